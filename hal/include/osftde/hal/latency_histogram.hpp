// cyclictest-style statistics of a duration: min / avg / max and a histogram
// of 1 us bins with an overflow bucket. Fixed size, no allocation.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <limits>

#include "osftde/hal/time.hpp"

namespace osftde::hal {

template <std::size_t Bins = 1000>
class LatencyHistogram {
 public:
  void add(TimeNs d) {
    if (d < 0) d = 0;  // a clock that woke early counts as zero latency
    min_ = std::min(min_, d);
    max_ = std::max(max_, d);
    sum_ += d;
    ++count_;
    const auto bin = static_cast<std::size_t>(d / kNsPerUs);
    if (bin < Bins) ++bins_[bin]; else ++overflow_;
  }
  void reset() { *this = LatencyHistogram(); }

  std::uint64_t count() const { return count_; }
  TimeNs min() const { return count_ ? min_ : 0; }
  TimeNs max() const { return max_; }
  double mean() const { return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0; }
  std::uint64_t bin(std::size_t us) const { return us < Bins ? bins_[us] : 0; }
  std::uint64_t overflow() const { return overflow_; }
  // Smallest d (1 us resolution) with at least fraction q of the samples at or below it.
  TimeNs quantile(double q) const {
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(count_));
    std::uint64_t acc = 0;
    for (std::size_t i = 0; i < Bins; ++i) {
      acc += bins_[i];
      if (acc >= target && acc > 0) return std::min(static_cast<TimeNs>(i + 1) * kNsPerUs, max_);
    }
    return max_;
  }

  // One line, cyclictest-like: "name: C:count Min:.. Avg:.. Max:.. (us)".
  void print_summary(std::FILE* f, const char* name) const {
    std::fprintf(f, "%-12s C:%9llu Min:%8.1f Avg:%8.1f P99:%8.1f Max:%8.1f us  (>%zu us: %llu)\n", name,
                 static_cast<unsigned long long>(count_), static_cast<double>(min()) / 1e3, mean() / 1e3,
                 static_cast<double>(quantile(0.99)) / 1e3, static_cast<double>(max_) / 1e3, Bins,
                 static_cast<unsigned long long>(overflow_));
  }
  // The histogram, one "us count" line per non-empty bin, as cyclictest -h prints.
  void print_histogram(std::FILE* f, const char* name) const {
    std::fprintf(f, "# histogram of %s (1 us bins)\n", name);
    for (std::size_t i = 0; i < Bins; ++i)
      if (bins_[i]) std::fprintf(f, "%06zu %llu\n", i, static_cast<unsigned long long>(bins_[i]));
    std::fprintf(f, "# overflow %llu\n", static_cast<unsigned long long>(overflow_));
  }

 private:
  std::array<std::uint64_t, Bins> bins_{};
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  TimeNs min_ = std::numeric_limits<TimeNs>::max();
  TimeNs max_ = 0;
  std::int64_t sum_ = 0;
};

}  // namespace osftde::hal
