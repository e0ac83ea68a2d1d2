// The clock every step is timed with, and a compiler barrier.
#pragma once

#include <time.h>

#include <cstdint>

namespace bench {

// CLOCK_MONOTONIC in ns (a vDSO call, no system call, when the clock source is the TSC).
inline std::int64_t now_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return std::int64_t(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

// Tells the compiler the object is read and memory may have changed, so the
// computation that produced it is neither removed nor moved past the clock.
template <typename T>
inline void escape(const T& object) {
  __asm__ __volatile__("" : : "r"(&object) : "memory");
}

}  // namespace bench
