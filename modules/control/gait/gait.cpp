#include "control/gait/gait.hpp"

#include <algorithm>
#include <cmath>

#include "common/config/config.hpp"

namespace quadpips::control {

GaitSchedule::GaitSchedule(const Gait& gait, double t0) : gait_(gait), t0_(t0) {}

void GaitSchedule::set_sequence(const ContactSequence& seq) { seq_ = seq; }

void GaitSchedule::set_gait(const Gait& gait, double t0) {
  gait_ = gait;
  t0_ = t0;
  seq_.count = 0;
}

void GaitSchedule::mode_at(double t, double& begin, double& end, ContactFlags& flags,
                           std::size_t& index) const noexcept {
  const double local = t - t0_;
  const double cycles = std::floor(local / gait_.period);
  const double base = t0_ + cycles * gait_.period;
  double u = local - cycles * gait_.period;
  if (u < 0) u = 0;
  double prev = 0.0;
  for (std::size_t i = 0; i < gait_.count; ++i) {
    if (u < gait_.modes[i].until || i + 1 == gait_.count) {
      begin = base + prev;
      end = base + gait_.modes[i].until;
      flags = gait_.modes[i].contact;
      index = i;
      return;
    }
    prev = gait_.modes[i].until;
  }
  begin = base;
  end = base + gait_.period;
  flags.fill(true);
  index = 0;
}

double GaitSchedule::stand_after_swings(double t) noexcept {
  // Each leg in the air at t keeps its swing (lift-off and touchdown where they were, so the
  // swing's phase runs on) and lands; no leg lifts again. A swing the schedule never ends (a
  // sequence cut off mid-swing) lands within one gait period.
  std::array<double, msg::kLegs> lift{}, land{};
  std::array<bool, msg::kLegs> up{};
  std::array<double, 2 * msg::kLegs + 1> events{};
  std::size_t n = 0;
  double all_down = t;
  for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
    const LegPhase lp = leg_phase(leg, t);
    up[leg] = !lp.contact;
    if (!up[leg]) continue;
    lift[leg] = t - lp.phase * lp.duration;
    land[leg] = t + std::min(lp.time_left, gait_.period);
    events[n++] = lift[leg];
    events[n++] = land[leg];
    all_down = std::max(all_down, land[leg]);
  }
  events[n++] = all_down;
  std::sort(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(n));
  seq_.count = 0;
  for (std::size_t e = 0; e < n; ++e) {
    if (seq_.count > 0 && events[e] <= seq_.start[seq_.count - 1]) continue;
    ContactFlags flags{true, true, true, true};
    for (std::size_t leg = 0; leg < msg::kLegs; ++leg) flags[leg] = !(up[leg] && lift[leg] <= events[e] && events[e] < land[leg]);
    seq_.start[seq_.count] = events[e];
    seq_.contact[seq_.count++] = flags;
  }
  return all_down;
}

ContactFlags GaitSchedule::contact(double t) const noexcept {
  if (seq_.count > 0) {
    std::size_t i = 0;
    while (i + 1 < seq_.count && seq_.start[i + 1] <= t) ++i;
    if (t < seq_.start[0]) return seq_.contact[0];
    return seq_.contact[i];
  }
  double b = 0, e = 0;
  ContactFlags f{};
  std::size_t idx = 0;
  mode_at(t, b, e, f, idx);
  return f;
}

LegPhase GaitSchedule::leg_phase(std::size_t leg, double t) const noexcept {
  // Walk back and forward over mode boundaries until the leg's state changes; bounded by the
  // number of modes (two cycles), so this never loops without end.
  const bool c = contact(t)[leg];
  constexpr double kEps = 1e-9;
  double begin = t, end = t;
  if (seq_.count > 0) {
    std::size_t i = 0;
    while (i + 1 < seq_.count && seq_.start[i + 1] <= t) ++i;
    std::size_t j = i;
    while (j > 0 && seq_.contact[j - 1][leg] == c) --j;
    begin = seq_.start[j];
    std::size_t k = i + 1;
    while (k < seq_.count && seq_.contact[k][leg] == c) ++k;
    end = k < seq_.count ? seq_.start[k] : begin + 1e9;  // holds forever after the last mode
  } else {
    double b = 0, e = 0;
    ContactFlags f{};
    std::size_t idx = 0;
    mode_at(t, b, e, f, idx);
    begin = b;
    end = e;
    for (std::size_t n = 0; n < 2 * Gait::kMaxModes; ++n) {  // extend backwards
      double pb = 0, pe = 0;
      ContactFlags pf{};
      mode_at(begin - kEps, pb, pe, pf, idx);
      if (pf[leg] != c) break;
      begin = pb;
    }
    for (std::size_t n = 0; n < 2 * Gait::kMaxModes; ++n) {  // extend forwards
      double nb = 0, ne = 0;
      ContactFlags nf{};
      mode_at(end + kEps, nb, ne, nf, idx);
      if (nf[leg] != c) break;
      end = ne;
    }
  }
  LegPhase p;
  p.contact = c;
  p.duration = end - begin;
  p.phase = p.duration > 0 ? (t - begin) / p.duration : 0.0;
  p.time_left = end - t;
  return p;
}

void GaitSchedule::contacts_over(double t0, double dt, std::size_t n, ContactFlags* out) const noexcept {
  for (std::size_t k = 0; k < n; ++k) out[k] = contact(t0 + dt * static_cast<double>(k));
}

Gait load_gait(const std::string& yaml_path, const std::string& name) {
  using config::Node;
  const Node root = Node::load_file(yaml_path);
  root.expect_only({"gaits"});
  const Node gaits = root.at("gaits");
  const auto g = gaits.find(name);
  if (!g) gaits.fail("no gait named '" + name + "'");
  g->expect_only({"period", "modes"});
  Gait gait;
  gait.name = name;
  gait.period = g->get_double("period", 0.05, 10.0);
  const Node modes = g->at("modes");
  if (modes.size() == 0 || modes.size() > Gait::kMaxModes) {
    modes.fail("expected 1 to " + std::to_string(Gait::kMaxModes) + " modes");
  }
  double prev = 0.0;
  for (std::size_t i = 0; i < modes.size(); ++i) {
    const Node m = modes[i];
    m.expect_only({"until", "contact"});
    GaitMode gm;
    gm.until = m.get_double("until", 0.0, gait.period);
    if (gm.until <= prev) m.at("until").fail("mode ends must increase");
    const auto feet = m.get_strings("contact", 0);
    int stance = 0;
    for (const auto& f : feet) {
      const char* names[] = {"LF", "RF", "LH", "RH"};
      bool found = false;
      for (std::size_t leg = 0; leg < msg::kLegs; ++leg) {
        if (f == names[leg]) {
          gm.contact[leg] = true;
          found = true;
        }
      }
      if (!found) m.at("contact").fail("unknown foot '" + f + "' (expected LF, RF, LH, RH)");
      ++stance;
    }
    if (stance < 2) m.at("contact").fail("at least two feet must stay on the ground");
    gait.modes[i] = gm;
    prev = gm.until;
  }
  gait.count = modes.size();
  if (std::fabs(prev - gait.period) > 1e-9) {
    modes.fail("the last mode must end at the period (" + std::to_string(gait.period) + " s)");
  }
  return gait;
}

}  // namespace quadpips::control
