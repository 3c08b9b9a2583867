// The stack as `quadpips run` wires it, on the MuJoCo simulation: standing, faults injected at the
// HAL boundary (the monitor must catch each and the robot must stay up), and determinism of the
// whole loop, deterministic mode against itself and against the multi-threaded real-time mode.
#include "stack/stack.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "common/robot/robot_description.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::app {
namespace {

std::string src(const std::string& rel) { return ::quadpips::testing::source_path(rel); }

cli::StackConfig config(const std::string& robot, double duration) {
  cli::StackConfig c;
  c.robot_yaml = src("config/robots/" + robot + ".yaml");
  c.world_yaml = src("config/worlds/" + robot + "/flat.yaml");
  c.hal = "sim";
  c.mode = "deterministic";
  c.duration_s = duration;
  c.seed = 3;
  return c;
}

double base_height(Stack& s) {
  msg::GroundTruth gt;
  EXPECT_TRUE(s.hal().ground_truth(gt));
  return gt.world_T_base.translation[2];
}

class StackOnRobot : public ::testing::TestWithParam<const char*> {};

TEST_P(StackOnRobot, StandsUnderTheWholeBodyControllerWithoutMonitorTriggers) {
  const auto robot = robot::load_robot(src(std::string("config/robots/") + GetParam() + ".yaml"));
  Stack s(config(GetParam(), 3.0));
  s.run();
  const StackReport r = s.report();
  EXPECT_EQ(r.outcome, "running") << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  EXPECT_NEAR(base_height(s), robot.nominal_base_height, 0.01) << "the WBC holds the nominal height";
}

struct FaultCase {
  hal::Fault::Kind kind;
  double duration;
  const char* cause;
};

TEST_P(StackOnRobot, InjectedFaultsTriggerTheMonitorAndTheRobotStaysUp) {
  const auto robot = robot::load_robot(src(std::string("config/robots/") + GetParam() + ".yaml"));
  for (const FaultCase fc : {FaultCase{hal::Fault::Kind::kNanJoint, 0.5, "not_a_number"},
                             FaultCase{hal::Fault::Kind::kFrozenImu, 1.0, "frozen_imu"},
                             FaultCase{hal::Fault::Kind::kDropSnapshots, 0.05, "stale_snapshot"}}) {
    cli::StackConfig c = config(GetParam(), 4.0);
    c.faults.push_back(hal::Fault{fc.kind, from_seconds(1.0), from_seconds(fc.duration), 4});
    Stack s(c);
    s.run();
    const StackReport r = s.report();
    EXPECT_GE(r.monitor_triggers, 1u) << fc.cause << "\n" << r.summary;
    EXPECT_NE(r.summary.find(fc.cause), std::string::npos) << r.summary;
    EXPECT_EQ(r.monitor_action, "hold_stance") << "the hold settles the robot: no need to damp\n" << r.summary;
    EXPECT_GT(r.commands_overridden, 2000u);
    EXPECT_EQ(r.outcome, "running") << "the robot must not fall\n" << r.summary;
    EXPECT_GT(base_height(s), 0.85 * robot.nominal_base_height) << fc.cause;
    if (fc.kind == hal::Fault::Kind::kDropSnapshots) {  // counted where they happen (before: "stale reads 0")
      const auto at = r.summary.find("stale reads ");
      ASSERT_NE(at, std::string::npos) << r.summary;
      EXPECT_GE(std::stoul(r.summary.substr(at + 12)), 50u) << r.summary;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, StackOnRobot, ::testing::Values("go2", "anymal_c"));

TEST(StackPerception, EgocanRegionsAndPlannersRunInTheLoop) {
  cli::StackConfig c = config("go2", 1.5);
  c.perception_yaml = src("config/perception.yaml");
  c.regions_yaml = src("config/regions.yaml");
  c.planning_yaml = src("config/planning.yaml");
  Stack s(c);
  s.run();
  const StackReport r = s.report();
  EXPECT_GT(r.regions, 20u) << "the floor in front of the robot becomes planar regions\n" << r.summary;
  EXPECT_GT(r.foothold_plans, 10u) << r.summary;
  EXPECT_GE(r.last_plan_stances, 2u) << "a plan toward the world's goal\n" << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  // The steppability row (5 Hz) labels frames and the egocan places them (about 7 in 1.5 s).
  EXPECT_GE(r.labelled_frames, 5u) << r.summary;
  EXPECT_NE(r.summary.find("labels applied"), std::string::npos) << r.summary;
}

void walk(cli::StackConfig& c, bool on_regions) {
  c.walking = true;
  c.gaits_yaml = src("config/gaits.yaml");
  c.gait = "trot";
  c.walk_speed = 0.5;
  c.walk_on_regions = on_regions;
}

// The mission of the flat world: its goal 3 m ahead. The MPC (50 Hz) walks the robot there
// under the WBC (1 kHz), one SQP iteration per update; the trial judge decides.
TEST_P(StackOnRobot, WalksToTheGoalOfTheFlatWorld) {
  cli::StackConfig c = config(GetParam(), 0.0);  // until the trial is decided
  walk(c, false);
  Stack s(c);
  s.run();
  const StackReport r = s.report();
  EXPECT_EQ(r.outcome, "success") << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  EXPECT_GT(r.mpc_updates, 100u) << r.summary;
  std::printf("%s", r.summary.c_str());
}

// A transient fault mid-trot (issue 17): the monitor holds the stance, the legs in swing going
// down to their nominal joints (frozen in the air, the Go2 fell in both cases), and once the
// cause has been clear for resume_after (config/control.yaml) the walk resumes and reaches the
// goal. ANYmal C still tips over in this hold (docs/benchmark.md): not asserted for it.
TEST(StackFaults, TransientFaultWhileWalkingHoldsThenResumesToTheGoal) {
  for (const FaultCase fc : {FaultCase{hal::Fault::Kind::kNanJoint, 0.05, "not_a_number"},
                             FaultCase{hal::Fault::Kind::kDropSnapshots, 0.2, "stale_snapshot"}}) {
    cli::StackConfig c = config("go2", 0.0);
    c.control_yaml = src("config/control.yaml");
    walk(c, false);
    c.faults.push_back(hal::Fault{fc.kind, from_seconds(2.5), from_seconds(fc.duration), 4});
    Stack s(c);
    s.run();
    const StackReport r = s.report();
    EXPECT_EQ(r.outcome, "success") << fc.cause << "\n" << r.summary;
    EXPECT_GE(r.monitor_triggers, 1u) << fc.cause << "\n" << r.summary;
    EXPECT_EQ(r.monitor_resumes, 1u) << fc.cause << "\n" << r.summary;
    EXPECT_NE(r.summary.find(std::string(fc.cause) + " -> resumed"), std::string::npos) << r.summary;
    EXPECT_EQ(r.monitor_action, "none") << r.summary;
  }
}

// A depth stream gone bad while walking on perceived regions (issue 17: corrupt_depth was never
// detected, the regions went from 211 to 0 and the Go2 fell): the camera task drops the bad
// frames, the monitor stands the robot, and it walks on to the goal once the frames are back.
TEST(StackFaults, CorruptDepthWhileWalkingStandsThenResumesToTheGoal) {
  cli::StackConfig c = config("go2", 0.0);
  c.perception_yaml = src("config/perception.yaml");
  c.regions_yaml = src("config/regions.yaml");
  c.planning_yaml = src("config/planning.yaml");
  c.control_yaml = src("config/control.yaml");
  walk(c, true);
  c.faults.push_back(hal::Fault{hal::Fault::Kind::kCorruptDepth, from_seconds(2.0), from_seconds(1.0), 0});
  Stack s(c);
  s.run();
  const StackReport r = s.report();
  EXPECT_EQ(r.outcome, "success") << r.summary;
  EXPECT_NE(r.summary.find("bad_frame -> stand"), std::string::npos) << r.summary;
  EXPECT_NE(r.summary.find("bad_frame -> resumed"), std::string::npos) << r.summary;
  EXPECT_NE(r.summary.find("out of range"), std::string::npos) << "the dropped frames, with their reason\n" << r.summary;
  EXPECT_EQ(r.monitor_resumes, 1u) << r.summary;
}

// The main job's configuration: perception in the loop and the MPC's footholds snapped to the
// perceived planar regions.
TEST(StackWalking, WalksToTheGoalWithFootholdsOnPerceivedRegions) {
  cli::StackConfig c = config("go2", 0.0);
  c.perception_yaml = src("config/perception.yaml");
  c.regions_yaml = src("config/regions.yaml");
  c.planning_yaml = src("config/planning.yaml");
  walk(c, true);
  Stack s(c);
  s.run();
  const StackReport r = s.report();
  EXPECT_EQ(r.outcome, "success") << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  EXPECT_GT(r.regions, 20u) << r.summary;
  std::printf("%s", r.summary.c_str());
}

TEST(StackDeterminism, SameInputsGiveBitIdenticalTrials) {
  cli::StackConfig c = config("go2", 1.5);
  walk(c, false);  // the MPC in the loop too
  Stack a(c), b(c);
  a.run();
  b.run();
  EXPECT_EQ(a.report().trial_json, b.report().trial_json);
  msg::GroundTruth ga, gb;
  a.hal().ground_truth(ga);
  b.hal().ground_truth(gb);
  EXPECT_EQ(ga.world_T_base.translation, gb.world_T_base.translation);
}

TEST(StackDeterminism, RealTimeModeMatchesDeterministicMode) {
  // The same loop on one SCHED_FIFO thread per rate group, released by the wall clock: logical
  // execution time and same-tick chaining make it bit-identical, unless a release was missed
  // (counted as a slip; such a run is repeated, bounded).
  // Short runs, many tries: on a virtual machine a thread now and then wakes over a millisecond
  // late, which the executive counts as a slip (and skips that release).
  cli::StackConfig c = config("go2", 0.4);
  c.camera_rate_hz = -1;  // the simulated camera renders inside the 1 kHz tick: no camera here
  Stack det(c);
  det.run();
  msg::GroundTruth want;
  det.hal().ground_truth(want);
  int clean = 0;
  for (int attempt = 0; attempt < 15 && clean == 0; ++attempt) {
    c.mode = "real_time";
    Stack rt(c);
    rt.run();
    if (rt.report().slips != 0) continue;
    ++clean;
    msg::GroundTruth got;
    rt.hal().ground_truth(got);
    EXPECT_EQ(got.world_T_base.translation, want.world_T_base.translation);
    EXPECT_EQ(rt.report().trial_json, det.report().trial_json);
  }
  EXPECT_EQ(clean, 1) << "the machine was too loaded to keep the 1 kHz schedule";
}

}  // namespace
}  // namespace quadpips::app
