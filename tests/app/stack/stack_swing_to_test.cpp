// The planner's own walk through the wired stack (walking.reference: swing_to): the foothold
// planner's stances on the world's exact planar regions (region_source: world), each stance
// transition optimised by the swing TO (Ipopt), assembled into the MPC's reference and tracked
// by the MPC (50 Hz) and the WBC (1 kHz) in the MuJoCo simulation. Go2 on the ramped stepping
// stones world: up the 9 degree ramp onto the landing before the stones, no fall, no monitor
// trigger, every reference made of converged transitions only.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "stack/stack.hpp"

namespace quadpips::app {
namespace {

std::string src(const std::string& rel) {
  const char* s = std::getenv("QUADPIPS_SOURCE_DIR");
  return std::string(s ? s : ".") + "/" + rel;
}

cli::StackConfig stones(double duration) {
  cli::StackConfig c;
  c.robot_yaml = src("config/robots/go2.yaml");
  c.world_yaml = src("config/worlds/go2/ramped_stepping_stones.yaml");
  c.hal = "sim";
  c.mode = "deterministic";
  c.duration_s = duration;
  c.seed = 1;
  c.camera_rate_hz = -1;  // the regions are the world's: nothing to perceive
  c.region_source = "world";
  c.planning_yaml = src("config/planning.yaml");
  c.walking = true;
  c.gaits_yaml = src("config/gaits.yaml");
  c.walk_reference = "swing_to";
  c.swing_to_transitions = 5;
  c.plan_gait = "static_walk";
  return c;
}

TEST(StackSwingTo, Go2ClimbsTheRampOfTheRampedSteppingStonesOnTheSwingToReference) {
  Stack s(stones(25.0));
  s.run();
  const StackReport r = s.report();
  std::printf("%s", r.summary.c_str());
  msg::GroundTruth gt;
  ASSERT_TRUE(s.hal().ground_truth(gt));
  const auto& p = gt.world_T_base.translation;
  std::printf("base at (%.3f, %.3f, %.3f) after 25 s\n", p[0], p[1], p[2]);
  EXPECT_EQ(r.outcome, "running") << "no fall\n" << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  EXPECT_EQ(r.swing_to_failures, 0u) << r.summary;
  EXPECT_GE(r.references, 8u) << r.summary;
  // The ramp rises 0.15 m from x = 0.6 m to 1.53 m; the landing (top 0.15 m) spans 1.53-1.89 m.
  EXPECT_GT(p[0], 1.45) << "up the ramp\n" << r.summary;
  EXPECT_GT(p[2], 0.15 + 0.28) << "standing on the landing's height\n" << r.summary;
}

}  // namespace
}  // namespace quadpips::app
