#include "perception/depth_check/depth_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace quadpips::perception {

DepthCheckSettings depth_check_settings_from_yaml(const config::Node& m) {
  DepthCheckSettings s;
  // The valid range is the camera's own (the robot YAML), set by the caller: not a key here.
  m.expect_only({"max_out_of_range_fraction", "min_valid_fraction", "loss_ratio", "mean_rate", "frozen_frames", "stride"});
  s.max_out_of_range_fraction = m.get_double_or("max_out_of_range_fraction", s.max_out_of_range_fraction, 0.0, 1.0);
  s.min_valid_fraction = m.get_double_or("min_valid_fraction", s.min_valid_fraction, 0.0, 1.0);
  s.loss_ratio = m.get_double_or("loss_ratio", s.loss_ratio, 0.0, 1.0);
  s.mean_rate = m.get_double_or("mean_rate", s.mean_rate, 0.001, 1.0);
  s.frozen_frames = static_cast<std::uint32_t>(m.get_int_or("frozen_frames", s.frozen_frames, 0, 100000));
  s.stride = static_cast<std::uint32_t>(m.get_int_or("stride", s.stride, 1, 1000));
  return s;
}

const char* verdict_name(DepthVerdict v) {
  switch (v) {
    case DepthVerdict::kOk: return "ok";
    case DepthVerdict::kBadHeader: return "bad header";
    case DepthVerdict::kOutOfRange: return "out of range";
    case DepthVerdict::kTooFewValid: return "too few valid pixels";
    case DepthVerdict::kSuddenLoss: return "sudden loss of valid pixels";
    case DepthVerdict::kFrozen: return "frozen";
  }
  return "?";
}

DepthCheck::DepthCheck(const DepthCheckSettings& s) : s_(s) {
  s_.stride = std::max<std::uint32_t>(1, s_.stride);  // the pixel loop's step
  last_sample_.resize(static_cast<std::size_t>(msg::kDepthMaxWidth) * msg::kDepthMaxHeight / s_.stride + 1);
}

DepthVerdict DepthCheck::check(const msg::DepthImage& f) noexcept {
  const auto verdict = [&](DepthVerdict v) {
    ++counts_[static_cast<std::size_t>(v)];
    return v;
  };
  bool pose_finite = true;
  for (const double x : f.world_T_camera.translation) pose_finite = pose_finite && std::isfinite(x);
  for (const double x : f.world_T_camera.rotation) pose_finite = pose_finite && std::isfinite(x);
  if (f.width <= 0 || f.height <= 0 || f.width > msg::kDepthMaxWidth || f.height > msg::kDepthMaxHeight ||
      !(f.fx > 0.0f) || !(f.fy > 0.0f) || !std::isfinite(f.cx) || !std::isfinite(f.cy) || !pose_finite) {
    valid_fraction_ = 0.0;
    return verdict(DepthVerdict::kBadHeader);
  }
  const std::size_t n = static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height);
  const auto lo = static_cast<float>(s_.min_range), hi = static_cast<float>(s_.max_range);
  std::size_t sampled = 0, valid = 0, out_of_range = 0, changed = 0;
  for (std::size_t i = 0; i < n; i += s_.stride, ++sampled) {
    const float z = f.depth[i];
    if (z >= lo && z <= hi) {
      ++valid;
    } else if (!std::isnan(z)) {
      ++out_of_range;  // finite outside the range, or infinite
    }
    std::uint32_t bits = 0;
    std::memcpy(&bits, &z, sizeof bits);
    if (sampled >= last_n_ || last_sample_[sampled] != bits) ++changed;
    last_sample_[sampled] = bits;
  }
  last_n_ = sampled;
  same_ = changed == 0 ? same_ + 1 : 0;
  const double total = static_cast<double>(sampled);
  valid_fraction_ = static_cast<double>(valid) / total;
  if (static_cast<double>(out_of_range) > s_.max_out_of_range_fraction * total) return verdict(DepthVerdict::kOutOfRange);
  if (valid_fraction_ < s_.min_valid_fraction) return verdict(DepthVerdict::kTooFewValid);
  if (s_.loss_ratio > 0.0 && mean_valid_ > 0.0 && valid_fraction_ < s_.loss_ratio * mean_valid_) {
    return verdict(DepthVerdict::kSuddenLoss);
  }
  if (s_.frozen_frames > 0 && same_ >= s_.frozen_frames) return verdict(DepthVerdict::kFrozen);
  mean_valid_ = mean_valid_ < 0.0 ? valid_fraction_ : mean_valid_ + s_.mean_rate * (valid_fraction_ - mean_valid_);
  return verdict(DepthVerdict::kOk);
}

}  // namespace quadpips::perception
