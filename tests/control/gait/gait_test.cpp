#include "control/gait/gait.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "common/config/config.hpp"
#include "common/testing/alloc_counter.hpp"
#include "common/testing/source_tree.hpp"

namespace quadpips::control {
namespace {

std::string gaits_yaml() { return ::quadpips::testing::source_path("config/gaits.yaml"); }

TEST(Gait, StandingTrotMatchesTheAuthorsSchedule) {
  const Gait g = load_gait(gaits_yaml(), "standing_trot");
  GaitSchedule s(g, 0.0);
  // LF+RH swing 0-0.40, full stance to 0.50, RF+LH swing to 0.90, full stance to 1.0.
  EXPECT_EQ(s.contact(0.10), (ContactFlags{false, true, true, false}));
  EXPECT_EQ(s.contact(0.45), (ContactFlags{true, true, true, true}));
  EXPECT_EQ(s.contact(0.60), (ContactFlags{true, false, false, true}));
  EXPECT_EQ(s.contact(0.95), (ContactFlags{true, true, true, true}));
  EXPECT_EQ(s.contact(7.10), (ContactFlags{false, true, true, false})) << "periodic";
  const LegPhase lf = s.leg_phase(0, 0.10);
  EXPECT_FALSE(lf.contact);
  EXPECT_NEAR(lf.duration, 0.40, 1e-9);
  EXPECT_NEAR(lf.phase, 0.25, 1e-9);
  EXPECT_NEAR(lf.time_left, 0.30, 1e-9);
  // LF stands from 0.40 to 1.40 (the next cycle's swing starts at 1.0).
  const LegPhase lf_st = s.leg_phase(0, 0.70);
  EXPECT_TRUE(lf_st.contact);
  EXPECT_NEAR(lf_st.duration, 0.60, 1e-9);
  EXPECT_NEAR(lf_st.time_left, 0.30, 1e-9);
}

TEST(Gait, TrotAndStaticWalkKeepEnoughFeetDown) {
  for (const char* name : {"trot", "static_walk", "stance"}) {
    const Gait g = load_gait(gaits_yaml(), name);
    GaitSchedule s(g, 0.3);
    for (double t = 0; t < 2 * g.period; t += 0.01) {
      int down = 0;
      for (bool c : s.contact(t)) down += c ? 1 : 0;
      EXPECT_GE(down, std::string(name) == "static_walk" ? 3 : 2) << name << " t=" << t;
    }
  }
}

// An operator stop mid-trot: the swinging pair lands when its swing ends, the pair in stance
// does not lift, and every foot stays down after.
TEST(Gait, StandAfterSwingsFinishesTheStepInProgress) {
  GaitSchedule s(load_gait(gaits_yaml(), "standing_trot"), 0.0);
  EXPECT_NEAR(s.stand_after_swings(0.10), 0.40, 1e-12);
  EXPECT_FALSE(s.periodic());
  // The swing in progress runs on (before: it restarted at the stop, the foot reference jumping
  // back to its lift-off point).
  const LegPhase lf = s.leg_phase(0, 0.10);
  EXPECT_FALSE(lf.contact);
  EXPECT_NEAR(lf.phase, 0.25, 1e-9);
  EXPECT_NEAR(lf.time_left, 0.30, 1e-9);
  EXPECT_EQ(s.contact(0.39), (ContactFlags{false, true, true, false}));
  EXPECT_EQ(s.contact(0.41), (ContactFlags{true, true, true, true}));
  EXPECT_EQ(s.contact(0.60), (ContactFlags{true, true, true, true})) << "RF+LH would have lifted";
  EXPECT_EQ(s.contact(9.0), (ContactFlags{true, true, true, true}));
  GaitSchedule standing(load_gait(gaits_yaml(), "standing_trot"), 0.0);
  EXPECT_EQ(standing.stand_after_swings(0.45), 0.45);  // all feet already down: stand from now
  EXPECT_EQ(standing.contact(0.60), (ContactFlags{true, true, true, true}));
  EXPECT_EQ(standing.contact(1.10), (ContactFlags{true, true, true, true}));
}

TEST(Gait, ExternalSequenceReplacesThePeriodicGait) {
  GaitSchedule s(load_gait(gaits_yaml(), "stance"));
  ContactSequence seq;
  seq.start[0] = 0.0;
  seq.contact[0] = {true, true, true, true};
  seq.start[1] = 1.0;
  seq.contact[1] = {false, true, true, true};
  seq.start[2] = 1.3;
  seq.contact[2] = {true, true, true, true};
  seq.count = 3;
  s.set_sequence(seq);
  EXPECT_FALSE(s.periodic());
  EXPECT_TRUE(s.contact(0.5)[0]);
  EXPECT_FALSE(s.contact(1.1)[0]);
  const LegPhase p = s.leg_phase(0, 1.1);
  EXPECT_NEAR(p.duration, 0.3, 1e-12);
  EXPECT_NEAR(p.time_left, 0.2, 1e-12);
  std::array<ContactFlags, 10> horizon{};
  testing::AllocationCounter c;
  s.contacts_over(0.9, 0.05, horizon.size(), horizon.data());
  EXPECT_EQ(c.count(), 0u);
  EXPECT_TRUE(horizon[1][0]);    // 0.95
  EXPECT_FALSE(horizon[3][0]);   // 1.05
  EXPECT_TRUE(horizon[9][0]);    // 1.35
}

TEST(Gait, BadGaitFilesNameTheKey) {
  const auto p = std::filesystem::temp_directory_path() / "quadpips_bad_gaits.yaml";
  std::ofstream(p) << "gaits:\n  hop:\n    period: 1.0\n    modes:\n      - {until: 0.5, contact: [LF]}\n"
                      "      - {until: 1.0, contact: [LF, RF, LH, RH]}\n";
  try {
    load_gait(p.string(), "hop");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gaits.hop.modes[0].contact': at least two feet"), std::string::npos)
        << e.what();
  }
  std::ofstream(p) << "gaits:\n  hop:\n    period: 1.0\n    modes:\n      - {until: 0.5, contact: [LF, XX]}\n";
  EXPECT_THROW(load_gait(p.string(), "hop"), config::ConfigError);
  std::ofstream(p) << "gaits:\n  hop:\n    period: 1.0\n    modes:\n      - {until: 0.5, contact: [LF, RF]}\n";
  try {
    load_gait(p.string(), "hop");
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("must end at the period"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_gait(gaits_yaml(), "gallop"), config::ConfigError);
}

}  // namespace
}  // namespace quadpips::control
