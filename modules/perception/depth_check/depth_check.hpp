#pragma once
// Depth frame health check: every raw frame from the camera is checked before the egocan or the
// network sees it. A bad frame is counted and dropped by the caller; a stream bad for longer than
// the monitor allows makes the robot stand (control/monitor's kBadFrame). Checks, in order:
//   header        size within the message, focal lengths positive, pose finite;
//   out of range  more than max_out_of_range_fraction of the pixels finite but outside
//                 [min_range, max_range], or infinite (a healthy camera writes NaN for no return);
//   too few valid fewer than min_valid_fraction of the pixels valid (in range);
//   sudden loss   the valid fraction below loss_ratio x its running mean over good frames;
//   frozen        the sampled pixels bit-identical to the previous frame's for frozen_frames
//                 frames in a row (sensor noise makes every live frame differ).
// Pixels are sampled on a stride (`stride`), so a 640 x 480 frame costs about 0.1 ms.
// Real time: check() allocates nothing, locks nothing, throws nothing.
#include <cstdint>
#include <string>
#include <vector>

#include "common/config/config.hpp"
#include "common/msg/messages.hpp"

namespace quadpips::perception {

struct DepthCheckSettings {
  double min_range = 0.1;                 // m, valid depths: the camera's range (robot YAML), set by the caller
  double max_range = 10.0;                // m
  double max_out_of_range_fraction = 0.01;
  double min_valid_fraction = 0.05;
  double loss_ratio = 0.3;                // 0: no sudden-loss check
  double mean_rate = 0.05;                // weight of a good frame in the running mean
  std::uint32_t frozen_frames = 10;       // 0: no frozen check
  std::uint32_t stride = 7;               // every stride-th pixel is sampled (odd: every row and column phase)
};

// The `depth_check` map of perception.yaml (README-perception.md); missing keys keep the defaults.
// min_range and max_range are not read: they are the camera's (robot YAML).
DepthCheckSettings depth_check_settings_from_yaml(const config::Node& map);

enum class DepthVerdict : std::uint8_t { kOk = 0, kBadHeader, kOutOfRange, kTooFewValid, kSuddenLoss, kFrozen };
const char* verdict_name(DepthVerdict v);
inline constexpr std::size_t kDepthVerdicts = 6;

class DepthCheck {
 public:
  explicit DepthCheck(const DepthCheckSettings& s);
  DepthVerdict check(const msg::DepthImage& frame) noexcept;
  double last_valid_fraction() const { return valid_fraction_; }
  std::uint64_t count(DepthVerdict v) const { return counts_[static_cast<std::size_t>(v)]; }
  const DepthCheckSettings& settings() const { return s_; }

 private:
  DepthCheckSettings s_;
  std::vector<std::uint32_t> last_sample_;  // bit patterns of the previous frame's sampled pixels
  std::size_t last_n_ = 0;
  std::uint32_t same_ = 0;
  double mean_valid_ = -1.0;  // running mean of good frames' valid fraction (-1: none yet)
  double valid_fraction_ = 0.0;
  std::uint64_t counts_[kDepthVerdicts]{};
};

}  // namespace quadpips::perception
