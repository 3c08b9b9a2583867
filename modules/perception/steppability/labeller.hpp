#pragma once
// The steppability task's one call (issue 8 item 3; the paper ran inference in its own thread at
// 5 Hz): the newest depth frame in (a copy the task owns), conditioning + the network, and the
// labelled frame out as msg::StepLabelFrame (conditioned model-sized depth, labels, intrinsics and
// the frame's own world_T_camera and t_sample) for the egocan task, which places the labels with
// that pose (LeggedEgocan::apply_labels / EgocanPipeline::on_step_labels) although the egocan has
// moved on since. A frame older than max_age_s, or a failed inference, yields nothing: the egocan
// is never waited on, and frames inserted meanwhile keep what they have (unknown when new).
//
// Single-threaded, no schedule knowledge. Not real-time code (OpenCV DNN allocates inside
// forward()); it belongs to a low-priority task, never to the egocan's.
#include <cstdint>
#include <memory>
#include <string>

#include "common/clock.hpp"
#include "common/msg/messages.hpp"
#include "perception/steppability/steppability.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

// The `steppability:` map of config/perception.yaml (keys in config/README-perception.md).
struct StepLabellerSettings {
  SteppabilityConfig net;  // model_path, input size, threads
  double max_age_s = 0.5;  // a frame older than this at the task's time is not labelled
};
// Reads a `steppability:` map; `model` (required) is resolved against the YAML file's directory.
// Throws config::ConfigError naming file, line, key and expectation.
StepLabellerSettings steppability_settings_from_yaml(const config::Node& map);
// Reads the `steppability` key of a file (config/perception.yaml).
StepLabellerSettings load_steppability_settings(const std::string& path);

enum class LabelStatus : std::uint8_t {
  kLabelled = 0,  // `out` holds the labelled frame
  kNoFrame,       // the frame is empty (width or height 0)
  kTooOld,        // older than max_age_s at t_now: not inferred
  kFailed,        // conditioning or inference failed (last_error() says why)
};
const char* to_string(LabelStatus s);

class SteppabilityLabeller {
 public:
  // Loads the model; throws std::runtime_error naming the file when it cannot, and
  // std::invalid_argument when the input size does not fit msg::StepLabelFrame.
  explicit SteppabilityLabeller(const StepLabellerSettings& settings);
  ~SteppabilityLabeller();
  SteppabilityLabeller(const SteppabilityLabeller&) = delete;
  SteppabilityLabeller& operator=(const SteppabilityLabeller&) = delete;

  // Labels `raw` (a full-resolution depth frame, its world_T_camera and t_sample set) at the
  // task's time t_now. `out` is written only when kLabelled is returned.
  LabelStatus step(const msg::DepthImage& raw, TimeNs t_now, msg::StepLabelFrame& out);

  struct Stats {
    std::uint64_t labelled = 0, no_frame = 0, too_old = 0, failed = 0;
  };
  const Stats& stats() const { return stats_; }
  const std::string& last_error() const { return last_error_; }
  const StepLabellerSettings& settings() const { return settings_; }

 private:
  StepLabellerSettings settings_;
  SteppabilityNet net_;
  std::unique_ptr<msg::LabelImage> labels_;
  Stats stats_;
  std::string last_error_;
};

}  // namespace quadpips::perception
