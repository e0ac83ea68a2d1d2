// Franka Emika Panda, 7 revolute joints.
//
// Kinematics: the manufacturer's modified (Craig) Denavit-Hartenberg
// parameters (a, d, alpha per joint; flange 0.107 m along the last z).
// Inertial parameters: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano,
// A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With
// Retrieval of Feasible Parameters Using Penalty-Based Optimization",
// IEEE RA-L 4(4), 2019, supplementary material, Tables VIII-IX: masses [kg],
// centres of mass [m] in the DH link frames, inertia tensors [kg m^2] about the
// centre of mass in the same frames (Ixx, Ixy, Ixz, Iyy, Iyz, Izz).
#pragma once

#include <cmath>

#include "osftde/spatial_chain.hpp"

namespace osftde::models {

template <typename Scalar = double>
SpatialChain<Scalar, 7> panda() {
  SpatialChain<Scalar, 7> m;
  const Scalar h = Scalar(kPi / 2);
  const Scalar dh[7][3] = {{0, Scalar(0.333), 0},       {0, 0, -h}, {0, Scalar(0.316), h},
                           {Scalar(0.0825), 0, h},      {Scalar(-0.0825), Scalar(0.384), -h},
                           {0, 0, h},                   {Scalar(0.088), 0, h}};
  const Scalar mass[7] = {Scalar(4.970684), Scalar(0.646926), Scalar(3.228604), Scalar(3.587895),
                          Scalar(1.225946), Scalar(1.666555), Scalar(0.735522)};
  const Scalar com[7][3] = {{Scalar(3.875e-03), Scalar(2.081e-03), 0},
                            {Scalar(-3.141e-03), Scalar(-2.872e-02), Scalar(3.495e-03)},
                            {Scalar(2.7518e-02), Scalar(3.9252e-02), Scalar(-6.6502e-02)},
                            {Scalar(-5.317e-02), Scalar(1.04419e-01), Scalar(2.7454e-02)},
                            {Scalar(-1.1953e-02), Scalar(4.1065e-02), Scalar(-3.8437e-02)},
                            {Scalar(6.0149e-02), Scalar(-1.4117e-02), Scalar(-1.0517e-02)},
                            {Scalar(1.0517e-02), Scalar(-4.252e-03), Scalar(6.1597e-02)}};
  const Scalar inertia[7][6] = {
      {Scalar(7.0337e-01), Scalar(-1.3900e-04), Scalar(6.7720e-03), Scalar(7.0661e-01), Scalar(1.9169e-02), Scalar(9.1170e-03)},
      {Scalar(7.9620e-03), Scalar(-3.9250e-03), Scalar(1.0254e-02), Scalar(2.8110e-02), Scalar(7.0400e-04), Scalar(2.5995e-02)},
      {Scalar(3.7242e-02), Scalar(-4.7610e-03), Scalar(-1.1396e-02), Scalar(3.6155e-02), Scalar(-1.2805e-02), Scalar(1.0830e-02)},
      {Scalar(2.5853e-02), Scalar(7.7960e-03), Scalar(-1.3320e-03), Scalar(1.9552e-02), Scalar(8.6410e-03), Scalar(2.8323e-02)},
      {Scalar(3.5549e-02), Scalar(-2.1170e-03), Scalar(-4.0370e-03), Scalar(2.9474e-02), Scalar(2.2900e-04), Scalar(8.6270e-03)},
      {Scalar(1.9640e-03), Scalar(1.0900e-04), Scalar(-1.1580e-03), Scalar(4.3540e-03), Scalar(3.4100e-04), Scalar(5.4330e-03)},
      {Scalar(1.2516e-02), Scalar(-4.2800e-04), Scalar(-1.1960e-03), Scalar(1.0027e-02), Scalar(-7.4100e-04), Scalar(4.8150e-03)}};
  for (int i = 0; i < 7; ++i) {
    m.type[i] = JointType::revolute;
    set_modified_dh(m, i, dh[i][0], dh[i][1], dh[i][2]);
    m.mass[i] = mass[i];
    m.com[i] = Vec3<Scalar>(com[i][0], com[i][1], com[i][2]);
    const Scalar* t = inertia[i];
    m.inertia[i] << t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5];
  }
  m.tool_translation = Vec3<Scalar>(0, 0, Scalar(0.107));
  return m;
}

}  // namespace osftde::models
