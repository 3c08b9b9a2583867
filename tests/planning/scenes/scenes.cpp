#include "tests/planning/scenes/scenes.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include "common/testing/source_tree.hpp"

namespace quadpips::planning::scenes {

namespace {

constexpr double kPi = std::numbers::pi;

msg::Quatd yaw_quat(double yaw) { return {std::cos(0.5 * yaw), 0.0, 0.0, std::sin(0.5 * yaw)}; }

double round_to(double v, double step) { return std::round(v / step) * step; }

}  // namespace

std::string planning_config_path() { return ::quadpips::testing::source_path("config/planning.yaml"); }

std::string planning_config_path_or_source_tree() {
  const std::string path = planning_config_path();
  std::ifstream f(path);
  return f.good() ? path : std::string();
}

msg::PoseData pose_xy_yaw(double x, double y, double z, double yaw) {
  msg::PoseData p;
  p.rotation = yaw_quat(yaw);
  p.translation = {x, y, z};
  return p;
}

std::uint32_t add_region(msg::PlanarRegions& r, double cx, double cy, double cz, double yaw,
                         const std::vector<std::array<double, 2>>& vertices, msg::Steppability label) {
  if (r.count >= msg::kMaxRegions) throw std::runtime_error("scene: more than kMaxRegions regions");
  if (vertices.size() < 3 || vertices.size() > msg::kMaxRegionVertices) {
    throw std::runtime_error("scene: a region needs 3..kMaxRegionVertices vertices");
  }
  msg::PlanarRegion& g = r.regions[r.count];
  g = msg::PlanarRegion{};
  g.id = 1000 + r.count;
  g.world_T_region = pose_xy_yaw(cx, cy, cz, yaw);
  g.normal = {0.0, 0.0, 1.0};
  g.n_vertices = static_cast<std::uint8_t>(vertices.size());
  double area = 0;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    g.boundary[i] = vertices[i];
    const auto& a = vertices[i];
    const auto& b = vertices[(i + 1) % vertices.size()];
    area += a[0] * b[1] - b[0] * a[1];
  }
  g.area = 0.5 * area;
  if (g.area <= 0) throw std::runtime_error("scene: region vertices must be counter-clockwise");
  g.support = 100;
  g.label = label;
  ++r.count;
  return g.id;
}

std::uint32_t add_rect(msg::PlanarRegions& r, double cx, double cy, double cz, double yaw, double size_x,
                       double size_y) {
  const double hx = 0.5 * size_x, hy = 0.5 * size_y;
  return add_region(r, cx, cy, cz, yaw, {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}});
}

void add_tiles(msg::PlanarRegions& r, double x0, double x1, double y0, double y1, double z, double tile) {
  const auto nx = static_cast<int>(std::floor((x1 - x0) / tile + 1e-6)) + 1;
  const auto ny = static_cast<int>(std::floor((y1 - y0) / tile + 1e-6)) + 1;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) add_rect(r, x0 + tile * i, y0 + tile * j, z, 0.0, tile, tile);
  }
}

std::uint32_t add_world_polygon(msg::PlanarRegions& r, const std::vector<std::array<double, 2>>& corners,
                                double z, double yaw) {
  // Area centroid (shoelace).
  double a = 0, cx = 0, cy = 0;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    const auto& p = corners[i];
    const auto& q = corners[(i + 1) % corners.size()];
    const double cr = p[0] * q[1] - q[0] * p[1];
    a += cr;
    cx += (p[0] + q[0]) * cr;
    cy += (p[1] + q[1]) * cr;
  }
  cx /= 3.0 * a;
  cy /= 3.0 * a;
  const double c = std::cos(yaw), s = std::sin(yaw);
  std::vector<std::array<double, 2>> local;
  for (const auto& p : corners) {
    const double dx = p[0] - cx, dy = p[1] - cy;
    local.push_back({c * dx + s * dy, -s * dx + c * dy});
  }
  return add_region(r, cx, cy, z, yaw, local);
}

int region_index(const msg::PlanarRegions& r, std::uint32_t id) {
  for (std::uint32_t i = 0; i < r.count; ++i) {
    if (r.regions[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

msg::Stance snap_stance(const msg::PlanarRegions& r, double x, double y, double yaw, double half_length,
                        double half_width) {
  msg::Stance s;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  const std::array<std::array<double, 2>, 4> local{
      {{half_length, half_width}, {half_length, -half_width}, {-half_length, half_width}, {-half_length, -half_width}}};
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const double fx = x + c * local[leg][0] - sn * local[leg][1];
    const double fy = y + sn * local[leg][0] + c * local[leg][1];
    double best = std::numeric_limits<double>::max();
    for (std::uint32_t i = 0; i < r.count; ++i) {
      const auto& t = r.regions[i].world_T_region.translation;
      const double d = std::hypot(t[0] - fx, t[1] - fy);
      if (d < best) {
        best = d;
        s.foot[leg] = t;
        s.region[leg] = r.regions[i].id;
      }
    }
    s.in_contact[leg] = true;
  }
  double mx = 0, my = 0, mz = 0;
  for (const auto& f : s.foot) {
    mx += 0.25 * f[0];
    my += 0.25 * f[1];
    mz += 0.25 * f[2];
  }
  s.torso = pose_xy_yaw(mx, my, mz, yaw);
  return s;
}

namespace {

std::unique_ptr<Scene> make(const std::string& name, const std::string& robot) {
  auto s = std::make_unique<Scene>();
  s->name = name;
  s->robot = robot;
  return s;
}

msg::GoalCommand goal_at(double x, double y, double yaw, double radius) {
  msg::GoalCommand g;
  g.x = x;
  g.y = y;
  g.yaw = yaw;
  g.radius = radius;
  g.active = true;
  return g;
}

constexpr double kGo2Height = 0.325;  // planning.yaml's nominal torso height
constexpr double kGo2HalfLength = 0.175, kGo2HalfWidth = 0.125;

// The staggered trot that fits a 0.15 m lattice (see stepping_stones): one stance per entry.
std::vector<msg::Stance> lattice_trot(const msg::PlanarRegions& r, double x_end) {
  const double pitch = 0.15;
  std::array<std::array<double, 2>, 4> f{{{0.30, 0.15}, {0.45, -0.15}, {0.0, 0.15}, {0.0, -0.15}}};
  std::vector<msg::Stance> path;
  auto snap = [&]() {
    msg::Stance s;
    for (std::size_t leg = 0; leg < 4; ++leg) {
      s.in_contact[leg] = true;
      bool found = false;
      for (std::uint32_t i = 0; i < r.count; ++i) {
        const auto& t = r.regions[i].world_T_region.translation;
        if (std::hypot(t[0] - f[leg][0], t[1] - f[leg][1]) < 1e-6) {
          s.foot[leg] = t;
          s.region[leg] = r.regions[i].id;
          found = true;
        }
      }
      if (!found) throw std::runtime_error("lattice_trot: a path stone is missing");
    }
    path.push_back(s);
  };
  snap();
  for (int k = 0; path.size() < msg::kMaxStances; ++k) {
    const std::array<std::size_t, 2> legs = (k % 2 == 0) ? std::array<std::size_t, 2>{0, 3} : std::array<std::size_t, 2>{1, 2};
    for (std::size_t leg : legs) f[leg][0] += pitch;
    if (std::max(f[0][0], f[1][0]) > x_end + 1e-9) break;
    snap();
  }
  return path;
}

// A 0.15 m lattice of 0.12 m stones; the two rows y = +-0.15 are always kept (they carry the
// given path), the other lattice points as chosen by `keep`.
template <class Keep>
void add_lattice(msg::PlanarRegions& r, int nx, int ny, double x0, Keep keep) {
  const double pitch = 0.15, stone = 0.12;
  for (int i = 0; i < nx; ++i) {
    for (int j = -ny; j <= ny; ++j) {
      const double x = x0 + pitch * i, y = pitch * j;
      if (j == 1 || j == -1 || keep(i, j)) add_rect(r, round_to(x, 1e-9), y, 0.0, 0.0, stone, stone);
    }
  }
}

}  // namespace

std::unique_ptr<Scene> flat_ground() {
  auto s = make("flat_ground", "go2");
  add_tiles(s->regions, -0.40, 2.20, -0.50, 0.50, 0.0, 0.10);
  s->start_torso = pose_xy_yaw(0.0, 0.0, kGo2Height, 0.0);
  s->start = snap_stance(s->regions, 0.0, 0.0, 0.0, kGo2HalfLength, kGo2HalfWidth);
  s->goal = goal_at(1.8, 0.0, 0.0, 0.30);
  return s;
}

std::unique_ptr<Scene> stepping_stones(std::uint32_t seed) {
  auto s = make("stepping_stones", "go2");
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  add_lattice(s->regions, 19, 4, -0.30, [&](int, int) { return u(rng) < 0.35; });
  s->given_path = lattice_trot(s->regions, 2.4);
  s->start = s->given_path.front();
  s->start_torso = pose_xy_yaw(0.1875, 0.0, kGo2Height, 0.0);
  s->goal = goal_at(2.0, 0.0, 0.0, 0.30);
  return s;
}

std::unique_ptr<Scene> gap() {
  auto s = make("gap", "go2");
  add_tiles(s->regions, -0.15, 0.45, -0.20, 0.20, 0.0, 0.10);  // a small ledge, edge at x = 0.5
  add_tiles(s->regions, 1.15, 2.05, -0.40, 0.40, 0.0, 0.10);   // edge at x = 1.1: a 0.6 m gap
  s->start_torso = pose_xy_yaw(0.15, 0.0, kGo2Height, 0.0);
  s->start = snap_stance(s->regions, 0.15, 0.0, 0.0, kGo2HalfLength, kGo2HalfWidth);
  s->goal = goal_at(1.65, 0.0, 0.0, 0.30);
  return s;
}

std::unique_ptr<Scene> winding_beam() {
  auto s = make("winding_beam", "go2");
  add_tiles(s->regions, -0.60, 0.30, -0.40, 0.40, 0.0, 0.10);  // start platform, edge x = 0.35
  // Beam centre line y = A (1 - cos(2 pi u)) / 2, x = x0 + L u: leaves and rejoins the straight
  // start-goal line tangentially and bulges A = 0.8 m away from it.
  const double x0 = 0.35, len = 2.4, amp = 0.8, width = 0.45;
  auto centre = [&](double uu) {
    return std::array<double, 2>{x0 + len * uu, 0.5 * amp * (1.0 - std::cos(2.0 * kPi * uu))};
  };
  // Arc-length table.
  const int fine = 2000;
  std::vector<double> arc(fine + 1, 0.0);
  for (int i = 1; i <= fine; ++i) {
    const auto a = centre(static_cast<double>(i - 1) / fine), b = centre(static_cast<double>(i) / fine);
    arc[static_cast<std::size_t>(i)] = arc[static_cast<std::size_t>(i - 1)] + std::hypot(b[0] - a[0], b[1] - a[1]);
  }
  const double total = arc.back();
  const int segments = static_cast<int>(std::round(total / 0.10));
  auto at_arc = [&](double sarc) {
    const auto it = std::lower_bound(arc.begin(), arc.end(), sarc);
    const auto i = static_cast<double>(std::min<std::ptrdiff_t>(it - arc.begin(), fine));
    return i / fine;
  };
  auto frame = [&](double uu, std::array<double, 2>& c, std::array<double, 2>& n, double& yaw) {
    c = centre(uu);
    const double dx = len, dy = 0.5 * amp * 2.0 * kPi * std::sin(2.0 * kPi * uu);
    yaw = std::atan2(dy, dx);
    n = {-std::sin(yaw), std::cos(yaw)};
  };
  for (int i = 0; i <= 40; ++i) s->centreline.push_back(centre(i / 40.0));
  const std::array<double, 5> off{-0.5 * width, -0.25 * width, 0.0, 0.25 * width, 0.5 * width};
  for (int k = 0; k < segments; ++k) {
    const double ua = at_arc(total * k / segments), ub = at_arc(total * (k + 1) / segments);
    std::array<double, 2> ca, na, cb, nb;
    double ya = 0, yb = 0, ym = 0;
    frame(ua, ca, na, ya);
    frame(ub, cb, nb, yb);
    std::array<double, 2> cm, nm;
    frame(0.5 * (ua + ub), cm, nm, ym);
    for (std::size_t j = 0; j + 1 < off.size(); ++j) {
      const std::vector<std::array<double, 2>> quad{
          {ca[0] + off[j] * na[0], ca[1] + off[j] * na[1]},
          {cb[0] + off[j] * nb[0], cb[1] + off[j] * nb[1]},
          {cb[0] + off[j + 1] * nb[0], cb[1] + off[j + 1] * nb[1]},
          {ca[0] + off[j + 1] * na[0], ca[1] + off[j + 1] * na[1]}};
      add_world_polygon(s->regions, quad, 0.0, ym);
    }
  }
  add_tiles(s->regions, 2.80, 3.40, -0.40, 0.40, 0.0, 0.10);  // goal platform, edge x = 2.75
  // Isolated stones on the straight start-goal line, too far apart (and from the beam) to use.
  add_rect(s->regions, 1.20, 0.0, 0.0, 0.0, 0.15, 0.15);
  add_rect(s->regions, 1.95, 0.0, 0.0, 0.0, 0.15, 0.15);
  s->start_torso = pose_xy_yaw(-0.15, 0.0, kGo2Height, 0.0);
  s->start = snap_stance(s->regions, -0.15, 0.0, 0.0, kGo2HalfLength, kGo2HalfWidth);
  s->goal = goal_at(3.15, 0.0, 0.0, 0.30);
  return s;
}

std::unique_ptr<Scene> parallel_beams() {
  auto s = make("parallel_beams", "anymal_c");
  add_tiles(s->regions, -1.35, -0.15, -0.75, 0.75, 0.0, 0.15);  // start platform, edge x = -0.075
  // Two 2.0 x 0.2 m planks, centre lines 0.85 m apart, from x = 0 to 2, in 20 tiles each.
  const int n = 20;
  const double piece = 2.0 / n;
  for (int side = -1; side <= 1; side += 2) {
    for (int i = 0; i < n; ++i) add_rect(s->regions, piece * (i + 0.5), 0.425 * side, 0.0, 0.0, piece, 0.2);
  }
  add_tiles(s->regions, 2.15, 3.05, -0.75, 0.75, 0.0, 0.15);  // goal platform, edge x = 2.075
  s->start_torso = pose_xy_yaw(-0.75, 0.0, 0.55, 0.0);
  s->start = snap_stance(s->regions, -0.75, 0.0, 0.0, 0.435, 0.30);
  s->goal = goal_at(2.6, 0.0, 0.0, 0.30);
  return s;
}

std::unique_ptr<Scene> sparse_stones_300(std::uint32_t seed) {
  auto s = make("sparse_stones_300", "go2");
  // 29 x 15 lattice (435 points): the two path rows (58) plus 242 of the other 377, drawn.
  const int nx = 29, ny = 7;
  std::vector<int> others;
  for (int i = 0; i < nx; ++i) {
    for (int j = -ny; j <= ny; ++j) {
      if (j != 1 && j != -1) others.push_back(i * 100 + j);
    }
  }
  std::mt19937 rng(seed);
  std::shuffle(others.begin(), others.end(), rng);
  others.resize(242);
  std::sort(others.begin(), others.end());
  add_lattice(s->regions, nx, ny, -0.30,
              [&](int i, int j) { return std::binary_search(others.begin(), others.end(), i * 100 + j); });
  if (s->regions.count != 300) throw std::runtime_error("sparse_stones_300: expected 300 regions");
  s->given_path = lattice_trot(s->regions, 3.9);
  s->start = s->given_path.front();
  s->start_torso = pose_xy_yaw(0.1875, 0.0, kGo2Height, 0.0);
  s->goal = goal_at(3.6, 0.0, 0.0, 0.30);
  return s;
}

}  // namespace quadpips::planning::scenes
