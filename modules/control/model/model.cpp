#include "control/model/model.hpp"
#include "common/math/se3.hpp"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace quadpips::control::model {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

using math::skew;

// Spatial vectors are [angular; linear] (Featherstone). A transform from a parent to a child
// frame is (E, r): E = child_R_parent, r = child origin in parent coordinates.

// X m: a motion vector from parent to child coordinates.
Vector6 motion_to_child(const Matrix3d& E, const Vector3d& r, const Vector6& m) {
  Vector6 out;
  out.head<3>().noalias() = E * m.head<3>();
  out.tail<3>().noalias() = E * (m.tail<3>() - r.cross(m.head<3>()));
  return out;
}

// X' f: a force vector from child to parent coordinates.
Vector6 force_to_parent(const Matrix3d& E, const Vector3d& r, const Vector6& f) {
  Vector6 out;
  out.tail<3>().noalias() = E.transpose() * f.tail<3>();
  out.head<3>().noalias() = E.transpose() * f.head<3>();
  out.head<3>() += r.cross(out.tail<3>());
  return out;
}

Matrix6 motion_transform(const Matrix3d& E, const Vector3d& r) {
  Matrix6 X;
  X.topLeftCorner<3, 3>() = E;
  X.topRightCorner<3, 3>().setZero();
  X.bottomLeftCorner<3, 3>().noalias() = -E * skew(r);
  X.bottomRightCorner<3, 3>() = E;
  return X;
}

// v x* f (spatial force cross product).
Vector6 cross_force(const Vector6& v, const Vector6& f) {
  Vector6 out;
  out.head<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
  out.tail<3>() = v.head<3>().cross(f.tail<3>());
  return out;
}

// v x m (spatial motion cross product).
Vector6 cross_motion(const Vector6& v, const Vector6& m) {
  Vector6 out;
  out.head<3>() = v.head<3>().cross(m.head<3>());
  out.tail<3>() = v.head<3>().cross(m.tail<3>()) + v.tail<3>().cross(m.head<3>());
  return out;
}

// Spatial inertia about a frame's origin of a body with mass m, centre of mass c and
// rotational inertia I_c about c (all in that frame).
Matrix6 spatial_inertia(double m, const Vector3d& c, const Matrix3d& I_c) {
  const Matrix3d cx = skew(c);
  Matrix6 I;
  I.topLeftCorner<3, 3>() = I_c + m * cx * cx.transpose();
  I.topRightCorner<3, 3>() = m * cx;
  I.bottomLeftCorner<3, 3>() = m * cx.transpose();
  I.bottomRightCorner<3, 3>() = m * Matrix3d::Identity();
  return I;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  T.translation() = Vector3d(p.position.x, p.position.y, p.position.z);
  return T;
}

bool is_movable(int type) {
  return type == urdf::Joint::REVOLUTE || type == urdf::Joint::CONTINUOUS || type == urdf::Joint::PRISMATIC;
}

const char* joint_type_name(int type) {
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

}  // namespace

RigidBodyModel::RigidBodyModel(const ModelSpec& spec) : gravity_(spec.gravity), armature_(spec.armature) {
  std::string xml;
  std::string source;
  if (spec.urdf.find("<robot") != std::string::npos) {
    xml = spec.urdf;
    source = "URDF text";
  } else {
    source = spec.urdf;
    std::ifstream in(spec.urdf);
    if (!in) throw std::runtime_error(spec.urdf + ": cannot read the URDF file");
    std::ostringstream ss;
    ss << in.rdbuf();
    xml = ss.str();
  }
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDF(xml);
  if (!urdf) throw std::runtime_error(source + ": not a valid URDF (urdfdom could not parse it)");
  robot_name_ = urdf->getName();
  const std::string where = source + " (robot '" + robot_name_ + "'): ";
  auto fail = [&where](const std::string& what) { throw std::runtime_error(where + what); };

  // Bodies 1..12 are the listed joints' child links; the list order is the order of v.
  std::map<std::string, int> body_of_joint;
  for (int i = 0; i < kNumJoints; ++i) {
    const std::string& name = spec.joints[static_cast<std::size_t>(i)];
    const urdf::JointConstSharedPtr joint = urdf->getJoint(name);
    if (!joint) fail("joint '" + name + "' (joints[" + std::to_string(i) + "]) not found");
    if (!is_movable(joint->type)) {
      fail("joint '" + name + "' is " + joint_type_name(joint->type) + "; expected revolute, continuous or prismatic");
    }
    if (!body_of_joint.emplace(name, i + 1).second) fail("joint '" + name + "' is listed twice");
    joint_names_[static_cast<std::size_t>(i)] = name;
    const auto b = static_cast<std::size_t>(i + 1);
    joint_type_[b] = joint->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
    const Vector3d axis(joint->axis.x, joint->axis.y, joint->axis.z);
    if (axis.norm() < 1e-12) fail("joint '" + name + "' has a zero axis");
    axis_[b] = axis.normalized();
    const auto k = static_cast<std::size_t>(i);
    const double inf = std::numeric_limits<double>::infinity();
    const bool bounded = joint->limits && joint->type != urdf::Joint::CONTINUOUS;
    limits_.lower[k] = bounded ? joint->limits->lower : -inf;
    limits_.upper[k] = bounded ? joint->limits->upper : inf;
    limits_.velocity[k] = joint->limits && joint->limits->velocity > 0.0 ? joint->limits->velocity : inf;
    limits_.effort[k] = joint->limits && joint->limits->effort > 0.0 ? joint->limits->effort : inf;
  }
  for (const auto& [name, joint] : urdf->joints_) {
    if (joint->type == urdf::Joint::FLOATING || joint->type == urdf::Joint::PLANAR ||
        joint->type == urdf::Joint::UNKNOWN) {
      fail("joint '" + name + "' is " + joint_type_name(joint->type) +
           "; only revolute, continuous, prismatic and fixed joints are supported (the floating base is implicit)");
    }
    if (is_movable(joint->type) && body_of_joint.count(name) == 0) {
      fail("movable joint '" + name + "' is not in the joint list");
    }
  }

  // Walk the tree from the root: fixed joints merge their child link into the moving body
  // above them, movable joints start a new body.
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (!root) fail("no root link");
  for (auto& I : inertia_) I.setZero();
  for (auto& c : body_com_) c.setZero();
  parent_[0] = -1;
  tree_rotation_[0].setIdentity();
  tree_position_[0].setZero();
  axis_[0].setZero();
  struct Visit {
    urdf::LinkConstSharedPtr link;
    int body;
    Eigen::Isometry3d body_T_link;
  };
  std::vector<Visit> stack{{root, 0, Eigen::Isometry3d::Identity()}};
  while (!stack.empty()) {
    const Visit at = stack.back();
    stack.pop_back();
    links_.push_back({at.link->name, at.body, at.body_T_link.linear(), at.body_T_link.translation()});
    if (at.link->inertial && at.link->inertial->mass > 0.0) {
      const urdf::Inertial& in = *at.link->inertial;
      Matrix3d I_c;
      I_c << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Isometry3d body_T_inertial = at.body_T_link * to_isometry(in.origin);
      const Matrix3d& R = body_T_inertial.linear();
      const auto b = static_cast<std::size_t>(at.body);
      inertia_[b] += spatial_inertia(in.mass, body_T_inertial.translation(), R * I_c * R.transpose());
      body_mass_[b] += in.mass;
      body_com_[b] += in.mass * body_T_inertial.translation();
    }
    for (const urdf::JointSharedPtr& joint : at.link->child_joints) {
      const urdf::LinkConstSharedPtr child = urdf->getLink(joint->child_link_name);
      if (!child) fail("joint '" + joint->name + "' has no child link '" + joint->child_link_name + "'");
      const Eigen::Isometry3d body_T_joint = at.body_T_link * to_isometry(joint->parent_to_joint_origin_transform);
      if (joint->type == urdf::Joint::FIXED) {
        stack.push_back({child, at.body, body_T_joint});
        continue;
      }
      const int b = body_of_joint.at(joint->name);
      if (at.body >= b) {
        fail("joint '" + joint->name + "' is listed before '" +
             joint_names_[static_cast<std::size_t>(at.body - 1)] + "', the joint it hangs from (list parents first)");
      }
      const auto bi = static_cast<std::size_t>(b);
      parent_[bi] = at.body;
      tree_rotation_[bi] = body_T_joint.linear();
      tree_position_[bi] = body_T_joint.translation();
      stack.push_back({child, b, Eigen::Isometry3d::Identity()});
    }
  }
  for (int b = 0; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    if (body_mass_[bi] > 0.0) body_com_[bi] /= body_mass_[bi];
    total_mass_ += body_mass_[bi];
  }
  if (!(total_mass_ > 0.0)) fail("no link has a mass");

  auto frame_of = [&](const std::string& name, const std::string& role) -> const LinkFrame& {
    const int k = link_index(name);
    if (k < 0) fail(role + " link '" + name + "' not found");
    return links_[static_cast<std::size_t>(k)];
  };
  for (int f = 0; f < kNumLegs; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const LinkFrame& foot = frame_of(spec.feet[fi], "foot");
    foot_body_[fi] = foot.body;
    foot_offset_[fi] = foot.position;
  }
  if (!spec.camera_link.empty()) {
    const LinkFrame& cam = frame_of(spec.camera_link, "camera");
    has_camera_ = true;
    camera_body_ = cam.body;
    camera_rotation_ = cam.rotation * spec.camera_in_link.linear();
    camera_position_ = cam.position + cam.rotation * spec.camera_in_link.translation();
  }
}

int RigidBodyModel::link_index(std::string_view link_name) const {
  for (std::size_t k = 0; k < links_.size(); ++k) {
    if (links_[k].name == link_name) return static_cast<int>(k);
  }
  return -1;
}

Vector6 RigidBodyModel::motion_subspace(int body) const {
  Vector6 s = Vector6::Zero();
  const auto b = static_cast<std::size_t>(body);
  if (joint_type_[b] == JointType::kRevolute) {
    s.head<3>() = axis_[b];
  } else {
    s.tail<3>() = axis_[b];
  }
  return s;
}

void RigidBodyModel::update_kinematics(const ConfigVector& q, const VelocityVector& v, ModelData& d) const {
  // The base: S_0 maps [v_world; omega_base] to the body-coordinate twist [omega; R' v_world];
  // its rate gives the velocity-product term [0; -omega x v_body] (d/dt R' = -[omega]x R').
  const Eigen::Quaterniond quat = Eigen::Quaterniond(q(3), q(4), q(5), q(6)).normalized();
  d.body[0].rotation = quat.toRotationMatrix();
  d.body[0].position = q.head<3>();
  const Matrix3d& R0 = d.body[0].rotation;
  d.velocity[0].head<3>() = v.segment<3>(3);
  d.velocity[0].tail<3>().noalias() = R0.transpose() * v.head<3>();
  d.bias_acceleration[0].head<3>().setZero();
  d.bias_acceleration[0].tail<3>() = -d.velocity[0].head<3>().cross(d.velocity[0].tail<3>());
  d.joint_velocity_product[0] = d.bias_acceleration[0];
  d.com = body_mass_[0] * (d.body[0].position + R0 * body_com_[0]);

  for (int b = 1; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    const auto p = static_cast<std::size_t>(parent_[bi]);
    const double qj = q(7 + b - 1);
    const double vj = v(6 + b - 1);
    Matrix3d parent_R_body;
    Vector3d parent_p_body = tree_position_[bi];
    if (joint_type_[bi] == JointType::kRevolute) {
      parent_R_body.noalias() = tree_rotation_[bi] * Eigen::AngleAxisd(qj, axis_[bi]).toRotationMatrix();
    } else {
      parent_R_body = tree_rotation_[bi];
      parent_p_body.noalias() += tree_rotation_[bi] * (axis_[bi] * qj);
    }
    d.parent_rotation[bi] = parent_R_body.transpose();
    d.parent_offset[bi] = parent_p_body;
    d.body[bi].rotation.noalias() = d.body[p].rotation * parent_R_body;
    d.body[bi].position = d.body[p].position + d.body[p].rotation * parent_p_body;

    const Vector6 vJ = motion_subspace(b) * vj;
    d.velocity[bi] = motion_to_child(d.parent_rotation[bi], parent_p_body, d.velocity[p]) + vJ;
    d.joint_velocity_product[bi] = cross_motion(d.velocity[bi], vJ);
    d.bias_acceleration[bi] = motion_to_child(d.parent_rotation[bi], parent_p_body, d.bias_acceleration[p]) +
                              d.joint_velocity_product[bi];
    d.com += body_mass_[bi] * (d.body[bi].position + d.body[bi].rotation * body_com_[bi]);
  }
  d.com /= total_mass_;

  for (int f = 0; f < kNumLegs; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const Pose& body = d.body[static_cast<std::size_t>(foot_body_[fi])];
    d.foot_position[fi] = body.position + body.rotation * foot_offset_[fi];
  }
  if (has_camera_) {
    const Pose& body = d.body[static_cast<std::size_t>(camera_body_)];
    d.camera.rotation.noalias() = body.rotation * camera_rotation_;
    d.camera.position = body.position + body.rotation * camera_position_;
  }
}

void RigidBodyModel::compute_mass_matrix(ModelData& d) const {
  // Composite rigid body algorithm (Featherstone, RBDA sec. 6.2) with the base's motion
  // subspace S_0 = [[0, I], [R0', 0]] (columns: world linear velocity, base angular velocity).
  for (int b = 0; b < kNumBodies; ++b) d.composite_inertia[static_cast<std::size_t>(b)] = inertia_[static_cast<std::size_t>(b)];
  for (int b = kNumBodies - 1; b > 0; --b) {
    const auto bi = static_cast<std::size_t>(b);
    const Matrix6 X = motion_transform(d.parent_rotation[bi], d.parent_offset[bi]);
    d.composite_inertia[static_cast<std::size_t>(parent_[bi])].noalias() += X.transpose() * d.composite_inertia[bi] * X;
  }
  MassMatrix& M = d.mass_matrix;
  M.setZero();  // joints on different branches do not couple
  const Matrix3d& R0 = d.body[0].rotation;
  for (int b = kNumBodies - 1; b > 0; --b) {
    const int col = 5 + b;
    const Vector6 S = motion_subspace(b);
    Vector6 F = d.composite_inertia[static_cast<std::size_t>(b)] * S;
    M(col, col) = S.dot(F) + armature_;
    int k = b;
    while (parent_[static_cast<std::size_t>(k)] != 0) {
      const auto ki = static_cast<std::size_t>(k);
      F = force_to_parent(d.parent_rotation[ki], d.parent_offset[ki], F);
      k = parent_[ki];
      M(5 + k, col) = motion_subspace(k).dot(F);
      M(col, 5 + k) = M(5 + k, col);
    }
    const auto ki = static_cast<std::size_t>(k);
    F = force_to_parent(d.parent_rotation[ki], d.parent_offset[ki], F);  // base coordinates
    d.momentum_base.col(col) = F;
    // S_0' [n; f] = [R0 f; n].
    M.block<3, 1>(0, col).noalias() = R0 * F.tail<3>();
    M.block<3, 1>(3, col) = F.head<3>();
    M.block<1, 6>(col, 0) = M.block<6, 1>(0, col).transpose();
  }
  const Matrix6& I0 = d.composite_inertia[0];
  d.momentum_base.leftCols<3>().noalias() = I0.rightCols<3>() * R0.transpose();
  d.momentum_base.middleCols<3>(3) = I0.leftCols<3>();
  M.topLeftCorner<3, 6>().noalias() = R0 * d.momentum_base.block<3, 6>(3, 0);
  M.block<3, 6>(3, 0) = d.momentum_base.topLeftCorner<3, 6>();

  // Centroidal momentum matrix: the system momentum moved from the base frame to the centre of
  // mass with world axes, reordered to [linear; angular].
  Jacobian6& A = d.centroidal_matrix;
  A.topRows<3>().noalias() = R0 * d.momentum_base.bottomRows<3>();
  A.bottomRows<3>().noalias() = R0 * d.momentum_base.topRows<3>();
  A.bottomRows<3>().noalias() += skew(d.body[0].position - d.com) * A.topRows<3>();
}

void RigidBodyModel::rnea(const VelocityVector* vdot, ModelData& d, VelocityVector& tau) const {
  // Gravity enters as an upward acceleration of the base (RBDA sec. 5.3).
  const Matrix3d& R0 = d.body[0].rotation;
  Vector6 a0 = d.bias_acceleration[0];
  a0.tail<3>().noalias() -= R0.transpose() * gravity_;
  if (vdot != nullptr) {
    a0.head<3>() += vdot->segment<3>(3);
    a0.tail<3>().noalias() += R0.transpose() * vdot->head<3>();
  }
  d.acceleration[0] = a0;
  for (int b = 0; b < kNumBodies; ++b) {
    const auto bi = static_cast<std::size_t>(b);
    if (b > 0) {
      const auto p = static_cast<std::size_t>(parent_[bi]);
      d.acceleration[bi] = motion_to_child(d.parent_rotation[bi], d.parent_offset[bi], d.acceleration[p]) +
                           d.joint_velocity_product[bi];
      if (vdot != nullptr) d.acceleration[bi] += motion_subspace(b) * (*vdot)(5 + b);
    }
    d.force[bi].noalias() = inertia_[bi] * d.acceleration[bi];
    d.force[bi] += cross_force(d.velocity[bi], inertia_[bi] * d.velocity[bi]);
  }
  for (int b = kNumBodies - 1; b > 0; --b) {
    const auto bi = static_cast<std::size_t>(b);
    tau(5 + b) = motion_subspace(b).dot(d.force[bi]);
    d.force[static_cast<std::size_t>(parent_[bi])] += force_to_parent(d.parent_rotation[bi], d.parent_offset[bi], d.force[bi]);
  }
  tau.head<3>().noalias() = R0 * d.force[0].tail<3>();
  tau.segment<3>(3) = d.force[0].head<3>();
}

void RigidBodyModel::compute_bias(ModelData& d) const {
  rnea(nullptr, d, d.bias);
  // The base force of this pass is the external wrench that produces the motion at vdot = 0
  // while holding the robot against gravity. About the centre of mass, in world axes, the
  // rate of centroidal momentum is that wrench minus gravity's (m g through the CoM, no moment).
  const Matrix3d& R0 = d.body[0].rotation;
  const Vector3d f = R0 * d.force[0].tail<3>();
  d.centroidal_bias.head<3>() = f + total_mass_ * gravity_;
  d.centroidal_bias.tail<3>() = R0 * d.force[0].head<3>() + (d.body[0].position - d.com).cross(f);
}

void RigidBodyModel::inverse_dynamics(const VelocityVector& vdot, ModelData& d, VelocityVector& tau) const {
  rnea(&vdot, d, tau);
}

void RigidBodyModel::point_jacobian(int body, const Vector3d& point_world, const ModelData& d, Jacobian6& J) const {
  J.setZero();
  const Pose& base = d.body[0];
  J.topLeftCorner<3, 3>().setIdentity();
  J.block<3, 3>(0, 3).noalias() = -skew(point_world - base.position) * base.rotation;
  J.block<3, 3>(3, 3) = base.rotation;
  int k = body;
  while (k != 0) {
    const auto ki = static_cast<std::size_t>(k);
    const Vector3d axis = d.body[ki].rotation * axis_[ki];
    if (joint_type_[ki] == JointType::kRevolute) {
      J.block<3, 1>(0, 5 + k) = axis.cross(point_world - d.body[ki].position);
      J.block<3, 1>(3, 5 + k) = axis;
    } else {
      J.block<3, 1>(0, 5 + k) = axis;
    }
    k = parent_[ki];
  }
}

void RigidBodyModel::compute_foot_jacobians(ModelData& d) const {
  Jacobian6 J;
  for (int f = 0; f < kNumLegs; ++f) {
    const auto fi = static_cast<std::size_t>(f);
    const auto b = static_cast<std::size_t>(foot_body_[fi]);
    point_jacobian(foot_body_[fi], d.foot_position[fi], d, J);
    d.foot_jacobian[fi] = J.topRows<3>();
    // Classical acceleration of a point r fixed in the body at vdot = 0, from the spatial
    // bias acceleration [omega_dot; a_origin]: a = a_origin + omega_dot x r + omega x (v + omega x r).
    const Vector3d& r = foot_offset_[fi];
    const Vector3d w = d.velocity[b].head<3>();
    const Vector3d v = d.velocity[b].tail<3>();
    const Vector6& a = d.bias_acceleration[b];
    const Vector3d acc = a.tail<3>() + a.head<3>().cross(r) + w.cross(v + w.cross(r));
    d.foot_bias_acceleration[fi].noalias() = d.body[b].rotation * acc;
  }
}

void RigidBodyModel::compute_all(const ConfigVector& q, const VelocityVector& v, ModelData& d) const {
  update_kinematics(q, v, d);
  compute_mass_matrix(d);
  compute_bias(d);
  compute_foot_jacobians(d);
}

Pose RigidBodyModel::link_pose(int link, const ModelData& d) const {
  const LinkFrame& frame = links_[static_cast<std::size_t>(link)];
  const Pose& body = d.body[static_cast<std::size_t>(frame.body)];
  Pose out;
  out.rotation.noalias() = body.rotation * frame.rotation;
  out.position = body.position + body.rotation * frame.position;
  return out;
}

void RigidBodyModel::link_jacobian(int link, const Vector3d& point_in_link, const ModelData& d, Jacobian6& J) const {
  const Pose pose = link_pose(link, d);
  point_jacobian(links_[static_cast<std::size_t>(link)].body, pose.position + pose.rotation * point_in_link, d, J);
}

ConfigVector RigidBodyModel::neutral_configuration() {
  ConfigVector q = ConfigVector::Zero();
  q(3) = 1.0;
  return q;
}

ConfigVector RigidBodyModel::integrate(const ConfigVector& q, const VelocityVector& v, double dt) {
  ConfigVector out = q;
  out.head<3>() += dt * v.head<3>();
  const Eigen::Quaterniond quat = Eigen::Quaterniond(q(3), q(4), q(5), q(6)).normalized();
  const Vector3d w = v.segment<3>(3) * dt;
  const double angle = w.norm();
  const Eigen::Quaterniond step =
      angle > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / angle)) : Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond next = (quat * step).normalized();  // body-frame angular velocity
  out(3) = next.w();
  out(4) = next.x();
  out(5) = next.y();
  out(6) = next.z();
  out.tail<kNumJoints>() += dt * v.tail<kNumJoints>();
  return out;
}

}  // namespace quadpips::control::model
