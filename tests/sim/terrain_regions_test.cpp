// The exact-geometry planar regions (sim_stub/terrain_regions.hpp) on the benchmark worlds:
// every region vertex and centroid lies on the terrain's top (vertical ray), regions are convex
// and counter-clockwise about their normal, covered faces give nothing, and the ramped stepping
// stones world gives one region per stone, tiles on the inclined ramp and none on the ramp's base
// under it.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>

#include "sim_stub/simulator.hpp"
#include "sim_stub/terrain_regions.hpp"
#include "common/testing/alloc_counter.hpp"
#include "tests/sim/sim_test_util.hpp"

namespace quadpips::sim {
namespace {

Eigen::Vector3d world_point(const msg::PlanarRegion& r, double x, double y) {
  const auto& q = r.world_T_region.rotation;
  const auto& t = r.world_T_region.translation;
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]) * Eigen::Vector3d(x, y, 0.0) + Eigen::Vector3d(t[0], t[1], t[2]);
}

struct Built {
  std::unique_ptr<Simulator> sim;
  std::unique_ptr<msg::PlanarRegions> regions = std::make_unique<msg::PlanarRegions>();
  TerrainRegionReport report;
};

Built build(const std::string& world, const TerrainRegionOptions& opt = {}) {
  Built b;
  SimOptions so;
  so.noise = false;
  b.sim = std::make_unique<Simulator>(testing::robot("go2"), load_world(testing::world_yaml("go2", world)), so);
  b.report = terrain_regions(b.sim->world(), b.sim->terrain(), opt, *b.regions);
  return b;
}

class TerrainRegionWorlds : public ::testing::TestWithParam<const char*> {};

TEST_P(TerrainRegionWorlds, EveryRegionLiesOnTheExposedTerrainTop) {
  const Built b = build(GetParam());
  const msg::PlanarRegions& R = *b.regions;
  ASSERT_GT(R.count, 10u);
  EXPECT_EQ(b.report.overflow, 0u);
  for (std::uint32_t k = 0; k < R.count; ++k) {
    const msg::PlanarRegion& r = R.regions[k];
    ASSERT_GE(r.n_vertices, 3);
    EXPECT_EQ(r.id, k + 1);
    EXPECT_GT(r.area, 0.0);
    const Eigen::Vector3d n(r.normal[0], r.normal[1], r.normal[2]);
    EXPECT_NEAR(n.norm(), 1.0, 1e-9);
    EXPECT_GT(n.z(), std::cos(30.0 * M_PI / 180.0));
    const Eigen::Vector3d c = world_point(r, 0.0, 0.0);
    EXPECT_NEAR(b.sim->terrain().height_at(c.x(), c.y()), c.z(), 1e-3) << "region " << k;
    const std::size_t nv = r.n_vertices;
    for (std::size_t i = 0; i < nv; ++i) {
      const auto& a = r.boundary[i];
      const auto& bb = r.boundary[(i + 1) % nv];
      const auto& cc = r.boundary[(i + 2) % nv];
      // Convex, counter-clockwise: every turn is to the left.
      EXPECT_GT((bb[0] - a[0]) * (cc[1] - bb[1]) - (bb[1] - a[1]) * (cc[0] - bb[0]), 0.0) << "region " << k;
      // Vertices pulled 2 mm toward the centroid are on the terrain.
      const Eigen::Vector3d v = world_point(r, a[0] * 0.98, a[1] * 0.98);
      EXPECT_NEAR(b.sim->terrain().height_at(v.x(), v.y()), v.z(), 2e-3) << "region " << k << " vertex " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Go2, TerrainRegionWorlds, ::testing::Values("flat", "ramped_stepping_stones", "stairs", "sparse_stepping_stones"));

TEST(TerrainRegions, RampedSteppingStonesHasEveryStoneTheRampAndNothingUnderIt) {
  const Built b = build("ramped_stepping_stones");
  const msg::PlanarRegions& R = *b.regions;
  int stones = 0, inclined = 0;
  for (std::uint32_t k = 0; k < R.count; ++k) {
    const msg::PlanarRegion& r = R.regions[k];
    const Eigen::Vector3d c = world_point(r, 0.0, 0.0);
    if (r.n_vertices == 8) {
      ++stones;
      EXPECT_NEAR(c.z(), 0.15, 1e-9);
      EXPECT_NEAR(r.area, 0.5 * 8 * 0.0672 * 0.0672 * std::sin(2 * M_PI / 8), 1e-6);
    }
    if (r.normal[2] < 0.999) {
      ++inclined;
      EXPECT_GT(c.x(), 0.6);
      EXPECT_LT(c.x(), 1.53);
    }
    // The ramp's base (z = 0, |y| <= 0.45 m) is covered by the ramp (|y| <= 0.3 m) from x = 0.6 m on.
    if (std::abs(c.z()) < 1e-6) {
      EXPECT_FALSE(c.x() > 0.62 && c.x() < 1.5 && std::abs(c.y()) < 0.3) << "region " << k << " at " << c.x() << ", " << c.y();
    }
  }
  EXPECT_EQ(stones, 21);
  EXPECT_GE(inclined, 10);
  EXPECT_GT(b.report.covered, 0u);
}

TEST(TerrainRegions, TilesAreNoLargerThanAsked) {
  TerrainRegionOptions opt;
  opt.tile = 0.2;
  const Built b = build("flat", opt);
  double area = 0.0;
  for (std::uint32_t k = 0; k < b.regions->count; ++k) {
    EXPECT_LE(b.regions->regions[k].area, 0.2 * 0.2 + 1e-9);
    area += b.regions->regions[k].area;
  }
  // The ground tiles cover the corridor: the start-goal box grown by the margin.
  const World& w = b.sim->world();
  const double m = opt.corridor_margin;
  EXPECT_NEAR(area, (std::abs(w.goal.x - w.start.x) + 2 * m) * (std::abs(w.goal.y - w.start.y) + 2 * m), 1e-9);
}

// A world of any size as a local map: ANYmal C's worlds give more than the message's 384 regions
// (the first 384 left the far end of the world without any); the ones near the robot, nearest
// first, fit.
TEST(TerrainRegions, LocalMapOfAWorldLargerThanTheMessage) {
  SimOptions so;
  so.noise = false;
  Simulator sim(testing::robot("anymal_c"), load_world(testing::world_yaml("anymal_c", "sparse_stepping_stones")), so);
  std::vector<msg::PlanarRegion> all;
  terrain_regions(sim.world(), sim.terrain(), TerrainRegionOptions{}, all);
  ASSERT_GT(all.size(), msg::kMaxRegions);
  auto capped = std::make_unique<msg::PlanarRegions>();
  EXPECT_GT(terrain_regions(sim.world(), sim.terrain(), TerrainRegionOptions{}, *capped).overflow, 0u);
  LocalTerrainRegions local(all, 1.5);
  auto out = std::make_unique<msg::PlanarRegions>();
  for (const double x : {0.0, 2.5, 5.0}) {
    const std::size_t left = local.select(x, 0.0, *out);
    ASSERT_GT(out->count, 0u) << x;
    double farthest = 0.0;
    std::uint32_t prev_id = 0;
    for (std::uint32_t k = 0; k < out->count; ++k) {
      const auto& t = out->regions[k].world_T_region.translation;
      farthest = std::max(farthest, std::hypot(t[0] - x, t[1]));
      EXPECT_GT(out->regions[k].id, prev_id) << "published in id order";
      prev_id = out->regions[k].id;
    }
    EXPECT_LE(farthest, 1.5);
    // Every region left out is at least as far as every one published.
    std::size_t beyond = 0;
    for (const auto& r : all) {
      const double d = std::hypot(r.world_T_region.translation[0] - x, r.world_T_region.translation[1]);
      if (d <= 1.5) ++beyond;
    }
    EXPECT_EQ(beyond, out->count + left) << x;
  }
  quadpips::testing::AllocationCounter none;
  local.select(2.5, 0.0, *out);
  EXPECT_EQ(none.count(), 0u) << "select() allocates nothing";
}

}  // namespace
}  // namespace quadpips::sim
