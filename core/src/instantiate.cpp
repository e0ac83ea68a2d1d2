// Instantiates the core templates for the scalar types and sizes the product
// ships, under core/'s strict flags (-Wall -Wextra -Wpedantic -Wshadow -Werror
// -fno-exceptions -fno-rtti). Nothing here is linked into an image.
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/controllers/pseudo_inverse.hpp"
#include "osftde/models/panda.hpp"
#include "osftde/nominal_inertia.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde {

template class OsftdeController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsfController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class PseudoInverseController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;

template class OsftdeController<PlanarChain<float, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsfController<PlanarChain<float, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;

template class OsftdeController<PlanarChain<double, 7>, EndEffectorPositionTask, EndEffectorOrientationTask,
                                JointPostureTask<7>>;
template class OsftdeController<PlanarChain<float, 12>, EndEffectorPositionTask, EndEffectorOrientationTask,
                                JointPostureTask<12>>;

template Vec<double, 3> inverse_dynamics(const PlanarChain<double, 3>&, const PlanarKinematics<double, 3>&,
                                         const Vec<double, 3>&, const Vec<double, 3>&, double);
template Mat<float, 12, 12> mass_matrix(const PlanarChain<float, 12>&, const PlanarKinematics<float, 12>&);

template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>>;
template class OsfController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>>;
template class PseudoInverseController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask,
                                       JointPostureTask<7>>;
template class OsftdeController<SpatialChain<float, 7>, ToolPositionTask, ToolOrientationTask, JointPostureTask<7>>;

template void forward_kinematics(const SpatialChain<double, 7>&, const Vec<double, 7>&, SpatialKinematics<double, 7>&);
template Mat<double, 6, 7> tool_jacobian(const SpatialChain<double, 7>&, const SpatialKinematics<double, 7>&);
template Vec<double, 6> tool_jdot_qdot(const SpatialChain<double, 7>&, const SpatialKinematics<double, 7>&,
                                       const Vec<double, 7>&);
template Vec<double, 7> inverse_dynamics(const SpatialChain<double, 7>&, const SpatialKinematics<double, 7>&,
                                         const Vec<double, 7>&, const Vec<double, 7>&, double);
template Mat<float, 12, 12> mass_matrix(const SpatialChain<float, 12>&, const SpatialKinematics<float, 12>&);
template Vec<float, 12> inverse_dynamics(const SpatialChain<float, 12>&, const SpatialKinematics<float, 12>&,
                                         const Vec<float, 12>&, const Vec<float, 12>&, float);
template SpatialChain<float, 7> models::panda<float>();

}  // namespace osftde
