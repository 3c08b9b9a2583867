#include "planning/reference/reference.hpp"
#include "common/math/interpolation.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace quadpips::planning::reference {

namespace {

constexpr std::size_t uz(int i) { return static_cast<std::size_t>(i); }
using swing_to::kKnots;
using swing_to::kNx;
using swing_to::StateVector;

using math::smoothstep;

}  // namespace

bool assemble(std::span<const swing_to::TransitionResult> tr, TimeNs t_start, const ReferenceConfig& cfg,
              msg::ReferenceTrajectory& out, AssemblyReport& report, std::size_t new_plan_at) noexcept {
  out.valid = false;
  out.count = 0;
  out.t_sample = t_start;
  report = AssemblyReport{};
  if (tr.empty()) return false;
  for (std::size_t j = 0; j < tr.size(); ++j) {
    if (!tr[j].ok()) {
      report.status = AssemblyStatus::kFailedTransition;
      report.transition = tr[j].transition;
      report.ipopt_status = tr[j].ipopt_status;
      report.request.t_sample = t_start;
      report.request.cause = msg::ReplanCause::kSwingToFailed;
      report.request.transition = tr[j].transition;
      report.request.ipopt_status = tr[j].ipopt_status;
      return false;
    }
    const std::size_t first = j >= new_plan_at && new_plan_at > 0 ? new_plan_at : 0;  // where j's plan starts in tr
    if (tr[j].transition != tr[first].transition + (j - first)) {
      report.status = AssemblyStatus::kNotContiguous;
      report.transition = tr[j].transition;
      return false;
    }
  }
  const std::size_t total = tr.size() * kKnots + 1;
  const std::size_t stride = (total - 1 + (msg::kMaxReferenceKnots - 1) - 1) / (msg::kMaxReferenceKnots - 1);
  report.stride = std::max<std::size_t>(1, stride);
  const double dt = tr[0].dt;
  const double T = dt * kKnots;
  const double b = std::max(cfg.blend, 1e-9);
  std::size_t n = 0;
  for (std::size_t g = 0;; g = std::min(g + report.stride, total - 1)) {  // the last knot always kept
    // Global knot g: transition j, local knot k (the last transition keeps its x_N).
    const std::size_t j = std::min(g / kKnots, tr.size() - 1);
    const int k = static_cast<int>(g - j * kKnots);
    const swing_to::TransitionResult& r = tr[j];
    StateVector x = r.x[uz(k)];
    const double t = static_cast<double>(g) * dt;
    // Junction on the left (start of j) and on the right (end of j).
    if (j > 0) {
      const StateVector d = r.x[0] - tr[j - 1].x[uz(kKnots)];
      const double tj = static_cast<double>(j) * T;
      if (t - tj <= b) x -= 0.5 * (1.0 - smoothstep((t - tj) / b)) * d;
    }
    if (j + 1 < tr.size()) {
      const StateVector d = tr[j + 1].x[0] - r.x[uz(kKnots)];
      const double tj = static_cast<double>(j + 1) * T;
      if (tj - t <= b) x += 0.5 * smoothstep((t - (tj - b)) / b) * d;
    }
    msg::ReferenceKnot& kn = out.knots[n];
    kn.t = t;
    for (int c = 0; c < kNx; ++c) kn.x[uz(c)] = x(c);
    const int ku = std::min(k, kKnots - 1);
    for (int c = 0; c < swing_to::kNu; ++c) kn.u[uz(c)] = r.u[uz(ku)](c);
    if (k == kKnots) {
      for (int c = 12; c < 24; ++c) kn.u[uz(c)] = 0.0;  // at rest at the end
    }
    kn.contact = r.contact[uz(k)];
    ++n;
    if (g == total - 1 || n == msg::kMaxReferenceKnots) break;
  }
  for (std::size_t j = 1; j < tr.size(); ++j)
    report.max_junction_jump = std::max(report.max_junction_jump, (tr[j].x[0] - tr[j - 1].x[uz(kKnots)]).cwiseAbs().maxCoeff());
  out.count = static_cast<std::uint32_t>(n);
  out.valid = n >= 2;
  report.status = out.valid ? AssemblyStatus::kOk : AssemblyStatus::kEmpty;
  return out.valid;
}

void contact_sequence(const msg::ReferenceTrajectory& ref, control::ContactSequence& out) noexcept {
  out.count = 0;
  const double t0 = to_seconds(ref.t_sample);
  const std::size_t n = std::min<std::size_t>(ref.count, msg::kMaxReferenceKnots);
  for (std::size_t i = 0; i < n && out.count < control::ContactSequence::kMaxModes; ++i) {
    if (out.count > 0 && ref.knots[i].contact == out.contact[out.count - 1]) continue;
    out.start[out.count] = t0 + ref.knots[i].t;
    out.contact[out.count] = ref.knots[i].contact;
    ++out.count;
  }
}

void reference_state(const msg::ReferenceTrajectory& ref, double t, StateVector& x) noexcept {
  const std::size_t n = std::min<std::size_t>(ref.count, msg::kMaxReferenceKnots);
  x.setZero();
  if (n == 0) return;
  const double tl = t - to_seconds(ref.t_sample);
  std::size_t i = 0;
  while (i + 2 < n && ref.knots[i + 1].t <= tl) ++i;
  if (n == 1) {
    for (int c = 0; c < kNx; ++c) x(c) = ref.knots[0].x[uz(c)];
    return;
  }
  const auto& a = ref.knots[i];
  const auto& bk = ref.knots[i + 1];
  const double span = bk.t - a.t;
  const double s = span > 0 ? std::clamp((tl - a.t) / span, 0.0, 1.0) : 0.0;
  for (int c = 0; c < kNx; ++c) x(c) = (1.0 - s) * a.x[uz(c)] + s * bk.x[uz(c)];
}

msg::ReplanRequest ReplanMonitor::check(const msg::ReferenceTrajectory& ref, const msg::BaseState& state) const noexcept {
  msg::ReplanRequest q;
  q.t_sample = state.t_sample;
  if (!ref.valid || ref.count == 0) return q;
  const double t = to_seconds(state.t_sample);
  const auto& r = state.world_T_base.rotation;
  const Eigen::Matrix3d R = Eigen::Quaterniond(r[0], r[1], r[2], r[3]).normalized().toRotationMatrix();
  StateVector x;
  reference_state(ref, t, x);
  const Eigen::Vector3d th = control::mpc::euler_zyx(R, x(control::mpc::kIdxEuler));
  const double pitch = th(1), roll = th(2);
  const double e_pitch = pitch - x(control::mpc::kIdxEuler + 1), e_roll = roll - x(control::mpc::kIdxEuler + 2);
  const auto& p = state.world_T_base.translation;
  const double e_pos = (Eigen::Vector3d(p[0], p[1], p[2]) - x.segment<3>(control::mpc::kIdxPos)).norm();
  if (std::fabs(pitch) > cfg_.max_tilt || std::fabs(roll) > cfg_.max_tilt || std::fabs(e_pitch) > cfg_.max_tilt_error ||
      std::fabs(e_roll) > cfg_.max_tilt_error || e_pos > cfg_.max_position_error) {
    q.cause = msg::ReplanCause::kTipping;
    return q;
  }
  const std::size_t n = std::min<std::size_t>(ref.count, msg::kMaxReferenceKnots);
  if (t >= to_seconds(ref.t_sample) + ref.knots[n - 1].t - cfg_.completion_lead) q.cause = msg::ReplanCause::kReferenceCompleted;
  return q;
}

}  // namespace quadpips::planning::reference
