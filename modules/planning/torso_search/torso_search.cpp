#include "planning/torso_search/torso_search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "common/bounded_heap.hpp"
#include "common/config/config.hpp"
#include "common/math/se3.hpp"

namespace quadpips::planning {

using math::Vec3;

namespace {

constexpr double kPi = std::numbers::pi;

// Uniform xy grid over a point set with per-cell linked lists (head/next), sized once. Queries
// visit the 3x3 cells around a point, so they find every point within one cell size.
class PointGrid {
 public:
  static constexpr int kMaxCellsPerAxis = 64;

  void allocate(std::size_t max_points) {
    head_.assign(static_cast<std::size_t>(kMaxCellsPerAxis) * kMaxCellsPerAxis, -1);
    next_.assign(max_points, -1);
  }
  // Covers [min, max] with cells of at least `cell` (larger where the extent needs it).
  void reset(double min_x, double min_y, double max_x, double max_y, double cell) {
    const double span = std::max(max_x - min_x, max_y - min_y);
    cell_ = std::max({cell, span / (kMaxCellsPerAxis - 1), 1e-3});
    x0_ = min_x;
    y0_ = min_y;
    nx_ = std::min(kMaxCellsPerAxis, static_cast<int>((max_x - min_x) / cell_) + 1);
    ny_ = std::min(kMaxCellsPerAxis, static_cast<int>((max_y - min_y) / cell_) + 1);
    std::fill(head_.begin(), head_.begin() + static_cast<std::ptrdiff_t>(nx_ * ny_), -1);
  }
  void insert(std::int32_t idx, double x, double y) {
    const std::size_t c = cell_of(x, y);
    next_[static_cast<std::size_t>(idx)] = head_[c];
    head_[c] = idx;
  }
  template <class F>
  void for_each_near(double x, double y, F&& f) const {
    const int cx = clamp_x(x), cy = clamp_y(y);
    for (int j = std::max(0, cy - 1); j <= std::min(ny_ - 1, cy + 1); ++j) {
      for (int i = std::max(0, cx - 1); i <= std::min(nx_ - 1, cx + 1); ++i) {
        for (std::int32_t k = head_[static_cast<std::size_t>(j * nx_ + i)]; k >= 0;
             k = next_[static_cast<std::size_t>(k)]) {
          f(k);
        }
      }
    }
  }

 private:
  int clamp_x(double x) const { return std::clamp(static_cast<int>(std::floor((x - x0_) / cell_)), 0, nx_ - 1); }
  int clamp_y(double y) const { return std::clamp(static_cast<int>(std::floor((y - y0_) / cell_)), 0, ny_ - 1); }
  std::size_t cell_of(double x, double y) const { return static_cast<std::size_t>(clamp_y(y) * nx_ + clamp_x(x)); }

  std::vector<std::int32_t> head_, next_;
  double x0_ = 0, y0_ = 0, cell_ = 1;
  int nx_ = 1, ny_ = 1;
};

using HeapEntry = SearchEntry;
using Heap = BoundedSearchHeap;

Vec3 to_vec(const msg::Vec3f& v) { return Vec3(v[0], v[1], v[2]); }

math::Quat to_quat(const msg::Quatd& q) { return math::Quat(q[0], q[1], q[2], q[3]).normalized(); }

msg::PoseData to_pose_data(const math::Quat& q, const Vec3& t) {
  msg::PoseData p;
  p.rotation = {q.w(), q.x(), q.y(), q.z()};
  p.translation = {t.x(), t.y(), t.z()};
  return p;
}

// Where steppable regions lie (xy cells of kCell, over a square about the robot): per cell
// the lowest and highest region height within the fit radius of the cell's centre.
class SupportGrid {
 public:
  static constexpr double kCell = 0.05;  // m

  void allocate(double half_extent) {
    n_ = std::max(1, static_cast<int>(std::ceil(2.0 * half_extent / kCell)));
    half_ = 0.5 * n_ * kCell;
    lo_.assign(static_cast<std::size_t>(n_) * static_cast<std::size_t>(n_), 0.0f);
    hi_.assign(lo_.size(), 0.0f);
  }
  void reset(double cx, double cy) {
    x0_ = cx - half_;
    y0_ = cy - half_;
    std::fill(lo_.begin(), lo_.end(), std::numeric_limits<float>::infinity());
    std::fill(hi_.begin(), hi_.end(), -std::numeric_limits<float>::infinity());
  }
  // Marks the cells within `radius` (xy) of the region's polygon with its plane's height there.
  void add(const msg::PlanarRegion& r, double radius) {
    const std::size_t nv = std::min<std::size_t>(r.n_vertices, msg::kMaxRegionVertices);
    if (nv < 3) return;
    const math::Quat q = to_quat(r.world_T_region.rotation);
    const Vec3 c = to_vec(r.world_T_region.translation);
    const Vec3 n = q * Vec3::UnitZ();
    if (!(n.z() > 0.1)) return;
    std::array<Eigen::Vector2d, msg::kMaxRegionVertices> v, e;
    std::array<double, msg::kMaxRegionVertices> len;
    double bx0 = std::numeric_limits<double>::max(), by0 = bx0, bx1 = -bx0, by1 = -bx0;
    for (std::size_t k = 0; k < nv; ++k) {
      const Vec3 w = c + q * Vec3(r.boundary[k][0], r.boundary[k][1], 0.0);
      v[k] = w.head<2>();
      bx0 = std::min(bx0, w.x());
      by0 = std::min(by0, w.y());
      bx1 = std::max(bx1, w.x());
      by1 = std::max(by1, w.y());
    }
    for (std::size_t k = 0; k < nv; ++k) {
      e[k] = v[(k + 1) % nv] - v[k];
      len[k] = e[k].norm();
    }
    const int i0 = std::max(0, static_cast<int>(std::floor((bx0 - radius - x0_) / kCell)));
    const int i1 = std::min(n_ - 1, static_cast<int>(std::floor((bx1 + radius - x0_) / kCell)));
    const int j0 = std::max(0, static_cast<int>(std::floor((by0 - radius - y0_) / kCell)));
    const int j1 = std::min(n_ - 1, static_cast<int>(std::floor((by1 + radius - y0_) / kCell)));
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector2d p(x0_ + (i + 0.5) * kCell, y0_ + (j + 0.5) * kCell);
        // Outside distance to the convex polygon (counter-clockwise seen from above): the largest
        // distance beyond an edge line (a lower bound of the true one, equal off the corners).
        double out = -std::numeric_limits<double>::max();
        for (std::size_t k = 0; k < nv && out <= radius; ++k) {
          if (len[k] < 1e-9) continue;
          out = std::max(out, (e[k].x() * (p.y() - v[k].y()) - e[k].y() * (p.x() - v[k].x())) / -len[k]);
        }
        if (out > radius) continue;
        const double z = c.z() - (n.x() * (p.x() - c.x()) + n.y() * (p.y() - c.y())) / n.z();
        const std::size_t idx = static_cast<std::size_t>(j) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i);
        lo_[idx] = std::min(lo_[idx], static_cast<float>(z));
        hi_[idx] = std::max(hi_[idx], static_cast<float>(z));
      }
    }
  }
  // Some region within the radius of (x, y) lies within dz of height z.
  bool supports(double x, double y, double z, double dz) const {
    const int i = static_cast<int>(std::floor((x - x0_) / kCell)), j = static_cast<int>(std::floor((y - y0_) / kCell));
    if (i < 0 || j < 0 || i >= n_ || j >= n_) return false;
    const std::size_t idx = static_cast<std::size_t>(j) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(i);
    return static_cast<double>(lo_[idx]) <= z + dz && static_cast<double>(hi_[idx]) >= z - dz;
  }

 private:
  std::vector<float> lo_, hi_;
  double x0_ = 0, y0_ = 0, half_ = 0;
  int n_ = 1;
};

// Torso orientation above a region: z along the region normal, x the heading `yaw` projected
// into the region plane.
math::Quat torso_orientation(const Vec3& normal, double yaw) {
  const Vec3 heading(std::cos(yaw), std::sin(yaw), 0.0);
  Vec3 x = heading - heading.dot(normal) * normal;
  if (x.squaredNorm() < 1e-12) x = Vec3::UnitX();
  x.normalize();
  math::Mat3 r;
  r.col(0) = x;
  r.col(1) = normal.cross(x);
  r.col(2) = normal;
  return math::Quat(r).normalized();
}

}  // namespace

const char* to_string(TorsoSearchStatus s) {
  switch (s) {
    case TorsoSearchStatus::kNone: return "none";
    case TorsoSearchStatus::kReachedGoal: return "reached goal";
    case TorsoSearchStatus::kLocalGoal: return "local goal (the goal node is not within the goal radius)";
    case TorsoSearchStatus::kGoalUnreachable:
      return "goal unreachable: no chain of torso nodes connects the start to the goal node";
    case TorsoSearchStatus::kBudgetExhausted: return "budget exhausted (expansions or time)";
    case TorsoSearchStatus::kNoGoal: return "no active goal";
    case TorsoSearchStatus::kNoNodes: return "no torso node reachable from the start";
    case TorsoSearchStatus::kInvalidState: return "invalid base state";
  }
  return "?";
}

// ------------------------------------------------------------------------------- parameters

TorsoSearchParams TorsoSearchParams::from_config(const config::Node& root, std::string_view robot) {
  // The top-level and per-robot maps are shared with foothold_search; both check the full list.
  root.expect_only({"torso_search", "foothold_search", "robots"});
  const config::Node robots = root.at("robots");
  robots.expect_only({"go2", "anymal_c"});
  if (!robots.has(robot)) robots.fail("no robot '" + std::string(robot) + "' (expected go2 or anymal_c)");
  const config::Node r = robots.at(robot);
  r.expect_only({"nominal_torso_height", "hip", "torso_search", "foothold_search", "swing_to"});

  TorsoSearchParams p;
  const config::Node ts = root.at("torso_search");
  ts.expect_only({"yaw_step", "max_yaw_difference", "yaw_weight", "max_expansions", "max_time_ms"});
  p.yaw_step = ts.get_double("yaw_step", 0.01, 2.0 * kPi);
  p.max_yaw_difference = ts.get_double("max_yaw_difference", 0.0, kPi);
  p.yaw_weight = ts.get_double("yaw_weight", 0.0, 100.0);
  p.max_expansions = static_cast<std::uint32_t>(ts.get_int("max_expansions", 1, 10000000));
  p.max_time_ms = ts.get_double("max_time_ms", 0.0, 10000.0);

  p.nominal_torso_height = r.get_double("nominal_torso_height", 0.05, 2.0);
  const config::Node rt = r.at("torso_search");
  rt.expect_only({"node_spacing", "max_edge_distance", "local_search_radius", "stance_fit_radius", "stance_fit_height"});
  p.node_spacing = rt.get_double("node_spacing", 0.0, 5.0);
  p.max_edge_distance = rt.get_double("max_edge_distance", 0.01, 5.0);
  p.local_search_radius = rt.get_double("local_search_radius", 0.0, 100.0);
  p.stance_fit_radius = rt.get_double_or("stance_fit_radius", p.stance_fit_radius, 0.0, 1.0);
  p.stance_fit_height = rt.get_double_or("stance_fit_height", p.stance_fit_height, 0.0, 2.0);
  // The nominal stance is the foothold search's ideal one (robots.<robot>.foothold_search.stance).
  if (const auto fs = r.find("foothold_search")) {
    if (const auto st = fs->find("stance")) {
      p.stance_half_width = 0.5 * st->get_double_or("ideal_width", 2.0 * p.stance_half_width, 0.01, 5.0);
    }
  }
  return p;
}

TorsoSearchParams TorsoSearchParams::load(const std::string& file, std::string_view robot) {
  return from_config(config::Node::load_file(file), robot);
}

// ------------------------------------------------------------------------------- search

struct TorsoSearch::Impl {
  TorsoSearchParams p;
  std::uint32_t n_yaw = 1;
  int yaw_span = 1;  // yaw indices either side of the nearest one that may lie within the limit

  // Node sets (one per kept region): lifted position, normal, base yaw, region index.
  std::vector<Vec3> pos, normal;
  std::vector<double> yaw0;
  std::vector<std::uint32_t> region_index;
  std::uint32_t sets = 0;
  PointGrid grid;
  SupportGrid support;
  std::vector<std::uint8_t> fit;  // per node: its stance fits across (all 1 with the test off)

  // Per node (set * n_yaw + k; the start is sets * n_yaw).
  std::vector<double> g;
  std::vector<std::int32_t> parent;
  std::vector<std::uint32_t> stamp;  // == gen: touched in this plan
  std::vector<std::uint8_t> closed;
  std::uint32_t gen = 0;
  Heap heap;
  std::vector<std::int32_t> chain;  // path reconstruction scratch

  Vec3 start_pos = Vec3::Zero();
  double start_yaw = 0;
  math::Quat start_rot = math::Quat::Identity();
  Vec3 goal_pos = Vec3::Zero();
  double goal_yaw = 0;

  TorsoSearchStats stats;
  msg::TorsoPath out;

  explicit Impl(const TorsoSearchParams& params) : p(params) {
    n_yaw = std::max<std::uint32_t>(1, static_cast<std::uint32_t>(std::lround(2.0 * kPi / p.yaw_step)));
    // |m - x| <= lim / step around the real index x, |x - round(x)| <= 1/2: |m - m0| <= lim/step + 1/2.
    yaw_span = static_cast<int>(std::floor(p.max_yaw_difference / p.yaw_step + 0.5 + 1e-9));
    pos.resize(msg::kMaxRegions);
    normal.resize(msg::kMaxRegions);
    yaw0.resize(msg::kMaxRegions);
    region_index.resize(msg::kMaxRegions);
    grid.allocate(msg::kMaxRegions);
    const std::size_t nodes = msg::kMaxRegions * n_yaw + 1;
    g.resize(nodes);
    parent.resize(nodes);
    stamp.resize(nodes, 0);
    closed.resize(nodes);
    heap.allocate(16 * nodes);
    chain.resize(nodes);
    fit.assign(nodes, 1);
    if (p.stance_fit_radius > 0) {
      const double reach = p.stance_half_width + p.stance_fit_radius;
      support.allocate((p.local_search_radius > 0 ? p.local_search_radius : 5.0) + reach + SupportGrid::kCell);
    }
  }

  // Stance fit (see the header): both sides of node (s, k) have a region near them.
  void fit_stances(const msg::PlanarRegions& regions) {
    const std::size_t nodes = static_cast<std::size_t>(sets) * n_yaw;
    std::fill(fit.begin(), fit.begin() + static_cast<std::ptrdiff_t>(nodes), 1);
    if (!(p.stance_fit_radius > 0) || sets == 0) return;
    support.reset(start_pos.x(), start_pos.y());
    const std::uint32_t count = std::min<std::uint32_t>(regions.count, msg::kMaxRegions);
    for (std::uint32_t i = 0; i < count; ++i) {
      if (regions.regions[i].label == msg::Steppability::kSteppable) support.add(regions.regions[i], p.stance_fit_radius);
    }
    std::uint32_t unfit = 0;
    for (std::uint32_t s = 0; s < sets; ++s) {
      const Vec3& n = normal[s];
      const Vec3 ground = pos[s] - p.nominal_torso_height * n;
      for (std::uint32_t k = 0; k < n_yaw; ++k) {
        const auto node = static_cast<std::int32_t>(s * n_yaw + k);
        const double yaw = yaw_of_node(node), cy = std::cos(yaw), sy = std::sin(yaw);
        bool ok = true;
        for (int f = 0; f < 2 && ok; ++f) {
          const double ly = (f == 0 ? 1.0 : -1.0) * p.stance_half_width;
          const double x = ground.x() - sy * ly, y = ground.y() + cy * ly;
          const double z = ground.z() - (n.x() * (x - ground.x()) + n.y() * (y - ground.y())) / std::max(n.z(), 1e-3);
          ok = support.supports(x, y, z, p.stance_fit_height);
        }
        if (!ok) {
          fit[static_cast<std::size_t>(node)] = 0;
          ++unfit;
        }
      }
    }
    if (unfit == nodes) {  // nothing fits: the test says nothing about this view
      std::fill(fit.begin(), fit.begin() + static_cast<std::ptrdiff_t>(nodes), 1);
      unfit = 0;
    }
    stats.unfit = unfit;
  }

  std::int32_t start_node() const { return static_cast<std::int32_t>(sets * n_yaw); }
  double yaw_of_node(std::int32_t n) const {
    if (n == start_node()) return start_yaw;
    const auto s = static_cast<std::uint32_t>(n) / n_yaw, k = static_cast<std::uint32_t>(n) % n_yaw;
    return math::wrap_angle(yaw0[s] + p.yaw_step * static_cast<double>(k));
  }
  const Vec3& pos_of_node(std::int32_t n) const {
    return n == start_node() ? start_pos : pos[static_cast<std::uint32_t>(n) / n_yaw];
  }
  double metric(const Vec3& a, double ya, const Vec3& b, double yb) const {
    return (a - b).norm() + p.yaw_weight * std::abs(math::wrap_angle(ya - yb));
  }
  double heuristic(std::int32_t n) const { return metric(pos_of_node(n), yaw_of_node(n), goal_pos, goal_yaw); }

  // Builds the node sets: steppable regions in range, merged by node spacing.
  void build_nodes(const msg::PlanarRegions& regions) {
    sets = 0;
    const std::uint32_t count = std::min<std::uint32_t>(regions.count, msg::kMaxRegions);
    double min_x = std::numeric_limits<double>::max(), min_y = min_x;
    double max_x = -min_x, max_y = -min_x;
    // First pass: candidates (kept in pos/normal arrays, compacted by the merge below).
    std::uint32_t cand = 0;
    for (std::uint32_t i = 0; i < count; ++i) {
      const msg::PlanarRegion& r = regions.regions[i];
      if (r.label != msg::Steppability::kSteppable) continue;
      Vec3 n = to_vec(r.normal);
      if (!(n.norm() > 1e-9)) continue;
      n.normalize();
      const Vec3 c = to_vec(r.world_T_region.translation);
      if (p.local_search_radius > 0 && (c - start_pos).head<2>().norm() > p.local_search_radius) continue;
      pos[cand] = c + p.nominal_torso_height * n;
      normal[cand] = n;
      yaw0[cand] = math::yaw_of(to_quat(r.world_T_region.rotation));
      region_index[cand] = i;
      min_x = std::min(min_x, pos[cand].x());
      min_y = std::min(min_y, pos[cand].y());
      max_x = std::max(max_x, pos[cand].x());
      max_y = std::max(max_y, pos[cand].y());
      ++cand;
    }
    if (cand == 0) return;
    // Merge: keep a candidate only when no kept one lies within node_spacing (in order).
    if (p.node_spacing > 0) {
      grid.reset(min_x, min_y, max_x, max_y, p.node_spacing);
      const double s2 = p.node_spacing * p.node_spacing;
      for (std::uint32_t i = 0; i < cand; ++i) {
        bool near = false;
        grid.for_each_near(pos[i].x(), pos[i].y(), [&](std::int32_t k) {
          if ((pos[static_cast<std::size_t>(k)] - pos[i]).squaredNorm() < s2) near = true;
        });
        if (near) continue;
        pos[sets] = pos[i];
        normal[sets] = normal[i];
        yaw0[sets] = yaw0[i];
        region_index[sets] = region_index[i];
        grid.insert(static_cast<std::int32_t>(sets), pos[sets].x(), pos[sets].y());
        ++sets;
      }
    } else {
      sets = cand;
    }
    grid.reset(min_x, min_y, max_x, max_y, p.max_edge_distance);
    for (std::uint32_t i = 0; i < sets; ++i) grid.insert(static_cast<std::int32_t>(i), pos[i].x(), pos[i].y());
  }

  bool touched(std::int32_t n) const { return stamp[static_cast<std::size_t>(n)] == gen; }

  void plan(const msg::PlanarRegions& regions, const msg::PoseData& start, const msg::GoalCommand& goal,
            msg::TorsoPath& path) {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    stats = TorsoSearchStats{};
    path.t_sample = regions.t_sample;
    path.count = 0;
    path.valid = false;
    path.reached_goal = false;
    path.local_goal = start;
    if (!goal.active) {
      stats.status = TorsoSearchStatus::kNoGoal;
      return;
    }
    start_rot = to_quat(start.rotation);
    start_pos = to_vec(start.translation);
    start_yaw = math::yaw_of(start_rot);
    build_nodes(regions);
    stats.regions_used = sets;
    stats.nodes = sets * n_yaw + 1;
    if (sets == 0) {
      stats.status = TorsoSearchStatus::kNoNodes;
      return;
    }
    fit_stances(regions);

    // Goal node: the node nearest the global goal (xy distance + weighted yaw difference).
    const Vec3 goal_xy(goal.x, goal.y, 0.0);
    double best = std::numeric_limits<double>::max();
    std::int32_t goal_node = -1;
    for (std::uint32_t s = 0; s < sets; ++s) {
      const double k_real = math::wrap_angle(goal.yaw - yaw0[s]) / p.yaw_step;
      auto k = static_cast<std::int64_t>(std::lround(k_real)) % static_cast<std::int64_t>(n_yaw);
      if (k < 0) k += n_yaw;
      auto node = static_cast<std::int32_t>(s * n_yaw + static_cast<std::uint32_t>(k));
      if (!fit[static_cast<std::size_t>(node)]) {  // the set's fitting yaw nearest the goal's
        node = -1;
        double least = std::numeric_limits<double>::max();
        for (std::uint32_t m = 0; m < n_yaw; ++m) {
          const auto other = static_cast<std::int32_t>(s * n_yaw + m);
          const double dy = std::abs(math::wrap_angle(yaw_of_node(other) - goal.yaw));
          if (fit[static_cast<std::size_t>(other)] && dy < least) {
            least = dy;
            node = other;
          }
        }
        if (node < 0) continue;
      }
      const double d = (pos[s] - goal_xy).head<2>().norm() +
                       p.yaw_weight * std::abs(math::wrap_angle(yaw_of_node(node) - goal.yaw));
      if (d < best) {
        best = d;
        goal_node = node;
      }
    }
    goal_pos = pos_of_node(goal_node);
    goal_yaw = yaw_of_node(goal_node);
    // The goal is one edge beyond the goal node at most (the floor at the goal itself may be out
    // of view, or merged into a node a node spacing away): then the path ends over the goal.
    const bool goal_in_radius = (goal_pos - goal_xy).head<2>().norm() <= std::max(goal.radius, p.max_edge_distance);

    // A*.
    ++gen;
    if (gen == 0) {  // stamp wrap-around: clear once every 2^32 plans
      std::fill(stamp.begin(), stamp.end(), 0);
      gen = 1;
    }
    heap.clear();
    const std::int32_t s0 = start_node();
    stamp[static_cast<std::size_t>(s0)] = gen;
    g[static_cast<std::size_t>(s0)] = 0;
    parent[static_cast<std::size_t>(s0)] = -1;
    closed[static_cast<std::size_t>(s0)] = 0;
    heap.push({heuristic(s0), 0.0, s0});

    std::int32_t reached = -1;
    std::int32_t nearest = s0;  // expanded node of least heuristic (the partial answer)
    double nearest_h = heuristic(s0);
    bool budget = false;
    bool start_has_edges = false;  // some node other than the start was expanded
    const double dmax2 = p.max_edge_distance * p.max_edge_distance;
    const double lim = p.max_yaw_difference + 1e-9;

    while (!heap.empty()) {
      const HeapEntry top = heap.pop();
      const auto u = static_cast<std::size_t>(top.node);
      if (closed[u] || top.g > g[u]) continue;  // stale entry
      closed[u] = 1;
      if (top.node == goal_node) {
        reached = top.node;
        break;
      }
      const double hu = top.f - top.g;
      if (hu < nearest_h || (hu == nearest_h && top.g < g[static_cast<std::size_t>(nearest)])) {
        nearest_h = hu;
        nearest = top.node;
      }
      if (++stats.expansions >= p.max_expansions) {
        budget = true;
        break;
      }
      if (p.max_time_ms > 0 && (stats.expansions & 31u) == 0 &&
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count() > p.max_time_ms) {
        budget = true;
        break;
      }
      if (top.node != s0) start_has_edges = true;
      const Vec3 pu = pos_of_node(top.node);
      const double yu = yaw_of_node(top.node);
      const double gu = g[u];
      bool overflow = false;
      grid.for_each_near(pu.x(), pu.y(), [&](std::int32_t sj) {
        const auto sjs = static_cast<std::size_t>(sj);
        const double d2 = (pos[sjs] - pu).squaredNorm();
        if (d2 > dmax2) return;
        const double d = std::sqrt(d2);
        const double m_real = math::wrap_angle(yu - yaw0[sjs]) / p.yaw_step;
        const auto m0 = static_cast<std::int64_t>(std::lround(m_real));
        for (std::int64_t dm = -yaw_span; dm <= yaw_span; ++dm) {
          std::int64_t m = (m0 + dm) % static_cast<std::int64_t>(n_yaw);
          if (m < 0) m += n_yaw;
          const auto v = static_cast<std::int32_t>(static_cast<std::uint32_t>(sj) * n_yaw + static_cast<std::uint32_t>(m));
          if (v == top.node) continue;
          ++stats.edges;
          const double dyaw = std::abs(math::wrap_angle(yaw_of_node(v) - yu));
          if (dyaw > lim) continue;
          const double gv = gu + d + p.yaw_weight * dyaw;
          const auto vs = static_cast<std::size_t>(v);
          if (touched(v)) {
            if (closed[vs] || gv >= g[vs]) continue;
          } else {
            stamp[vs] = gen;
            closed[vs] = 0;
          }
          g[vs] = gv;
          parent[vs] = top.node;
          if (!heap.push({gv + heuristic(v), gv, v})) overflow = true;
        }
        // yaw_span may revisit an index when n_yaw is tiny; harmless (the second is not better).
      });
      if (overflow) {
        budget = true;
        break;
      }
    }

    std::int32_t end = reached;
    if (reached >= 0) {
      stats.status = goal_in_radius ? TorsoSearchStatus::kReachedGoal : TorsoSearchStatus::kLocalGoal;
    } else {
      end = nearest;
      stats.status = budget ? TorsoSearchStatus::kBudgetExhausted : TorsoSearchStatus::kGoalUnreachable;
      if (nearest == s0) {
        // No edge from the start at all, or none leads nearer the goal: no path to give.
        if (!start_has_edges && !budget) stats.status = TorsoSearchStatus::kNoNodes;
        return;
      }
    }
    stats.path_cost = g[static_cast<std::size_t>(end)];

    // Reconstruct start -> end.
    std::size_t len = 0;
    for (std::int32_t n = end; n >= 0; n = parent[static_cast<std::size_t>(n)]) chain[len++] = n;
    stats.truncated = len > msg::kMaxTorsoPath;
    const std::size_t keep = std::min(len, msg::kMaxTorsoPath);
    for (std::size_t i = 0; i < keep; ++i) {
      const std::int32_t n = chain[len - 1 - i];
      if (n == s0) {
        path.poses[i] = start;
      } else {
        const std::uint32_t s = static_cast<std::uint32_t>(n) / n_yaw;
        path.poses[i] = to_pose_data(torso_orientation(normal[s], yaw_of_node(n)), pos[s]);
      }
    }
    path.reached_goal = stats.status == TorsoSearchStatus::kReachedGoal && !stats.truncated;
    if (path.reached_goal) end_on_the_goal(goal, end, path.poses[keep - 1]);
    path.count = static_cast<std::uint32_t>(keep);
    path.local_goal = path.poses[keep - 1];
    path.valid = keep >= 2;
  }

  // The goal node stands for the regions merged into it (the torso over the first one's
  // centroid), up to one edge from the goal: a walk that ends within the foothold search's
  // tolerance of it can end outside the goal's radius and never get nearer (the floor at the goal
  // may be out of view, under the robot). The path ends over the goal itself, on the plane of the
  // goal node's torso; the foothold search puts the feet on the regions around it.
  void end_on_the_goal(const msg::GoalCommand& goal, std::int32_t node, msg::PoseData& last) const {
    if (node == start_node()) return;
    const Vec3& n = normal[static_cast<std::uint32_t>(node) / n_yaw];
    if (!(n.z() > 1e-3)) return;
    const Vec3& at = pos_of_node(node);
    const double z = at.z() - (n.x() * (goal.x - at.x()) + n.y() * (goal.y - at.y())) / n.z();
    last.translation = {goal.x, goal.y, z};
  }
};

TorsoSearch::TorsoSearch(const TorsoSearchParams& params) : impl_(std::make_unique<Impl>(params)) {}
TorsoSearch::~TorsoSearch() = default;

const msg::TorsoPath& TorsoSearch::step(const msg::PlanarRegions& regions, const msg::BaseState& state,
                                        const msg::GoalCommand& goal) {
  if (!state.valid) {
    impl_->stats = TorsoSearchStats{};
    impl_->stats.status = TorsoSearchStatus::kInvalidState;
    impl_->out.count = 0;
    impl_->out.valid = false;
    impl_->out.reached_goal = false;
    impl_->out.t_sample = state.t_sample;
    return impl_->out;
  }
  impl_->plan(regions, state.world_T_base, goal, impl_->out);
  impl_->out.t_sample = std::max(regions.t_sample, state.t_sample);
  return impl_->out;
}

void TorsoSearch::plan(const msg::PlanarRegions& regions, const msg::PoseData& start, const msg::GoalCommand& goal,
                       msg::TorsoPath& out) {
  impl_->plan(regions, start, goal, out);
}

const TorsoSearchStats& TorsoSearch::stats() const { return impl_->stats; }
const TorsoSearchParams& TorsoSearch::params() const { return impl_->p; }

}  // namespace quadpips::planning
