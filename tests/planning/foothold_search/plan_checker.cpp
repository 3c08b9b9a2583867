#include "tests/planning/foothold_search/plan_checker.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>

namespace quadpips::planning::check {

namespace {

constexpr double kTol = 1e-9;  // slack for rounding differences between two implementations

Eigen::Vector3d v3(const msg::Vec3f& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

const msg::PlanarRegion* find_region(const msg::PlanarRegions& r, std::uint32_t id) {
  if (id == msg::kNoRegion) return nullptr;
  for (std::uint32_t i = 0; i < r.count; ++i) {
    if (r.regions[i].id == id) return &r.regions[i];
  }
  return nullptr;
}

const char* leg_name(std::size_t leg) {
  static const char* names[4] = {"LF", "RF", "LH", "RH"};
  return names[leg];
}

bool same_foot(const msg::Stance& a, const msg::Stance& b, std::size_t leg) {
  return a.region[leg] == b.region[leg] && (v3(a.foot[leg]) - v3(b.foot[leg])).norm() < 1e-12;
}

unsigned moved_mask(const msg::Stance& a, const msg::Stance& b) {
  unsigned m = 0;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    if (!same_foot(a, b, leg)) m |= 1u << leg;
  }
  return m;
}

}  // namespace

Eigen::Vector3d region_normal(const msg::PlanarRegions& r, std::uint32_t id) {
  const msg::PlanarRegion* g = find_region(r, id);
  if (g == nullptr) return Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d n = v3(g->normal);
  return n.norm() > 1e-9 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::UnitZ();
}

bool nominal_torso(const msg::PlanarRegions& r, const msg::Stance& s, const FootholdSearchParams& p, Torso& out) {
  Eigen::Vector3d nsum = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
  for (std::size_t leg = 0; leg < 4; ++leg) {
    nsum += region_normal(r, s.region[leg]);
    mean += 0.25 * v3(s.foot[leg]);
  }
  if (nsum.norm() < 1e-9) return false;
  out.z = nsum.normalized();
  const Eigen::Vector3d lf = v3(s.foot[0]), rf = v3(s.foot[1]), lh = v3(s.foot[2]), rh = v3(s.foot[3]);
  const Eigen::Vector3d front_minus_hind = 0.5 * ((lf - lh) + (rf - rh));
  const Eigen::Vector3d left_minus_right = 0.5 * ((lf - rf) + (lh - rh));
  // Heading: the mean of the front-hind direction and the left-right direction turned by -90 deg.
  const Eigen::Vector3d heading(front_minus_hind.x() + left_minus_right.y(),
                                front_minus_hind.y() - left_minus_right.x(), 0.0);
  const Eigen::Vector3d xp = heading - heading.dot(out.z) * out.z;
  if (xp.norm() < 1e-9) return false;
  out.x = xp.normalized();
  out.y = out.z.cross(out.x);
  out.p = mean + p.nominal_torso_height * out.z;
  if (p.torso_over_feet) out.p.head<2>() = mean.head<2>();  // above the mean foot, along gravity
  return true;
}

bool in_superquadric(const FootholdSearchParams& p, std::size_t leg, const Eigen::Vector3d& local) {
  const bool front = leg == 0 || leg == 1, left = leg == 0 || leg == 2;
  const Eigen::Vector3d c(front ? p.reach.centre[0] : -p.reach.centre[0],
                          left ? p.reach.centre[1] : -p.reach.centre[1], p.reach.centre[2]);
  double sum = 0;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sum += std::pow(std::abs((local[i] - c[i]) / p.reach.semi_axes[k]), p.reach.exponents[k]);
  }
  return sum <= 1.0 + kTol;
}

namespace {

// The stance's six shape deviations over their bounds in the frame t (front and hind width,
// left and right length, front and hind shear); a bound is broken at >= 1.
std::array<double, 6> shape_deviation(const FootholdSearchParams& p, const msg::Stance& s, const Torso& t) {
  const Eigen::Vector3d lf = v3(s.foot[0]), rf = v3(s.foot[1]), lh = v3(s.foot[2]), rh = v3(s.foot[3]);
  // Width: max_width_error wider, max_narrowing (where set) narrower.
  const auto width = [&](double w) {
    const double rel = w >= p.stance.width ? p.stance.max_width_error : p.stance.narrowing();
    return std::abs(w - p.stance.width) / (rel * p.stance.width);
  };
  const auto length = [&](double l) { return std::abs(l - p.stance.length) / (p.stance.max_length_error * p.stance.length); };
  // Shear: the left feet's lead over the right ones along the heading, front and hind pair.
  const auto shear = [&](double d) { return p.stance.max_shear > 0.0 ? std::abs(d) / (p.stance.max_shear * p.stance.length) : 0.0; };
  return {width(t.y.dot(lf - rf)), width(t.y.dot(lh - rh)), length(t.x.dot(lf - lh)),
          length(t.x.dot(rf - rh)), shear(t.x.dot(lf - rf)), shear(t.x.dot(lh - rh))};
}

}  // namespace

bool stable(const FootholdSearchParams& p, const msg::Stance& s, const Torso& t) {
  for (const double d : shape_deviation(p, s, t)) {
    if (d >= 1.0 + kTol) return false;
  }
  return true;
}

bool stable_after(const FootholdSearchParams& p, const msg::Stance& a, const Torso& ta, const msg::Stance& b,
                  const Torso& tb) {
  const std::array<double, 6> db = shape_deviation(p, b, tb), da = shape_deviation(p, a, ta),
                              da_in_b = shape_deviation(p, a, tb);
  for (std::size_t i = 0; i < db.size(); ++i) {
    const bool a_broke = da[i] >= 1.0 - kTol;
    if (db[i] >= 1.0 + kTol && !(a_broke && db[i] <= std::max(da[i], da_in_b[i]) + kTol)) return false;
  }
  return true;
}

double pose_clearance(const msg::PlanarRegion& g);

// How far the pose lies inside the region's real edges; the boundary where the region does not say.
double real_edge_clearance(const msg::PlanarRegion& g) {
  return g.edge_clearance >= 0.0 ? g.edge_clearance : pose_clearance(g);
}

double edge_cost(const msg::PlanarRegions& r, const FootholdSearchParams& p, const Torso& ta, const Torso& tb,
                 const msg::Stance& a, const msg::Stance& b) {
  double c = (tb.p - ta.p).norm() + p.step_cost;
  // A touchdown nearer its region's real edges than preferred_clearance (the boundary where the
  // region does not say).
  for (std::size_t leg = 0; leg < 4 && p.clearance_cost > 0.0; ++leg) {
    if (same_foot(a, b, leg)) continue;
    const msg::PlanarRegion* g = find_region(r, b.region[leg]);
    if (g == nullptr) continue;
    c += p.clearance_cost * std::max(0.0, p.preferred_clearance - real_edge_clearance(*g));
  }
  // Ideal lateral place of foot i: +-w/2 across the torso frame, left positive.
  for (std::size_t leg = 0; leg < 4; ++leg) {
    const double iy = (leg % 2 == 0 ? 0.5 : -0.5) * p.stance.width;
    c += p.stance_cost * std::abs(tb.y.dot(v3(b.foot[leg]) - tb.p) - iy);
  }
  // Two feet moved: the difference of their steps.
  std::vector<std::size_t> moved;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    if (!same_foot(a, b, leg)) moved.push_back(leg);
  }
  if (moved.size() == 2) {
    const Eigen::Vector3d d = (v3(b.foot[moved[0]]) - v3(a.foot[moved[0]])) - (v3(b.foot[moved[1]]) - v3(a.foot[moved[1]]));
    c += p.sync_cost * d.head<2>().norm();
  }
  // Heading change: the angle between the x axes' horizontal directions.
  const Eigen::Vector2d ha = ta.x.head<2>().normalized(), hb = tb.x.head<2>().normalized();
  c += p.yaw_cost * std::acos(std::clamp(ha.dot(hb), -1.0, 1.0));
  return c;
}

double pose_clearance(const msg::PlanarRegion& g) {
  // The pose is the origin of the region's frame; boundary counter-clockwise in that frame.
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = g.n_vertices;
  if (n < 3) return -best;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a(g.boundary[i][0], g.boundary[i][1]), b(g.boundary[(i + 1) % n][0], g.boundary[(i + 1) % n][1]);
    const Eigen::Vector2d e = b - a;
    if (e.norm() < 1e-12) continue;
    const Eigen::Vector2d inward(-e.y(), e.x());
    best = std::min(best, inward.normalized().dot(-a));
  }
  return best;
}

std::vector<unsigned> gait_sets(Gait gait, bool acyclic) {
  const unsigned lf = 1, rf = 2, lh = 4, rh = 8;
  if (acyclic) return {lf | rh, rf | lh, lf, rf, lh, rh};
  if (gait == Gait::kStaticWalk) return {lh, lf, rh, rf};
  return {lf | rh, rf | lh};
}

namespace {

// The heading of a torso's x axis against a goal pose's x axis (rad, in [0, pi]).
double heading_error(const Torso& t, const msg::PoseData& goal) {
  const Eigen::Quaterniond q(goal.rotation[0], goal.rotation[1], goal.rotation[2], goal.rotation[3]);
  const Eigen::Vector3d gx = q.normalized().toRotationMatrix().col(0);
  const Eigen::Vector2d a = t.x.head<2>().normalized(), b = gx.head<2>().normalized();
  return std::acos(std::clamp(a.dot(b), -1.0, 1.0));
}

}  // namespace

double support_offset(const msg::Stance& a, unsigned moved, const Eigen::Vector3d& torso) {
  std::size_t stance[4] = {};
  std::size_t n = 0;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    if (!(moved & (1u << leg))) stance[n++] = leg;
  }
  if (n != 2) return 0.0;
  const Eigen::Vector2d p0 = v3(a.foot[stance[0]]).head<2>(), p1 = v3(a.foot[stance[1]]).head<2>();
  const Eigen::Vector2d q = torso.head<2>() - p0;
  if ((p1 - p0).norm() < 1e-9) return q.norm();
  const Eigen::Vector2d d = (p1 - p0).normalized();
  return (q - q.dot(d) * d).norm();
}

namespace {

// The checks of one transition; nullptr when valid, else the reason (detail, when given, gets
// the numbers). Kept allocation-free on the valid and the plain-rejection paths: the oracle
// calls it for every candidate.
const char* transition_error(const msg::PlanarRegions& r, const FootholdSearchParams& p, const msg::Stance& a,
                             const msg::Stance& b, unsigned moved, const msg::PoseData& goal, std::string* detail) {
  if (moved == 0) return "no foot moved";
  Torso ta, tb;
  if (!nominal_torso(r, a, p, ta)) return "degenerate stance before the transition";
  // Reach from the lift-off stance's torso (the paper), or the touchdown stance's.
  const bool tb_ok = nominal_torso(r, b, p, tb);
  if (p.reach_at_touchdown && !tb_ok) return "degenerate stance after the transition";
  const Torso& tr = p.reach_at_touchdown ? tb : ta;
  for (std::size_t leg = 0; leg < 4; ++leg) {
    if (!b.in_contact[leg]) return "a foot is not in contact in a full stance";
    if (!(moved & (1u << leg))) {
      if (!same_foot(a, b, leg)) return "a foot moved but is not in the swing set";
      continue;
    }
    const msg::PlanarRegion* g = find_region(r, b.region[leg]);
    if (g == nullptr) return "a swing foot touches down on no region";
    if (g->label != msg::Steppability::kSteppable) return "a swing foot lands on a non-steppable region";
    if ((v3(b.foot[leg]) - v3(g->world_T_region.translation)).norm() > 1e-9) {
      return "a foothold is not its region's pose";
    }
    if (b.region[leg] == a.region[leg]) return "a swing foot lands on the region it lifted off";
    if (p.min_clearance > 0.0 && pose_clearance(*g) < p.min_clearance - kTol) return "a touchdown region is too small for the margin";
    if (p.min_edge_clearance > 0.0 && real_edge_clearance(*g) < p.min_edge_clearance - kTol) {
      return "a touchdown lies nearer its region's real edges than min_edge_clearance";
    }
    for (std::size_t o = 0; o < 4; ++o) {
      if (o != leg && b.region[o] != msg::kNoRegion && b.region[o] == b.region[leg]) {
        return "two feet share a region";
      }
    }
    const Eigen::Vector3d d = v3(b.foot[leg]) - tr.p;
    const Eigen::Vector3d local(tr.x.dot(d), tr.y.dot(d), tr.z.dot(d));
    if (!in_superquadric(p, leg, local)) {
      if (detail != nullptr) {
        std::ostringstream s;
        s << leg_name(leg) << " at " << local.transpose() << " in the torso frame";
        *detail = s.str();
      }
      return "a touchdown lies outside its superquadric";
    }
    const double swing = (v3(b.foot[leg]) - v3(a.foot[leg])).norm();
    if (swing > p.max_swing_distance + kTol) {
      if (detail != nullptr) *detail = std::string(leg_name(leg)) + " swings " + std::to_string(swing) + " m";
      return "a swing is longer than d_max_swing";
    }
  }
  if (!tb_ok) return "degenerate stance after the transition";
  if (!stable_after(p, a, ta, b, tb)) return "the stance after the transition breaks a stance-stability bound, or one the stance before broke further";
  if (p.max_support_offset > 0.0 &&
      std::max(support_offset(a, moved, ta.p), support_offset(a, moved, tb.p)) > p.max_support_offset + kTol) {
    return "a torso of a two-foot swing lies off the stance feet's line by more than max_support_offset";
  }
  if (p.max_heading_error > 0.0) {
    const double eb = heading_error(tb, goal);
    if (eb > p.max_heading_error + kTol && eb > heading_error(ta, goal) + kTol) {
      return "the stance turns away from the local goal's heading past max_heading_error";
    }
  }
  return nullptr;
}

}  // namespace

std::string check_transition(const msg::PlanarRegions& r, const FootholdSearchParams& p, const msg::Stance& a,
                             const msg::Stance& b, unsigned moved, const msg::PoseData& goal) {
  std::string detail;
  const char* e = transition_error(r, p, a, b, moved, goal, &detail);
  if (e == nullptr) return {};
  return detail.empty() ? std::string(e) : std::string(e) + " (" + detail + ")";
}

Report check_sequence(const msg::PlanarRegions& r, const FootholdSearchParams& p, const msg::PoseData& goal,
                      const std::vector<msg::Stance>& seq) {
  Report rep;
  const Eigen::Vector3d gp = v3(goal.translation);
  const auto sets = gait_sets(p.gait, p.acyclic);
  Torso prev;
  if (seq.empty() || !nominal_torso(r, seq[0], p, prev)) {
    rep.error = "empty or degenerate sequence";
    return rep;
  }
  rep.goal_distance = (prev.p - gp).norm();
  for (std::size_t k = 1; k < seq.size(); ++k) {
    if (rep.goal_distance <= p.goal_tolerance) break;
    const unsigned m = moved_mask(seq[k - 1], seq[k]);
    const std::string e = check_transition(r, p, seq[k - 1], seq[k], m, goal);
    if (!e.empty()) {
      rep.error = "transition " + std::to_string(k) + ": " + e;
      return rep;
    }
    Torso t;
    nominal_torso(r, seq[k], p, t);
    rep.cost += edge_cost(r, p, prev, t, seq[k - 1], seq[k]);
    rep.goal_distance = (t.p - gp).norm();
    prev = t;
    (void)sets;
  }
  return rep;
}

namespace {
Report check_plan_in_mode(const msg::PlanarRegions& r, const FootholdSearchParams& p, const FootholdRequest& req,
                          const msg::FootholdPlan& plan) {
  Report rep;
  std::ostringstream err;
  if (plan.count == 0 || plan.count > msg::kMaxStances) {
    rep.error = "plan has " + std::to_string(plan.count) + " stances";
    return rep;
  }
  for (std::size_t leg = 0; leg < 4; ++leg) {
    if (!same_foot(plan.stances[0], req.start, leg)) {
      rep.error = std::string("first stance is not the start (") + leg_name(leg) + ")";
      return rep;
    }
  }
  const Eigen::Vector3d gp = v3(req.local_goal.translation);
  const auto sets = gait_sets(p.gait, p.acyclic);
  Torso prev;
  if (!nominal_torso(r, plan.stances[0], p, prev)) {
    rep.error = "degenerate start stance";
    return rep;
  }
  std::vector<double> dist{(prev.p - gp).norm()};
  for (std::uint32_t k = 1; k < plan.count; ++k) {
    const msg::Stance& a = plan.stances[k - 1];
    const msg::Stance& b = plan.stances[k];
    const unsigned m = moved_mask(a, b);
    std::string e = check_transition(r, p, a, b, m, req.local_goal);
    if (e.empty()) {
      if (p.acyclic) {
        if (std::find(sets.begin(), sets.end(), m) == sets.end()) e = "swing set not allowed in acyclic mode";
      } else if (k == 1) {
        const auto it = std::find(sets.begin(), sets.end(), m);
        if (it == sets.end()) {
          e = "first swing set is not one of the gait's";
        } else {
          rep.first_phase = static_cast<int>(it - sets.begin());
          if (req.first_phase >= 0 && rep.first_phase != req.first_phase) e = "first swing set is not the requested phase";
        }
      } else if (m != sets[static_cast<std::size_t>(rep.first_phase + static_cast<int>(k) - 1) % sets.size()]) {
        e = "swing set breaks the gait's contact sequence";
      }
    }
    Torso t;
    if (e.empty()) {
      nominal_torso(r, b, p, t);
      const Eigen::Vector3d tp = v3(b.torso.translation);
      const Eigen::Quaterniond q(b.torso.rotation[0], b.torso.rotation[1], b.torso.rotation[2], b.torso.rotation[3]);
      const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
      if ((tp - t.p).norm() > 1e-9) {
        e = "stance torso position is not the nominal torso";
      } else if ((R.col(0) - t.x).norm() > 1e-6 || (R.col(2) - t.z).norm() > 1e-6) {
        e = "stance torso orientation is not the nominal torso's";
      }
    }
    if (!e.empty()) {
      rep.error = "transition " + std::to_string(k) + ": " + e;
      return rep;
    }
    rep.cost += edge_cost(r, p, prev, t, a, b);
    dist.push_back((t.p - gp).norm());
    prev = t;
  }
  rep.goal_distance = dist.back();
  if (plan.status == msg::PlanStatus::kReachedGoal) {
    if (rep.goal_distance > p.goal_tolerance + kTol) {
      err << "status reached goal but the last torso is " << rep.goal_distance << " m from q_LG";
      rep.error = err.str();
    }
    for (std::size_t k = 0; k + 1 < dist.size(); ++k) {
      if (dist[k] <= p.goal_tolerance - kTol) rep.error = "plan goes on after reaching the goal";
    }
  } else {
    for (double d : dist) {
      if (d <= p.goal_tolerance - kTol) rep.error = "plan not marked reached but a stance is within the goal tolerance";
    }
  }
  return rep;
}
}  // namespace

Report check_plan(const msg::PlanarRegions& r, const FootholdSearchParams& p, const FootholdRequest& req,
                  const msg::FootholdPlan& plan) {
  Report rep = check_plan_in_mode(r, p, req, plan);
  if (!rep.error.empty() && !p.acyclic && p.acyclic_when_stuck) {
    // The search's acyclic retry: then the plan must hold as an acyclic one.
    FootholdSearchParams q = p;
    q.acyclic = true;
    Report retry = check_plan_in_mode(r, q, req, plan);
    if (retry.error.empty()) return retry;
  }
  return rep;
}

OracleResult exhaustive(const msg::PlanarRegions& r, const FootholdSearchParams& p, const FootholdRequest& req,
                        int max_transitions) {
  OracleResult res;
  res.cost = std::numeric_limits<double>::infinity();
  const auto sets = gait_sets(p.gait, p.acyclic);
  const Eigen::Vector3d gp = v3(req.local_goal.translation);
  std::vector<const msg::PlanarRegion*> steppable;
  for (std::uint32_t i = 0; i < r.count; ++i) {
    if (r.regions[i].label == msg::Steppability::kSteppable) steppable.push_back(&r.regions[i]);
  }
  // phase: index of the next swing set (-1: any, at the start of a cyclic search).
  std::function<void(const msg::Stance&, const Torso&, int, double, int)> dfs =
      [&](const msg::Stance& a, const Torso& ta, int phase, double g, int depth) {
        ++res.sequences;
        const double d = (ta.p - gp).norm();
        if (d <= p.goal_tolerance) {
          if (g < res.cost) {
            res.cost = g;
            res.transitions = depth;
          }
          return;
        }
        if (depth >= max_transitions) return;
        if (g + std::max(0.0, d - p.goal_tolerance) >= res.cost) return;  // exact bound
        for (std::size_t si = 0; si < sets.size(); ++si) {
          if (!p.acyclic && phase >= 0 && static_cast<int>(si) != phase) continue;
          const unsigned w = sets[si];
          const int next = p.acyclic ? 0 : static_cast<int>((si + 1) % sets.size());
          std::vector<std::size_t> legs;
          for (std::size_t leg = 0; leg < 4; ++leg) {
            if (w & (1u << leg)) legs.push_back(leg);
          }
          std::function<void(std::size_t, msg::Stance&)> place = [&](std::size_t i, msg::Stance& b) {
            if (i == legs.size()) {
              if (transition_error(r, p, a, b, w, req.local_goal, nullptr) != nullptr) return;
              Torso tb;
              nominal_torso(r, b, p, tb);
              dfs(b, tb, next, g + edge_cost(r, p, ta, tb, a, b), depth + 1);
              return;
            }
            for (const msg::PlanarRegion* reg : steppable) {
              b.foot[legs[i]] = reg->world_T_region.translation;
              b.region[legs[i]] = reg->id;
              place(i + 1, b);
            }
            b.foot[legs[i]] = a.foot[legs[i]];
            b.region[legs[i]] = a.region[legs[i]];
          };
          msg::Stance b = a;
          place(0, b);
        }
      };
  Torso t0;
  if (!nominal_torso(r, req.start, p, t0)) return res;
  dfs(req.start, t0, p.acyclic ? 0 : req.first_phase, 0.0, 0);
  return res;
}

}  // namespace quadpips::planning::check
