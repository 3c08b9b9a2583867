#include "common/robot/robot_description.hpp"

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <vector>

#include "common/config/config.hpp"

namespace quadpips::robot {

using config::Node;

Eigen::Isometry3d CameraMount::base_T_camera() const {
  // Unpitched optical axes in the base frame: x_opt = -y_base (right), y_opt = -z_base (down),
  // z_opt = +x_base (forward). Pitching down is a positive rotation about the base y axis.
  Eigen::Matrix3d level;
  level.col(0) = -Eigen::Vector3d::UnitY();
  level.col(1) = -Eigen::Vector3d::UnitZ();
  level.col(2) = Eigen::Vector3d::UnitX();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * level;
  t.translation() = position;
  return t;
}

std::array<Eigen::Vector3d, kNumLegs> RobotDescription::foot_positions(
    const std::array<double, kNumJoints>& q) const {
  std::array<Eigen::Vector3d, kNumLegs> feet;
  for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
    const LegChain& chain = legs[leg];
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    for (std::size_t s = 0; s < chain.count; ++s) {
      const LegChain::Segment& seg = chain.segments[s];
      t = t * seg.parent_T_joint;
      if (seg.joint >= 0) {
        t.rotate(Eigen::AngleAxisd(q[static_cast<std::size_t>(seg.joint)], seg.axis));
      }
    }
    feet[leg] = t.translation();
  }
  return feet;
}

namespace {

constexpr double kPi = std::numbers::pi;

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    default: return "of unknown type";
  }
}

Eigen::Isometry3d to_eigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The sphere collision radius of a link, or a negative number when it has none.
double sphere_radius(const urdf::Link& link) {
  std::vector<urdf::CollisionSharedPtr> all = link.collision_array;
  if (all.empty() && link.collision) all.push_back(link.collision);
  for (const auto& c : all) {
    if (c && c->geometry && c->geometry->type == urdf::Geometry::SPHERE) {
      return static_cast<const urdf::Sphere&>(*c->geometry).radius;
    }
  }
  return -1.0;
}

}  // namespace

RobotDescription load_robot(const std::string& yaml_path) {
  const Node root = Node::load_file(yaml_path);
  root.expect_only({"name", "urdf", "base_link", "joints", "feet", "foot_radius", "nominal", "gains",
                    "sim", "camera"});
  RobotDescription r;

  const Node name = root.at("name");
  r.name = name.as_string();
  if (r.name.empty()) name.fail("expected a non-empty robot name");

  // --- URDF ---
  const Node urdf_key = root.at("urdf");
  const std::string urdf_name = urdf_key.as_string();
  r.urdf_path = config::resolve_path(root, urdf_name);
  r.urdf_xml = read_text(r.urdf_path);
  if (r.urdf_xml.empty()) urdf_key.fail("cannot read URDF file '" + r.urdf_path + "'");
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(r.urdf_xml);
  if (!model) {
    urdf_key.fail("'" + urdf_name + "' is not a valid URDF (urdfdom rejected it; its reason is logged above)");
  }
  const std::string in_urdf = " in " + urdf_name;

  const Node base_key = root.at("base_link");
  r.base_link = base_key.as_string();
  if (!model->getLink(r.base_link)) base_key.fail("link '" + r.base_link + "' not found" + in_urdf);
  if (model->getRoot()->name != r.base_link) {
    base_key.fail("link '" + r.base_link + "' is not the root link of " + urdf_name + " (its root is '" +
                  model->getRoot()->name + "')");
  }

  // --- joints: 12 revolute joints, the only actuated ones in the URDF ---
  const Node joints_key = root.at("joints");
  const std::vector<std::string> joint_names = root.get_strings("joints", kNumJoints);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    const std::string& jn = joint_names[i];
    const Node jk = joints_key[i];
    if (std::find(joint_names.begin(), joint_names.begin() + static_cast<std::ptrdiff_t>(i), jn) !=
        joint_names.begin() + static_cast<std::ptrdiff_t>(i)) {
      jk.fail("joint '" + jn + "' is listed twice");
    }
    const urdf::JointConstSharedPtr j = model->getJoint(jn);
    if (!j) joints_key.fail("joint '" + jn + "' not found" + in_urdf);
    if (j->type != urdf::Joint::REVOLUTE) {
      joints_key.fail("joint '" + jn + "'" + in_urdf + " is " + joint_type_name(j->type) +
                      ", expected revolute");
    }
    if (!j->limits || !(j->limits->lower < j->limits->upper) || !(j->limits->velocity > 0.0) ||
        !(j->limits->effort > 0.0)) {
      joints_key.fail("joint '" + jn + "'" + in_urdf +
                      " needs <limit> with lower < upper, velocity > 0 and effort > 0");
    }
    r.joint_names[i] = jn;
    r.limits[i] = {j->limits->lower, j->limits->upper, j->limits->velocity, j->limits->effort};
  }
  for (const auto& [jn, j] : model->joints_) {
    if (j->type != urdf::Joint::FIXED &&
        std::find(joint_names.begin(), joint_names.end(), jn) == joint_names.end()) {
      joints_key.fail(urdf_name + " has the " + joint_type_name(j->type) + " joint '" + jn +
                      "' that is not in this list (every movable joint must be one of the 12)");
    }
  }

  // --- feet: each below its own leg's HAA, HFE and KFE, in that order ---
  const Node feet_key = root.at("feet");
  const std::vector<std::string> feet = root.get_strings("feet", kNumLegs);
  for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
    const std::string& fn = feet[leg];
    urdf::LinkConstSharedPtr link = model->getLink(fn);
    if (!link) feet_key.fail("link '" + fn + "' not found" + in_urdf);
    std::vector<urdf::JointConstSharedPtr> path;  // foot to base
    for (urdf::LinkConstSharedPtr l = link; l->getParent(); l = l->getParent()) path.push_back(l->parent_joint);
    std::reverse(path.begin(), path.end());
    if (path.size() > LegChain::kMaxSegments) {
      feet_key.fail("link '" + fn + "'" + in_urdf + " is " + std::to_string(path.size()) +
                    " joints below the base; at most " + std::to_string(LegChain::kMaxSegments) + " supported");
    }
    LegChain& chain = r.legs[leg];
    std::vector<std::size_t> actuated;
    for (const auto& j : path) {
      LegChain::Segment& seg = chain.segments[chain.count++];
      seg.parent_T_joint = to_eigen(j->parent_to_joint_origin_transform);
      if (j->type == urdf::Joint::FIXED) continue;
      const auto idx = static_cast<std::size_t>(
          std::find(joint_names.begin(), joint_names.end(), j->name) - joint_names.begin());
      seg.joint = static_cast<int>(idx);
      seg.axis = Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z);
      if (seg.axis.norm() < 1e-9) joints_key.fail("joint '" + j->name + "'" + in_urdf + " has a zero axis");
      seg.axis.normalize();
      actuated.push_back(idx);
    }
    const std::size_t first = leg * kJointsPerLeg;
    if (actuated != std::vector<std::size_t>{first, first + 1, first + 2}) {
      feet_key.fail("link '" + fn + "'" + in_urdf + " is not below joints '" + joint_names[first] + "', '" +
                    joint_names[first + 1] + "', '" + joint_names[first + 2] +
                    "' (base to foot, with no other movable joint): a foot must be below its own leg's knee");
    }
    r.foot_links[leg] = fn;
  }

  const Node radius_key = root.at("foot_radius");
  r.foot_radius = radius_key.as_double(0.001, 0.2);
  for (const auto& fn : r.foot_links) {
    const double sr = sphere_radius(*model->getLink(fn));
    if (sr >= 0.0 && std::abs(sr - r.foot_radius) > 1e-9) {
      radius_key.fail("differs from the collision sphere of '" + fn + "'" + in_urdf + " (radius " + fmt(sr) + ")");
    }
  }

  // --- total mass ---
  for (const auto& [ln, l] : model->links_) {
    if (l->inertial) r.total_mass += l->inertial->mass;
  }
  if (!(r.total_mass > 0.0)) urdf_key.fail("'" + urdf_name + "' has no link with a positive mass");

  // --- nominal stance ---
  const Node nominal = root.at("nominal");
  nominal.expect_only({"joints", "base_height"});
  r.nominal_joints = nominal.get_array<kNumJoints>("joints", -2.0 * kPi, 2.0 * kPi);
  const Node nominal_joints = nominal.at("joints");
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (r.nominal_joints[i] < r.limits[i].q_min || r.nominal_joints[i] > r.limits[i].q_max) {
      nominal_joints[i].fail("joint '" + r.joint_names[i] + "' at " + fmt(r.nominal_joints[i]) +
                             " is outside its limits [" + fmt(r.limits[i].q_min) + ", " +
                             fmt(r.limits[i].q_max) + "]" + in_urdf);
    }
  }
  const Node height_key = nominal.at("base_height");
  r.nominal_base_height = height_key.as_double(0.05, 2.0);
  {
    // The stance and the height must agree: base over flat ground = foot depth + foot radius.
    const auto p = r.foot_positions(r.nominal_joints);
    double depth = 0.0;
    for (const auto& f : p) depth -= f.z() / static_cast<double>(kNumLegs);
    const double fk_height = depth + r.foot_radius;
    if (std::abs(fk_height - r.nominal_base_height) > 0.02) {
      height_key.fail("disagrees with " + urdf_name + ": at nominal.joints the feet put the base " +
                      fmt(fk_height) + " m over flat ground");
    }
    // Feet order LF, RF, LH, RH: front feet ahead of the base origin, left feet to its left.
    for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
      const bool front = leg < 2, left = leg % 2 == 0;
      if ((p[leg].x() > 0.0) != front || (p[leg].y() > 0.0) != left) {
        feet_key.fail("foot '" + r.foot_links[leg] + "' is at x " + fmt(p[leg].x()) + ", y " + fmt(p[leg].y()) +
                      " at the nominal stance; position " + std::to_string(leg) + " must be the " +
                      (front ? "front " : "hind ") + (left ? "left" : "right") + " foot (order LF, RF, LH, RH)");
      }
    }
  }

  // --- gains ---
  const Node gains = root.at("gains");
  gains.expect_only({"kp", "kd"});
  r.kp = gains.get_array<kJointsPerLeg>("kp", 0.0, 2000.0);
  r.kd = gains.get_array<kJointsPerLeg>("kd", 0.0, 200.0);

  // --- simulation ---
  const Node sim = root.at("sim");
  sim.expect_only({"joint_damping", "armature", "joint_friction", "foot_friction", "contact_impratio"});
  r.joint_damping = sim.get_double("joint_damping", 0.0, 100.0);
  r.armature = sim.get_double("armature", 0.0, 10.0);
  r.joint_friction = sim.get_double("joint_friction", 0.0, 100.0);
  r.foot_friction = sim.get_double("foot_friction", 0.0, 5.0);
  r.contact_impratio = sim.get_double_or("contact_impratio", 1.0, 1.0, 100.0);

  // --- camera ---
  const Node cam = root.at("camera");
  cam.expect_only({"parent", "position", "pitch", "width", "height", "fx", "fy", "cx", "cy", "rate_hz",
                   "min_range", "max_range"});
  CameraMount& c = r.camera;
  const Node parent = cam.at("parent");
  c.parent = parent.as_string();
  if (c.parent != r.base_link) {
    parent.fail("expected the base link '" + r.base_link + "' (position and pitch are in the base frame), got '" +
                c.parent + "'");
  }
  const auto pos = cam.get_array<3>("position", -2.0, 2.0);
  c.position = Eigen::Vector3d(pos[0], pos[1], pos[2]);
  c.pitch = cam.get_double("pitch", -kPi / 2.0, kPi / 2.0);
  c.width = static_cast<int>(cam.get_int("width", 1, 8192));
  c.height = static_cast<int>(cam.get_int("height", 1, 8192));
  c.fx = cam.get_double("fx", 1.0, 1e5);
  c.fy = cam.get_double("fy", 1.0, 1e5);
  c.cx = cam.get_double("cx", 0.0, static_cast<double>(c.width));
  c.cy = cam.get_double("cy", 0.0, static_cast<double>(c.height));
  c.rate_hz = cam.get_double("rate_hz", 0.1, 1000.0);
  c.min_range = cam.get_double("min_range", 0.0, 100.0);
  c.max_range = cam.get_double("max_range", c.min_range + 1e-3, 1000.0);
  return r;
}

}  // namespace quadpips::robot
