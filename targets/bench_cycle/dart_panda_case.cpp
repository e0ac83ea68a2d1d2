// The osf_dart rows: the OSF law on DART (dart_osf.hpp) on the Panda, k = 1
// (tool position), k = 2 (+ tool orientation) and 2b (+ the null-space posture
// behaviour), on the same input table, references, gains and torque limit as
// the osf rows of panda_case.cpp. Compiled only when CMake found DART
// (OSFTDE_BENCH_HAVE_DART); main.cpp registers them.
//
// No counting twin (DART's operations cannot be counted: flops are reported as
// unknown). count_ops instead runs the DART controller and a fresh
// OsfController side by side over the whole input table (every input the timed
// run sees) and reports max |tau_dart - tau_osf| / max(1, |tau_osf|).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include <dart/config.hpp>

#include "dart_osf.hpp"
#include "dart_panda.hpp"
#include "panda_setup.hpp"
#include "timer.hpp"

namespace bench {

namespace {

template <typename Task>
DartOsfController::Task dart_task(const osftde::TaskReference<double, 3>& ref) {
  DartOsfController::Task t;
  const osftde::PositionGains<double, 3> gains = benchmark_gains<double, 3>();
  t.kp = gains.kp;
  t.kv = gains.kv;
  t.velocity = ref.velocity;
  t.acceleration = ref.acceleration;
  if constexpr (std::is_same_v<Task, osftde::ToolPositionTask>) {
    t.type = DartOsfController::TaskType::tool_position;
    t.position = ref.position;
  } else {
    static_assert(std::is_same_v<Task, osftde::ToolOrientationTask>, "osf_dart has tool position and orientation");
    t.type = DartOsfController::TaskType::tool_orientation;
    t.rotation = osftde::rotation_from_vector<double>(ref.position);  // R_d from the rotation-vector reference
  }
  return t;
}

template <bool Behaviour, typename... Tasks, std::size_t... I>
DartOsfController::Config dart_config(const PandaPoint& point, std::index_sequence<I...>) {
  const auto refs = make_panda_references<double, Tasks...>(point);
  DartOsfController::Config c;
  (c.tasks.push_back(dart_task<std::tuple_element_t<I, std::tuple<Tasks...>>>(std::get<I>(refs))), ...);
  c.torque_limit = Eigen::VectorXd::Constant(kPandaDof, 1e9);  // as make_panda_controller
  if constexpr (Behaviour) {
    const auto p = benchmark_null_space_posture<double, 7>(point.q0);
    c.posture.enabled = true;
    c.posture.rest = p.rest;
    c.posture.kp = p.kp;
    c.posture.kv = p.kv;
  }
  return c;
}

template <bool Behaviour, typename... Tasks>
std::unique_ptr<DartOsfController> make_dart_controller(const PandaPoint& point) {
  return std::make_unique<DartOsfController>(make_dart_panda(point.model),
                                             dart_config<Behaviour, Tasks...>(point, std::index_sequence_for<Tasks...>{}));
}

template <bool Behaviour, typename... Tasks>
class DartPandaCase final : public Case {
 public:
  explicit DartPandaCase(std::shared_ptr<const PandaPoint> point)
      : point_(std::move(point)),
        controller_(make_dart_controller<Behaviour, Tasks...>(*point_)),
        q_(kPandaDof),
        dq_(kPandaDof) {
    info_.kind = Kind::osf_dart;
    info_.n = kPandaDof;
    info_.k = int(sizeof...(Tasks));
    info_.task_dims = {Tasks::dim...};
    info_.robot = Robot::panda;
    info_.posture = Behaviour ? Posture::null_space_behaviour : Posture::none;
  }

  const CaseInfo& info() const override { return info_; }

  void run_untimed(std::size_t steps) override {
    const auto* table = point_->table.data();
    double sum = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto& m = table[index_];
      index_ = (index_ + 1) & (kTableSize - 1);
      q_ = m.q;
      dq_ = m.qd;
      sum += controller_->step(q_, dq_).sum();
    }
    g_sink = g_sink + sum;
  }

  // As PandaCase::run_timed. The copy of the fixed-size measurement into the
  // VectorXd DART takes is inside the timed region (part of using the API).
  void run_timed(std::int64_t* ns, std::size_t steps) override {
    const auto* table = point_->table.data();
    double sum = 0;
    double peak = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto& m = table[index_];
      index_ = (index_ + 1) & (kTableSize - 1);
      escape(m);
      const std::int64_t t0 = now_ns();
      q_ = m.q;
      dq_ = m.qd;
      const Eigen::VectorXd& tau = controller_->step(q_, dq_);
      escape(tau);
      const std::int64_t t1 = now_ns();
      ns[s] = t1 - t0;
      sum += tau.sum();
      peak = std::max(peak, tau.cwiseAbs().maxCoeff());
    }
    g_sink = g_sink + sum;
    max_abs_torque_ = std::max(max_abs_torque_, peak);
  }

  double max_abs_torque() const override { return max_abs_torque_; }

  OpStats count_ops(std::size_t warmup, std::size_t steps) override {
    OpStats stats;
    stats.flops_counted = false;
    stats.steps = warmup + steps;
    stats.torque_difference_vs_osf = torque_difference_vs_osf(*point_, warmup + steps, stats.singular_steps);
    return stats;
  }

  // A fresh DART controller and a fresh OsfController on the first `steps`
  // table entries.
  static double torque_difference_vs_osf(const PandaPoint& point, std::size_t steps, std::size_t& singular_steps) {
    auto dart = make_dart_controller<Behaviour, Tasks...>(point);
    auto osf = make_panda_controller<Kind::osf, Behaviour, double, Tasks...>(point);
    const auto refs = make_panda_references<double, Tasks...>(point);
    Eigen::VectorXd q(kPandaDof), dq(kPandaDof);
    double worst = 0;
    for (std::size_t s = 0; s < steps; ++s) {
      const auto& m = point.table[s & (kTableSize - 1)];
      q = m.q;
      dq = m.qd;
      const Eigen::VectorXd& tau_dart = dart->step(q, dq);
      const auto out = osf->step(m, refs);
      for (int j = 0; j < kPandaDof; ++j) {
        const double d = std::fabs(tau_dart(j) - out.torque(j)) / std::max(1.0, std::fabs(out.torque(j)));
        worst = std::max(worst, std::isfinite(d) ? d : HUGE_VAL);
      }
    }
    singular_steps = dart->singular_steps();
    return worst;
  }

 private:
  std::shared_ptr<const PandaPoint> point_;
  std::unique_ptr<DartOsfController> controller_;
  Eigen::VectorXd q_, dq_;
  CaseInfo info_;
  std::size_t index_ = 0;
  double max_abs_torque_ = 0;
};

}  // namespace

std::string add_dart_panda_cases(CaseList& out) {
  using osftde::ToolOrientationTask;
  using osftde::ToolPositionTask;
  auto point = std::make_shared<const PandaPoint>();
  DartPanda probe = make_dart_panda(point->model);
  const DartModelCheck check = check_dart_panda(point->model, probe);
  std::string note = std::string("DART ") + DART_VERSION + ": " + check.summary();
  if (!check.passed()) {
    std::fprintf(stderr, "bench_cycle: %s; the osf_dart rows are left out\n", check.summary().c_str());
    return note + "; osf_dart rows left out";
  }
  out.push_back(std::make_unique<DartPandaCase<false, ToolPositionTask>>(point));
  out.push_back(std::make_unique<DartPandaCase<false, ToolPositionTask, ToolOrientationTask>>(point));
  out.push_back(std::make_unique<DartPandaCase<true, ToolPositionTask, ToolOrientationTask>>(point));
  return note;
}

}  // namespace bench
