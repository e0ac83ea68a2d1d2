// URDF in and out, see urdf_model.hpp. The XML is first read with TinyXML (the
// parser urdfdom itself uses) to report malformed XML with its position and to
// check the tree structure that urdfdom does not check (a link named as the
// child of two joints is silently re-parented by urdfdom, and a loop below a
// root is accepted); then urdfdom builds the model, its console_bridge
// messages captured and returned as the error.
#include "osftde/sim/urdf_model.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_parser/urdf_parser.h>

#include "osftde/models/panda.hpp"
#include "osftde/models/planar_as_spatial.hpp"
#include "osftde/planar_chain.hpp"

namespace osftde::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// Full precision, round-trips every double.
std::string num(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// ---------------------------------------------------------------- structure check (TinyXML)

struct XmlJoint {
  std::string name, type, parent, child;
};

std::string check_structure(const std::string& xml) {
  TiXmlDocument doc;
  doc.Parse(xml.c_str());
  if (doc.Error()) {  // TinyXML gives no position for errors at the end of the input
    if (doc.ErrorRow() <= 0)
      return std::string("malformed XML: ") + doc.ErrorDesc() + (xml.empty() ? "" : " (unexpected end of the document)");
    return "malformed XML at line " + std::to_string(doc.ErrorRow()) + ", column " + std::to_string(doc.ErrorCol()) +
           ": " + doc.ErrorDesc();
  }
  const TiXmlElement* robot = doc.FirstChildElement("robot");
  if (robot == nullptr) return "malformed URDF: no <robot> element";
  std::set<std::string> links;
  for (const TiXmlElement* l = robot->FirstChildElement("link"); l != nullptr; l = l->NextSiblingElement("link")) {
    const char* n = l->Attribute("name");
    if (n == nullptr) return "malformed URDF: a <link> without a name (line " + std::to_string(l->Row()) + ")";
    if (!links.insert(n).second) return "link " + quoted(n) + ": defined twice";
  }
  std::vector<XmlJoint> joints;
  for (const TiXmlElement* j = robot->FirstChildElement("joint"); j != nullptr; j = j->NextSiblingElement("joint")) {
    XmlJoint x;
    const char* n = j->Attribute("name");
    if (n == nullptr) return "malformed URDF: a <joint> without a name (line " + std::to_string(j->Row()) + ")";
    x.name = n;
    const char* t = j->Attribute("type");
    x.type = t != nullptr ? t : "";
    const TiXmlElement* p = j->FirstChildElement("parent");
    const TiXmlElement* c = j->FirstChildElement("child");
    if (p == nullptr || c == nullptr || p->Attribute("link") == nullptr || c->Attribute("link") == nullptr)
      return "joint " + quoted(x.name) + ": no <parent link=...> or <child link=...>";
    x.parent = p->Attribute("link");
    x.child = c->Attribute("link");
    for (const std::string* l : {&x.parent, &x.child})
      if (links.count(*l) == 0) return "joint " + quoted(x.name) + ": link " + quoted(*l) + " is not defined";
    joints.push_back(x);
  }
  std::map<std::string, const XmlJoint*> parent_joint;
  for (const XmlJoint& j : joints) {
    if (j.parent == j.child) return "joint " + quoted(j.name) + ": kinematic loop, link " + quoted(j.child) + " is its own parent";
    auto [it, inserted] = parent_joint.emplace(j.child, &j);
    if (!inserted)
      return "link " + quoted(j.child) + ": two parents (joints " + quoted(it->second->name) + " and " + quoted(j.name) +
             "): a kinematic loop or a second parent, URDF describes trees only";
  }
  // Every link has at most one parent now; follow parents to find cycles.
  std::map<std::string, int> state;  // 1 on the current walk, 2 done
  for (const std::string& start : links) {
    std::vector<std::string> walk;
    for (std::string l = start;;) {
      if (state[l] == 2) break;
      if (state[l] == 1)
        return "kinematic loop through link " + quoted(l) + " (joint " + quoted(parent_joint[l]->name) +
               "): URDF describes trees only";
      state[l] = 1;
      walk.push_back(l);
      auto it = parent_joint.find(l);
      if (it == parent_joint.end()) break;
      l = it->second->parent;
    }
    for (const std::string& w : walk) state[w] = 2;
  }
  return {};
}

// ---------------------------------------------------------------- urdfdom with captured messages

class CapturingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
    else if (level == console_bridge::CONSOLE_BRIDGE_LOG_WARN) warnings.push_back(text);
  }
  std::vector<std::string> errors, warnings;
};

std::string join(const std::vector<std::string>& v, const char* sep) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

// ---------------------------------------------------------------- geometry and inertia

struct Transform {
  Matrix3d r = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();
  Transform operator*(const Transform& o) const { return {r * o.r, p + r * o.p}; }
  bool is_identity() const { return r.isIdentity(0) && p.isZero(0); }
};

Transform from_pose(const urdf::Pose& pose) {
  Transform t;
  const urdf::Rotation& q = pose.rotation;
  t.r = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  t.p = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

struct Body {
  double mass = 0;
  Vector3d com = Vector3d::Zero();
  Matrix3d inertia = Matrix3d::Zero();  // about com
};

// b (given in a frame placed at t) merged into a: parallel-axis theorem.
void merge(Body& a, const Body& b, const Transform& t) {
  if (b.mass == 0) return;
  const Vector3d cb = t.p + t.r * b.com;
  const Matrix3d ib = t.r * b.inertia * t.r.transpose();
  const double m = a.mass + b.mass;
  const Vector3d c = (a.mass * a.com + b.mass * cb) / m;
  auto shift = [](double mass, const Vector3d& d) {
    return Matrix3d(mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose()));
  };
  a.inertia = a.inertia + shift(a.mass, a.com - c) + ib + shift(b.mass, cb - c);
  a.mass = m;
  a.com = c;
}

// The link's own inertial, in its frame. `moving`: the link is the child of a movable joint.
std::string link_body(const urdf::Link& link, bool moving, Body& out) {
  out = Body{};
  const std::string where = "link " + quoted(link.name);
  if (!link.inertial) return moving ? where + ": no <inertial>" : std::string();
  const urdf::Inertial& in = *link.inertial;
  if (!std::isfinite(in.mass) || in.mass < 0 || (moving && in.mass == 0))
    return where + ": mass " + num(in.mass) + " (must be positive)";
  Matrix3d i;
  i << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  if (!i.allFinite()) return where + ": inertia is not finite";
  const Transform o = from_pose(in.origin);
  out.mass = in.mass;
  out.com = o.p;
  out.inertia = o.r * i * o.r.transpose();  // I_link = R I R^T
  if (in.mass == 0) return {};
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(i);
  const Vector3d l = eig.eigenvalues();
  const double scale = l.cwiseAbs().sum();
  if (!(l.minCoeff() > 1e-12 * scale) || scale == 0)
    return where + ": inertia is not positive definite (principal moments " + num(l(0)) + ", " + num(l(1)) + ", " +
           num(l(2)) + ")";
  const double tol = 1e-9 * scale;
  if (l(0) + l(1) < l(2) - tol)
    return where + ": inertia violates the triangle inequality (principal moments " + num(l(0)) + " + " + num(l(1)) +
           " < " + num(l(2)) + ")";
  return {};
}

bool movable(int type) {
  return type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS || type == urdf::Joint::PRISMATIC;
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "unknown";
  }
}

// Merge every link fixed (directly or through fixed joints) to `link` but not on the path.
std::string merge_fixed_subtree(const urdf::Link& link, const std::set<const urdf::Link*>& path, const Transform& t,
                                Body& into, std::vector<std::string>& warnings) {
  for (const auto& j : link.child_joints) {
    urdf::LinkConstSharedPtr child;
    for (const auto& c : link.child_links)
      if (c->name == j->child_link_name) child = c;
    if (!child || path.count(child.get()) != 0) continue;
    if (j->type != urdf::Joint::FIXED) {
      warnings.push_back("joint " + quoted(j->name) + " (" + type_name(j->type) + ") and the links below it are off the " +
                         "chain and left out");
      continue;
    }
    const Transform tc = t * from_pose(j->parent_to_joint_origin_transform);
    Body b;
    if (std::string e = link_body(*child, false, b); !e.empty()) return e;
    merge(into, b, tc);
    if (std::string e = merge_fixed_subtree(*child, path, tc, into, warnings); !e.empty()) return e;
  }
  return {};
}

Expected<ChainDescription> build_chain(const urdf::ModelInterface& model, const UrdfImportOptions& opt) {
  Expected<ChainDescription> out;
  ChainDescription& c = out.value;
  c.robot_name = model.getName();
  c.gravity = opt.gravity;
  urdf::LinkConstSharedPtr base = opt.base_link.empty() ? model.getRoot() : model.getLink(opt.base_link);
  if (!base) {
    out.error = opt.base_link.empty() ? "URDF has no root link" : "base link " + quoted(opt.base_link) + ": not found";
    return out;
  }
  c.base_link = base->name;
  // The path, tip first.
  std::vector<urdf::LinkConstSharedPtr> path;
  if (!opt.tip_link.empty()) {
    urdf::LinkConstSharedPtr l = model.getLink(opt.tip_link);
    if (!l) {
      out.error = "tip link " + quoted(opt.tip_link) + ": not found";
      return out;
    }
    while (l && l != base) {
      path.push_back(l);
      l = l->getParent();
    }
    if (!l) {
      out.error = "tip link " + quoted(opt.tip_link) + ": not below base link " + quoted(base->name);
      return out;
    }
  } else {
    urdf::LinkConstSharedPtr l = base;
    std::vector<urdf::LinkConstSharedPtr> down;
    while (!l->child_links.empty()) {
      if (l->child_links.size() > 1) {
        std::string names;
        for (const auto& ch : l->child_links) names += (names.empty() ? "" : ", ") + quoted(ch->name);
        out.error = "link " + quoted(l->name) + ": the tree branches here (child links " + names +
                    "); give the tip link (--tip)";
        return out;
      }
      l = l->child_links.front();
      down.push_back(l);
    }
    path.assign(down.rbegin(), down.rend());
  }
  if (path.empty()) {
    out.error = "base link " + quoted(base->name) + " is the tip: no joints";
    return out;
  }
  std::reverse(path.begin(), path.end());
  c.tip_link = path.back()->name;
  const std::set<const urdf::Link*> on_path = [&] {
    std::set<const urdf::Link*> s{base.get()};
    for (const auto& l : path) s.insert(l.get());
    return s;
  }();

  int n_movable = 0;
  for (const auto& l : path) {
    const urdf::Joint& j = *l->parent_joint;
    if (movable(j.type)) ++n_movable;
    else if (j.type != urdf::Joint::FIXED) {
      out.error = "joint " + quoted(j.name) + ": type " + type_name(j.type) + " is not supported (revolute, " +
                  "continuous, prismatic and fixed are)";
      return out;
    }
  }
  if (n_movable == 0) {
    out.error = "no movable joint between base link " + quoted(base->name) + " and tip link " + quoted(c.tip_link);
    return out;
  }
  if (n_movable > opt.max_dof) {
    out.error = "chain " + quoted(base->name) + " -> " + quoted(c.tip_link) + ": " + std::to_string(n_movable) +
                " movable joints, more than the maximum of " + std::to_string(opt.max_dof);
    return out;
  }

  Transform acc;  // from the current moving link (or the base) to the current path link
  Body body;      // of the current moving link
  bool have_moving = false;
  std::string tool_joint;
  auto finish_link = [&] {
    if (!have_moving) return;
    ChainJoint& cj = c.joints.back();
    cj.mass = body.mass;
    cj.com = body.com;
    cj.inertia = body.inertia;
  };
  for (const auto& l : path) {
    const urdf::Joint& j = *l->parent_joint;
    const Transform origin = from_pose(j.parent_to_joint_origin_transform);
    if (j.type == urdf::Joint::FIXED) {
      acc = acc * origin;
      tool_joint = j.name;
      if (have_moving) {
        Body b;
        if (std::string e = link_body(*l, false, b); !e.empty()) { out.error = e; return out; }
        merge(body, b, acc);
        if (std::string e = merge_fixed_subtree(*l, on_path, acc, body, c.warnings); !e.empty()) { out.error = e; return out; }
      }
      continue;
    }
    finish_link();
    ChainJoint cj;
    cj.name = j.name;
    cj.link = l->name;
    cj.type = j.type == urdf::Joint::PRISMATIC ? JointType::prismatic : JointType::revolute;
    const Transform t = acc * origin;
    cj.tree_rotation = t.r;
    cj.tree_translation = t.p;
    const Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    if (!axis.allFinite() || axis.norm() < 1e-12) {
      out.error = "joint " + quoted(j.name) + ": zero <axis>";
      return out;
    }
    cj.axis = axis.normalized();
    if (j.type != urdf::Joint::CONTINUOUS && j.limits) {
      cj.limits.present = true;
      cj.limits.lower = j.limits->lower;
      cj.limits.upper = j.limits->upper;
      cj.limits.effort = j.limits->effort;
      cj.limits.velocity = j.limits->velocity;
    }
    c.joints.push_back(cj);
    if (std::string e = link_body(*l, true, body); !e.empty()) { out.error = e; return out; }
    have_moving = true;
    acc = Transform{};
    tool_joint.clear();
    if (std::string e = merge_fixed_subtree(*l, on_path, acc, body, c.warnings); !e.empty()) { out.error = e; return out; }
  }
  finish_link();
  c.tool_rotation = acc.r;
  c.tool_translation = acc.p;
  c.tool_joint = tool_joint;  // the last fixed joint of the path, empty if the tip moves
  return out;
}

// ---------------------------------------------------------------- export helpers

// URDF rpy (fixed X, then Y, then Z: R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix.
Vector3d rpy_of(const Matrix3d& r) {
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  if (std::hypot(r(0, 0), r(1, 0)) > 1e-9) return {std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0))};
  return {0.0, pitch, std::atan2(-r(0, 1), r(1, 1))};  // gimbal lock: roll folded into yaw
}

std::string origin_xml(const Vector3d& p, const Matrix3d& r) {
  const Vector3d rpy = rpy_of(r);
  return "<origin xyz=\"" + num(p.x()) + " " + num(p.y()) + " " + num(p.z()) + "\" rpy=\"" + num(rpy.x()) + " " +
         num(rpy.y()) + " " + num(rpy.z()) + "\"/>";
}

template <int N>
ChainDescription planar_chain_description(const std::string& prefix) {
  return chain_from_spatial(models::planar_as_spatial(uniform_rod_chain<double, N>(1.5 / N, 1.0)), prefix,
                            "planar_" + std::to_string(N));
}

template <int... N>
bool planar_by_count(int n, const std::string& prefix, ChainDescription& out, std::integer_sequence<int, N...>) {
  return ((n == N + 2 ? (out = planar_chain_description<N + 2>(prefix), true) : false) || ...);
}

}  // namespace

// ---------------------------------------------------------------- public API

Expected<ChainDescription> chain_from_urdf_string(const std::string& xml, const UrdfImportOptions& options) {
  Expected<ChainDescription> out;
  try {
    if (std::string e = check_structure(xml); !e.empty()) {
      out.error = e;
      return out;
    }
    CapturingHandler capture;
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&capture);
    urdf::ModelInterfaceSharedPtr model;
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.errors.push_back(e.what());
    }
    console_bridge::useOutputHandler(previous);
    if (!model || !capture.errors.empty()) {
      out.error = "urdfdom: " + (capture.errors.empty() ? std::string("could not parse the URDF") : join(capture.errors, "; "));
      return out;
    }
    out = build_chain(*model, options);
    for (const auto& w : capture.warnings) out.value.warnings.push_back("urdfdom: " + w);
    out.value.source = "<string>";
  } catch (const std::exception& e) {
    out.error = std::string("URDF import failed: ") + e.what();
  }
  return out;
}

Expected<ChainDescription> chain_from_urdf_file(const std::string& path, const UrdfImportOptions& options) {
  Expected<ChainDescription> out;
  Expected<std::string> text = read_text_file(path);
  if (!text) {
    out.error = text.error;
    return out;
  }
  out = chain_from_urdf_string(text.value, options);
  if (!out) out.error = path + ": " + out.error;
  out.value.source = path;
  return out;
}

std::string urdf_from_chain(const ChainDescription& c) {
  // URDF assumes gravity along -z of the base: rotate the base if the model's is not.
  Matrix3d base = Matrix3d::Identity();
  const double g = c.gravity.norm();
  if (g > 0) base = Eigen::Quaterniond::FromTwoVectors(c.gravity / g, -Vector3d::UnitZ()).toRotationMatrix();
  std::ostringstream x;
  x << "<?xml version=\"1.0\"?>\n";
  x << "<!-- Written by osftde urdf_model from the chain " << quoted(c.base_link) << " -> " << quoted(c.tip_link);
  if (!c.source.empty()) x << " of " << c.source;
  x << ". Gravity " << num(g) << " m/s^2 along -z of " << quoted(c.base_link);
  if (!base.isIdentity(0)) x << " (the model's gravity direction, the first joint's origin is rotated to match)";
  x << ". -->\n";
  x << "<robot name=\"" << c.robot_name << "\">\n";
  x << "  <link name=\"" << c.base_link << "\"/>\n";
  std::string parent = c.base_link;
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const ChainJoint& j = c.joints[i];
    const Matrix3d r = i == 0 ? Matrix3d(base * j.tree_rotation) : j.tree_rotation;
    const Vector3d p = i == 0 ? Vector3d(base * j.tree_translation) : j.tree_translation;
    const bool prismatic = j.type == JointType::prismatic;
    const char* type = prismatic ? "prismatic" : (j.limits.present ? "revolute" : "continuous");
    x << "  <joint name=\"" << j.name << "\" type=\"" << type << "\">\n";
    x << "    <parent link=\"" << parent << "\"/>\n    <child link=\"" << j.link << "\"/>\n";
    x << "    " << origin_xml(p, r) << "\n";
    x << "    <axis xyz=\"" << num(j.axis.x()) << " " << num(j.axis.y()) << " " << num(j.axis.z()) << "\"/>\n";
    if (j.limits.present)
      x << "    <limit lower=\"" << num(j.limits.lower) << "\" upper=\"" << num(j.limits.upper) << "\" effort=\""
        << num(j.limits.effort) << "\" velocity=\"" << num(j.limits.velocity) << "\"/>\n";
    else if (prismatic)  // URDF requires limits on a prismatic joint: generous ones
      x << "    <limit lower=\"-1000\" upper=\"1000\" effort=\"1000000\" velocity=\"1000\"/>\n";
    x << "  </joint>\n";
    const Matrix3d& in = j.inertia;
    x << "  <link name=\"" << j.link << "\">\n    <inertial>\n";
    x << "      " << origin_xml(j.com, Matrix3d::Identity()) << "\n";
    x << "      <mass value=\"" << num(j.mass) << "\"/>\n";
    x << "      <inertia ixx=\"" << num(in(0, 0)) << "\" ixy=\"" << num(0.5 * (in(0, 1) + in(1, 0))) << "\" ixz=\""
      << num(0.5 * (in(0, 2) + in(2, 0))) << "\" iyy=\"" << num(in(1, 1)) << "\" iyz=\""
      << num(0.5 * (in(1, 2) + in(2, 1))) << "\" izz=\"" << num(in(2, 2)) << "\"/>\n";
    x << "    </inertial>\n  </link>\n";
    parent = j.link;
  }
  const bool identity_tool = c.tool_rotation.isIdentity(0) && c.tool_translation.isZero(0);
  if (!c.tool_joint.empty() || !identity_tool) {
    const std::string link = c.tool_joint.empty() || c.tip_link == parent ? parent + "_tool" : c.tip_link;
    const std::string joint = c.tool_joint.empty() ? link + "_joint" : c.tool_joint;
    x << "  <joint name=\"" << joint << "\" type=\"fixed\">\n";
    x << "    <parent link=\"" << parent << "\"/>\n    <child link=\"" << link << "\"/>\n";
    x << "    " << origin_xml(c.tool_translation, c.tool_rotation) << "\n  </joint>\n";
    x << "  <link name=\"" << link << "\"/>\n";
  }
  x << "</robot>\n";
  return x.str();
}

Expected<std::string> model_header_from_chain(const ChainDescription& c, const std::string& name) {
  Expected<std::string> out;
  const bool identifier = !name.empty() && !std::isdigit(static_cast<unsigned char>(name[0])) &&
                          name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_") ==
                              std::string::npos;
  if (!identifier) {
    out.error = "model name " + quoted(name) + ": not a C++ identifier";
    return out;
  }
  if (c.joints.empty()) {
    out.error = "chain " + quoted(c.base_link) + " -> " + quoted(c.tip_link) + ": no joints";
    return out;
  }
  auto s = [](double v) { return "Scalar(" + num(v) + ")"; };
  auto vec = [&](const Vector3d& v) { return "Vec3<Scalar>(" + s(v.x()) + ", " + s(v.y()) + ", " + s(v.z()) + ")"; };
  auto mat = [&](const Matrix3d& m) {
    std::string r;
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r += (r.empty() ? "" : ", ") + s(m(i, k));
    return r;
  };
  const std::string n = std::to_string(c.joints.size());
  std::ostringstream h;
  h << "// Generated by urdf_tool from " << (c.source.empty() ? std::string("<string>") : c.source) << ", robot "
    << quoted(c.robot_name) << ", base link " << quoted(c.base_link) << ", tip link " << quoted(c.tip_link)
    << ".\n// Do not edit: regenerate with `urdf_tool import`.\n";
  h << "#pragma once\n\n#include \"osftde/spatial_chain.hpp\"\n\nnamespace osftde::models {\n\n";
  h << "template <typename Scalar = double>\nSpatialChain<Scalar, " << n << "> " << name << "() {\n";
  h << "  SpatialChain<Scalar, " << n << "> m;\n";
  for (std::size_t i = 0; i < c.joints.size(); ++i) {
    const ChainJoint& j = c.joints[i];
    h << "  // joint " << i << ": " << quoted(j.name) << " moving link " << quoted(j.link) << "\n";
    h << "  m.type[" << i << "] = JointType::" << (j.type == JointType::prismatic ? "prismatic" : "revolute") << ";\n";
    h << "  m.tree_rotation[" << i << "] << " << mat(j.tree_rotation) << ";\n";
    h << "  m.tree_translation[" << i << "] = " << vec(j.tree_translation) << ";\n";
    h << "  m.axis[" << i << "] = " << vec(j.axis) << ";\n";
    h << "  m.mass[" << i << "] = " << s(j.mass) << ";\n";
    h << "  m.com[" << i << "] = " << vec(j.com) << ";\n";
    h << "  m.inertia[" << i << "] << " << mat(j.inertia) << ";\n";
  }
  h << "  m.tool_rotation << " << mat(c.tool_rotation) << ";\n";
  h << "  m.tool_translation = " << vec(c.tool_translation) << ";\n";
  h << "  m.gravity = " << vec(c.gravity) << ";\n";
  h << "  return m;\n}\n\n}  // namespace osftde::models\n";
  out.value = h.str();
  return out;
}

Expected<ChainDescription> builtin_chain(const std::string& model, const std::string& prefix) {
  Expected<ChainDescription> out;
  if (model == "panda") {
    out.value = chain_from_spatial(models::panda<double>(), prefix, "panda");
  } else if (model == "paper_3dof_arm") {
    out.value = chain_from_spatial(models::planar_as_spatial(paper_3dof_arm<double>()), prefix, "paper_3dof_arm");
  } else if (model.rfind("planar_", 0) == 0 && model.size() > 7 &&
             model.find_first_not_of("0123456789", 7) == std::string::npos && model.size() <= 9 &&
             planar_by_count(std::stoi(model.substr(7)), prefix, out.value, std::make_integer_sequence<int, 11>{})) {
  } else {
    out.error = "unknown model " + quoted(model) + " (panda, paper_3dof_arm, planar_2 .. planar_12)";
  }
  return out;
}

Expected<std::string> read_text_file(const std::string& path) {
  Expected<std::string> out;
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    out.error = path + ": cannot be read";
    return out;
  }
  std::ostringstream s;
  s << f.rdbuf();
  out.value = s.str();
  return out;
}

std::string write_text_file(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  return f ? std::string() : path + ": cannot be written";
}

}  // namespace osftde::sim
