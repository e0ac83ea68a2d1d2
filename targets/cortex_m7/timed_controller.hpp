// A controller seen through a stopwatch: forwards step() (whatever its
// arguments) and reset() to the wrapped controller and keeps min / mean / max
// of the clock's difference around each step(). The control task calls it as
// it calls any controller; nothing of the step changes.
#pragma once

#include <cstdint>
#include <type_traits>
#include <utility>

#include "osftde/hal/time.hpp"

namespace osftde::m7 {

struct StepCost {
  std::uint64_t count = 0;
  std::int64_t sum = 0;
  std::int64_t min = INT64_MAX;
  std::int64_t max = 0;
  void add(std::int64_t d) {
    ++count;
    sum += d;
    if (d < min) min = d;
    if (d > max) max = d;
  }
  double mean() const { return count ? static_cast<double>(sum) / static_cast<double>(count) : 0.0; }
};

// Controller::kTakesStepInterval where the controller declares it (the
// control task then hands step() the interval since the last one), else false.
template <typename C, typename = void>
struct takes_step_interval : std::false_type {};
template <typename C>
struct takes_step_interval<C, std::void_t<decltype(C::kTakesStepInterval)>>
    : std::bool_constant<C::kTakesStepInterval> {};

template <typename Controller, typename Clock>
class TimedController {
 public:
  using Scalar = typename Controller::Scalar;
  static constexpr int N = Controller::N;
  using References = typename Controller::References;
  static constexpr bool kTakesStepInterval = takes_step_interval<Controller>::value;

  TimedController(Controller& c, const Clock& clock) : c_(c), clock_(clock) {}

  template <typename... Args>
  auto step(Args&&... args) {
    const hal::TimeNs t0 = clock_.now();
    auto out = c_.step(std::forward<Args>(args)...);
    const hal::TimeNs t1 = clock_.now();
    cost_.add(t1 - t0);
    return out;
  }
  void reset() { c_.reset(); }
  const StepCost& cost() const { return cost_; }

 private:
  Controller& c_;
  const Clock& clock_;
  StepCost cost_;
};

}  // namespace osftde::m7
