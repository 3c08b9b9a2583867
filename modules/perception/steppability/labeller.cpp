// The steppability task's call: conditioning + inference -> msg::StepLabelFrame (see labeller.hpp).
#include "perception/steppability/labeller.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>

#include "common/config/config.hpp"

namespace quadpips::perception {

StepLabellerSettings steppability_settings_from_yaml(const config::Node& map) {
  map.expect_only({"model", "input_width", "input_height", "threads", "max_age_s"});
  StepLabellerSettings s;
  SteppabilityConfig& n = s.net;
  n.model_path = config::resolve_path(map, map.get_string("model"));
  n.input_width = static_cast<int>(map.get_int_or("input_width", n.input_width, 8, msg::kStepLabelMaxWidth));
  n.input_height = static_cast<int>(map.get_int_or("input_height", n.input_height, 8, msg::kStepLabelMaxHeight));
  n.threads = static_cast<int>(map.get_int_or("threads", n.threads, 1, 16));
  s.max_age_s = map.get_double_or("max_age_s", s.max_age_s, 0.0, 10.0);
  return s;
}

StepLabellerSettings load_steppability_settings(const std::string& path) {
  const config::Node root = config::Node::load_file(path);
  return steppability_settings_from_yaml(root.at("steppability"));
}

const char* to_string(LabelStatus s) {
  switch (s) {
    case LabelStatus::kLabelled: return "labelled";
    case LabelStatus::kNoFrame: return "no frame";
    case LabelStatus::kTooOld: return "too old";
    case LabelStatus::kFailed: return "inference failed";
  }
  return "?";
}

namespace {
const SteppabilityConfig& checked(const SteppabilityConfig& c) {
  if (c.input_width < 1 || c.input_height < 1 || c.input_width > msg::kStepLabelMaxWidth ||
      c.input_height > msg::kStepLabelMaxHeight) {
    throw std::invalid_argument("steppability: model input " + std::to_string(c.input_width) + "x" +
                                std::to_string(c.input_height) + " does not fit msg::StepLabelFrame (at most " +
                                std::to_string(msg::kStepLabelMaxWidth) + "x" +
                                std::to_string(msg::kStepLabelMaxHeight) + ")");
  }
  return c;
}
}  // namespace

SteppabilityLabeller::SteppabilityLabeller(const StepLabellerSettings& settings)
    : settings_(settings), net_(checked(settings.net)), labels_(std::make_unique<msg::LabelImage>()) {}

SteppabilityLabeller::~SteppabilityLabeller() = default;

LabelStatus SteppabilityLabeller::step(const msg::DepthImage& raw, TimeNs t_now, msg::StepLabelFrame& out) {
  if (raw.width <= 0 || raw.height <= 0) {
    ++stats_.no_frame;
    return LabelStatus::kNoFrame;
  }
  // Checked before the inference, which would be wasted: the egocan checks the age again when
  // the labels arrive (EgocanPipeline::on_step_labels), which covers a slow inference.
  const double age = static_cast<double>(t_now - raw.t_sample) / static_cast<double>(kNsPerSec);
  if (age > settings_.max_age_s) {
    ++stats_.too_old;
    return LabelStatus::kTooOld;
  }
  try {
    net_.infer(raw, *labels_);
  } catch (const std::exception& e) {  // a bad frame or an OpenCV error: report, apply nothing
    last_error_ = e.what();
    ++stats_.failed;
    return LabelStatus::kFailed;
  }
  const msg::DepthImage& d = net_.conditioned();
  if (d.width != labels_->width || d.height != labels_->height || d.width > msg::kStepLabelMaxWidth ||
      d.height > msg::kStepLabelMaxHeight) {
    last_error_ = "steppability: labels " + std::to_string(labels_->width) + "x" + std::to_string(labels_->height) +
                  " do not match the conditioned frame " + std::to_string(d.width) + "x" + std::to_string(d.height);
    ++stats_.failed;
    return LabelStatus::kFailed;
  }
  out.t_sample = d.t_sample;
  out.width = d.width;
  out.height = d.height;
  out.fx = d.fx;
  out.fy = d.fy;
  out.cx = d.cx;
  out.cy = d.cy;
  out.world_T_camera = d.world_T_camera;
  const auto n = static_cast<std::ptrdiff_t>(d.width) * d.height;
  std::copy(d.depth.begin(), d.depth.begin() + n, out.depth.begin());
  std::copy(labels_->label.begin(), labels_->label.begin() + n, out.label.begin());
  ++stats_.labelled;
  return LabelStatus::kLabelled;
}

}  // namespace quadpips::perception
