// URDF in and out (host code, uses urdfdom; not part of the firmware).
//
// A URDF tree is read into a run-time chain description from a base link to a
// tip link: revolute and continuous joints become revolute joints, prismatic
// joints prismatic; fixed joints are folded in (their transform is composed
// into the next movable joint's tree transform, a fixed child's inertia is
// merged into its parent link, fixed joints after the last movable joint form
// the tool transform). The description converts to SpatialChain<double, N>
// for a compile-time N, and any SpatialChain (or, through
// models::planar_as_spatial, a planar chain) is written out as URDF text. A
// generator writes a firmware model header from a description.
//
// Conventions are SpatialChain's (osftde/spatial_chain.hpp), which are URDF's:
// a joint's <origin> is its tree transform in the parent link's frame, the
// link frame is the joint frame after the joint motion. URDF has no gravity:
// import assumes ImportOptions::gravity (default 9.81 along -z of the base
// link); export of a chain whose gravity is not along -z rotates the base so
// that it is (the first joint's origin carries that rotation).
//
// Errors never throw: every entry point returns an Expected whose `error`
// names the offending element, e.g. "link 'panda_link3': no <inertial>".
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "osftde/sim/expected.hpp"
#include "osftde/spatial_chain.hpp"

namespace osftde::sim {

struct UrdfJointLimits {
  bool present = false;  // false: revolute written as `continuous`, prismatic with generous limits
  double lower = 0, upper = 0, effort = 0, velocity = 0;
};

// One movable joint and the link it moves (with every link fixed to it merged in).
struct ChainJoint {
  std::string name;  // URDF joint name
  std::string link;  // URDF child link name
  JointType type = JointType::revolute;
  Eigen::Matrix3d tree_rotation = Eigen::Matrix3d::Identity();  // in the previous link's frame
  Eigen::Vector3d tree_translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint frame
  double mass = 0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();        // link frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();    // about the COM, link frame
  UrdfJointLimits limits;
};

struct ChainDescription {
  std::string robot_name = "robot";
  std::string source;     // file the description was read from (or "<string>")
  std::string base_link;  // fixed to the world
  std::string tip_link;   // last link of the path (the tool link, if any)
  std::vector<ChainJoint> joints;
  std::string tool_joint;  // fixed joint into the tool link (empty: tip is the last moving link)
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();  // in the last link's frame
  Eigen::Vector3d tool_translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);
  std::vector<std::string> warnings;  // e.g. movable branches off the path that were left out
};

struct UrdfImportOptions {
  std::string base_link;  // empty: the root link
  std::string tip_link;   // empty: the single leaf (error if the tree branches)
  int max_dof = 12;       // the firmware's maximum number of movable joints
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  // in the base link's frame
};

Expected<ChainDescription> chain_from_urdf_string(const std::string& xml, const UrdfImportOptions& options = {});
Expected<ChainDescription> chain_from_urdf_file(const std::string& path, const UrdfImportOptions& options = {});

// URDF text of a description: links and joints by the description's names,
// full-precision numbers (%.17g), every link's inertial with origin and the
// full inertia tensor.
std::string urdf_from_chain(const ChainDescription& chain);

// A firmware model header: namespace osftde::models, function
// `template <typename Scalar = double> SpatialChain<Scalar, N> <function_name>()`.
Expected<std::string> model_header_from_chain(const ChainDescription& chain, const std::string& function_name);

// The built-in models by name: panda, paper_3dof_arm, planar_N (N = 2..12:
// N uniform rods, 1.5 m in total, 1 kg each), links named `<prefix>link<i>`.
Expected<ChainDescription> builtin_chain(const std::string& model, const std::string& prefix);

Expected<std::string> read_text_file(const std::string& path);
std::string write_text_file(const std::string& path, const std::string& text);  // error message or empty

// Compile-time conversions.
template <int N>
Expected<SpatialChain<double, N>> to_spatial_chain(const ChainDescription& c) {
  Expected<SpatialChain<double, N>> out;
  if (static_cast<int>(c.joints.size()) != N) {
    out.error = "chain '" + c.base_link + "' -> '" + c.tip_link + "' has " + std::to_string(c.joints.size()) +
                " movable joints, the model type has " + std::to_string(N);
    return out;
  }
  SpatialChain<double, N>& m = out.value;
  for (int i = 0; i < N; ++i) {
    const ChainJoint& j = c.joints[static_cast<std::size_t>(i)];
    m.type[i] = j.type;
    m.tree_rotation[i] = j.tree_rotation;
    m.tree_translation[i] = j.tree_translation;
    m.axis[i] = j.axis;
    m.mass[i] = j.mass;
    m.com[i] = j.com;
    m.inertia[i] = j.inertia;
  }
  m.tool_rotation = c.tool_rotation;
  m.tool_translation = c.tool_translation;
  m.gravity = c.gravity;
  return out;
}

// Names: base `<prefix>link0`, joint i `<prefix>joint<i+1>` moving `<prefix>link<i+1>`,
// tool `<prefix>tool` on the fixed joint `<prefix>tool_joint`.
template <int N>
ChainDescription chain_from_spatial(const SpatialChain<double, N>& m, const std::string& prefix,
                                    const std::string& robot_name = "robot") {
  ChainDescription c;
  c.robot_name = robot_name;
  c.base_link = prefix + "link0";
  for (int i = 0; i < N; ++i) {
    ChainJoint j;
    j.name = prefix + "joint" + std::to_string(i + 1);
    j.link = prefix + "link" + std::to_string(i + 1);
    j.type = m.type[i];
    j.tree_rotation = m.tree_rotation[i];
    j.tree_translation = m.tree_translation[i];
    j.axis = m.axis[i];
    j.mass = m.mass[i];
    j.com = m.com[i];
    j.inertia = m.inertia[i];
    c.joints.push_back(j);
  }
  c.tool_joint = prefix + "tool_joint";
  c.tip_link = prefix + "tool";
  c.tool_rotation = m.tool_rotation;
  c.tool_translation = m.tool_translation;
  c.gravity = m.gravity;
  return c;
}

}  // namespace osftde::sim
