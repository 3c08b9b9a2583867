// Rigid-body model (modules/control/model) against MuJoCo 2.2.2 on the project's URDFs.
//
// Frame conventions: none to map. The model's q, v, vdot and generalised forces are laid out
// exactly as MuJoCo's free joint + hinges (base position, quaternion (w, x, y, z); world-frame
// linear velocity, base-frame angular velocity), so MuJoCo's qpos/qvel/qM/qfrc_bias/jacp/jacr
// compare entry by entry once the joints are matched by name (MuJoCo orders dofs by its body
// tree, the model by the joint list). MuJoCo gets the same URDF with a `world` link joined to
// `base` by a floating joint (which it turns into a free joint) and one extra massless link on
// a fixed joint to check the camera frame.
//
// One import quirk is mapped: MuJoCo diagonalises a URDF's full inertia tensor with an
// iterative eigensolver that stops early (Go2's base ixx comes back 1.7e-9 off, 7e-8 relative,
// enough to move M by 5e-8). So the oracle's copy of the URDF states every inertial in its
// principal axes (rpy + diagonal, computed here to round-off), which MuJoCo imports exactly;
// the unmodified file is also compared, at MuJoCo's import precision (1e-6).
//
// J-dot v is compared with the acceleration MuJoCo's mj_rnePostConstraint gives at qacc = 0.
// MuJoCo has no A-dot v: it is checked (and J-dot v again) by central differences of A(q(t)) v
// along q(t) = integrate(q, v, t) (v constant in these coordinates).
#include "control/model/model.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/testing/alloc_counter.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wconversion"
#include <urdf_parser/urdf_parser.h>
#include "common/testing/source_tree.hpp"
#pragma GCC diagnostic pop

namespace quadpips::control::model {
namespace {

const std::array<std::string, kNumJoints> kJoints = {"LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
                                                     "LH_HAA", "LH_HFE", "LH_KFE", "RH_HAA", "RH_HFE", "RH_KFE"};
const std::array<std::string, kNumLegs> kFeet = {"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"};

// Camera test mount: position and roll-pitch-yaw of the camera in the base frame.
const Eigen::Vector3d kCameraXyz(0.28, -0.01, 0.05);
const Eigen::Vector3d kCameraRpy(0.3, 0.785, -0.2);

std::string source_dir() { return ::quadpips::testing::source_dir(); }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string urdf_path(const std::string& robot) { return source_dir() + "/config/robots/" + robot + ".urdf"; }

Eigen::Isometry3d camera_mount() {
  // URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(kCameraRpy.z(), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(kCameraRpy.y(), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(kCameraRpy.x(), Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = kCameraXyz;
  return T;
}

ModelSpec spec_for(const std::string& robot) {
  ModelSpec spec;
  spec.urdf = urdf_path(robot);
  spec.joints = kJoints;
  spec.feet = kFeet;
  spec.camera_link = "base";
  spec.camera_in_link = camera_mount();
  return spec;
}

std::string format(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", x);
  return buf;
}

// Every <inertial> with products of inertia rewritten as the same tensor in its principal axes.
std::string principal_axis_inertials(const std::string& urdf) {
  const urdf::ModelInterfaceSharedPtr parsed = urdf::parseURDF(urdf);
  if (!parsed) throw std::runtime_error("urdfdom cannot parse the URDF");
  std::string out = urdf;
  for (const auto& [name, link] : parsed->links_) {
    if (!link->inertial) continue;
    const urdf::Inertial& in = *link->inertial;
    if (in.ixy == 0.0 && in.ixz == 0.0 && in.iyz == 0.0) continue;
    const urdf::Rotation& r = in.origin.rotation;
    const Eigen::Matrix3d R_o = Eigen::Quaterniond(r.w, r.x, r.y, r.z).normalized().toRotationMatrix();
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(R_o * I * R_o.transpose());
    // Eigenvectors ordered and signed to stay near the link axes (no gimbal lock in the rpy).
    Eigen::Matrix3d V;
    Eigen::Vector3d diag;
    std::array<bool, 3> used{};
    for (int i = 0; i < 3; ++i) {
      int best = 0;
      double best_abs = -1.0;
      for (int k = 0; k < 3; ++k) {
        if (!used[static_cast<std::size_t>(k)] && std::abs(eig.eigenvectors()(i, k)) > best_abs) {
          best_abs = std::abs(eig.eigenvectors()(i, k));
          best = k;
        }
      }
      used[static_cast<std::size_t>(best)] = true;
      V.col(i) = eig.eigenvectors().col(best) * (eig.eigenvectors()(i, best) < 0.0 ? -1.0 : 1.0);
      diag(i) = eig.eigenvalues()(best);
    }
    if (V.determinant() < 0.0) V.col(2) *= -1.0;
    const double pitch = std::asin(-V(2, 0));
    const double roll = std::atan2(V(2, 1), V(2, 2));
    const double yaw = std::atan2(V(1, 0), V(0, 0));
    const std::string block = "<inertial><origin xyz=\"" + format(in.origin.position.x) + " " +
                              format(in.origin.position.y) + " " + format(in.origin.position.z) + "\" rpy=\"" +
                              format(roll) + " " + format(pitch) + " " + format(yaw) + "\"/><mass value=\"" +
                              format(in.mass) + "\"/><inertia ixx=\"" + format(diag(0)) + "\" ixy=\"0\" ixz=\"0\" iyy=\"" +
                              format(diag(1)) + "\" iyz=\"0\" izz=\"" + format(diag(2)) + "\"/></inertial>";
    const std::size_t at = out.find("<link name=\"" + name + "\"");
    const std::size_t begin = out.find("<inertial>", at);
    const std::size_t end = out.find("</inertial>", begin);
    if (at == std::string::npos || begin == std::string::npos || end == std::string::npos ||
        end > out.find("</link>", at)) {
      throw std::runtime_error("cannot locate the inertial of link " + name);
    }
    out.replace(begin, end + std::string("</inertial>").size() - begin, block);
  }
  return out;
}

// The URDF as MuJoCo should see it: floating base, camera test link, the compiler options,
// and (unless `as_is`) principal-axis inertials.
std::string mujoco_urdf(const std::string& urdf, bool as_is = false) {
  std::string out = as_is ? urdf : principal_axis_inertials(urdf);
  const std::size_t robot = out.find("<robot");
  const std::size_t open_end = out.find('>', robot);
  std::ostringstream extra;
  extra << "\n<link name=\"world\"/>\n"
        << "<joint name=\"floating_base\" type=\"floating\"><parent link=\"world\"/><child link=\"base\"/></joint>\n"
        << "<link name=\"camera_test\"/>\n"
        << "<joint name=\"camera_test_fixed\" type=\"fixed\"><parent link=\"base\"/><child link=\"camera_test\"/>"
        << "<origin xyz=\"" << kCameraXyz.x() << " " << kCameraXyz.y() << " " << kCameraXyz.z() << "\" rpy=\""
        << kCameraRpy.x() << " " << kCameraRpy.y() << " " << kCameraRpy.z() << "\"/></joint>\n";
  if (out.find("<mujoco>") == std::string::npos) {
    extra << "<mujoco><compiler fusestatic=\"false\" discardvisual=\"true\" inertiafromgeom=\"false\"/></mujoco>\n";
  }
  out.insert(open_end + 1, extra.str());
  return out;
}

// MuJoCo model and data for one robot, with the maps from model indices to MuJoCo's.
struct MujocoOracle {
  mjModel* m = nullptr;
  mjData* d = nullptr;
  std::array<int, kNq> qpos{};  // model q index -> MuJoCo qpos index
  std::array<int, kNv> dof{};   // model v index -> MuJoCo dof index
  int base_body = -1;
  std::array<int, kNumLegs> foot_body{};
  int camera_body = -1;

  explicit MujocoOracle(const std::string& robot, bool as_is = false)
      : MujocoOracle(robot, read_file(urdf_path(robot)), as_is) {}
  MujocoOracle(const std::string& robot, const std::string& urdf, bool as_is) {
    const std::filesystem::path file =
        std::filesystem::temp_directory_path() / ("quadpips_model_test_" + robot + "_" + std::to_string(::getpid()) + ".urdf");
    {
      std::ofstream out(file);
      out << mujoco_urdf(urdf, as_is);
    }
    char error[1000] = "";
    m = mj_loadXML(file.c_str(), nullptr, error, sizeof(error));
    std::filesystem::remove(file);
    if (m == nullptr) throw std::runtime_error("MuJoCo could not load " + robot + ": " + error);
    d = mj_makeData(m);
    m->opt.gravity[0] = 0.0;
    m->opt.gravity[1] = 0.0;
    m->opt.gravity[2] = -9.81;
    int free_joint = -1;
    for (int j = 0; j < m->njnt; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) free_joint = j;
    }
    if (free_joint < 0 || m->nv != kNv || m->nq != kNq) throw std::runtime_error("unexpected MuJoCo model for " + robot);
    for (int i = 0; i < 7; ++i) qpos[static_cast<std::size_t>(i)] = m->jnt_qposadr[free_joint] + i;
    for (int i = 0; i < 6; ++i) dof[static_cast<std::size_t>(i)] = m->jnt_dofadr[free_joint] + i;
    for (int k = 0; k < kNumJoints; ++k) {
      const int j = mj_name2id(m, mjOBJ_JOINT, kJoints[static_cast<std::size_t>(k)].c_str());
      if (j < 0) throw std::runtime_error("MuJoCo has no joint " + kJoints[static_cast<std::size_t>(k)]);
      qpos[static_cast<std::size_t>(7 + k)] = m->jnt_qposadr[j];
      dof[static_cast<std::size_t>(6 + k)] = m->jnt_dofadr[j];
    }
    base_body = mj_name2id(m, mjOBJ_BODY, "base");
    for (int f = 0; f < kNumLegs; ++f) foot_body[static_cast<std::size_t>(f)] = mj_name2id(m, mjOBJ_BODY, kFeet[static_cast<std::size_t>(f)].c_str());
    camera_body = mj_name2id(m, mjOBJ_BODY, "camera_test");
    if (base_body < 0 || camera_body < 0) throw std::runtime_error("MuJoCo fused the base or camera body");
    for (const int b : foot_body) {
      if (b < 0) throw std::runtime_error("MuJoCo fused a foot body");
    }
  }
  MujocoOracle(const MujocoOracle&) = delete;
  MujocoOracle& operator=(const MujocoOracle&) = delete;
  ~MujocoOracle() {
    mj_deleteData(d);
    mj_deleteModel(m);
  }

  void set_state(const ConfigVector& q, const VelocityVector& v) {
    for (int i = 0; i < kNq; ++i) d->qpos[qpos[static_cast<std::size_t>(i)]] = q(i);
    for (int i = 0; i < kNv; ++i) d->qvel[dof[static_cast<std::size_t>(i)]] = v(i);
    mj_forward(m, d);
    mj_subtreeVel(m, d);
  }
  MassMatrix mass_matrix() const {
    std::vector<mjtNum> full(static_cast<std::size_t>(m->nv * m->nv));
    mj_fullM(m, full.data(), d->qM);
    MassMatrix M;
    for (int i = 0; i < kNv; ++i)
      for (int j = 0; j < kNv; ++j) M(i, j) = full[static_cast<std::size_t>(dof[static_cast<std::size_t>(i)] * m->nv + dof[static_cast<std::size_t>(j)])];
    return M;
  }
  VelocityVector from_dofs(const mjtNum* x) const {
    VelocityVector out;
    for (int i = 0; i < kNv; ++i) out(i) = x[dof[static_cast<std::size_t>(i)]];
    return out;
  }
  VelocityVector bias() const { return from_dofs(d->qfrc_bias); }
  VelocityVector inverse_dynamics(const VelocityVector& vdot) {
    for (int i = 0; i < kNv; ++i) d->qacc[dof[static_cast<std::size_t>(i)]] = vdot(i);
    std::vector<mjtNum> out(static_cast<std::size_t>(m->nv));
    mj_rne(m, d, 1, out.data());
    return from_dofs(out.data());
  }
  Jacobian6 jacobian(int body, const mjtNum* point) const {
    std::vector<mjtNum> jacp(static_cast<std::size_t>(3 * m->nv)), jacr(static_cast<std::size_t>(3 * m->nv));
    mj_jac(m, d, jacp.data(), jacr.data(), point, body);
    Jacobian6 J;
    for (int r = 0; r < 3; ++r) {
      for (int i = 0; i < kNv; ++i) {
        J(r, i) = jacp[static_cast<std::size_t>(r * m->nv + dof[static_cast<std::size_t>(i)])];
        J(3 + r, i) = jacr[static_cast<std::size_t>(r * m->nv + dof[static_cast<std::size_t>(i)])];
      }
    }
    return J;
  }
  // Classical linear acceleration (world) of a body's origin at qacc = 0 without gravity, from
  // MuJoCo's spatial cacc/cvel (about the subtree CoM, world axes). Not mj_objectAcceleration:
  // that one is taken at the body's inertial frame, which MuJoCo moves off the origin of a
  // massless body (ANYmal's feet).
  Eigen::Vector3d bias_acceleration(int body) {
    const mjtNum g = m->opt.gravity[2];
    m->opt.gravity[2] = 0.0;
    for (int i = 0; i < m->nv; ++i) d->qacc[i] = 0.0;
    mj_rnePostConstraint(m, d);
    m->opt.gravity[2] = g;
    const Eigen::Vector3d c = Eigen::Map<const Eigen::Vector3d>(d->subtree_com + 3 * m->body_rootid[body]);
    const Eigen::Vector3d r = xpos(body) - c;
    const Eigen::Map<const Vector6> acc(d->cacc + 6 * body);
    const Eigen::Map<const Vector6> vel(d->cvel + 6 * body);
    const Eigen::Vector3d v_point = vel.tail<3>() + vel.head<3>().cross(r);
    return acc.tail<3>() + acc.head<3>().cross(r) + vel.head<3>().cross(v_point);
  }
  Eigen::Vector3d xpos(int body) const { return Eigen::Map<const Eigen::Vector3d>(d->xpos + 3 * body); }
  Eigen::Matrix3d xmat(int body) const {
    return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
  }
};

class Sampler {
 public:
  explicit Sampler(unsigned seed) : rng_(seed) {}
  ConfigVector configuration() {
    ConfigVector q;
    for (int i = 0; i < 3; ++i) q(i) = uniform(-1.0, 1.0);
    Eigen::Vector4d quat;
    for (int i = 0; i < 4; ++i) quat(i) = normal_(rng_);
    q.segment<4>(3) = quat.normalized();
    for (int i = 0; i < kNumJoints; ++i) q(7 + i) = uniform(-2.5, 2.5);
    return q;
  }
  VelocityVector velocity(double scale = 2.0) {
    VelocityVector v;
    for (int i = 0; i < kNv; ++i) v(i) = scale * normal_(rng_);
    return v;
  }

 private:
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  std::mt19937 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

// |a - b| <= tol * max(1, |b|) entry by entry; returns the largest such scaled error.
template <class A, class B>
double scaled_error(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return ((a - b).array().abs() / b.array().abs().max(1.0)).maxCoeff();
}

class ModelVsMujoco : public ::testing::TestWithParam<std::string> {};

TEST_P(ModelVsMujoco, AgreesOnRandomStates) {
  const std::string robot = GetParam();
  const RigidBodyModel model(spec_for(robot));
  MujocoOracle mj(robot);
  auto d = std::make_unique<ModelData>();
  Sampler sample(robot == "go2" ? 11u : 12u);
  constexpr double kTol = 1e-9;
  double worst_M = 0, worst_h = 0, worst_J = 0, worst_com = 0, worst_tau = 0, worst_h_G = 0, worst_pose = 0, worst_Jdot = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const ConfigVector q = sample.configuration();
    const VelocityVector v = sample.velocity();
    model.compute_all(q, v, *d);
    mj.set_state(q, v);

    worst_M = std::max(worst_M, scaled_error(d->mass_matrix, mj.mass_matrix()));
    worst_h = std::max(worst_h, scaled_error(d->bias, mj.bias()));
    worst_com = std::max(worst_com, scaled_error(d->com, Eigen::Map<const Eigen::Vector3d>(mj.d->subtree_com + 3 * mj.base_body)));
    for (int f = 0; f < kNumLegs; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const int body = mj.foot_body[fi];
      worst_pose = std::max(worst_pose, scaled_error(d->foot_position[fi], mj.xpos(body)));
      const Jacobian6 J_mj = mj.jacobian(body, mj.d->xpos + 3 * body);
      worst_J = std::max(worst_J, scaled_error(d->foot_jacobian[fi], J_mj.topRows<3>()));
      Jacobian6 J6;
      model.link_jacobian(model.link_index(kFeet[fi]), Eigen::Vector3d::Zero(), *d, J6);
      worst_J = std::max(worst_J, scaled_error(J6, J_mj));
      worst_Jdot = std::max(worst_Jdot, scaled_error(d->foot_bias_acceleration[fi], mj.bias_acceleration(body)));
    }
    worst_pose = std::max(worst_pose, scaled_error(d->camera.position, mj.xpos(mj.camera_body)));
    worst_pose = std::max(worst_pose, scaled_error(d->camera.rotation, mj.xmat(mj.camera_body)));
    // Every other link frame (the moving bodies keep their URDF names in MuJoCo).
    for (int b = 1; b < mj.m->nbody; ++b) {
      if (b == mj.camera_body) continue;  // MuJoCo-only link, checked above
      const int link = model.link_index(mj_id2name(mj.m, mjOBJ_BODY, b));
      ASSERT_GE(link, 0) << mj_id2name(mj.m, mjOBJ_BODY, b);
      const Pose pose = model.link_pose(link, *d);
      worst_pose = std::max(worst_pose, scaled_error(pose.position, mj.xpos(b)));
      worst_pose = std::max(worst_pose, scaled_error(pose.rotation, mj.xmat(b)));
    }
    // Centroidal momentum: MuJoCo's subtree linear velocity and angular momentum about the CoM.
    Vector6 h_G_mj;
    h_G_mj.head<3>() = mj.m->body_subtreemass[mj.base_body] * Eigen::Map<const Eigen::Vector3d>(mj.d->subtree_linvel + 3 * mj.base_body);
    h_G_mj.tail<3>() = Eigen::Map<const Eigen::Vector3d>(mj.d->subtree_angmom + 3 * mj.base_body);
    worst_h_G = std::max(worst_h_G, scaled_error(d->centroidal_matrix * v, h_G_mj));
    // Inverse dynamics with an acceleration, against mj_rne(flg_acc = 1).
    const VelocityVector vdot = sample.velocity(5.0);
    VelocityVector tau;
    model.inverse_dynamics(vdot, *d, tau);
    worst_tau = std::max(worst_tau, scaled_error(tau, mj.inverse_dynamics(vdot)));
    worst_tau = std::max(worst_tau, scaled_error(tau, (d->mass_matrix * vdot + d->bias).eval()));
  }
  EXPECT_LE(worst_M, kTol) << "mass matrix";
  EXPECT_LE(worst_h, kTol) << "bias forces";
  EXPECT_LE(worst_J, kTol) << "foot Jacobians";
  EXPECT_LE(worst_Jdot, kTol) << "foot J-dot v";
  EXPECT_LE(worst_com, kTol) << "centre of mass";
  EXPECT_LE(worst_pose, kTol) << "link, foot and camera poses";
  EXPECT_LE(worst_h_G, kTol) << "centroidal momentum A v";
  EXPECT_LE(worst_tau, kTol) << "inverse dynamics";
  std::printf("%s: worst scaled error M %.2e h %.2e J %.2e J-dot v %.2e com %.2e pose %.2e A v %.2e tau %.2e\n",
              robot.c_str(), worst_M, worst_h, worst_J, worst_Jdot, worst_com, worst_pose, worst_h_G, worst_tau);
}

// The drives' reflected inertia (ModelSpec::armature, the robot YAML's sim.armature, which the
// simulation gives MuJoCo's dof_armature): the WBC's mass matrix has it on the joint diagonal,
// as MuJoCo's, so the torques it computes move the simulated legs as it planned.
TEST_P(ModelVsMujoco, ArmatureOnTheJointDiagonalAsMujocos) {
  const std::string robot = GetParam();
  ModelSpec spec = spec_for(robot);
  spec.armature = 0.05;
  const RigidBodyModel model(spec);
  const RigidBodyModel bare(spec_for(robot));
  MujocoOracle mj(robot);
  for (int k = 0; k < kNumJoints; ++k) mj.m->dof_armature[mj.dof[static_cast<std::size_t>(6 + k)]] = 0.05;
  auto d = std::make_unique<ModelData>();
  auto d0 = std::make_unique<ModelData>();
  Sampler sample(7u);
  for (int trial = 0; trial < 20; ++trial) {
    const ConfigVector q = sample.configuration();
    const VelocityVector v = sample.velocity();
    model.compute_all(q, v, *d);
    bare.compute_all(q, v, *d0);
    mj.set_state(q, v);
    EXPECT_LE(scaled_error(d->mass_matrix, mj.mass_matrix()), 1e-9);
    const MassMatrix diff = d->mass_matrix - d0->mass_matrix;
    const double smallest = diff.bottomRightCorner(kNumJoints, kNumJoints).diagonal().minCoeff();
    EXPECT_NEAR(smallest, 0.05, 1e-12);
    EXPECT_NEAR(diff.cwiseAbs().sum(), 0.05 * kNumJoints, 1e-9) << "nothing but the joint diagonal";
  }
}

TEST_P(ModelVsMujoco, AgreesWithTheUnmodifiedUrdfAtMujocosImportPrecision) {
  const std::string robot = GetParam();
  const RigidBodyModel model(spec_for(robot));
  MujocoOracle mj(robot, /*as_is=*/true);
  auto d = std::make_unique<ModelData>();
  Sampler sample(31u);
  for (int trial = 0; trial < 100; ++trial) {
    const ConfigVector q = sample.configuration();
    const VelocityVector v = sample.velocity();
    model.compute_all(q, v, *d);
    mj.set_state(q, v);
    EXPECT_LE(scaled_error(d->mass_matrix, mj.mass_matrix()), 1e-6);
    EXPECT_LE(scaled_error(d->bias, mj.bias()), 1e-6);
  }
}

TEST_P(ModelVsMujoco, BiasAccelerationsMatchFiniteDifferences) {
  const std::string robot = GetParam();
  const RigidBodyModel model(spec_for(robot));
  auto d = std::make_unique<ModelData>();
  auto dp = std::make_unique<ModelData>();
  auto dm = std::make_unique<ModelData>();
  Sampler sample(robot == "go2" ? 21u : 22u);
  constexpr double h = 1e-5;
  double worst_foot = 0.0, worst_centroidal = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const ConfigVector q = sample.configuration();
    const VelocityVector v = sample.velocity();
    model.compute_all(q, v, *d);
    model.compute_all(RigidBodyModel::integrate(q, v, h), v, *dp);
    model.compute_all(RigidBodyModel::integrate(q, v, -h), v, *dm);
    for (int f = 0; f < kNumLegs; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      const Eigen::Vector3d fd = (dp->foot_jacobian[fi] * v - dm->foot_jacobian[fi] * v) / (2.0 * h);
      worst_foot = std::max(worst_foot, scaled_error(d->foot_bias_acceleration[fi], fd));
      // The foot position's second derivative is the same thing.
      const Eigen::Vector3d fd2 = (dp->foot_position[fi] - 2.0 * d->foot_position[fi] + dm->foot_position[fi]) / (h * h);
      EXPECT_LE(scaled_error(d->foot_bias_acceleration[fi], fd2), 1e-3);
    }
    const Vector6 fd = (dp->centroidal_matrix * v - dm->centroidal_matrix * v) / (2.0 * h);
    worst_centroidal = std::max(worst_centroidal, scaled_error(d->centroidal_bias, fd));
  }
  EXPECT_LE(worst_foot, 1e-6) << "foot J-dot v";
  EXPECT_LE(worst_centroidal, 1e-6) << "A-dot v";
  std::printf("%s: worst scaled error J-dot v %.2e A-dot v %.2e (central differences, h = %g)\n", robot.c_str(),
              worst_foot, worst_centroidal, h);
}

TEST_P(ModelVsMujoco, PhysicalStructure) {
  const std::string robot = GetParam();
  const RigidBodyModel model(spec_for(robot));
  MujocoOracle mj(robot);
  auto d = std::make_unique<ModelData>();
  Sampler sample(5u);
  const ConfigVector q = sample.configuration();
  model.compute_all(q, sample.velocity(), *d);
  // The URDF's total mass (config/robots/README.md) and MuJoCo's.
  EXPECT_NEAR(model.total_mass(), robot == "go2" ? 15.017 : 44.96, 1e-9);
  EXPECT_NEAR(model.total_mass(), mj.m->body_subtreemass[mj.base_body], 1e-12);
  // The world-linear block of M is m I; M is symmetric positive definite.
  EXPECT_LE((d->mass_matrix.topLeftCorner<3, 3>() - model.total_mass() * Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_LE((d->mass_matrix - d->mass_matrix.transpose()).norm(), 1e-12);
  EXPECT_EQ(Eigen::LLT<MassMatrix>(d->mass_matrix).info(), Eigen::Success);
  // The first rows of A are m times the CoM velocity Jacobian; A v at rest is zero, and at rest
  // the bias is pure gravity: -m g on the base's world force.
  model.compute_all(q, VelocityVector::Zero(), *d);
  EXPECT_LE(d->centroidal_bias.norm(), 1e-12);
  EXPECT_NEAR(d->bias(2), model.total_mass() * 9.81, 1e-9);
  for (int f = 0; f < kNumLegs; ++f) EXPECT_LE(d->foot_bias_acceleration[static_cast<std::size_t>(f)].norm(), 1e-12);
  // Foot f hangs from joints 3f..3f+2.
  for (int f = 0; f < kNumLegs; ++f) {
    EXPECT_EQ(model.foot_body(f), 3 * f + 3);
    EXPECT_EQ(model.parent(3 * f + 3), 3 * f + 2);
    EXPECT_EQ(model.parent(3 * f + 1), 0);
  }
  EXPECT_GT(model.joint_limits().effort[0], 0.0);
  EXPECT_LT(model.joint_limits().lower[1], model.joint_limits().upper[1]);
}

INSTANTIATE_TEST_SUITE_P(Robots, ModelVsMujoco, ::testing::Values("go2", "anymal_c"));

// The joint kinds the quadrupeds do not use: LF_KFE made prismatic, RF_HAA continuous.
TEST(RigidBodyModel, PrismaticAndContinuousJointsAgreeWithMujoco) {
  std::string urdf = read_file(urdf_path("go2"));
  for (const auto& [joint, type] : {std::pair<std::string, std::string>{"LF_KFE", "prismatic"}, {"RF_HAA", "continuous"}}) {
    const std::string from = "<joint name=\"" + joint + "\" type=\"revolute\">";
    const std::size_t at = urdf.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    urdf.replace(at, from.size(), "<joint name=\"" + joint + "\" type=\"" + type + "\">");
  }
  ModelSpec spec = spec_for("go2");
  spec.urdf = urdf;
  const RigidBodyModel model(spec);
  EXPECT_TRUE(std::isinf(model.joint_limits().upper[3]));
  MujocoOracle mj("go2_variant", urdf, false);
  auto d = std::make_unique<ModelData>();
  Sampler sample(41u);
  for (int trial = 0; trial < 100; ++trial) {
    const ConfigVector q = sample.configuration();
    const VelocityVector v = sample.velocity();
    model.compute_all(q, v, *d);
    mj.set_state(q, v);
    EXPECT_LE(scaled_error(d->mass_matrix, mj.mass_matrix()), 1e-9);
    EXPECT_LE(scaled_error(d->bias, mj.bias()), 1e-9);
    for (int f = 0; f < 2; ++f) {
      const int body = mj.foot_body[static_cast<std::size_t>(f)];
      EXPECT_LE(scaled_error(d->foot_position[static_cast<std::size_t>(f)], mj.xpos(body)), 1e-9);
      EXPECT_LE(scaled_error(d->foot_jacobian[static_cast<std::size_t>(f)], mj.jacobian(body, mj.d->xpos + 3 * body).topRows<3>()), 1e-9);
      EXPECT_LE(scaled_error(d->foot_bias_acceleration[static_cast<std::size_t>(f)], mj.bias_acceleration(body)), 1e-9);
    }
  }
}

TEST(RigidBodyModel, EvaluationDoesNotAllocate) {
  const RigidBodyModel model(spec_for("go2"));
  auto d = std::make_unique<ModelData>();
  Sampler sample(3u);
  const ConfigVector q = sample.configuration();
  const VelocityVector v = sample.velocity();
  const VelocityVector vdot = sample.velocity();
  const int link = model.link_index("RH_shank");
  ASSERT_GE(link, 0);
  VelocityVector tau;
  Jacobian6 J;
  testing::AllocationCounter count;
  model.compute_all(q, v, *d);
  model.inverse_dynamics(vdot, *d, tau);
  model.link_jacobian(link, Eigen::Vector3d(0.01, 0.0, -0.1), *d, J);
  const Pose pose = model.link_pose(link, *d);
  const ConfigVector next = RigidBodyModel::integrate(q, v, 0.001);
  EXPECT_EQ(count.count(), 0u);
  EXPECT_TRUE(tau.allFinite() && J.allFinite() && pose.position.allFinite() && next.allFinite());
}

TEST(RigidBodyModel, TakesUrdfText) {
  ModelSpec spec = spec_for("anymal_c");
  spec.urdf = read_file(urdf_path("anymal_c"));
  const RigidBodyModel model(spec);
  EXPECT_EQ(model.robot_name(), "anymal_c");
  EXPECT_EQ(model.joint_names()[4], "RF_HFE");
}

// The constructor's message names the URDF and the joint or link at fault.
void expect_error(const ModelSpec& spec, const std::string& needle) {
  try {
    const RigidBodyModel model(spec);
    ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RigidBodyModel, BadDescriptionsAreReportedClearly) {
  ModelSpec spec = spec_for("go2");
  spec.joints[3] = "RF_HAX";
  expect_error(spec, "joint 'RF_HAX' (joints[3]) not found");
  spec = spec_for("go2");
  std::swap(spec.joints[0], spec.joints[1]);
  expect_error(spec, "joint 'LF_HFE' is listed before 'LF_HAA'");
  spec = spec_for("go2");
  spec.joints[5] = "RF_HFE";
  expect_error(spec, "listed twice");
  spec = spec_for("go2");
  spec.joints[2] = "LF_FOOT_fixed";
  expect_error(spec, "joint 'LF_FOOT_fixed' is fixed; expected revolute");
  spec = spec_for("go2");
  spec.feet[2] = "LH_TOE";
  expect_error(spec, "foot link 'LH_TOE' not found");
  spec = spec_for("go2");
  spec.urdf = source_dir() + "/config/robots/no_such_robot.urdf";
  expect_error(spec, "no_such_robot.urdf: cannot read the URDF file");
  spec = spec_for("go2");
  spec.urdf = "<robot name=\"x\"><link name=\"a\"></robot>";
  expect_error(spec, "not a valid URDF");
  // The oracle's URDF has a floating joint from `world`: the model's base is implicit.
  spec = spec_for("go2");
  spec.urdf = mujoco_urdf(read_file(urdf_path("go2")));
  expect_error(spec, "joint 'floating_base' is floating");
  // A movable joint the list does not mention.
  spec = spec_for("go2");
  std::string text = read_file(urdf_path("go2"));
  text.replace(text.find("type=\"fixed\""), 12, "type=\"continuous\"");
  spec.urdf = text;
  expect_error(spec, "movable joint 'LF_FOOT_fixed' is not in the joint list");
}

}  // namespace
}  // namespace quadpips::control::model
