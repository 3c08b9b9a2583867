// The planner's own walk through the wired stack (method quadpips): the foothold planner's stances
// on the perceived planar regions (egocan -> superpixels -> regions, the steppability network),
// each stance transition optimised by the swing TO (Ipopt), assembled into the MPC's reference
// and tracked by the MPC (50 Hz) and the WBC (1 kHz) in the MuJoCo simulation:
// config/stack_stepping_stones.yaml, the Go2 on the ramped stepping stones world (up the 9 degree
// ramp, over 21 stones of 6.7 cm radius 0.15 m above the pit, onto the goal platform) with the
// robot's one planner file. Asserted: the trial's success within its time limit, no monitor
// trigger, every reference made of converged transitions only.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "cli/stack_config.hpp"
#include "common/testing/subprocess.hpp"
#include "stack/stack.hpp"

namespace quadpips::app {
namespace {

using quadpips::testing::source_path;

TEST(StackSwingTo, Go2CrossesTheRampedSteppingStonesOnTheSwingToReference) {
  cli::StackConfig c = cli::load_stack_config(source_path("config/stack_stepping_stones.yaml"));
  c.report_dir.clear();
  Stack s(c);
  s.run();
  const StackReport r = s.report();
  std::printf("%s", r.summary.c_str());
  EXPECT_EQ(r.outcome, "success") << r.summary;
  EXPECT_EQ(r.monitor_triggers, 0u) << r.summary;
  EXPECT_EQ(r.swing_to_failures, 0u) << r.summary;
  EXPECT_GE(r.references, 15u) << r.summary;
  EXPECT_NE(r.summary.find(" 0 dropped for tipping"), std::string::npos) << r.summary;
  // walking.continuous: most references continue the previous one mid-transition.
  EXPECT_EQ(r.summary.find("(0 continuations,"), std::string::npos) << r.summary;
  EXPECT_NE(r.summary.find(", 0 of them late"), std::string::npos) << "continuations keep their times\n" << r.summary;
}

// Ipopt in the loop keeps the deterministic mode bit-identical run to run.
TEST(StackSwingTo, SameInputsGiveBitIdenticalTrials) {
  cli::StackConfig c = cli::load_stack_config(source_path("config/stack_stepping_stones.yaml"));
  c.report_dir.clear();
  c.duration_s = 6.0;
  Stack a(c), b(c);
  a.run();
  b.run();
  EXPECT_GE(a.report().references, 2u) << a.report().summary;
  EXPECT_EQ(a.report().trial_json, b.report().trial_json);
  msg::GroundTruth ga, gb;
  a.hal().ground_truth(ga);
  b.hal().ground_truth(gb);
  EXPECT_EQ(ga.world_T_base.translation, gb.world_T_base.translation);
  EXPECT_EQ(ga.world_T_base.rotation, gb.world_T_base.rotation);
}

}  // namespace
}  // namespace quadpips::app
