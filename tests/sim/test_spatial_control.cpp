// OSFTDE on a spatial model in closed loop: the Panda plant with the
// controller's model 10 % off, k = 4 levels of sizes 3, 3, 1, 7 (tool
// position, tool orientation, one joint angle, full posture), through the
// in-process bus.
#include <cmath>

#include <Eigen/Cholesky>

#include "osftde/controllers/osftde.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/nominal_inertia_table.hpp"
#include "osftde/sim/in_process_bus.hpp"
#include "osftde/sim/planar_plant.hpp"
#include "osftde_generated/nominal_inertia_panda_alternating_10pct.hpp"

#include <CppUTest/TestHarness.h>

using namespace osftde;

TEST_GROUP(SpatialControl){};

TEST(SpatialControl, OsftdeFourLevelsOnThePandaHoldsThePoseAndUsesTheNullSpace) {
  using PandaModel = SpatialChain<double, 7>;
  using Controller = OsftdeController<PandaModel, ToolPositionTask, ToolOrientationTask, JointAngleTask<2>,
                                      JointPostureTask<7>>;
  const PandaModel truth = models::panda<double>();
  PandaModel belief = truth;
  for (int i = 0; i < 7; ++i) {  // the controller's masses and inertias 10 % off, alternating
    belief.mass[i] *= i % 2 ? 0.9 : 1.1;
    belief.inertia[i] *= i % 2 ? 0.9 : 1.1;
  }
  const Vec<double, 7> q0 = (Vec<double, 7>() << 0.0, -kPi / 4, 0.0, -3 * kPi / 4, 0.0, kPi / 2, kPi / 4).finished();
  SpatialKinematics<double, 7> kin;
  Controller::Config c;
  c.kinematics = belief;
  // The Gauss scenario's A_bar for this (alternating 10 %) model: s = 0.5793 of A_belief(q0).
  c.nominal_inertia_inverse = table_matrix<double, 7>(generated::panda_alternating_10pct.nominal_inertia_inverse);
  c.torque_limit = (Vec<double, 7>() << 87, 87, 87, 87, 12, 12, 12).finished();
  auto set_gains = [](auto& g, double kp, double kv) {
    g.kp.setConstant(kp);
    g.kv.setConstant(kv);
  };
  set_gains(std::get<0>(c.gains), 100, 20);
  set_gains(std::get<1>(c.gains), 100, 20);
  set_gains(std::get<2>(c.gains), 25, 10);
  set_gains(std::get<3>(c.gains), 25, 10);
  Controller controller(c);

  sim::SpatialPlant<double, 7>::Config pc;
  pc.model = truth;
  sim::SpatialPlant<double, 7> plant(pc);
  plant.reset(q0);
  sim::InProcessBus<double, 7, sim::SpatialPlant<double, 7>> bus(plant);

  forward_kinematics(truth, q0, kin);
  Controller::References refs;
  std::get<0>(refs).position = kin.tool_position;
  std::get<1>(refs).position = rotation_vector(kin.tool_rotation);
  std::get<2>(refs).position(0) = q0(2) + 0.3;  // joint 3: the one direction the tool pose leaves free
  std::get<3>(refs).position = q0;
  hal::JointSample<double, 7> sample;
  double max_position_error = 0.0, max_angle_error = 0.0;
  for (int k = 0; k < 3000; ++k) {
    CHECK_TRUE(bus.read(sample) == hal::BusResult::ok);
    const StepOutput<double, 7> out = controller.step(sample.joints, refs);
    CHECK_FALSE(is_fault(out.status));
    bus.write(out.torque);
    if (k >= 200) {  // after the first transient of the TDE start
      forward_kinematics(truth, plant.q(), kin);
      max_position_error = std::max(max_position_error, (kin.tool_position - std::get<0>(refs).position).norm());
      max_angle_error = std::max(
          max_angle_error,
          ToolOrientationTask::error<double>(std::get<1>(refs).position, rotation_vector(kin.tool_rotation)).norm());
    }
  }
  CHECK_TRUE(max_position_error < 1e-3);
  CHECK_TRUE(max_angle_error < 2e-3);
  // Joint 3 moved toward its level-3 reference through the tool's null space
  // (self-motion), by most of the 0.3 rad it was asked for.
  CHECK_TRUE(plant.q()(2) - q0(2) > 0.2);
  CHECK_TRUE(plant.qd().norm() < 1e-2);  // and came to rest
}
