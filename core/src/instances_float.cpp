// The single-precision configurations, as a microcontroller with a
// single-precision FPU runs them (the paper's arm and the Panda target
// configuration), and float kernels they do not reach: the proof that core/
// compiles warning-free for float under the firmware flags.
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"

namespace osftde {

template class OsftdeController<PlanarChain<float, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsftdeController<SpatialChain<float, 7>, ToolPositionTask, ToolOrientationTask>;
template class OsfController<PlanarChain<float, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class GaussController<SpatialChain<float, 7>, ToolPositionTask>;

template Mat<float, 7, 7> mass_matrix(const SpatialChain<float, 7>&, const SpatialKinematics<float, 7>&);
template Vec<float, 7> inverse_dynamics(const SpatialChain<float, 7>&, const SpatialKinematics<float, 7>&,
                                        const Vec<float, 7>&, const Vec<float, 7>&, float);
template int gauss_control_law_actuated(const Mat<float, 2, 2>&, const Vec<float, 2>&, const Mat<float, 2, 2>&,
                                        const Vec<float, 2>&, const Mat<float, 2, 4>&, const Mat<float, 4, 4>&,
                                        const Vec<float, 4>&, Vec<float, 4>&, const PseudoInverseSettings<float>&);

}  // namespace osftde
