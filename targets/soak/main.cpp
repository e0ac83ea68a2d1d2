// The soak: the Gauss paper's figure eight on the Panda (7-DOF, OSFTDE with
// the null-space posture, 1 kHz) through the firmware's loop
// (hal::run_control_loop: the same ControlTask, schedule and in-process bus
// as host_sim) for an hour of simulated time, with faults injected at random
// and a recovery after each, then checked:
//
//   every injected fault got its defined reaction (count per kind),
//   no command beyond the envelope in any running cycle (max |tau_i| / limit_i,
//     max |tau_i(k) - tau_i(k-1)| / (rate_i L)),
//   no overrun in simulated time other than the injected ones,
//   no allocation in the loop after start-up (an operator-new counter; in a
//     build with the Eigen malloc guard, Eigen's too), no RSS growth.
//
//   soak [--hours H | --seconds S] [--seed N] [--fault-every S] [--quiet]
//
// Exit 0 if every check holds, 1 if one fails, 2 on bad options.
//
// The faults (one at a time; the next is drawn 2..2 x --fault-every s after
// the run is back in running mode), with the reaction each must get:
//   drop_short    1-3 samples in a row missing: no stop (the last torque is
//                 held in those cycles, MissedSampleTorque::hold_last), control
//                 goes on with the next sample
//   drive_silent  a drive stops answering: safe stop missed_samples on the 4th
//                 missing sample (max_missed_samples 3)
//   drive_fault   a drive reports a fault (EMCY / statusword): stop
//                 drive_fault in the cycle it is seen
//   nan_sample    a NaN position in one sample: stop controller_fault in
//                 that cycle
//   overrun       the control task's tick runs 1-3 periods long: the loop
//                 skips those releases (counted), no stop
//   torque_step   the reference jumps 0.5 m for 0.3 s (saturating torques):
//                 every command within the envelope; the arm may come to a
//                 joint-limit stop (joint_position_limit / joint_velocity_limit)
//                 or ride it out, both are the defined reaction
//
// The recovery, as an operator would after a safe stop: the loop's stop is
// left to finish (stopped: zero torque; the in-process drives have no brake),
// 0.2 s later the arm is put back at the rest posture (homing), and the task
// is reset (ControlTask::reset: the latch cleared, the controller's history
// dropped, the drives enabled again); the figure eight starts again from its
// settle phase. Faults that need no stop need no recovery.
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <random>
#include <string>

#include "cli.hpp"
#include "osftde/hal/control_loop.hpp"
#include "osftde/sim/bus_case.hpp"
#include "osftde/sim/gauss_loop_parts.hpp"
#include "osftde/sim/gauss_nominal_inertia.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/virtual_clock.hpp"

// ---- allocation counter: every operator new while counting ----------------
namespace {
bool g_counting = false;
std::uint64_t g_news = 0;
void* counted_new(std::size_t n) {
  if (g_counting) ++g_news;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* counted_new_aligned(std::size_t n, std::align_val_t a) {
  if (g_counting) ++g_news;
  const std::size_t al = static_cast<std::size_t>(a);
  void* p = nullptr;
  if (posix_memalign(&p, al < sizeof(void*) ? sizeof(void*) : al, n ? n : 1) == 0) return p;
  throw std::bad_alloc();
}
}  // namespace
void* operator new(std::size_t n) { return counted_new(n); }
void* operator new[](std::size_t n) { return counted_new(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {
using namespace osftde;
using hal::TimeNs;
using Plant = sim::SpatialPlant<double, 7>;
using Inner = sim::InProcessBus<double, 7, Plant>;

// Resident pages (/proc/self/statm: size, resident, shared): all, and the
// anonymous ones (resident - shared: heap, stack, data; not the binary's and
// libraries' file-backed pages, which come in as code paths first run).
struct Rss {
  long resident = -1, anonymous = -1;
};
Rss resident_pages() {
  Rss r;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return r;
  long size = 0, resident = 0, shared = 0;
  if (std::fscanf(f, "%ld %ld %ld", &size, &resident, &shared) == 3) r = {resident, resident - shared};
  std::fclose(f);
  return r;
}

// The in-process bus with one more fault: a NaN in the next sample's position.
class SoakBus {
 public:
  explicit SoakBus(Inner& inner) : inner_(inner) {}
  hal::BringUp bring_up(TimeNs now) { return inner_.bring_up(now); }
  void request(hal::DriveRequest r) { inner_.request(r); }
  hal::DriveSummary drives() const { return inner_.drives(); }
  void sync(TimeNs release) { inner_.sync(release); }
  void poll(TimeNs now) { inner_.poll(now); }
  TimeNs now() const { return inner_.now(); }
  const hal::BusStats& stats() const { return inner_.stats(); }
  hal::BusResult write(const Vec<double, 7>& tau) { return inner_.write(tau); }
  hal::BusResult collect(hal::JointSample<double, 7>& out, TimeNs deadline) {
    const hal::BusResult r = inner_.collect(out, deadline);
    if (nan_joint_ >= 0 && out.valid) {
      out.joints.q(nan_joint_) = std::numeric_limits<double>::quiet_NaN();
      nan_joint_ = -1;
    }
    return r;
  }
  void nan_in_next_sample(int joint) { nan_joint_ = joint; }

 private:
  Inner& inner_;
  int nan_joint_ = -1;
};

enum class Fault : int { drop_short = 0, drive_silent, drive_fault, nan_sample, overrun, torque_step };
constexpr int kKinds = 6;
const char* to_string(Fault f) {
  switch (f) {
    case Fault::drop_short: return "drop_short";
    case Fault::drive_silent: return "drive_silent";
    case Fault::drive_fault: return "drive_fault";
    case Fault::nan_sample: return "nan_sample";
    case Fault::overrun: return "overrun";
    case Fault::torque_step: return "torque_step";
  }
  return "?";
}
const char* reaction(Fault f) {
  switch (f) {
    case Fault::drop_short: return "no stop, control goes on";
    case Fault::drive_silent: return "stop missed_samples on the 4th miss";
    case Fault::drive_fault: return "stop drive_fault in the cycle seen";
    case Fault::nan_sample: return "stop controller_fault in that cycle";
    case Fault::overrun: return "releases skipped, no stop";
    case Fault::torque_step: return "within envelope; ride out or joint-limit stop";
  }
  return "?";
}

// The command line, declared in one place.
struct Options {
  double seconds = 3600.0;
  std::uint64_t seed = 20261221;
  double fault_every = 10.0;  // mean seconds of running between faults
  bool quiet = false;
};

void declare_options(CLI::App& app, Options& o) {
  // --hours sets the same duration in hours (the default, one hour).
  auto* hours = app.add_option_function<double>(
                       "--hours", [&o](double h) { o.seconds = 3600.0 * h; }, "simulated time [h] (default: 1)")
                    ->check(cli::Positive);
  app.add_option("--seconds", o.seconds, "simulated time [s]")->check(cli::Positive)->excludes(hours);
  app.add_option("--seed", o.seed, "seed of the fault draws");
  app.add_option("--fault-every", o.fault_every, "mean running time between faults [s]")->check(cli::at_least(0.2));
  app.add_flag("--quiet", o.quiet, "do not name each fault that is not answered as defined");
}

// Counters per fault kind.
struct KindCount {
  long injected = 0, answered = 0, stopped = 0;  // stopped: torque_step ending in a joint-limit stop
};

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  CLI::App app{"soak: the Panda's figure eight through the firmware loop with injected faults and recoveries, "
               "checked (exit 0 if every check holds, 1 if one fails, 2 on bad options)",
               "soak"};
  cli::conventions(app);
  declare_options(app, opt);
  if (const int rc = cli::parse(app, argc, argv); rc >= 0) return rc;
  sim::GaussScenarioOptions o;  // the Table I scenario: 1 kHz, the Panda's limits
  const double cycle_time = 4.0;  // the fast figure eight
  const sim::GaussCaseModels models = sim::gauss_case_models(sim::GaussModelError::alternating_10pct, o.relative_error);
  // A_bar of the controller's model: the generated header (cmake/panda_nominal_inertia.cmake).
  const sim::GaussNominalInertia nominal = sim::gauss_nominal_inertia(sim::GaussModelError::alternating_10pct);
  if (!nominal.admissible) {
    std::fprintf(stderr, "soak: no admissible A_bar\n");
    return 1;
  }
  Plant plant = sim::gauss_plant(models, o);
  Inner inner(plant);
  SoakBus bus(inner);
  sim::PandaOsftde controller = sim::gauss_osftde(models, o, nominal);
  const sim::FigureEight eight = sim::gauss_figure_eight(models, o, cycle_time);
  const hal::SafetyEnvelope<double, 7> envelope = sim::gauss_envelope(o);
  const TimeNs period = static_cast<TimeNs>(std::llround(o.period * 1e9));
  const hal::StaticSchedule<3> schedule = sim::scenario_schedule(period);
  const std::uint64_t ticks = static_cast<std::uint64_t>(std::llround(opt.seconds / o.period));
  std::printf("soak: Panda figure eight (%.0f s per cycle, alternating_10pct, A_bar = %.4f A(q_rest)), OSFTDE through the "
              "loop at %.0f Hz, %.0f s of simulated time (%" PRIu64 " ticks), seed %" PRIu64 ", a fault every ~%.0f s\n",
              cycle_time, nominal.scale, 1.0 / o.period, opt.seconds, ticks, opt.seed, opt.fault_every);
  std::fflush(stdout);

  std::mt19937_64 rng(opt.seed);
  auto uniform = [&](double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); };
  auto pick = [&](int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); };

  // The scenario's references, from the first running sample after each (re)start.
  std::tuple<TaskReference<double, 3>> refs;
  bool started = false;
  TimeNs t0 = 0;
  Vec<double, 3> offset = Vec<double, 3>::Zero();  // torque_step
  auto references_at = [&](TimeNs stamp) -> const std::tuple<TaskReference<double, 3>>& {
    if (!started) {
      started = true;
      t0 = stamp;
    }
    auto& r = std::get<0>(refs);
    eight.sample(static_cast<double>(stamp - t0) * 1e-9, r.position, r.velocity, r.acceleration);
    r.position += offset;
    return refs;
  };

  sim::VirtualClock clock;
  KindCount kinds[kKinds];
  long unexplained_stops = 0, restarts = 0, stops_by_reason[16] = {};
  std::uint64_t injected_overruns = 0, injected_skips = 0;
  double max_torque_ratio = 0.0, max_rate_ratio = 0.0;
  long running_cycles = 0, cycles_at_limit = 0;
  Vec<double, 7> prev_tau = Vec<double, 7>::Zero();
  bool prev_valid = false;
  const Vec<double, 7> rate_step = envelope.rate_limit * o.period;

  // The fault in progress.
  bool active = false;
  Fault kind = Fault::drop_short;
  long fault_cycle = 0;  // running cycles since the injection
  int fault_n = 0;       // drop_short: samples to drop; overrun: periods
  long next_fault = 0, since_start = 0;
  long stopped_for = 0;
  bool stop_counted = false;
  auto schedule_next = [&]() {
    next_fault = static_cast<long>(std::llround(uniform(0.2, 1.8) * opt.fault_every / o.period));
    since_start = 0;
  };
  schedule_next();

  auto finish_fault = [&](bool ok) {
    KindCount& k = kinds[static_cast<int>(kind)];
    if (ok) ++k.answered;
    else if (!opt.quiet)
      std::printf("soak: %s at %.3f s NOT answered as defined\n", to_string(kind), static_cast<double>(clock.now()) * 1e-9);
    active = false;
    offset.setZero();
    inner.drop_samples(false);
  };

  Rss rss_start;
  bool counting_started = false, rss_taken = false;
  const std::uint64_t warm_up = ticks < 8000 ? ticks / 4 : 2000;  // 2 s (a quarter of a short run)

  auto after_cycle = [&](const Vec<double, 7>& tau, auto& task) {
    const std::uint64_t tick = static_cast<std::uint64_t>(clock.now() / period);
    if (!counting_started) {  // from the first cycle on: the loop's own set-up is done
      counting_started = true;
      g_counting = true;
#ifdef EIGEN_RUNTIME_NO_MALLOC
      Eigen::internal::set_is_malloc_allowed(false);
#endif
    }
    if (!rss_taken && tick >= warm_up) {
      rss_taken = true;
      rss_start = resident_pages();  // (fopen allocates, with malloc: not counted, and freed)
    }
    const hal::ControlMode mode = task.mode();
    if (mode == hal::ControlMode::running) {
      ++running_cycles;
      ++since_start;
      for (int i = 0; i < 7; ++i) {
        const double r = std::fabs(tau(i)) / envelope.limit(i);
        max_torque_ratio = std::fmax(max_torque_ratio, std::isfinite(r) ? r : INFINITY);
        if (r >= 1.0 - 1e-12) ++cycles_at_limit;
        if (prev_valid) max_rate_ratio = std::fmax(max_rate_ratio, std::fabs(tau(i) - prev_tau(i)) / rate_step(i));
      }
      if (!tau.allFinite()) max_torque_ratio = INFINITY;
    }
    // Every write counts for the rate, also the zero of a stop: the next
    // running cycle after a restart is rated against it.
    prev_tau = tau;
    prev_valid = true;

    if (active) {
      ++fault_cycle;
      const bool stopped = task.stopped();
      const hal::SafeStopReason why = task.stop_reason();
      switch (kind) {
        case Fault::drop_short:
          if (stopped) {
            finish_fault(false);
          } else if (fault_cycle == fault_n) {
            inner.drop_samples(false);  // the next sample comes
          } else if (fault_cycle > fault_n) {
            finish_fault(true);  // and control goes on with it
          }
          break;
        case Fault::drive_silent:
          if (stopped || fault_cycle >= 4) finish_fault(why == hal::SafeStopReason::missed_samples && fault_cycle == 4);
          break;
        case Fault::drive_fault:
          finish_fault(why == hal::SafeStopReason::drive_fault && fault_cycle == 1 && tau.isZero(0.0));
          break;
        case Fault::nan_sample:
          finish_fault(why == hal::SafeStopReason::controller_fault && fault_cycle == 1 && tau.isZero(0.0));
          break;
        case Fault::overrun:
          if (stopped) finish_fault(false);
          else if (fault_cycle >= 50) finish_fault(true);
          break;
        case Fault::torque_step:
          if (fault_cycle == 300) offset.setZero();
          if (stopped) {
            const bool limit_stop = why == hal::SafeStopReason::joint_position_limit ||
                                    why == hal::SafeStopReason::joint_velocity_limit;
            if (limit_stop) ++kinds[static_cast<int>(kind)].stopped;
            finish_fault(limit_stop);
          } else if (fault_cycle >= 1300) {
            finish_fault(true);
          }
          break;
      }
      if (active) return true;
    }
    if (task.stopped()) {
      if (!stop_counted) ++stops_by_reason[static_cast<int>(task.stop_reason()) & 15];
      stop_counted = true;
      if (mode != hal::ControlMode::stopped) return true;  // the stop runs its course
      if (++stopped_for < 200) return true;               // 0.2 s, then the operator's recovery
      inner.set_fault_bits(0);
      inner.drop_samples(false);
      plant.reset(o.rest_posture);  // homed
      started = false;
      offset.setZero();
      task.reset();
      ++restarts;
      stopped_for = 0;
      stop_counted = false;
      schedule_next();
      return true;
    }
    if (mode != hal::ControlMode::running || since_start < next_fault) return true;
    // Inject the next fault (it acts from the next cycle on).
    kind = static_cast<Fault>(pick(0, kKinds - 1));
    ++kinds[static_cast<int>(kind)].injected;
    active = true;
    fault_cycle = 0;
    switch (kind) {
      case Fault::drop_short:
        fault_n = pick(1, 3);
        inner.drop_samples(true);
        break;
      case Fault::drive_silent: inner.drop_samples(true); break;
      case Fault::drive_fault: inner.set_fault_bits(1u << pick(0, 6)); break;
      case Fault::nan_sample: bus.nan_in_next_sample(pick(0, 6)); break;
      case Fault::overrun:
        fault_n = pick(1, 3);
        clock.advance(fault_n * period + period / 2);  // this tick's work ends late: fault_n releases pass
        ++injected_overruns;
        injected_skips += static_cast<std::uint64_t>(fault_n);
        break;
      case Fault::torque_step: {
        Vec<double, 3> d(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
        offset = 0.5 * d.normalized();
        break;
      }
    }
    return true;
  };
  // A stop that no fault explains is counted from the reasons below (the
  // faults' own stops are one per injection that stops).
  typename hal::ControlTask<SoakBus, sim::PandaOsftde>::Config tc;
  tc.envelope = envelope;
  hal::RingTrace<256> trace;
  const hal::ControlLoopStats s =
      hal::run_control_loop(clock, bus, controller, schedule, tc, ticks, references_at, after_cycle, trace);
  g_counting = false;
#ifdef EIGEN_RUNTIME_NO_MALLOC
  Eigen::internal::set_is_malloc_allowed(true);
#endif
  const Rss rss_end = resident_pages();
  const std::uint64_t news = g_news;

  // Stops: each injected fault that must stop stops once; torque_step may.
  long stops = 0;
  for (long n : stops_by_reason) stops += n;
  const long expected_stops = kinds[static_cast<int>(Fault::drive_silent)].answered +
                              kinds[static_cast<int>(Fault::drive_fault)].answered +
                              kinds[static_cast<int>(Fault::nan_sample)].answered +
                              kinds[static_cast<int>(Fault::torque_step)].stopped;
  unexplained_stops = stops - expected_stops;

  bool ok = true;
  auto check = [&](bool c, const char* what) {
    std::printf("  [%s] %s\n", c ? "ok" : "FAIL", what);
    ok = ok && c;
  };
  std::printf("\nsoak: %.1f s simulated, %" PRIu64 " ticks run, %ld running cycles, %ld restarts after a stop\n",
              static_cast<double>(clock.now()) * 1e-9, s.loop.ticks_run, running_cycles, restarts);
  std::printf("%-13s %8s %8s  %s\n", "fault", "injected", "answered", "defined reaction");
  long injected = 0, answered = 0;
  for (int k = 0; k < kKinds; ++k) {
    std::printf("%-13s %8ld %8ld  %s", to_string(static_cast<Fault>(k)), kinds[k].injected, kinds[k].answered,
                reaction(static_cast<Fault>(k)));
    if (static_cast<Fault>(k) == Fault::torque_step) std::printf(" (%ld joint-limit stops)", kinds[k].stopped);
    std::printf("\n");
    injected += kinds[k].injected;
    answered += kinds[k].answered;
  }
  std::printf("stops by reason:");
  for (int r = 0; r < 16; ++r)
    if (stops_by_reason[r] > 0) std::printf(" %s %ld", hal::to_string(static_cast<hal::SafeStopReason>(r)), stops_by_reason[r]);
  std::printf("\n");
  std::printf("max |tau_i| / limit_i = %.12f (%ld joint-cycles at the limit); max |dtau_i| / (rate_i L) = %.12f\n",
              max_torque_ratio, cycles_at_limit, max_rate_ratio);
  std::printf("overruns %" PRIu64 " (injected %" PRIu64 "), ticks skipped %" PRIu64 " (injected %" PRIu64 ")\n",
              s.loop.overruns, injected_overruns, s.loop.ticks_skipped, injected_skips);
  std::printf("allocations (operator new%s) in the loop: %" PRIu64 "; RSS from %.1f s on: %ld -> %ld pages, of them "
              "anonymous %ld -> %ld\n",
#ifdef EIGEN_RUNTIME_NO_MALLOC
              " and Eigen's malloc guard",
#else
              "",
#endif
              news, static_cast<double>(warm_up) * o.period, rss_start.resident, rss_end.resident, rss_start.anonymous,
              rss_end.anonymous);
  char line[160];
  std::snprintf(line, sizeof line, "every injected fault answered as defined (%ld of %ld)", answered, injected);
  check(answered == injected && !active, line);
  std::snprintf(line, sizeof line, "no stop without an injected fault (%ld)", unexplained_stops);
  check(unexplained_stops == 0, line);
  check(max_torque_ratio <= 1.0, "no command beyond a torque limit");
  check(max_rate_ratio <= 1.0 + 1e-9, "no command beyond a torque-rate limit (running cycles)");
  check(s.loop.overruns == injected_overruns && s.loop.ticks_skipped == injected_skips,
        "no overrun in simulated time but the injected ones");
  check(news == 0, "no allocation in the loop after start-up");
#if defined(__SANITIZE_ADDRESS__)
#define OSFTDE_SOAK_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OSFTDE_SOAK_ASAN 1
#endif
#endif
#ifdef OSFTDE_SOAK_ASAN
  std::printf("  [--] memory growth not checked under AddressSanitizer (its shadow and quarantine pages grow the RSS)\n");
#else
  check(rss_start.anonymous > 0 && rss_end.anonymous <= rss_start.anonymous, "no memory growth (anonymous RSS)");
#endif
  check(s.loop.ticks_run + s.loop.ticks_skipped == ticks, "every release of the run run or skipped");
  std::printf("soak: %s (seed %" PRIu64 ")\n", ok ? "PASSED" : "FAILED", opt.seed);
  return ok ? 0 : 1;
}
