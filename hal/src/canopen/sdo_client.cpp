#include "osftde/hal/canopen/sdo_client.hpp"

namespace osftde::hal::canopen {

CanFrame SdoClient::start_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t* buffer,
                                 std::size_t capacity, bool truncate) {
  *this = SdoClient{};
  state_ = State::initiate;
  upload_ = true;
  truncate_ = truncate;
  node_ = node;
  index_ = index;
  sub_ = sub;
  buffer_ = buffer;
  capacity_ = buffer == nullptr ? 0 : (capacity > kSdoMaxTransfer ? kSdoMaxTransfer : capacity);
  return encode_sdo({SdoKind::upload_request, index, sub, 0, 0}, node);
}

CanFrame SdoClient::start_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, const std::uint8_t* data,
                                   std::size_t size) {
  *this = SdoClient{};
  state_ = State::initiate;
  node_ = node;
  index_ = index;
  sub_ = sub;
  data_ = data;
  size_ = size > kSdoMaxTransfer ? kSdoMaxTransfer : size;
  if (size_ <= 4) {  // expedited, size indicated
    std::uint32_t v = 0;
    for (std::size_t i = size_; i-- > 0;) v = (v << 8) | data[i];
    return encode_sdo({SdoKind::download_request, index, sub, v, static_cast<std::uint8_t>(size_)}, node);
  }
  segmented_ = true;
  SdoSegmented m;
  m.kind = SdoSegmentedKind::download_initiate;
  m.index = index;
  m.subindex = sub;
  m.size_indicated = true;
  m.size = static_cast<std::uint32_t>(size_);
  return encode_sdo_segmented(m, node);
}

CanFrame SdoClient::abort(std::uint32_t code) {
  abort_code_ = code;
  state_ = State::idle;
  return encode_sdo({SdoKind::abort, index_, sub_, code, 0}, node_);
}

SdoClient::Event SdoClient::client_abort(std::uint32_t code, CanFrame& reply) {
  reply = abort(code);
  return Event::client_abort;
}

std::uint32_t SdoClient::value() const {
  std::uint32_t v = 0;
  const std::size_t n = stored() < 4 ? stored() : 4;
  for (std::size_t i = n; i-- > 0;) v = (v << 8) | buffer_[i];
  return v;
}

SdoClient::Event SdoClient::on_frame(const CanFrame& f, CanFrame& reply) {
  if (state_ == State::idle || node_of(Function::sdo_tx, f.id) != node_) return Event::ignored;
  SdoMessage m;
  std::uint8_t node = 0;
  if (decode_sdo(f, true, m, node) && m.kind == SdoKind::abort) {
    // The server's abort names the transfer's index and sub-index, segments or not.
    if (m.index != index_ || m.subindex != sub_) return Event::ignored;
    abort_code_ = m.value;
    state_ = State::idle;
    return Event::server_abort;
  }
  return upload_ ? on_upload(f, reply) : on_download(f, reply);
}

SdoClient::Reply SdoClient::read_reply(const CanFrame& f) {
  Reply r;
  std::uint8_t node = 0;
  r.expedited = decode_sdo(f, true, r.expedited_message, node);
  r.segmented = !r.expedited && decode_sdo_segmented(f, true, r.segmented_message, node);
  return r;
}

bool SdoClient::about_another_object(const Reply& r) const {
  if (r.expedited) return r.expedited_message.index != index_ || r.expedited_message.subindex != sub_;
  return r.segmented && r.segmented_message.kind == SdoSegmentedKind::upload_initiate_response &&
         (r.segmented_message.index != index_ || r.segmented_message.subindex != sub_);
}

SdoClient::Event SdoClient::on_upload(const CanFrame& f, CanFrame& reply) {
  const Reply in = read_reply(f);
  const SdoMessage& m = in.expedited_message;
  const SdoSegmented& g = in.segmented_message;
  const bool expedited = in.expedited, segmented = in.segmented;
  if (state_ == State::initiate) {
    if (about_another_object(in)) return Event::ignored;
    if (expedited && m.kind == SdoKind::upload_response) {
      size_ = m.size;
      received_ = m.size != 0 ? m.size : 4;
      if (received_ > capacity_ && !truncate_) return client_abort(sdo_abort::out_of_memory, reply);
      for (std::size_t i = 0; i < stored(); ++i) buffer_[i] = static_cast<std::uint8_t>(m.value >> (8 * i));
      state_ = State::idle;
      return Event::done;
    }
    if (segmented && g.kind == SdoSegmentedKind::upload_initiate_response) {
      segmented_ = true;
      size_ = g.size_indicated ? g.size : 0;
      if (size_ > capacity_ && !truncate_) return client_abort(sdo_abort::out_of_memory, reply);
      state_ = State::segments;
      toggle_ = false;
      SdoSegmented r;
      r.kind = SdoSegmentedKind::upload_segment_request;
      reply = encode_sdo_segmented(r, node_);
      return Event::send;
    }
    return Event::malformed;
  }
  if (!segmented || g.kind != SdoSegmentedKind::upload_segment) return Event::malformed;
  if (g.toggle != toggle_) return client_abort(sdo_abort::toggle_bit, reply);
  for (int i = 0; i < g.count; ++i, ++received_)
    if (received_ < capacity_) buffer_[received_] = g.data[i];
  if (received_ > capacity_ && !truncate_) return client_abort(sdo_abort::out_of_memory, reply);
  if (size_ != 0 && (received_ > size_ || (g.last && received_ != size_)))
    return client_abort(sdo_abort::length_mismatch, reply);
  if (g.last) {
    state_ = State::idle;
    return Event::done;
  }
  toggle_ = !toggle_;
  SdoSegmented r;
  r.kind = SdoSegmentedKind::upload_segment_request;
  r.toggle = toggle_;
  reply = encode_sdo_segmented(r, node_);
  return Event::send;
}

CanFrame SdoClient::next_download_segment() {
  SdoSegmented s;
  s.kind = SdoSegmentedKind::download_segment;
  s.toggle = toggle_;
  const std::size_t left = size_ - received_;
  s.count = static_cast<std::uint8_t>(left < 7 ? left : 7);
  for (int i = 0; i < s.count; ++i) s.data[i] = data_[received_ + static_cast<std::size_t>(i)];
  received_ += s.count;
  s.last = received_ == size_;
  return encode_sdo_segmented(s, node_);
}

SdoClient::Event SdoClient::on_download(const CanFrame& f, CanFrame& reply) {
  const Reply in = read_reply(f);
  const SdoMessage& m = in.expedited_message;
  const SdoSegmented& g = in.segmented_message;
  const bool expedited = in.expedited, segmented = in.segmented;
  if (state_ == State::initiate) {
    if (about_another_object(in)) return Event::ignored;
    if (!expedited || m.kind != SdoKind::download_response) return Event::malformed;
    if (!segmented_) {
      state_ = State::idle;
      return Event::done;
    }
    state_ = State::segments;
    toggle_ = false;
    reply = next_download_segment();
    return Event::send;
  }
  if (!segmented || g.kind != SdoSegmentedKind::download_segment_response) return Event::malformed;
  if (g.toggle != toggle_) return client_abort(sdo_abort::toggle_bit, reply);
  if (received_ == size_) {
    state_ = State::idle;
    return Event::done;
  }
  toggle_ = !toggle_;
  reply = next_download_segment();
  return Event::send;
}

}  // namespace osftde::hal::canopen
