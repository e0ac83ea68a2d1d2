#include "osftde/hal/linux/realtime.hpp"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace osftde::hal {

RealtimeReport setup_realtime(const RealtimeRequest& req) {
  RealtimeReport r;
  if (req.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.memory_locked = true;
      r.memory_note = "mlockall(MCL_CURRENT|MCL_FUTURE) granted";
    } else {
      r.memory_note = std::string("mlockall refused: ") + std::strerror(errno) + " (needs CAP_IPC_LOCK or RLIMIT_MEMLOCK)";
    }
  } else {
    r.memory_note = "memory locking not requested";
  }
  if (req.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = req.fifo_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
      r.fifo = true;
      r.fifo_note = "SCHED_FIFO priority " + std::to_string(req.fifo_priority) + " granted";
    } else {
      r.fifo_note = std::string("SCHED_FIFO refused: ") + std::strerror(errno) +
                    " (needs CAP_SYS_NICE or an rtprio limit); running SCHED_OTHER";
    }
  } else {
    r.fifo_note = "SCHED_FIFO not requested";
  }
  if (req.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(req.cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) == 0) {
      r.pinned = true;
      r.pin_note = "pinned to CPU " + std::to_string(req.cpu);
    } else {
      r.pin_note = std::string("CPU pinning refused: ") + std::strerror(errno);
    }
  } else {
    r.pin_note = "CPU pinning not requested";
  }
  return r;
}

void RealtimeReport::print(std::FILE* f) const {
  std::fprintf(f, "realtime: %s; %s; %s\n", memory_note.c_str(), fifo_note.c_str(), pin_note.c_str());
}

}  // namespace osftde::hal
