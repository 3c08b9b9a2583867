#pragma once
// Steppability inference (paper Sec. IV-B): a compact DeepLabV3+-style network, trained on
// synthetic primitive-shape scenes (scene_generator.hpp, tools/train.py), run on the CPU through
// OpenCV DNN. Input: a depth frame; output: a label image of msg::Steppability values that the
// egocan's insert carries with that frame.
//
// Domain alignment, the real side: a raw frame (e.g. 640 x 480) is decimated by 2 (median of the
// valid pixels of each 2x2 block, perception/normals DepthConditioner) until it has the model's
// input width, the last pass filling holes; synthetic training frames go through the very same
// condition_for_model(), so both sides meet in one distribution.
//
// Network input (1 x 4 x H x W, float): depth z (m), elevation of the point above the camera along
// gravity (m, negative below; from the frame's world_T_camera), validity (0/1), and the cosine of
// the surface normal with gravity's up (central differences of the back-projected points, the
// normal turned toward the camera; 0 where a neighbour is invalid). Invalid pixels carry 0. Output: 1 x 3 x H x W logits of steppable, passable,
// non-passable; invalid depth gets kUnknown.
//
// Not real-time code: OpenCV DNN allocates inside forward(). It belongs to its own low-priority
// task (docs/architecture.md), never to the egocan's.
#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "common/msg/messages.hpp"
#include "perception/normals/normals.hpp"

namespace quadpips::perception {

inline constexpr int kStepInputChannels = 4;
inline constexpr int kStepClasses = 3;  // steppable, passable, non-passable (label = class + 1)

struct SteppabilityConfig {
  std::string model_path;  // ONNX file (modules/perception/steppability/model/steppability.onnx)
  int input_width = 160;
  int input_height = 120;
  int threads = 1;         // cv::setNumThreads for the inference thread
};

// The model's path in a source tree.
std::string default_steppability_model(const std::string& source_dir);

// Decimates `raw` by 2 until it is input_width wide (its width must be input_width * 2^k, k >= 0,
// and its height input_height * 2^k), filling one-pixel holes on the last pass. Throws
// std::invalid_argument naming the size when it cannot.
class StepDepthConditioner {
 public:
  StepDepthConditioner(int input_width, int input_height);
  void condition(const msg::DepthImage& raw, msg::DepthImage& out);

 private:
  int w_, h_;
  DepthConditioner decimate_, last_, same_;
};

// Fills the network input (planar CHW, kStepInputChannels x h x w floats) from a conditioned frame.
void make_step_input(const msg::DepthImage& d, float* chw);

// Nearest-sample downscale of a label image to w x h (the pixel at each block's centre).
void downsample_labels(const msg::LabelImage& in, int w, int h, msg::LabelImage& out);

class SteppabilityNet {
 public:
  // Loads the ONNX model; throws std::runtime_error naming the file when it cannot.
  explicit SteppabilityNet(const SteppabilityConfig& cfg);
  ~SteppabilityNet();
  SteppabilityNet(const SteppabilityNet&) = delete;
  SteppabilityNet& operator=(const SteppabilityNet&) = delete;

  // Raw frame in, labels out (input_width x input_height, t_sample copied from the frame).
  void infer(const msg::DepthImage& raw, msg::LabelImage& out);
  // Already conditioned frame (input size) in.
  void infer_conditioned(const msg::DepthImage& conditioned, msg::LabelImage& out);

  const SteppabilityConfig& config() const { return cfg_; }
  const msg::DepthImage& conditioned() const { return *cond_; }

 private:
  struct Impl;
  SteppabilityConfig cfg_;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<msg::DepthImage> cond_;
  StepDepthConditioner conditioner_;
};

}  // namespace quadpips::perception
