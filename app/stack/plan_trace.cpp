#include "stack/plan_trace.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

#include "common/math/se3.hpp"
#include "common/msg/pose.hpp"

namespace quadpips::app {
namespace {

double yaw_of(const msg::PoseData& p) { return math::yaw_of(msg::to_pose(p).rotation); }

std::FILE* open_for_writing(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot write the plan trace");
  return f;
}

void close_checked(std::FILE* f, const std::string& path) {
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error(path + ": writing the plan trace failed");
}

constexpr const char* kRegionsHeader =
    "plan,t,region,label,support,area,edge_clearance,origin_x,origin_y,origin_z,normal_x,normal_y,normal_z,vertices\n";

void write_region_row(std::FILE* f, std::size_t plan, double t, const msg::PlanarRegion& r) {
  const math::Pose w = msg::to_pose(r.world_T_region);
  std::fprintf(f, "%zu,%.3f,%u,%d,%u,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,", plan, t, r.id, static_cast<int>(r.label),
               r.support, r.area, r.edge_clearance, w.translation.x(), w.translation.y(), w.translation.z(), r.normal[0],
               r.normal[1], r.normal[2]);
  const std::size_t nv = std::min<std::size_t>(r.n_vertices, msg::kMaxRegionVertices);
  for (std::size_t v = 0; v < nv; ++v) {
    const math::Vec3 p = w * math::Vec3(r.boundary[v][0], r.boundary[v][1], 0.0);
    std::fprintf(f, "%s%.4f %.4f %.4f", v == 0 ? "" : ";", p.x(), p.y(), p.z());
  }
  std::fprintf(f, "\n");
}

}  // namespace

PlanTrace::PlanTrace(std::size_t capacity)
    : entries_(capacity), last_regions_(std::make_unique<msg::PlanarRegions>()) {}

void PlanTrace::record(double t, const msg::FootholdPlan& plan, const msg::TorsoPath& torso,
                       const msg::PlanarRegions& regions) noexcept {
  *last_regions_ = regions;
  if (size_ >= entries_.size()) {
    ++dropped_;
    return;
  }
  Entry& e = entries_[size_++];
  e.t = t;
  e.plan = plan;
  e.torso = torso;
  e.n_regions = 0;
  const std::uint32_t n_stances = std::min<std::uint32_t>(plan.count, static_cast<std::uint32_t>(msg::kMaxStances));
  const std::uint32_t n_all = std::min<std::uint32_t>(regions.count, static_cast<std::uint32_t>(msg::kMaxRegions));
  for (std::uint32_t k = 0; k < n_stances; ++k) {
    for (const std::uint32_t id : plan.stances[k].region) {
      if (id == msg::kNoRegion) continue;
      const auto kept_end = e.regions.begin() + e.n_regions;
      if (std::any_of(e.regions.begin(), kept_end, [id](const msg::PlanarRegion& r) { return r.id == id; })) continue;
      const auto all_end = regions.regions.begin() + n_all;
      const auto it = std::find_if(regions.regions.begin(), all_end, [id](const msg::PlanarRegion& r) { return r.id == id; });
      if (it == all_end) continue;  // a stance kept from an earlier plan, on a region since gone
      if (e.n_regions >= kRegionsPerPlan) {
        ++regions_dropped_;
        continue;
      }
      e.regions[e.n_regions++] = *it;
    }
  }
}

void PlanTrace::write_csv(const std::string& plans_csv, const std::string& torso_csv, const std::string& regions_csv) const {
  std::FILE* f = open_for_writing(plans_csv);
  std::fprintf(f, "plan,t,status,continues,stance,torso_x,torso_y,torso_z,torso_yaw");
  for (const char* leg : {"lf", "rf", "lh", "rh"}) {
    std::fprintf(f, ",contact_%s,foot_%s_x,foot_%s_y,foot_%s_z,region_%s", leg, leg, leg, leg, leg);
  }
  std::fprintf(f, "\n");
  for (std::size_t i = 0; i < size_; ++i) {
    const Entry& e = entries_[i];
    const std::uint32_t n = std::min<std::uint32_t>(e.plan.count, static_cast<std::uint32_t>(msg::kMaxStances));
    for (std::uint32_t k = 0; k < n; ++k) {
      const msg::Stance& s = e.plan.stances[k];
      std::fprintf(f, "%zu,%.3f,%d,%.3f,%u,%.4f,%.4f,%.4f,%.4f", i, e.t, static_cast<int>(e.plan.status),
                   static_cast<double>(e.plan.continues) * 1e-9, k, s.torso.translation[0], s.torso.translation[1],
                   s.torso.translation[2], yaw_of(s.torso));
      for (std::size_t l = 0; l < msg::kLegs; ++l) {
        const long region = s.region[l] == msg::kNoRegion ? -1L : static_cast<long>(s.region[l]);
        std::fprintf(f, ",%d,%.4f,%.4f,%.4f,%ld", s.in_contact[l] ? 1 : 0, s.foot[l][0], s.foot[l][1], s.foot[l][2], region);
      }
      std::fprintf(f, "\n");
    }
  }
  close_checked(f, plans_csv);

  f = open_for_writing(torso_csv);
  std::fprintf(f, "plan,t,valid,reached_goal,pose,x,y,z,yaw\n");
  for (std::size_t i = 0; i < size_; ++i) {
    const Entry& e = entries_[i];
    const std::uint32_t n = std::min<std::uint32_t>(e.torso.count, static_cast<std::uint32_t>(msg::kMaxTorsoPath));
    for (std::uint32_t k = 0; k < n; ++k) {
      const msg::PoseData& p = e.torso.poses[k];
      std::fprintf(f, "%zu,%.3f,%d,%d,%u,%.4f,%.4f,%.4f,%.4f\n", i, e.t, e.torso.valid ? 1 : 0, e.torso.reached_goal ? 1 : 0, k,
                   p.translation[0], p.translation[1], p.translation[2], yaw_of(p));
    }
  }
  close_checked(f, torso_csv);

  f = open_for_writing(regions_csv);
  std::fprintf(f, "%s", kRegionsHeader);
  for (std::size_t i = 0; i < size_; ++i) {
    const Entry& e = entries_[i];
    for (std::uint32_t k = 0; k < e.n_regions; ++k) write_region_row(f, i, e.t, e.regions[k]);
  }
  close_checked(f, regions_csv);
}

void PlanTrace::write_last_regions_csv(const std::string& path) const {
  std::FILE* f = open_for_writing(path);
  std::fprintf(f, "%s", kRegionsHeader);
  if (size_ > 0) {
    const Entry& e = entries_[size_ - 1];
    const std::uint32_t n = std::min<std::uint32_t>(last_regions_->count, static_cast<std::uint32_t>(msg::kMaxRegions));
    for (std::uint32_t k = 0; k < n; ++k) write_region_row(f, size_ - 1, e.t, last_regions_->regions[k]);
  }
  close_checked(f, path);
}

}  // namespace quadpips::app
