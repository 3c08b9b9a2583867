// Robot descriptions (config/robots): loading, limits and masses against ROBOTS.md, the nominal
// stance through our FK, MuJoCo as the oracle for the URDF (it loads it; its kinematics and mass
// agree with ours), and the config errors a bad YAML must give.
#include "common/robot/robot_description.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::robot {
namespace {

namespace fs = std::filesystem;

std::string robots_dir() { return ::quadpips::testing::source_path("config/robots"); }

std::string yaml_of(const std::string& robot) { return robots_dir() + "/" + robot + ".yaml"; }

const std::array<std::string, kNumJoints> kJointOrder = {
    "LF_HAA", "LF_HFE", "LF_KFE", "RF_HAA", "RF_HFE", "RF_KFE",
    "LH_HAA", "LH_HFE", "LH_KFE", "RH_HAA", "RH_HFE", "RH_KFE"};

std::size_t jidx(const std::string& name) {
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    if (kJointOrder[i] == name) return i;
  }
  ADD_FAILURE() << "no joint " << name;
  return 0;
}

void expect_limits(const RobotDescription& r, const std::string& joint, double lo, double hi, double dq,
                   double tau) {
  const JointLimits& l = r.limits[jidx(joint)];
  EXPECT_NEAR(l.q_min, lo, 1e-9) << r.name << " " << joint;
  EXPECT_NEAR(l.q_max, hi, 1e-9) << r.name << " " << joint;
  EXPECT_NEAR(l.dq_max, dq, 1e-9) << r.name << " " << joint;
  EXPECT_NEAR(l.tau_max, tau, 1e-9) << r.name << " " << joint;
}

TEST(RobotDescription, BothRobotsLoadWithJointsAndFeetInOrder) {
  for (const std::string robot : {"go2", "anymal_c"}) {
    const RobotDescription r = load_robot(yaml_of(robot));
    EXPECT_EQ(r.name, robot);
    EXPECT_EQ(r.base_link, "base");
    EXPECT_EQ(r.joint_names, kJointOrder);
    EXPECT_EQ(r.foot_links, (std::array<std::string, 4>{"LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"}));
    EXPECT_TRUE(fs::exists(r.urdf_path)) << r.urdf_path;
    EXPECT_NE(r.urdf_xml.find("<robot"), std::string::npos);
    EXPECT_EQ(r.camera.parent, "base");
    EXPECT_EQ(r.camera.width, 640);
    EXPECT_EQ(r.camera.height, 480);
    // Each foot's chain holds exactly its own leg's three joints, in order.
    for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
      std::vector<int> j;
      for (std::size_t s = 0; s < r.legs[leg].count; ++s) {
        if (r.legs[leg].segments[s].joint >= 0) j.push_back(r.legs[leg].segments[s].joint);
      }
      const int f = static_cast<int>(leg * kJointsPerLeg);
      EXPECT_EQ(j, (std::vector<int>{f, f + 1, f + 2})) << robot << " leg " << leg;
    }
  }
}

TEST(RobotDescription, Go2LimitsAndMassMatchRobotsMd) {
  const RobotDescription r = load_robot(yaml_of("go2"));
  expect_limits(r, "LF_HAA", -1.0472, 1.0472, 30.1, 23.7);
  expect_limits(r, "RH_HAA", -1.0472, 1.0472, 30.1, 23.7);
  expect_limits(r, "RF_HFE", -1.5708, 3.4907, 30.1, 23.7);  // front thigh
  expect_limits(r, "LH_HFE", -0.5236, 4.5379, 30.1, 23.7);  // hind thigh
  expect_limits(r, "LF_KFE", -2.7227, -0.83776, 15.7, 35.55);
  expect_limits(r, "RH_KFE", -2.7227, -0.83776, 15.7, 35.55);
  // 6.921 + 4 x (0.678 + 1.152 + 0.154 + 0.04) = 15.017 kg.
  EXPECT_NEAR(r.total_mass, 15.017, 1e-6);
  EXPECT_DOUBLE_EQ(r.foot_radius, 0.022);
  EXPECT_DOUBLE_EQ(r.joint_damping, 2.0);
  EXPECT_DOUBLE_EQ(r.armature, 0.01);
  EXPECT_DOUBLE_EQ(r.joint_friction, 0.2);
}

TEST(RobotDescription, AnymalCLimitsAndMassMatchRobotsMd) {
  const RobotDescription r = load_robot(yaml_of("anymal_c"));
  // HAA limits depend on the side.
  expect_limits(r, "LF_HAA", -0.72, 0.49, 7.5, 80.0);
  expect_limits(r, "LH_HAA", -0.72, 0.49, 7.5, 80.0);
  expect_limits(r, "RF_HAA", -0.49, 0.72, 7.5, 80.0);
  expect_limits(r, "RH_HAA", -0.49, 0.72, 7.5, 80.0);
  for (std::size_t i = 0; i < kNumJoints; ++i) {
    EXPECT_DOUBLE_EQ(r.limits[i].tau_max, 80.0) << kJointOrder[i];
    EXPECT_DOUBLE_EQ(r.limits[i].dq_max, 7.5) << kJointOrder[i];
  }
  // Front and hind HFE/KFE ranges mirror each other.
  EXPECT_DOUBLE_EQ(r.limits[jidx("LF_HFE")].q_min, -r.limits[jidx("LH_HFE")].q_max);
  EXPECT_DOUBLE_EQ(r.limits[jidx("RF_KFE")].q_min, -r.limits[jidx("RH_KFE")].q_max);
  // 19.2 lumped base + 4 x (2.781 + 3.071 + 0.588) = 44.96 kg ("about 45 kg").
  EXPECT_NEAR(r.total_mass, 44.96, 1e-6);
  EXPECT_DOUBLE_EQ(r.foot_radius, 0.03);
  EXPECT_DOUBLE_EQ(r.joint_damping, 1.0);
  EXPECT_DOUBLE_EQ(r.joint_friction, 0.1);
}

TEST(RobotDescription, NominalStancePutsFeetUnderTheBase) {
  for (const std::string robot : {"go2", "anymal_c"}) {
    const RobotDescription r = load_robot(yaml_of(robot));
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      EXPECT_GE(r.nominal_joints[i], r.limits[i].q_min) << robot << " " << kJointOrder[i];
      EXPECT_LE(r.nominal_joints[i], r.limits[i].q_max) << robot << " " << kJointOrder[i];
    }
    const auto p = r.foot_positions(r.nominal_joints);
    for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
      EXPECT_NEAR(p[leg].z(), -(r.nominal_base_height - r.foot_radius), 0.015) << robot << " leg " << leg;
      EXPECT_EQ(p[leg].x() > 0.0, leg < 2) << robot << " leg " << leg << " front feet x > 0";
      EXPECT_EQ(p[leg].y() > 0.0, leg % 2 == 0) << robot << " leg " << leg << " left feet y > 0";
    }
    // Left/right and front/hind mirror images (1 mm).
    EXPECT_NEAR(p[0].x(), p[1].x(), 1e-3);
    EXPECT_NEAR(p[0].y(), -p[1].y(), 1e-3);
    EXPECT_NEAR(p[0].z(), p[1].z(), 1e-3);
    EXPECT_NEAR(p[0].x(), -p[2].x(), 1e-3);
    EXPECT_NEAR(p[0].y(), p[2].y(), 1e-3);
    EXPECT_NEAR(p[0].z(), p[2].z(), 1e-3);
    EXPECT_NEAR(p[3].x(), -p[0].x(), 1e-3);
    EXPECT_NEAR(p[3].y(), -p[0].y(), 1e-3);
    EXPECT_NEAR(p[3].z(), p[0].z(), 1e-3);
  }
}

TEST(RobotDescription, Go2StandingFootPositionsByHand) {
  // (0, 0.9, -1.8): thigh and calf of 0.213 m at +-0.9 rad from vertical, so the foot is straight
  // under the thigh joint, 2 x 0.213 cos(0.9) below it.
  const RobotDescription r = load_robot(yaml_of("go2"));
  const auto p = r.foot_positions(r.nominal_joints);
  EXPECT_NEAR(p[0].x(), 0.1934, 1e-9);
  EXPECT_NEAR(p[0].y(), 0.0465 + 0.0955, 1e-9);
  EXPECT_NEAR(p[0].z(), -2.0 * 0.213 * std::cos(0.9), 1e-9);
  // Positive thigh angle swings the foot backward and (from straight) up; positive hip abduction
  // on the left leg moves the foot outward (+y).
  std::array<double, kNumJoints> q{};
  q[1] = 0.3;
  EXPECT_LT(r.foot_positions(q)[0].x(), 0.1934 - 0.1);
  q = {};
  q[0] = 0.3;
  EXPECT_GT(r.foot_positions(q)[0].y(), 0.0465 + 0.0955 + 0.1);
}

TEST(RobotDescription, FootPositionsDoNotAllocate) {
  const RobotDescription r = load_robot(yaml_of("go2"));
  std::array<Eigen::Vector3d, kNumLegs> p;
  quadpips::testing::AllocationCounter c;
  p = r.foot_positions(r.nominal_joints);
  EXPECT_EQ(c.count(), 0u);
  EXPECT_LT(p[0].z(), 0.0);
}

TEST(RobotDescription, CameraOpticalFrame) {
  const RobotDescription r = load_robot(yaml_of("go2"));
  EXPECT_NEAR(r.camera.pitch, 0.785, 1e-12);  // 45 deg down, as in the paper
  const Eigen::Isometry3d t = r.camera.base_T_camera();
  const Eigen::Matrix3d R = t.linear();
  const double p = r.camera.pitch;
  // Optical z forward and pitched down, x to the right, y down-ish.
  EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d(std::cos(p), 0.0, -std::sin(p)), 1e-12));
  EXPECT_TRUE(R.col(0).isApprox(Eigen::Vector3d(0.0, -1.0, 0.0), 1e-12));
  EXPECT_LT(R.col(1).z(), -0.5);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(t.translation().isApprox(r.camera.position));
  EXPECT_GT(r.camera.position.x(), 0.19);  // ahead of the trunk box
  // A pixel below the image centre looks further down than the centre ray.
  const Eigen::Vector3d below = R * Eigen::Vector3d(0.0, 100.0 / r.camera.fy, 1.0).normalized();
  EXPECT_LT(below.z(), R.col(2).z());
  EXPECT_LT(load_robot(yaml_of("anymal_c")).camera.pitch, p);
}

// --- MuJoCo as the oracle for the URDF ---

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

TEST(RobotDescription, MujocoLoadsTheUrdfAndAgrees) {
  for (const std::string robot : {"go2", "anymal_c"}) {
    const RobotDescription r = load_robot(yaml_of(robot));
    char err[1024] = "";
    std::unique_ptr<mjModel, MjModelDeleter> m(mj_loadXML(r.urdf_path.c_str(), nullptr, err, sizeof err));
    ASSERT_TRUE(m) << robot << ": " << err;
    EXPECT_STREQ(err, "") << robot << " (warning)";
    // No world link: MuJoCo fixes the base to the world. world + base + 4 x (hip, thigh, shank, foot).
    EXPECT_EQ(m->nbody, 18) << robot;
    EXPECT_EQ(m->njnt, 12) << robot;
    EXPECT_EQ(m->nq, 12) << robot;
    EXPECT_NEAR(mj_getTotalmass(m.get()), r.total_mass, 1e-9) << robot;
    for (std::size_t i = 0; i < kNumJoints; ++i) {
      const int id = mj_name2id(m.get(), mjOBJ_JOINT, r.joint_names[i].c_str());
      ASSERT_GE(id, 0) << robot << " " << r.joint_names[i];
      const auto k = static_cast<std::size_t>(id);
      EXPECT_EQ(m->jnt_type[k], mjJNT_HINGE);
      EXPECT_EQ(m->jnt_qposadr[k], id);  // MuJoCo keeps the URDF order, which is ours
      EXPECT_NEAR(m->jnt_range[2 * k], r.limits[i].q_min, 1e-9);
      EXPECT_NEAR(m->jnt_range[2 * k + 1], r.limits[i].q_max, 1e-9);
    }
    // Foot spheres of the stated radius (and only spheres and primitives).
    for (const auto& foot : r.foot_links) {
      const int b = mj_name2id(m.get(), mjOBJ_BODY, foot.c_str());
      ASSERT_GE(b, 0) << foot;
      const auto bb = static_cast<std::size_t>(b);
      ASSERT_EQ(m->body_geomnum[bb], 1);
      const auto g = static_cast<std::size_t>(m->body_geomadr[bb]);
      EXPECT_EQ(m->geom_type[g], mjGEOM_SPHERE);
      EXPECT_NEAR(m->geom_size[3 * g], r.foot_radius, 1e-12);
    }
    for (int g = 0; g < m->ngeom; ++g) EXPECT_NE(m->geom_type[static_cast<std::size_t>(g)], mjGEOM_MESH);

    std::unique_ptr<mjData, MjDataDeleter> d(mj_makeData(m.get()));
    // No self-collision at the nominal stance (there is no floor in this model, so any contact
    // is between two of the robot's own geoms).
    for (std::size_t i = 0; i < kNumJoints; ++i) d->qpos[i] = r.nominal_joints[i];
    mj_forward(m.get(), d.get());
    EXPECT_EQ(d->ncon, 0) << robot << ": self-contact at the nominal stance";

    // Our FK against MuJoCo's at the nominal stance and at random joint angles within the limits.
    const int base = mj_name2id(m.get(), mjOBJ_BODY, "base");
    ASSERT_GE(base, 0);
    std::mt19937 rng(7);
    for (int trial = 0; trial < 20; ++trial) {
      std::array<double, kNumJoints> q = r.nominal_joints;
      if (trial > 0) {
        for (std::size_t i = 0; i < kNumJoints; ++i) {
          q[i] = std::uniform_real_distribution<double>(r.limits[i].q_min, r.limits[i].q_max)(rng);
        }
      }
      for (std::size_t i = 0; i < kNumJoints; ++i) d->qpos[i] = q[i];
      mj_kinematics(m.get(), d.get());
      const auto ours = r.foot_positions(q);
      for (std::size_t leg = 0; leg < kNumLegs; ++leg) {
        const auto b = static_cast<std::size_t>(mj_name2id(m.get(), mjOBJ_BODY, r.foot_links[leg].c_str()));
        const auto bb = static_cast<std::size_t>(base);
        const Eigen::Vector3d theirs(d->xpos[3 * b] - d->xpos[3 * bb], d->xpos[3 * b + 1] - d->xpos[3 * bb + 1],
                                     d->xpos[3 * b + 2] - d->xpos[3 * bb + 2]);
        EXPECT_LT((ours[leg] - theirs).norm(), 1e-9) << robot << " trial " << trial << " leg " << leg;
      }
    }
  }
}

// --- config errors ---

class RobotConfigErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("quadpips_robot_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::ifstream in(yaml_of("go2"));
    std::ostringstream s;
    s << in.rdbuf();
    good_ = s.str();
    // Point the copy at the real URDF by absolute path.
    replace(good_, "urdf: go2.urdf", "urdf: " + robots_dir() + "/go2.urdf");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  static void replace(std::string& text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << "test setup: '" << from << "' not in go2.yaml";
    text.replace(at, from.size(), to);
  }
  // Writes the edited YAML and returns the ConfigError message of loading it ("" if none).
  std::string error_of(const std::string& from, const std::string& to) {
    std::string text = good_;
    replace(text, from, to);
    path_ = (dir_ / "bad.yaml").string();
    std::ofstream(path_) << text;
    try {
      load_robot(path_);
    } catch (const config::ConfigError& e) {
      return e.what();
    }
    return "";
  }
  void expect_error(const std::string& from, const std::string& to, const std::string& key,
                    const std::string& what) {
    const std::string msg = error_of(from, to);
    ASSERT_FALSE(msg.empty()) << "no ConfigError for '" << to << "'";
    EXPECT_EQ(msg.rfind(path_ + ":", 0), 0u) << msg;  // starts with the file name
    EXPECT_NE(msg.find("key '" + key + "'"), std::string::npos) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << msg;
  }
  fs::path dir_;
  std::string good_, path_;
};

TEST_F(RobotConfigErrors, TheUneditedCopyLoads) {
  EXPECT_EQ(error_of("name: go2", "name: go2"), "");
}

TEST_F(RobotConfigErrors, UnknownKey) {
  expect_error("name: go2\n", "name: go2\ncolour: red\n", "colour", "unknown key");
  expect_error("  pitch: 0.785", "  roll: 0.0\n  pitch: 0.785", "camera.roll", "unknown key");
  expect_error("  armature: 0.01", "  armature: 0.01\n  gravity: 9.81", "sim.gravity", "unknown key");
}

TEST_F(RobotConfigErrors, MissingKey) {
  expect_error("foot_radius: 0.022", "", "foot_radius", "missing");
  expect_error("  fx: 382.6\n", "", "camera.fx", "missing");
}

TEST_F(RobotConfigErrors, WrongType) {
  expect_error("foot_radius: 0.022", "foot_radius: [0.022]", "foot_radius", "expected a number");
  expect_error("  width: 640", "  width: wide", "camera.width", "expected an integer");
  expect_error("  kp: [60.0, 60.0, 60.0]", "  kp: 60.0", "gains.kp", "expected a sequence");
}

TEST_F(RobotConfigErrors, OutOfRange) {
  expect_error("  pitch: 0.785", "  pitch: 3.0", "camera.pitch", "expected a number in");
  expect_error("  foot_friction: 0.8", "  foot_friction: -0.8", "sim.foot_friction", "expected a number in");
  expect_error("  foot_friction: 0.8", "  foot_friction: 0.8\n  contact_impratio: 0.5", "sim.contact_impratio",
               "expected a number in");
  expect_error("  max_range: 10.0", "  max_range: 0.05", "camera.max_range", "expected a number in");
  // Within the number range but outside the URDF joint limits.
  expect_error("joints: [0.0, 0.9, -1.8,", "joints: [0.0, 0.9, -0.5,", "nominal.joints[2]", "outside its limits");
}

TEST_F(RobotConfigErrors, JointNotInUrdf) {
  expect_error("joints: [LF_HAA,", "joints: [LF_HAX,", "joints", "joint 'LF_HAX' not found in ");
  // Fixed joints are not actuated joints.
  expect_error("joints: [LF_HAA,", "joints: [LF_FOOT_fixed,", "joints", "expected revolute");
  expect_error("RH_HFE, RH_KFE]", "RH_HFE, RH_HFE]", "joints[11]", "listed twice");
}

TEST_F(RobotConfigErrors, FeetMustHangBelowTheirOwnKnee) {
  expect_error("feet: [LF_FOOT, RF_FOOT,", "feet: [RF_FOOT, LF_FOOT,", "feet", "below its own leg's knee");
  expect_error("feet: [LF_FOOT,", "feet: [LF_thigh,", "feet", "below its own leg's knee");
  expect_error("feet: [LF_FOOT,", "feet: [LF_TOE,", "feet", "link 'LF_TOE' not found in ");
  // Legs swapped consistently in both lists: the chains are fine, the positions are not LF, RF, ...
  std::string text = good_;
  replace(text, "joints: [LF_HAA, LF_HFE, LF_KFE, RF_HAA, RF_HFE, RF_KFE,",
          "joints: [RF_HAA, RF_HFE, RF_KFE, LF_HAA, LF_HFE, LF_KFE,");
  replace(text, "feet: [LF_FOOT, RF_FOOT,", "feet: [RF_FOOT, LF_FOOT,");
  good_ = text;
  expect_error("name: go2", "name: go2", "feet", "must be the front left foot");
}

TEST_F(RobotConfigErrors, InconsistentWithTheUrdf) {
  expect_error("base_height: 0.287", "base_height: 0.35", "nominal.base_height", "disagrees with");
  expect_error("foot_radius: 0.022", "foot_radius: 0.02", "foot_radius", "collision sphere");
  expect_error("base_link: base", "base_link: LF_hip", "base_link", "not the root link");
  expect_error("  parent: base", "  parent: LF_hip", "camera.parent", "expected the base link");
  expect_error("go2.urdf", "go3.urdf", "urdf", "cannot read URDF file");
}

}  // namespace
}  // namespace quadpips::robot
