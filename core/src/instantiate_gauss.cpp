// Instantiates the Gauss-principle kernels and controllers, and the controllers
// with the null-space posture behaviour on the Panda, under core/'s strict
// flags (see instantiate.cpp; a second file so the two compile in parallel).
#include "osftde/controllers/gauss.hpp"
#include "osftde/controllers/osf.hpp"
#include "osftde/controllers/osftde.hpp"
#include "osftde/gauss.hpp"
#include "osftde/models/panda.hpp"

namespace osftde {

template class GaussController<SpatialChain<double, 7>, ToolPositionTask>;
template class GaussController<SpatialChain<float, 7>, ToolPositionTask>;
template class GaussController<SpatialChain<double, 7>, ToolPositionTask, ToolOrientationTask>;
template class GaussController<PlanarChain<double, 3>, EndEffectorPositionTask, EndEffectorOrientationTask>;
template class OsftdeController<SpatialChain<double, 7>, ToolPositionTask>;
template class OsfController<SpatialChain<double, 7>, ToolPositionTask>;
template int gauss_control_law(const Mat<double, 3, 7>&, const Vec<double, 3>&, const Mat<double, 7, 7>&,
                               const Vec<double, 7>&, const Mat<double, 7, 7>&, const Vec<double, 7>&,
                               Vec<double, 7>&, const PseudoInverseSettings<double>&);
template int gauss_control_law_actuated(const Mat<float, 2, 2>&, const Vec<float, 2>&, const Mat<float, 2, 2>&,
                                        const Vec<float, 2>&, const Mat<float, 2, 4>&, const Mat<float, 4, 4>&,
                                        const Vec<float, 4>&, Vec<float, 4>&, const PseudoInverseSettings<float>&);
template int hybrid_control_law(const Mat<double, 7, 7>&, const Mat<double, 7, 7>&, const Mat<double, 1, 7>&,
                                const Vec<double, 1>&, const Vec<double, 1>&, const Vec<double, 7>&, Vec<double, 7>&,
                                const PseudoInverseSettings<double>&);
template int impedance_control_law_kinematic(const Mat<double, 7, 7>&, const Mat<double, 7, 7>&,
                                             const Mat<double, 6, 7>&, const Mat<double, 6, 6>&,
                                             const Vec<double, 6>&, const Vec<double, 7>&, const Vec<double, 7>&,
                                             Vec<double, 7>&, const PseudoInverseSettings<double>&);
template int impedance_control_law_dynamically_consistent(const Mat<double, 7, 7>&, const Mat<double, 6, 7>&,
                                                          const Mat<double, 6, 6>&, const Vec<double, 6>&,
                                                          const Vec<double, 7>&, const Vec<double, 7>&,
                                                          Vec<double, 7>&, const PseudoInverseSettings<double>&);
template Mat<double, 7, 7> metric_inverse_sqrt(GaussMetric, const Mat<double, 7, 7>&, const Vec<double, 7>&);

}  // namespace osftde
