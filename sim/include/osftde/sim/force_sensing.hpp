// A six-axis force/torque sensor at the flange: the measurement side of the
// plant's contact (contact.hpp). What it reads is the interaction wrench of
// step_types.hpp's WrenchMeasurement: the force F_C the tool exerts ON the
// environment and its moment about the sensor's origin (the flange origin),
// both in the flange frame,
//   f_s = R_F^T F_C,   m_s = r x f_s      (r: the contact point in the flange frame)
// The tool beyond the sensor is massless here: no tool weight or inertia in
// the reading, only the contact.
//
// The reading, per axis i, at each sample:
//   w_filtered(t_k)  = a w_filtered(t_k - h) + (1 - a) w(t_k),   a = exp(-2 pi f_c h)
//   w_measured(t_k)  = w_filtered(t_k) + bias_i + sigma_i n_k
// The filter is the sensor's first-order low-pass of cutoff f_c, run by the
// plant after every RK4 sub-step h on the true wrench at its end (exact for a
// wrench held over the sub-step: its step response is 1 - exp(-2 pi f_c t) at
// the sub-step instants); f_c = 0: no filter. Bias and white Gaussian noise
// (standard deviation sigma_i; drive_sensing.hpp's SplitMix64/Box-Muller,
// its own seed, reproducible) are those of the sensor's output, after the
// filter, as a data sheet states them.
#pragma once

#include <cmath>
#include <cstdint>

#include "osftde/sim/drive_sensing.hpp"
#include "osftde/step_types.hpp"

namespace osftde::sim {

template <typename Scalar>
struct ForceSensorModel {
  bool enabled = false;                                // off: WrenchMeasurement stays invalid
  Vec<Scalar, 6> bias = Vec<Scalar, 6>::Zero();        // (force [N], moment [N m]) added to every reading
  Vec<Scalar, 6> noise_std = Vec<Scalar, 6>::Zero();   // sigma per axis, same units; 0 = none
  Scalar filter_cutoff = Scalar(0);                    // f_c [Hz]; 0 = no filter
  std::uint64_t noise_seed = 0xf07ce5e2500dULL;
};

template <typename Scalar>
class ForceTorqueSensing {
 public:
  using Wrench = Vec<Scalar, 6>;

  // `update_interval`: the time between two update() calls (the plant's sub-step h).
  ForceTorqueSensing(const ForceSensorModel<Scalar>& model, Scalar update_interval)
      : model_(model),
        pole_(model.filter_cutoff > Scalar(0) ? Scalar(std::exp(-2.0 * kPi * static_cast<double>(model.filter_cutoff) *
                                                                 static_cast<double>(update_interval)))
                                              : Scalar(0)),
        noise_(model.noise_seed) {}

  // A new run: the filter settled at `wrench`, the noise sequence restarted.
  void reset(const Wrench& wrench) {
    filtered_ = wrench;
    noise_ = GaussianNoise(model_.noise_seed);
  }

  // One filter update with the true wrench at the end of the interval.
  void update(const Wrench& wrench) { filtered_ = pole_ * filtered_ + (Scalar(1) - pole_) * wrench; }

  // The sample: filtered wrench + bias + noise, force then moment.
  WrenchMeasurement<Scalar> measure() {
    WrenchMeasurement<Scalar> m;
    if (!model_.enabled) return m;
    Wrench w = filtered_ + model_.bias;
    for (int i = 0; i < 6; ++i)
      if (model_.noise_std(i) > Scalar(0)) w(i) += model_.noise_std(i) * Scalar(noise_.next());
    m.force = w.template head<3>();
    m.moment = w.template tail<3>();
    m.valid = true;
    return m;
  }

  const Wrench& filtered() const { return filtered_; }
  Scalar pole() const { return pole_; }
  const ForceSensorModel<Scalar>& model() const { return model_; }

 private:
  ForceSensorModel<Scalar> model_;
  Scalar pole_;  // a; 0 = no filter
  GaussianNoise noise_;
  Wrench filtered_ = Wrench::Zero();
};

}  // namespace osftde::sim
