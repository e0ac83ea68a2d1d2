// HIL timing mode. One cycle, as the control task runs it over CAN: at the
// release (absolute wall-clock time k * period), SYNC on every bus, collect
// every drive's TPDOs (deadline: collect_fraction of the period after the
// release), then the RPDOs (controlword + target torque). Measured per cycle
// on CLOCK_MONOTONIC:
//   wake    release -> the thread runs (the OS's wake-up latency)
//   in      SYNC sent -> every TPDO of the cycle received (the bus round trip:
//           frames on the wire, the drives' answer, the receive path)
//   step    the control step between them (options.step: the shipped OSFTDE
//           configuration for 3 or 7 drives, timing_step.cpp; none otherwise)
//   cycle   SYNC sent -> every RPDO handed to the kernel (the whole cycle,
//           the step included)
//   cpu     the thread's own CPU time over sync + collect + write, the step
//           not included (CLOCK_THREAD_CPUTIME_ID: encode/decode and the
//           syscalls, user and kernel; time blocked in poll() does not count)
// Pacing is the wall clock; on a machine without vcan the kernel, its vcan
// and both programs run in a QEMU/TCG guest (options.environment), where every
// figure is emulated, far slower than native, and only the trend per drive
// means something.
#include "timing.hpp"

#include <cstdio>
#include <ctime>

#include <nlohmann/json.hpp>

#include "osftde/hal/latency_histogram.hpp"
#include "osftde/hal/linux/posix_clock.hpp"

namespace osftde::firmware {

namespace {

hal::TimeNs thread_cpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<hal::TimeNs>(ts.tv_sec) * hal::kNsPerS + ts.tv_nsec;
}

using Histogram = hal::LatencyHistogram<20000>;  // 1 us bins up to 20 ms (a TCG guest's cycles are ms)

// A histogram's summary in us.
nlohmann::ordered_json json_stats(const Histogram& h) {
  return {{"median", static_cast<double>(h.quantile(0.5)) / 1e3},
          {"p99", static_cast<double>(h.quantile(0.99)) / 1e3},
          {"max", static_cast<double>(h.max()) / 1e3},
          {"mean", h.mean() / 1e3}};
}

}  // namespace

int run_timing(hal::canopen::CanOpenMaster& master, const hal::canopen::MasterConfig& config, const TimingOptions& o,
               nlohmann::ordered_json* json) {
  hal::PosixClock clock;
  const hal::TimeNs period = static_cast<hal::TimeNs>(o.period * 1e9);
  const hal::TimeNs deadline_after = static_cast<hal::TimeNs>(o.collect_fraction * static_cast<double>(period));
  double zero[hal::canopen::kMaxDrives] = {};
  double q[hal::canopen::kMaxDrives] = {}, qd[hal::canopen::kMaxDrives] = {}, tau[hal::canopen::kMaxDrives] = {};

  // Bring-up, polled every period as the loop would.
  hal::TimeNs release = clock.now();
  hal::BringUp b = hal::BringUp::in_progress;
  for (int tick = 0; b == hal::BringUp::in_progress && tick < 60'000; ++tick) {
    release += period;
    clock.sleep_until(release);
    master.poll(clock.now());
    master.sync(clock.now());  // from NMT start on: the drives' first cycles, before 0x6061 is read back
    b = master.bring_up(clock.now());
  }
  if (b != hal::BringUp::done) {
    std::fprintf(stderr, "firmware --timing: bring-up failed: %s\n", master.error_text());
    master.shut_down(master.now());  // NMT pre-operational (a failure after NMT start left them operational)
    return 1;
  }

  Histogram wake, in, step, cycle, cpu;
  std::uint64_t overruns = 0, timeouts = 0, enable_cycles = 0;
  enum class Phase { enabling, measuring, stopping } phase = Phase::enabling;
  master.request(hal::DriveRequest::enable);
  int measured = 0, stop_cycles = 0;
  release = clock.now();
  std::uint64_t skipped = 0;
  while (true) {
    release += period;
    // Behind by more than a period (the last cycle overran): skip ahead to the
    // latest period boundary, as the cyclic executive does, and count it.
    const hal::TimeNs late = clock.now() - release;
    if (late > period) {
      release += late / period * period;
      if (phase == Phase::measuring) skipped += static_cast<std::uint64_t>(late / period);
    }
    clock.sleep_until(release);
    const hal::TimeNs w0 = clock.now();
    const hal::TimeNs c0 = thread_cpu();
    master.sync(w0);
    const hal::BusResult r = master.collect(release + deadline_after);
    const hal::TimeNs w1 = clock.now();
    hal::TimeNs c_step = 0;
    if (o.step != nullptr) {
      const hal::TimeNs s0 = thread_cpu();
      for (int i = 0; i < config.drives; ++i) {
        q[i] = master.position(i);
        qd[i] = master.velocity(i);
      }
      o.step->step(o.step->self, q, qd, tau);  // timed, not sent: the drives are rotors, not the arm
      c_step = thread_cpu() - s0;
    }
    const hal::TimeNs w_step = clock.now();
    master.write(zero);
    const hal::TimeNs w2 = clock.now();
    const hal::TimeNs c1 = thread_cpu() - c_step;
    master.poll(w2);  // heartbeats, EMCY, bus state: the slow-rate work, not timed
    if (phase == Phase::enabling) {
      ++enable_cycles;
      if (master.drives().all_enabled) phase = Phase::measuring;
      if (enable_cycles > 20'000 || master.drives().any_fault) {
        std::fprintf(stderr, "firmware --timing: the drives did not enable\n");
        master.shut_down(master.now() + 500 * hal::kNsPerMs);
        return 1;
      }
      continue;
    }
    if (phase == Phase::measuring) {
      wake.add(w0 - release);
      in.add(w1 - w0);
      if (o.step != nullptr) step.add(w_step - w1);
      cycle.add(w2 - w0);
      cpu.add(c1 - c0);
      if (r != hal::BusResult::ok) ++timeouts;
      if (w2 - release > period) ++overruns;
      if (++measured == o.cycles) {
        phase = Phase::stopping;
        master.request(hal::DriveRequest::quick_stop);
      }
      continue;
    }
    if (master.drives().all_stopped || ++stop_cycles > 5000) break;
  }
  master.shut_down(master.now() + 500 * hal::kNsPerMs);

  double worst_utilisation = 0.0;
  for (int i = 0; i < config.buses; ++i)
    worst_utilisation = master.bus_utilisation(i) > worst_utilisation ? master.bus_utilisation(i) : worst_utilisation;
  const double ceiling_hz = worst_utilisation > 0.0 ? 1.0 / (o.period * worst_utilisation) : 0.0;
  std::printf("timing: %d drives on %d bus(es), %.0f Hz (%s), %d cycles; bus-load ceiling %.0f Hz; control step: %s\n",
              config.drives, config.buses, 1.0 / o.period, o.environment, measured, ceiling_hz,
              o.step != nullptr ? o.step->name : "none");
  wake.print_summary(stdout, "wake");
  in.print_summary(stdout, "tpdos_in");
  if (o.step != nullptr) step.print_summary(stdout, "control_step");
  cycle.print_summary(stdout, "cycle");
  cpu.print_summary(stdout, "driver_cpu");
  std::printf("timing: %llu overruns (cycle end past the period), %llu periods skipped, %llu incomplete collects\n",
              static_cast<unsigned long long>(overruns), static_cast<unsigned long long>(skipped),
              static_cast<unsigned long long>(timeouts));
  if (json != nullptr) {
    nlohmann::ordered_json& j = *json;
    j = {{"drives", config.drives}, {"buses", config.buses}, {"rate_hz", 1.0 / o.period},
         {"cycles", measured},      {"environment", o.environment}};
    if (o.step != nullptr) j["control_step"] = o.step->name;
    j["bus_load_worst"] = worst_utilisation;
    j["bus_load_ceiling_hz"] = ceiling_hz;
    j["overruns"] = overruns;
    j["periods_skipped"] = skipped;
    j["incomplete_collects"] = timeouts;
    j["wake_us"] = json_stats(wake);
    j["tpdos_in_us"] = json_stats(in);
    if (o.step != nullptr) j["control_step_us"] = json_stats(step);
    j["cycle_us"] = json_stats(cycle);
    j["driver_cpu_us"] = json_stats(cpu);
  }
  return 0;
}

}  // namespace osftde::firmware
