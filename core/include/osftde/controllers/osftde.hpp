// OSFTDE: the Operational Space Formulation with Time-Delay Estimation
// (Jeong, Chang, Lee), eqs. (16)-(17).
//
//   Gamma = sum_i J_i|prev(i)^T F_i                                         (16)
//   F_i   = Lambda_bar_i (x**_i - x-ddot_i,bias)                            (17)
//         + F_i(t-L) - Lambda_bar_i x-ddot_i|prev(i)(t-L)     <- TDE of H_i|prev(i), (15)
//
// The only model is the constant nominal inertia A_bar; its inverse is computed
// offline (targets/nominal_inertia_tool) and handed in through the Config. No
// A(q), b, g, friction or J-dot is evaluated here. L is one control period.
//
// How x-ddot(t-L) is obtained from what a drive measures (joint positions and
// velocities sampled every L): the torque commanded at t-L was held over
// [t-L, t), so the joint acceleration it produced is the mean over that
// interval, q-ddot(t-L) ~ (q-dot(t) - q-dot(t-L)) / L. Multiplying (2) by
// Lambda_bar_i J_i|prev(i) A_bar^-1 shows that, under the torque (16),
//   F_i = Lambda_bar_i J_i|prev(i) q-ddot + (J_i|prev(i)^{A_bar+})^T H       (11)
// exactly (the lower- and higher-priority forces drop out by (7)), so the
// delayed term is evaluated as
//   F_i(t-L) - [Lambda_bar_i J_i|prev(i)](t-L) q-ddot(t-L),
// with Lambda_bar_i and J_i|prev(i) stored from the step that produced F_i(t-L).
//
// The timing contract (StepInterval): the paper takes every sample one period
// after the last and the computed torque as the one applied. When the loop
// says otherwise (k periods after missed samples or an overrun, a torque that
// was clamped, zeroed or held), the estimate uses what really happened: the
// mean acceleration over the k L elapsed, and the mean torque applied over
// them. A torque applied that differs from the one computed, by Delta-Gamma,
// changes the delayed task forces by [Lambda_bar_i J_i|prev(i) A_bar^-1](t-L)
// Delta-Gamma (the forces are that projection of Gamma, by (7)), which is the
// same as taking A_bar^-1 Delta-Gamma off q-ddot(t-L) in the delayed term; the
// posture behaviour's joint-space estimate then adds the applied torque. So a
// saturated torque is not fed back as if applied (anti-windup), and a gap in
// the samples does not add back a torque the arm never received. Beyond
// max_delay_periods the history is dropped and the step starts afresh.
// The velocity-product part of x-ddot_i|prev(i) in (9) is kept out of the
// delayed term and handled with the bias, below.
//
// Options beyond the paper (Config; all off by default, and then the step is
// the paper's, bit for bit):
//
// The estimate's low-pass filter (estimate_filter_cutoff). Under real sensing
// q-ddot(t-L) is a double difference of quantised positions
// (sim/drive_sensing.hpp), and the estimate passes that noise straight into
// the torque. Filtering q-ddot(t-L) alone would make the estimate
// inconsistent: F_i(t-L) would then hold the nonlinearities of t-L while the
// filtered acceleration lags behind them, and the difference is no longer an
// estimate of H. The established remedy, the disturbance observer's Q filter
// (Ohnishi, Shibata, Murakami, IEEE/ASME Trans. Mechatronics 1(1), 1996;
// time-delay estimation is that observer with a one-period delay in place of
// Q: Youcef-Toumi, Ito, ASME J. Dyn. Syst. Meas. Control 112(1), 1990),
// filters the delayed forces and the acceleration with the same filter Q:
//   H_hat_i(t) = Q[F_i(t-L)] - Q[[Lambda_bar_i J_i|prev(i)](t-L) q-ddot(t-L)]
//              = Q[F_i(t-L) - [Lambda_bar_i J_i|prev(i)](t-L) q-ddot(t-L)]  (Q linear)
// so the estimate is the filtered H (with A = A_bar exactly Q[H(t-L)], which
// tests/sim/test_sensing.cpp checks), and in steady state it still cancels a
// constant H exactly (Q has unit gain at 0 Hz). Q is first order, cutoff f_c,
// discretised exactly for its input held over the interval k L:
//   y(t) = y(t-kL) + (1 - a^k) (u(t) - y(t-kL)),   a = exp(-2 pi f_c L)
// so the timing contract (StepInterval) holds with the filter: k periods
// advance the filter by k L. The posture behaviour's joint-space estimate
// Gamma(t-L) - A_bar q-ddot(t-L) passes through the same Q. After the history
// is dropped the filter starts at its first input (no ramp from zero).
//
// The estimate's residual error, corrected (correction). Coulomb friction and
// stiction change sign at a velocity reversal within one period, which no
// delayed estimate can follow: the error is a pulse of up to 2 F_s per
// reversal. The TDC literature adds, beside the estimating and the injecting
// element, a correcting element on the error of the desired dynamics (Jin et
// al., "A time delay estimation based general framework for trajectory
// tracking control of robot manipulators", Int. J. Adv. Robot. Syst. 2012,
// doi:10.5772/45687; and M. Jin, S. H. Kang, P. H. Chang, "Robust compliant
// motion control of robot with nonlinear friction using time-delay
// estimation", IEEE Trans. Ind. Electron. 55(1), 2008, its ideal velocity
// feedback). With e_i = x_id - x_i the sliding variable is the integral of
// the desired error dynamics (21),
//   s_i = e-dot_i + integral (k_v e-dot_i + k_p e_i) dt    (= x-dot_ideal - x-dot, Jin, Kang, Chang 2008)
// zero while (21) holds and started at zero, and the task acceleration gains
//   x**_i += Gamma s_i + K sat(s_i / phi)
// (Gamma: the ideal velocity feedback gain; K, phi: a switching term with a
// boundary layer, the sliding-mode correcting element with a linear surface
// instead of Jin et al.'s terminal one). Then s-dot_i = -Gamma s_i - K
// sat(s_i / phi) - delta_i for an estimation error delta_i in x-ddot_i: the
// error of (21) is driven back instead of being integrated by the PD alone.
//
// Damped levels (always on; a posture where no level is damped runs the
// paper's step above, bit for bit). Near a singular posture the task inertia
// is damped (linalg.hpp, damped_task_inertia): along a direction of
// J_i|prev(i) A_bar^-1 J_i|prev(i)^T whose eigenvalue sigma^2 is below eps^2,
// Lambda_bar_i is 1/eps^2 instead of 1/sigma^2. Then (11) no longer holds:
// Lambda_bar_i J_i|prev(i) A_bar^-1 Gamma = P_i F_i + (the other levels' forces,
// which the damping no longer keeps out), with P_i = sigma^2/eps^2 < 1 along that
// direction, and the delayed term F_i(t-L) - Lambda_bar_i J_i|prev(i)
// q-ddot(t-L) (with A = A_bar) becomes (J^{A_bar+})^T H + (I - P_i) F_i(t-L) +
// the others' leak: the part (1 - P_i) of the last force is fed back whole,
// an integrator along the damped direction (1 - P_i -> 1 as sigma -> 0) that
// winds the force up where the arm cannot move and undoes the damping (its DC
// gain is Lambda_bar_i / P_i = 1/sigma^2, the undamped task inertia). At a step
// where a level is damped, every level's F_i(t-L) is therefore stored as what
// (11) says it is, F_i = J_i|prev(i)^{A_bar+ T} Gamma (Gamma the whole torque
// computed, posture included; the anti-windup term below then makes it the
// torque applied), so that the delayed term is exactly
//   J_i|prev(i)^{A_bar+ T} (Gamma(t-L) - A_bar q-ddot(t-L)) = (J_i|prev(i)^{A_bar+})^T H
// for any damping. Undamped, both are F_i (by (7)) up to round-off, so the
// switch at the onset of damping (P_i = 1 there) is continuous. With the
// posture behaviour the torque is then Gamma(t-L) + A_bar (q-ddot_cmd -
// q-ddot(t-L)), q-ddot_cmd = A_bar^-1 (sum_i J_i|prev(i)^T Lambda_bar_i a_i + N^T
// A_bar q-ddot_posture), because sum_i J_i|prev(i)^T J_i|prev(i)^{A_bar+ T} + N^T
// = I with the damped factors too: the joint-space time-delay loop, whose
// stability condition (||I - A^-1 A_bar|| < 1) does not depend on the
// hierarchy or its damping (tests/sim/test_singular_posture.cpp).
//
// The configuration-scheduled A_bar (schedule; nullptr = the paper's constant
// A_bar). A table of A_bar_c and A_bar_c^-1 over cells of the joints that
// change A(q) the most (osftde/nominal_inertia_table.hpp), each inverted and
// checked by the stability condition over its cell offline; the step selects
// the cell of q(t) (with hysteresis: a cell is left only once q is
// `hysteresis` beyond its edge, so a posture on a boundary does not chatter)
// and copies the pair from the table, no inversion online. The history at a
// switch: the delayed term of (15) is the estimate of the nonlinearities
// H(t-L) = Gamma(t-L) - A_bar q-ddot(t-L) of (2), which depends on A_bar;
// estimated with the old A_bar_c and used with the new A_bar_c', the step
// would torque A_bar_c' q-ddot* + Gamma(t-L) - A_bar_c q-ddot(t-L), a jump of
// (A_bar_c' - A_bar_c) q-ddot(t-L). At a switch each task's estimate is
// therefore recomputed with the new pair from the stored Gamma(t-L) and
// q-ddot(t-L), exactly the estimate's definition for A_bar_c':
//   H_i(t-L) = (J_i|prev(i)^{A_bar'+})^T H = Lambda_bar'_i J_i|prev(i) (A_bar'^-1 Gamma(t-L) - q-ddot(t-L)),
// projected with this step's J_i|prev(i) (the old step's projections belong to
// the old A_bar). With tasks that span the joint space the torque is then
// Gamma(t-L) + A_bar_c' (q-ddot*(t) - q-ddot(t-L)), as at any step, so the
// switch adds no jump beyond (A_bar_c' - A_bar_c) times the one-period
// acceleration error (test: unit_tests ScheduledNominalInertia). The posture
// behaviour's joint-space estimate takes the new A_bar as it is. Q's states
// restart at the recomputed estimate.
//
// Bias acceleration (18): x-ddot_i - x-ddot_i|prev(i), what task i receives from
// the higher-priority tasks plus its velocity product. With (16) the joint
// acceleration commanded by the tasks above is q-ddot_prev(i) = sum_{j<i}
// J_j|prev(j)^{A+} a_j, and the bias is J_i q-ddot_prev(i) + J-dot_i q-dot. The
// paper lets time delay supply the J-dot: here it is estimated from the last
// two samples, J-dot_i q-dot ~ (J_i(t) - J_i(t-L)) q-dot(t) / L, so no J-dot is
// derived analytically. Without it, task i inherits an error
// J_i J_j^{A+} J-dot_j q-dot from each task above (the term the paper's
// Proposition 1 drops), which on the paper's arm is a 0.2 deg orientation
// error at a 10 deg swing. Note the sign: the paper prints
// x-ddot_bias = x-ddot_i|prev(i) - x-ddot_i, but only the opposite sign makes
// (11) and (17) give x-ddot_i = x**_i, which the unit tests check.
//
// Contact (Sec. II-C; osftde/interaction.hpp): each task's x**_i is chosen by
// Config::interaction: position (21) (the default, the step above bit for
// bit), impedance (20) or implicit force (24)-(25); hybrid is not an OSFTDE
// mode (a Config asking for it latches fault_invalid_model). step(m, refs,
// since, wrench) takes the measured wrench. What each mode reads:
//   impedance       x_id, x-dot_id, x-ddot_id, Lambda_id, B_id, K_id, and F_ei measured
//   implicit_force  x-dot_id, x-ddot_id, Lambda_id, B_id, F_eid, and F_ei measured
// Both laws, as the paper writes them, contain the measured F_ei: the paper
// does not say F_ei may be left out. Its TDE does not need the contact
// force to cancel it: the environment's push -F_e is part of H (the robot's
// equation (2) with contact is A q-ddot + H = Gamma, H holding J^T F_e), so
// (15) estimates it with the rest and the closed loop is x-ddot_i = x**_i
// whatever the contact force is (perfect TDE). Then:
//   - with F_ei measured, x-ddot_i = x**_i of (20) is exactly the target
//     impedance (19) (test: ContactControllers OsftdeImpedanceAchievesEq19);
//     no J^T F_e feedforward is added (the TDE already has it; adding it would
//     count it twice). The same for (24): Lambda_id (x-ddot_id - x-ddot_i) +
//     B_id (x-dot_id - x-dot_i) = F_ei - F_eid.
//   - `sensed` false (no sensor: F_ei = 0 in (20), (24)): the TDE rejects the
//     contact force as a disturbance, so the closed loop is the position law
//     (21) (impedance) or Lambda_id (x-ddot_id - x-ddot_i) + B_id (..) = -F_eid
//     (implicit force): no compliance, and against a stiff surface nothing in
//     the loop sees the force. Whether "the TDE absorbs the contact force" is
//     a useful promise is the scenario's question; what the law is, is this.
// An invalid or non-finite wrench where a task reads one latches
// fault_invalid_measurement, zero torque (the history is dropped).
#pragma once

#include <cmath>
#include <tuple>
#include <type_traits>

#include "osftde/controller_common.hpp"
#include "osftde/interaction.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/task_stack.hpp"

namespace osftde {
template <typename Model, typename... Tasks>
class OsftdeController : public ControllerBase<Model, Tasks...> {
  using Base = ControllerBase<Model, Tasks...>;

 public:
  using typename Base::Gains;
  using typename Base::References;
  using typename Base::Scalar;
  static constexpr int N = Base::N;  // not a using-declaration: clang then rejects the out-of-line step()
  using Stack = TaskStack<Model, Tasks...>;

  struct Config {
    Model kinematics;                          // geometry only; inertial parameters are not read
    // A_bar^-1, computed offline. Zero until set: a controller built without it refuses to run.
    Mat<Scalar, N, N> nominal_inertia_inverse = Mat<Scalar, N, N>::Zero();
    Scalar period = Scalar(1e-3);              // L, the control period [s]
    Gains gains{};
    Vec<Scalar, N> torque_limit = unstated_limits<Scalar, N>();  // [N m], required (none: every step faults)
    NullSpacePosture<Scalar, N> posture{};     // optional behaviour in the residual null space
    // Singularity damping (task_hierarchy.hpp): a task direction is damped where its singular value
    // of J_i|prev(i) A_bar^-1/2 is below this times |J_i|prev(i) A_bar^-1/2|_F; in (0, 1), else every
    // step latches fault_invalid_model. 1e-2: through the stretched Panda 1e-3 and 5e-3 lose the arm
    // (tests/sim/test_singular_posture.cpp); every scenario of the main job is the same to the bit.
    Scalar singularity_damping = Scalar(1e-2);
    int max_delay_periods = 4;                 // longest interval the estimate bridges, in L (StepInterval)
    // The estimate's first-order low-pass Q, cutoff f_c [Hz]; 0 = off (the paper's estimate).
    Scalar estimate_filter_cutoff = Scalar(0);
    // The correcting element on the error of (21); both gains 0 = off.
    struct Correction {
      Scalar ideal_velocity_gain = Scalar(0);  // Gamma [1/s]
      Scalar switching_gain = Scalar(0);       // K [task unit/s^2]
      Scalar boundary_layer = Scalar(1e-3);    // phi [task unit/s], > 0
      bool enabled() const { return ideal_velocity_gain > Scalar(0) || switching_gain > Scalar(0); }
    } correction{};
    // The configuration-scheduled A_bar (constexpr table in ROM, generated
    // offline); nullptr = the constant nominal_inertia_inverse above (the paper).
    // With a schedule nominal_inertia_inverse is not read.
    const NominalInertiaSchedule<N>* schedule = nullptr;
    // At a cell switch, recompute the delayed estimate with the new A_bar (the
    // head of this file). false keeps the old A_bar's estimate, the
    // inconsistency it removes: for comparison in the tests only.
    bool schedule_recompute_estimate = true;
    TaskInteractions<Scalar, Tasks...> interaction{};  // per task: position (default), impedance, implicit force
    SensorMount<Scalar> sensor{};                      // the force/torque sensor in the tool frame
  };

  // A_bar itself (for the posture behaviour) is recovered from A_bar^-1 here,
  // once, outside the control path. An A_bar^-1 that is not a symmetric
  // positive definite matrix (a corrupt or mistyped nominal-inertia header) is
  // not an inertia: every step then latches fault_invalid_model, zero torque.
  explicit OsftdeController(const Config& config)
      : Base(config.torque_limit),
        config_(config),
        nominal_inertia_inverse_(config.nominal_inertia_inverse),
        nominal_inertia_valid_(config.schedule ? valid_schedule(*config.schedule)
                                               : valid_nominal_inertia_inverse(config.nominal_inertia_inverse,
                                                                               nominal_inertia_)),
        estimate_filter_pole_(estimate_filter_pole(config.estimate_filter_cutoff, config.period)),
        interaction_check_(check_interactions<Scalar, Tasks...>(config.interaction, kHybridAllowed)),
        damping_valid_(stack_.hierarchy.set_damping_threshold(config.singularity_damping)) {
    prepare_task_context(config_.kinematics, stack_.context);
  }

  bool nominal_inertia_valid() const { return nominal_inertia_valid_; }
  // The A_bar^-1 and A_bar of the last step (the schedule's cell, or the constant pair).
  const Mat<Scalar, N, N>& nominal_inertia_inverse() const { return nominal_inertia_inverse_; }
  const Mat<Scalar, N, N>& nominal_inertia() const { return nominal_inertia_; }
  int schedule_cell() const { return cell_; }            // -1: no schedule, or none selected yet
  long schedule_switches() const { return switches_; }  // cell changes with history (recomputed estimates)

  void reset() {
    Base::reset();
    have_history_ = false;
    have_estimate_ = false;
    cell_ = -1;
  }
  const Config& config() const { return config_; }
  // New interaction settings between two steps (a task sequencer: approach,
  // then a contact mode once the tool touches), checked as the constructor
  // checks them: settings a task cannot take latch fault_invalid_model.
  void set_interaction(const TaskInteractions<Scalar, Tasks...>& interaction) {
    config_.interaction = interaction;
    interaction_check_ = check_interactions<Scalar, Tasks...>(interaction, kHybridAllowed);
  }
  const Stack& stack() const { return stack_; }
  // The last step's torque before the clamp (telemetry: what the limit took off).
  const Vec<Scalar, N>& computed_torque() const { return torque_computed_; }

  static constexpr bool kTakesStepInterval = true;

  // One period after the last step, with this controller's own last torque applied.
  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs) {
    return step(m, refs, StepInterval<Scalar, N>{1, torque_applied_});
  }
  // As the loop saw it: `since` says how long ago the last step's sample was
  // and what torque the drives applied meanwhile.
  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs,
                             const StepInterval<Scalar, N>& since) {
    return step(m, refs, since, WrenchMeasurement<Scalar>{});
  }
  // With the force/torque sensor's reading (read only by the tasks whose mode needs it).
  StepOutput<Scalar, N> step(const JointMeasurement<Scalar, N>& m, const References& refs,
                             const StepInterval<Scalar, N>& since, const WrenchMeasurement<Scalar>& wrench);

 private:
  // Finite, symmetric to 1e-9 of its largest entry (1e-4 in float), and
  // positive definite (Cholesky of the lower triangle succeeds); fills a_bar
  // with its inverse.
  static bool valid_nominal_inertia_inverse(const Mat<Scalar, N, N>& a_bar_inverse, Mat<Scalar, N, N>& a_bar) {
    const Scalar tolerance = Scalar(std::is_same<Scalar, float>::value ? 1e-4 : 1e-9);
    const Scalar scale = a_bar_inverse.cwiseAbs().maxCoeff();
    const bool symmetric = (a_bar_inverse - a_bar_inverse.transpose()).cwiseAbs().maxCoeff() <= tolerance * scale;
    if (!all_finite(a_bar_inverse) || !symmetric || !spd_inverse<Scalar, N>(a_bar_inverse, a_bar)) {
      a_bar.setZero();
      return false;
    }
    return true;
  }

  // Every cell of a schedule: a well-formed grid, each A_bar_c^-1 an inertia
  // (as above) and A_bar_c finite. Outside the control path (construction).
  bool valid_schedule(const NominalInertiaSchedule<N>& s) {
    if (s.dims < 1 || s.dims > kMaxScheduledJoints || !(s.hysteresis >= 0.0) || !s.scale || !s.nominal_inertia ||
        !s.nominal_inertia_inverse)
      return false;
    long count = 1;
    for (int d = 0; d < s.dims; ++d) {
      if (s.joint[d] < 0 || s.joint[d] >= N || s.cells[d] < 1 || !(s.cell_width[d] > 2.0 * s.hysteresis) ||
          !std::isfinite(s.lower[d]) || !std::isfinite(s.cell_width[d]))
        return false;
      count *= s.cells[d];
    }
    if (count != s.cell_count) return false;
    for (int c = 0; c < s.cell_count; ++c) {
      Mat<Scalar, N, N> a_bar;
      const Mat<Scalar, N, N> a_bar_inverse = schedule_matrix<Scalar, N>(s.nominal_inertia_inverse, c);
      if (!valid_nominal_inertia_inverse(a_bar_inverse, a_bar) || !all_finite(schedule_matrix<Scalar, N>(s.nominal_inertia, c)))
        return false;
    }
    load_cell(s, 0);
    return true;
  }
  void load_cell(const NominalInertiaSchedule<N>& s, int cell) {
    nominal_inertia_inverse_ = schedule_matrix<Scalar, N>(s.nominal_inertia_inverse, cell);
    nominal_inertia_ = schedule_matrix<Scalar, N>(s.nominal_inertia, cell);
  }
  // The schedule's cell of q (hysteresis: the current cell is kept while q is
  // within it widened by s.hysteresis); loads the cell's pair on a change.
  // True when the cell changed with history (the estimate to recompute).
  [[gnu::noinline]] bool select_cell(const Vec<Scalar, N>& q) {
    const NominalInertiaSchedule<N>& s = *config_.schedule;
    if (cell_ >= 0 && schedule_cell_holds<Scalar, N>(s, cell_, q)) return false;
    const int cell = osftde::schedule_cell<Scalar, N>(s, q);
    if (cell == cell_) return false;
    const bool had_cell = cell_ >= 0;
    load_cell(s, cell);
    cell_ = cell;
    if (had_cell && have_history_) ++switches_;
    return had_cell;
  }

  // a = exp(-2 pi f_c L) of the estimate's filter Q; 0 when the filter is off
  // (or its cutoff is not a positive finite number). Outside the control path.
  static Scalar estimate_filter_pole(Scalar cutoff, Scalar period) {
    const double f = static_cast<double>(cutoff), l = static_cast<double>(period);
    if (!(f > 0.0) || !std::isfinite(f) || !(l > 0.0)) return Scalar(0);
    return Scalar(std::exp(-2.0 * kPi * f * l));
  }

  // The options of one level (see the head of this file): the correcting
  // element's acceleration, and Q's change from the raw estimate (15) to the
  // filtered one, added to the level's force, the torque and the acceleration
  // the lower levels inherit. Not inlined into step(): the paper's path keeps
  // its code and its cost.
  template <int I, typename Level>
  [[gnu::noinline]] void level_options(const Level& level, const References& refs, const Vec<Scalar, N>& qd,
                                       Scalar inv_period, Scalar filter_gain, bool filtering, bool correcting,
                                       const Vec<Scalar, N>& joint_acceleration_delayed,
                                       const Vec<Scalar, N>* switch_acceleration,
                                       Vec<Scalar, Stack::template Task<I>::dim>& force, Vec<Scalar, N>& tau,
                                       Vec<Scalar, N>& higher_priority_acceleration) {
    using Task = typename Stack::template Task<I>;
    constexpr int M = Task::dim;
    auto& mem = std::get<I>(memory_);
    Vec<Scalar, M> force_change = Vec<Scalar, M>::Zero();
    if (correcting) {
      // The correcting element: s_i = e-dot_i + integral (k_v e-dot_i + k_p e_i) dt, started at 0;
      // x**_i += Gamma s_i + K sat(s_i / phi).
      Vec<Scalar, M> e, xd, ed;
      task_errors<Task>(stack_.context, level.jacobian, std::get<I>(refs), qd, e, xd, ed);
      const auto& task_gains = std::get<I>(config_.gains);
      if (have_history_)
        mem.error_integral += (task_gains.kv.cwiseProduct(ed) + task_gains.kp.cwiseProduct(e)) / inv_period;
      else
        mem.error_integral = -ed;
      const Vec<Scalar, M> sliding = ed + mem.error_integral;
      const Scalar inv_phi = Scalar(1) / config_.correction.boundary_layer;
      Vec<Scalar, M> correction;
      for (int r = 0; r < M; ++r) {
        Scalar sat = sliding(r) * inv_phi;
        sat = sat > Scalar(1) ? Scalar(1) : (sat < Scalar(-1) ? Scalar(-1) : sat);
        correction(r) = config_.correction.ideal_velocity_gain * sliding(r) + config_.correction.switching_gain * sat;
      }
      force_change.noalias() = level.task_inertia * correction;
      higher_priority_acceleration.noalias() += level.dynamically_consistent_inverse * correction;
    }
    if (switch_acceleration) {
      // A schedule switch: the delayed estimate (15), made with the old A_bar,
      // recomputed with the new one from Gamma(t-L) and q-ddot(t-L): the
      // change from the one the step added to the recomputed one.
      const Vec<Scalar, M> projected_acceleration = mem.task_consistent_jacobian * joint_acceleration_delayed;
      const Vec<Scalar, M> old_estimate = mem.force - mem.task_inertia * projected_acceleration;
      const Vec<Scalar, M> recomputed = level.task_inertia * (level.task_consistent_jacobian * *switch_acceleration);
      mem.estimate = recomputed;  // Q restarts at the recomputed estimate
      force_change += recomputed - old_estimate;
    } else if (filtering && have_history_) {
      // Q on the estimate (15): the change from the raw estimate to the filtered one.
      const Vec<Scalar, M> projected_acceleration = mem.task_consistent_jacobian * joint_acceleration_delayed;
      const Vec<Scalar, M> raw = mem.force - mem.task_inertia * projected_acceleration;
      const Vec<Scalar, M> filtered =
          have_estimate_ ? Vec<Scalar, M>(mem.estimate + filter_gain * (raw - mem.estimate)) : raw;
      mem.estimate = filtered;
      force_change += filtered - raw;
    }
    force += force_change;
    tau.noalias() += level.task_consistent_jacobian.transpose() * force_change;
  }

  // At a damped level, F_i(t-L) for the next step's estimate (15) is what
  // (11) says the task force is, Lambda_bar_i J_i|prev(i) A_bar^-1 Gamma =
  // J_i|prev(i)^{A_bar+ T} Gamma, for every level (head of this file, "Damped
  // levels"). Out of line: the paper's path keeps its code and its cost.
  [[gnu::noinline]] void delayed_forces_from_torque(const Vec<Scalar, N>& tau) {
    stack_.hierarchy.for_each_level([&](const auto& level, auto index) {
      constexpr int I = decltype(index)::value;
      std::get<I>(memory_).force.noalias() = level.dynamically_consistent_inverse.transpose() * tau;
    });
  }

  template <int M>
  struct DelayedTask {
    Vec<Scalar, M> force = Vec<Scalar, M>::Zero();                          // F_i(t-L)
    Mat<Scalar, M, M> task_inertia = Mat<Scalar, M, M>::Zero();             // Lambda_bar_i(t-L)
    Mat<Scalar, M, N> task_consistent_jacobian = Mat<Scalar, M, N>::Zero(); // J_i|prev(i)(t-L)
    Mat<Scalar, M, N> jacobian = Mat<Scalar, M, N>::Zero();                 // J_i(t-L)
    Vec<Scalar, M> estimate = Vec<Scalar, M>::Zero();        // Q's state: the filtered estimate of t-L
    Vec<Scalar, M> error_integral = Vec<Scalar, M>::Zero();  // integral (k_v e-dot + k_p e) dt of s_i
  };

  using Base::guard_;
  Config config_;
  // A_bar^-1 in use: the constant one of the Config, or the schedule's cell's.
  Mat<Scalar, N, N> nominal_inertia_inverse_;
  Stack stack_{};
  std::tuple<DelayedTask<Tasks::dim>...> memory_{};
  // A_bar; declared before nominal_inertia_valid_, whose initialiser fills it.
  Mat<Scalar, N, N> nominal_inertia_;
  bool nominal_inertia_valid_;
  Vec<Scalar, N> qd_delayed_ = Vec<Scalar, N>::Zero();                 // q-dot(t-L)
  Vec<Scalar, N> torque_computed_ = Vec<Scalar, N>::Zero();            // Gamma(t-L), as computed (before the clamp)
  Vec<Scalar, N> torque_applied_ = Vec<Scalar, N>::Zero();             // Gamma(t-L), as clamped and returned
  bool have_history_ = false;
  Scalar estimate_filter_pole_;                                         // a of Q; 0 = no filter
  Vec<Scalar, N> joint_estimate_ = Vec<Scalar, N>::Zero();              // Q's state of the posture's H estimate
  bool have_estimate_ = false;                                          // Q's states hold the last step's estimate
  int cell_ = -1;                                                       // the schedule's cell in use
  long switches_ = 0;
  static constexpr bool kHybridAllowed = false;                         // hybrid is the Gauss law's only
  InteractionCheck interaction_check_;                                  // of Config::interaction
  bool damping_valid_;                                                  // Config::singularity_damping in (0, 1)
};

// Defined out of the class (not inline), so that the configurations compiled
// once in core/src/instances_*.cpp are not instantiated again where used.
template <typename Model, typename... Tasks>
auto OsftdeController<Model, Tasks...>::step(const JointMeasurement<Scalar, N>& m, const References& refs,
                                             const StepInterval<Scalar, N>& since,
                                             const WrenchMeasurement<Scalar>& wrench) -> StepOutput<Scalar, N> {
  StepOutput<Scalar, N> out;
  if (!nominal_inertia_valid_ || !damping_valid_ || !interaction_check_.valid) {
    guard_.trip(StepStatus::fault_invalid_model, out);
    return out;
  }
  if (!this->admit(m, refs, out)) {
    have_history_ = false;
    return out;
  }
  if (interaction_check_.reads_wrench && !wrench_usable(wrench)) {
    guard_.trip(StepStatus::fault_invalid_measurement, out);
    have_history_ = false;
    return out;
  }
  // The schedule's cell (beyond the paper; out of line): A_bar and A_bar^-1 of q(t).
  const bool switched = config_.schedule ? select_cell(m.q) : false;
  update_task_context(config_.kinematics, m.q, m.qd, /*with_jdot_qdot=*/false, stack_.context);
  stack_.load_jacobians();
  stack_.hierarchy.update(nominal_inertia_inverse_);
  const BaseWrench<Scalar> base_wrench =
      interaction_check_.reads_wrench ? wrench_at_task_point(stack_.context, config_.sensor, wrench) : BaseWrench<Scalar>{};

  // The interval since the last sample: k L. An interval the estimate cannot
  // bridge (or a malformed one) drops the history: this step starts afresh.
  // (Comparisons first: the paper's case, one period with the computed
  // torque applied, costs no arithmetic here.)
  const bool torque_differs = (since.applied_torque.array() != torque_computed_.array()).any();
  if (since.periods < 1 || since.periods > config_.max_delay_periods ||
      (torque_differs && !all_finite(since.applied_torque)))
    have_history_ = false;
  const Scalar inv_period = Scalar(1) / (since.periods == 1 ? config_.period : Scalar(since.periods) * config_.period);
  Vec<Scalar, N> joint_acceleration_delayed = Vec<Scalar, N>::Zero();  // q-ddot(t-L), the mean over k L
  if (have_history_) {
    joint_acceleration_delayed = (m.qd - qd_delayed_) * inv_period;
    // The torque applied differs from the one computed: the delayed forces
    // are those of the torque applied (see the head of this file).
    if (torque_differs)
      joint_acceleration_delayed.noalias() -= nominal_inertia_inverse_ * (since.applied_torque - torque_computed_);
  }
  // At a schedule switch: A_bar'^-1 Gamma(t-L) - q-ddot(t-L), from which every
  // level's estimate is recomputed with the new A_bar (head of this file).
  const bool recompute = switched && have_history_ && config_.schedule_recompute_estimate;
  Vec<Scalar, N> switch_acceleration;
  if (recompute) {
    switch_acceleration.noalias() = nominal_inertia_inverse_ * torque_computed_;
    switch_acceleration -= joint_acceleration_delayed;
  }

  // Q over the interval: y += (1 - a^k) (u - y); only when the filter is on
  // and the last step left an estimate (else Q starts at its input).
  const bool filtering = estimate_filter_pole_ > Scalar(0);
  Scalar filter_gain = Scalar(1);
  if (filtering && have_history_ && have_estimate_) {
    Scalar pole_k = estimate_filter_pole_;
    for (int k = 1; k < since.periods; ++k) pole_k *= estimate_filter_pole_;
    filter_gain = Scalar(1) - pole_k;
  }
  const bool correcting = config_.correction.enabled();

  Vec<Scalar, N> tau = Vec<Scalar, N>::Zero();
  Vec<Scalar, N> higher_priority_acceleration = Vec<Scalar, N>::Zero();  // q-ddot_prev(i)
  stack_.hierarchy.for_each_level([&](const auto& level, auto index) {
    constexpr int I = decltype(index)::value;
    using Task = typename Stack::template Task<I>;
    constexpr int M = Task::dim;
    auto& mem = std::get<I>(memory_);

    const auto& ia = std::get<I>(config_.interaction);
    const Vec<Scalar, M> x_star =
        !task_takes_wrench<Task> || ia.mode == TaskMode::position
            ? task_reference_acceleration<Task>(stack_.context, level.jacobian, std::get<I>(refs),
                                                std::get<I>(config_.gains), m.qd)  // (21)
            : interaction_reference_acceleration<Task>(stack_.context, level.jacobian, std::get<I>(refs),
                                                       std::get<I>(config_.gains), ia,
                                                       measured_task_force<Task>(ia, base_wrench), m.qd);  // (20), (24)
    Vec<Scalar, M> a = x_star - level.jacobian * higher_priority_acceleration;  // x** - x-ddot_bias (18)
    Vec<Scalar, M> force;
    if (have_history_) {
      a.noalias() -= (level.jacobian - mem.jacobian) * m.qd * inv_period;  // J-dot_i q-dot by time delay
      force = level.task_inertia * a;                                     // injecting the desired dynamics
      const Vec<Scalar, M> projected_acceleration = mem.task_consistent_jacobian * joint_acceleration_delayed;
      force += mem.force - mem.task_inertia * projected_acceleration;  // cancelling the nonlinearities (15)
    } else {
      force = level.task_inertia * a;
    }
    tau.noalias() += level.task_consistent_jacobian.transpose() * force;  // (16)
    higher_priority_acceleration.noalias() += level.dynamically_consistent_inverse * a;

    // The options, as changes to this level's force and acceleration (the
    // paper's step above stays as it is, so with the options off it is the
    // same arithmetic, bit for bit; out of line, so that it stays the same code).
    if (filtering || correcting || recompute)
      this->template level_options<I>(level, refs, m.qd, inv_period, filter_gain, filtering, correcting, joint_acceleration_delayed,
                       recompute ? &switch_acceleration : nullptr, force, tau, higher_priority_acceleration);

    mem.force = force;
    mem.task_inertia = level.task_inertia;
    mem.task_consistent_jacobian = level.task_consistent_jacobian;
    mem.jacobian = level.jacobian;
  });
  if (config_.posture.enabled) {
    // Null-space posture behaviour, with the joint-space time-delay estimate
    // H(t) ~ Gamma(t-L) - A_bar q-ddot(t-L) of (2) for its part of the
    // nonlinearities:  Gamma += N_prev(k+1)^T [A_bar (K_P0 (q_rest - q) - K_D0 q-dot) + H].
    // It leaves the tasks' estimates (11) exact: J_i|prev(i) A_bar^-1 N_prev(k+1)^T = 0.
    Vec<Scalar, N> posture_force;
    if (have_history_) {
      posture_force.noalias() = nominal_inertia_ * (config_.posture.acceleration(m.q, m.qd) - joint_acceleration_delayed);
      posture_force += torque_computed_;  // + A_bar A_bar^-1 Delta-Gamma above: the torque applied
    } else {
      posture_force.noalias() = nominal_inertia_ * config_.posture.acceleration(m.q, m.qd);
    }
    tau += stack_.hierarchy.residual_null_space_projector_transpose_times(posture_force);
    if (filtering && have_history_) {
      // Q on H(t-L) = Gamma_applied(t-L) - A_bar q-ddot(t-L): the change from the raw estimate to the filtered one.
      Vec<Scalar, N> raw = torque_computed_;
      raw.noalias() -= nominal_inertia_ * joint_acceleration_delayed;
      const Vec<Scalar, N> filtered =
          have_estimate_ && !recompute ? Vec<Scalar, N>(joint_estimate_ + filter_gain * (raw - joint_estimate_)) : raw;
      joint_estimate_ = filtered;
      tau += stack_.hierarchy.residual_null_space_projector_transpose_times(Vec<Scalar, N>(filtered - raw));
    }
  }
  qd_delayed_ = m.qd;
  have_estimate_ = have_history_;  // this step estimated (Q's states are set) iff it had history
  have_history_ = true;
  const bool singular = stack_.any_singular();
  // Near a singular posture (a damped level, beyond the paper): the delayed
  // forces (11) from the torque (head of this file, "Damped levels").
  if (singular) delayed_forces_from_torque(tau);
  if (!guard_.finish(tau, singular, out, stack_.conditioning())) have_history_ = false;
  torque_computed_ = tau;
  torque_applied_ = out.torque;  // what the drives apply until the next step, unless the loop says otherwise
  return out;
}

// The configurations the product ships, compiled once (core/src/instances_*.cpp).
extern template class OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
extern template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
extern template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;
extern template class OsftdeController<PlanarChain<float, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
extern template class OsftdeController<SpatialChain<float, 7>, ToolPositionTask, ToolOrientationTask>;

}  // namespace osftde
