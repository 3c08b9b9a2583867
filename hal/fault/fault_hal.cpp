#include "hal/fault/fault_hal.hpp"

#include <limits>

namespace quadpips::hal {

bool FaultInjectionHal::add(const Fault& f) {
  if (n_ >= kMaxFaults) return false;
  faults_[n_++] = f;
  return true;
}

bool FaultInjectionHal::active(Fault::Kind k, const Fault** which) const {
  for (std::size_t i = 0; i < n_; ++i) {
    const Fault& f = faults_[i];
    if (f.kind == k && now_ >= f.start && now_ < f.start + f.duration) {
      if (which != nullptr) *which = &f;
      return true;
    }
  }
  return false;
}

bool FaultInjectionHal::read_sensors(msg::SensorSnapshot& out) {
  msg::SensorSnapshot s;
  if (!inner_.read_sensors(s)) return false;
  if (active(Fault::Kind::kDropSnapshots)) {
    ++injected_;
    ++withheld_;
    return false;  // the link is silent: nothing new arrives
  }
  const Fault* f = nullptr;
  if (active(Fault::Kind::kNanJoint, &f)) {
    s.q[static_cast<std::size_t>(f->joint)] = std::numeric_limits<double>::quiet_NaN();
    ++injected_;
  }
  if (active(Fault::Kind::kFrozenImu)) {
    if (!have_frozen_) {
      frozen_ = s.imu;
      have_frozen_ = true;
    }
    s.imu = frozen_;
    ++injected_;
  } else {
    have_frozen_ = false;
  }
  out = s;
  return true;
}

bool FaultInjectionHal::read_depth(msg::DepthImage& out) {
  if (!inner_.read_depth(out)) return false;
  if (active(Fault::Kind::kCorruptDepth)) {
    const std::size_t n = static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height);
    for (std::size_t i = 0; i < n; i += 7) out.depth[i] = (i / 7) % 2 ? std::numeric_limits<float>::quiet_NaN() : -3.0f;
    ++injected_;
  }
  return true;
}

}  // namespace quadpips::hal
