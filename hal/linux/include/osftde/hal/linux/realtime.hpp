// Real-time setup of the calling thread on Linux: lock memory, ask for
// SCHED_FIFO, pin to a CPU. Each step reports whether it was granted and why
// not, so a run without privileges says so instead of silently being soft.
#pragma once

#include <cstdio>
#include <string>

namespace osftde::hal {

struct RealtimeRequest {
  bool lock_memory = true;
  int fifo_priority = 80;  // 0: do not ask for SCHED_FIFO
  int cpu = -1;            // -1: do not pin
};

struct RealtimeReport {
  bool memory_locked = false;
  bool fifo = false;
  bool pinned = false;
  std::string memory_note, fifo_note, pin_note;
  void print(std::FILE* f) const;
};

RealtimeReport setup_realtime(const RealtimeRequest& req);

}  // namespace osftde::hal
