// config/planning.yaml against the robot descriptions it plans for: the robot's own nominal
// stance (the stand-up stance of the paper) must be a stable stance of the planner, and from it
// every foot must reach a step forward and back by half the swing distance and up and down by 15 %
// of the torso height (stairs, platforms, the ramps' landings). A planner whose reach volume misses the
// robot's own ground never plans a step down (ANYmal C's superquadric once sat 0.18 m too high).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "common/robot/robot_description.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::planning {
namespace {

std::string source(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

class PlanningConfigFitsTheRobot : public ::testing::TestWithParam<std::string> {};

TEST_P(PlanningConfigFitsTheRobot, NominalStanceIsStableAndEveryFootReachesAStep) {
  const std::string name = GetParam();
  const robot::RobotDescription r = robot::load_robot(source("config/robots/" + name + ".yaml"));
  const FootholdSearchParams p = FootholdSearchParams::load(source("config/planning.yaml"), name);
  const auto feet = r.foot_positions(r.nominal_joints);  // base frame, foot centres
  // The stance on flat ground (foot contact points), measured as the planner does.
  const double w_front = feet[0].y() - feet[1].y(), w_hind = feet[2].y() - feet[3].y();
  const double l_left = feet[0].x() - feet[2].x(), l_right = feet[1].x() - feet[3].x();
  for (const double w : {w_front, w_hind}) {
    EXPECT_LT(std::abs(w - p.stance.width) / p.stance.width, 0.5 * p.stance.max_width_error) << name << " width " << w;
  }
  for (const double l : {l_left, l_right}) {
    EXPECT_LT(std::abs(l - p.stance.length) / p.stance.length, 0.5 * p.stance.max_length_error) << name << " length " << l;
  }
  // The nominal torso of that stance: the mean contact point lifted by the nominal torso height.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& f : feet) mean += 0.25 * (f - Eigen::Vector3d(0, 0, r.foot_radius));
  const Eigen::Vector3d torso = mean + Eigen::Vector3d(0, 0, p.nominal_torso_height);
  EXPECT_NEAR(p.nominal_torso_height, r.nominal_base_height, 0.05) << name << ": the torso the planner assumes";
  const double rise = 0.15 * p.nominal_torso_height;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const Eigen::Vector3d contact = feet[leg] - Eigen::Vector3d(0, 0, r.foot_radius);
    for (const Eigen::Vector3d& step : {Eigen::Vector3d(0.5 * p.max_swing_distance, 0, 0), Eigen::Vector3d(-0.5 * p.max_swing_distance, 0, 0),
                                       Eigen::Vector3d(0, 0, rise), Eigen::Vector3d(0, 0, -rise), Eigen::Vector3d(0, 0, 0)}) {
      const Eigen::Vector3d q = contact + step - torso;
      EXPECT_TRUE(p.reach.contains(leg, {q.x(), q.y(), q.z()}))
          << name << " leg " << leg << " cannot reach its nominal foothold moved by " << step.transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, PlanningConfigFitsTheRobot, ::testing::Values("go2", "anymal_c"));

}  // namespace
}  // namespace quadpips::planning
