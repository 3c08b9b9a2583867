// app/stack/plan_trace: record() allocates nothing and drops (counting) beyond its capacity;
// plans.csv has one row per stance with its feet and regions, torso_paths.csv one row per pose
// of the guiding path, regions.csv one row per region a plan's feet stand on, last_plan_regions.csv
// every region of the last plan; a file that cannot be written is an error that names it.
#include "stack/plan_trace.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "common/testing/alloc_counter.hpp"
#include "common/testing/csv.hpp"

namespace quadpips::app {
namespace {

struct Inputs {
  std::unique_ptr<msg::FootholdPlan> plan = std::make_unique<msg::FootholdPlan>();
  std::unique_ptr<msg::TorsoPath> torso = std::make_unique<msg::TorsoPath>();
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  Inputs() {
    // The regions of the plans' feet (below), and 99, on no foot.
    for (const std::uint32_t id : {99u, 0u, 2u, 3u, 10u, 12u, 13u}) {
      msg::PlanarRegion& r = regions->regions[regions->count++];
      r.id = id;
      r.world_T_region.translation = {static_cast<double>(id), 1.0, 0.1};
      r.normal = {0.0, 0.0, 1.0};
      r.n_vertices = 3;
      r.boundary[0] = {0.0, 0.0};
      r.boundary[1] = {0.2, 0.0};
      r.boundary[2] = {0.0, 0.1};
      r.edge_clearance = 0.025;
      r.support = 40;
      r.area = 0.01;
    }
    plan->status = msg::PlanStatus::kPartial;
    plan->count = 2;
    for (std::uint32_t k = 0; k < 2; ++k) {
      msg::Stance& s = plan->stances[k];
      s.in_contact = {true, k == 0, true, true};
      for (std::size_t l = 0; l < msg::kLegs; ++l) {
        s.foot[l] = {0.1 * static_cast<double>(l) + static_cast<double>(k), -0.2, 0.03};
        s.region[l] = static_cast<std::uint32_t>(10 * k + l);
      }
      s.region[1] = msg::kNoRegion;
      s.torso.translation = {0.5 + static_cast<double>(k), 0.0, 0.58};
      const double yaw = 0.3;  // about z: (cos yaw/2, 0, 0, sin yaw/2)
      s.torso.rotation = {std::cos(0.5 * yaw), 0.0, 0.0, std::sin(0.5 * yaw)};
    }
    torso->valid = true;
    torso->count = 3;
    for (std::uint32_t k = 0; k < 3; ++k) torso->poses[k].translation = {0.4 * static_cast<double>(k), 0.1, 0.58};
  }
};

TEST(PlanTrace, RecordsWithoutAllocatingAndDropsBeyondCapacity) {
  const Inputs in;
  PlanTrace trace(2);
  {
    testing::AllocationCounter alloc;
    for (int i = 0; i < 3; ++i) trace.record(0.05 * i, *in.plan, *in.torso, *in.regions);
    if (testing::counts_malloc()) {
      EXPECT_EQ(alloc.count(), 0u);
    }
  }
  EXPECT_EQ(trace.size(), 2u);
  EXPECT_EQ(trace.dropped(), 1u);
}

TEST(PlanTrace, CsvHasEveryStanceAndTorsoPose) {
  const Inputs in;
  PlanTrace trace(4);
  trace.record(1.25, *in.plan, *in.torso, *in.regions);
  in.plan->count = 1;
  in.torso->count = 0;  // no torso path: the plan's rows only
  trace.record(1.5, *in.plan, *in.torso, *in.regions);
  const std::string plans = ::testing::TempDir() + "plans_test.csv", torso = ::testing::TempDir() + "torso_test.csv",
                    regions = ::testing::TempDir() + "regions_test.csv";
  trace.write_csv(plans, torso, regions);

  const auto p = testing::read_csv_rows(plans);
  ASSERT_EQ(p.size(), 3u);  // 2 stances + 1
  EXPECT_EQ(p[0].at("plan"), "0");
  EXPECT_EQ(p[0].at("t"), "1.250");
  EXPECT_EQ(p[0].at("status"), "2");
  EXPECT_EQ(p[1].at("stance"), "1");
  EXPECT_EQ(p[1].at("torso_x"), "1.5000");
  EXPECT_EQ(p[1].at("torso_yaw"), "0.3000");
  EXPECT_EQ(p[1].at("contact_rf"), "0");
  EXPECT_EQ(p[1].at("foot_lh_x"), "1.2000");
  EXPECT_EQ(p[1].at("region_rh"), "13");
  EXPECT_EQ(p[1].at("region_rf"), "-1");
  EXPECT_EQ(p[2].at("plan"), "1");
  EXPECT_EQ(p[2].at("t"), "1.500");

  const auto q = testing::read_csv_rows(torso);
  ASSERT_EQ(q.size(), 3u);
  EXPECT_EQ(q[2].at("plan"), "0");
  EXPECT_EQ(q[2].at("pose"), "2");
  EXPECT_EQ(q[2].at("x"), "0.8000");
  EXPECT_EQ(q[2].at("valid"), "1");
  EXPECT_EQ(q[2].at("yaw"), "0.0000");

  // The regions the feet stand on, once per plan in the order the stances name them (RF has
  // none): plan 0 names 0, 2, 3 then 10, 12, 13; region 99 is on no foot and is left out.
  const auto r = testing::read_csv_rows(regions);
  ASSERT_EQ(r.size(), 9u);  // 6 for plan 0, 3 for plan 1 (one stance)
  EXPECT_EQ(r[0].at("plan"), "0");
  EXPECT_EQ(r[0].at("region"), "0");
  EXPECT_EQ(r[1].at("region"), "2");
  EXPECT_EQ(r[3].at("region"), "10");
  EXPECT_EQ(r[5].at("region"), "13");
  EXPECT_EQ(r[6].at("plan"), "1");
  EXPECT_EQ(r[8].at("region"), "3");
  EXPECT_EQ(r[3].at("edge_clearance"), "0.0250");
  EXPECT_EQ(r[3].at("origin_x"), "10.0000");
  EXPECT_EQ(r[3].at("support"), "40");
  EXPECT_EQ(r[3].at("vertices"), "10.0000 1.0000 0.1000;10.2000 1.0000 0.1000;10.0000 1.1000 0.1000");
}

// Every region the last plan was made on, including those no foot stands on (99), with the last
// plan's index; with no plan recorded, the header alone.
TEST(PlanTrace, LastPlanRegionsHaveEveryRegion) {
  const Inputs in;
  PlanTrace trace(4);
  const std::string path = ::testing::TempDir() + "last_plan_regions_test.csv";
  trace.write_last_regions_csv(path);
  EXPECT_EQ(testing::read_csv_rows(path).size(), 0u);
  trace.record(1.25, *in.plan, *in.torso, *in.regions);
  in.regions->count = 3;  // 99, 0, 2
  trace.record(1.5, *in.plan, *in.torso, *in.regions);
  trace.write_last_regions_csv(path);
  const auto r = testing::read_csv_rows(path);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].at("plan"), "1");
  EXPECT_EQ(r[0].at("t"), "1.500");
  EXPECT_EQ(r[0].at("region"), "99");
  EXPECT_EQ(r[2].at("region"), "2");
  EXPECT_EQ(r[2].at("vertices"), "2.0000 1.0000 0.1000;2.2000 1.0000 0.1000;2.0000 1.1000 0.1000");
}

TEST(PlanTrace, UnwritableFileIsNamed) {
  PlanTrace trace(1);
  const std::string path = "/nonexistent-dir/plans.csv";
  try {
    trace.write_csv(path, ::testing::TempDir() + "torso_unused.csv", ::testing::TempDir() + "regions_unused.csv");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadpips::app
