// The master's SDO client (CiA 301 7.2.4.3): one confirmed transfer at a time
// on one server's default SDO channel (requests on 0x600 + node, responses on
// 0x580 + node), expedited or segmented.
//
//  - Upload: initiate upload request; an expedited answer (e = 1) ends it, a
//    segmented one (e = 0, the size in bytes 4..7 if s = 1) is followed by
//    upload segment requests with the toggle bit 0, 1, 0, ... until the
//    segment with c = 1, its n unused bytes not taken.
//  - Download: up to 4 bytes expedited (e = 1, s = 1, n = 4 - size); longer
//    data in a segmented download: initiate with s = 1 and the size, then
//    segments of 7 bytes, the last with c = 1 and n = 7 - its data bytes, each
//    confirmed with the same toggle bit.
//  - Either side may abort. The client aborts a toggle bit that did not
//    alternate (0x05030000), an upload longer than its buffer (0x05040005,
//    unless the caller asked to truncate), an upload whose data differs from
//    the size indicated (0x06070010); the caller aborts a transfer that ran
//    past its timeout (abort(), 0x05040000).
//
// The client keeps no clock: the caller times each request it sends. It
// holds no copy of the data: an upload writes into the caller's buffer, a
// download reads from the caller's data, both until the transfer ends. The
// longest object it transfers is kSdoMaxTransfer bytes. Nothing allocates,
// nothing throws.
#pragma once

#include <cstddef>
#include <cstdint>

#include "osftde/hal/can/can_iface.hpp"
#include "osftde/hal/canopen/protocol.hpp"

namespace osftde::hal::canopen {

// The longest object the master's SDO client uploads or downloads [bytes]
// (what a buffer for a device name, 0x1008, holds).
constexpr std::size_t kSdoMaxTransfer = 64;

class SdoClient {
 public:
  // What a frame from the server did to the transfer.
  enum class Event : std::uint8_t {
    ignored,       // not an answer of this transfer (none open, or another index / sub-index)
    malformed,     // an SDO frame this transfer does not expect here (the wrong command): still waiting
    send,          // the transfer goes on: send `reply` (the next request)
    done,          // the transfer is complete
    server_abort,  // the server aborted it (abort_code())
    client_abort,  // the client aborts it: send `reply` (the abort request, abort_code())
  };

  // Reads index:sub into `buffer` (at most `capacity` bytes, capacity <= kSdoMaxTransfer).
  // `truncate`: data past the capacity is dropped (received() counts it),
  // instead of an abort 0x05040005. Returns the initiate upload request.
  CanFrame start_upload(std::uint8_t node, std::uint16_t index, std::uint8_t sub, std::uint8_t* buffer,
                        std::size_t capacity, bool truncate = false);
  // Writes `size` bytes (1..kSdoMaxTransfer) of `data`, little endian as the
  // object's type has them, to index:sub. Returns the initiate download request.
  CanFrame start_download(std::uint8_t node, std::uint16_t index, std::uint8_t sub, const std::uint8_t* data,
                          std::size_t size);
  // A frame from the server (on 0x580 + node; any other is ignored).
  Event on_frame(const CanFrame& f, CanFrame& reply);
  // Ends the open transfer with an abort request carrying `code` (returned, to send).
  CanFrame abort(std::uint32_t code);

  bool busy() const { return state_ != State::idle; }
  bool uploading() const { return upload_; }
  std::uint16_t index() const { return index_; }
  std::uint8_t subindex() const { return sub_; }
  std::uint32_t abort_code() const { return abort_code_; }
  // After an upload: the data bytes the server sent (may exceed the capacity
  // when truncating), and the size it indicated (0: not indicated, as in an
  // expedited answer with s = 0, whose 4 bytes are in the buffer).
  std::size_t received() const { return received_; }
  std::size_t stored() const { return received_ < capacity_ ? received_ : capacity_; }
  std::size_t size_indicated() const { return size_; }
  bool segmented() const { return segmented_; }
  // The first up to 4 bytes of the upload, little endian (an expedited value).
  std::uint32_t value() const;

 private:
  enum class State : std::uint8_t { idle, initiate, segments };
  Event client_abort(std::uint32_t code, CanFrame& reply);
  // A server's frame decoded as either kind of SDO response.
  struct Reply {
    SdoMessage expedited_message{};
    SdoSegmented segmented_message{};
    bool expedited = false;
    bool segmented = false;
  };
  static Reply read_reply(const CanFrame& f);
  // While the initiate is outstanding: a response about another object (not ours to take).
  bool about_another_object(const Reply& r) const;
  Event on_upload(const CanFrame& f, CanFrame& reply);
  Event on_download(const CanFrame& f, CanFrame& reply);
  CanFrame next_download_segment();

  State state_ = State::idle;
  bool upload_ = false;
  bool truncate_ = false;
  bool segmented_ = false;
  bool toggle_ = false;      // of the segment requested / sent last
  std::uint8_t node_ = 0;
  std::uint16_t index_ = 0;
  std::uint8_t sub_ = 0;
  std::uint8_t* buffer_ = nullptr;
  const std::uint8_t* data_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t received_ = 0;  // upload: data bytes so far; download: bytes sent so far
  std::size_t size_ = 0;      // upload: size indicated; download: the data's size
  std::uint32_t abort_code_ = 0;
};

}  // namespace osftde::hal::canopen
