#pragma once
// Depth conditioning and image-space surface normals: the geometric half of the affordance image
// I_afford = [I_depth I_normal I_step] (paper Sec. IV-A, IV-C).
//
// DepthConditioner: every invalid pixel (0, NaN, +-inf, outside [min_range, max_range]) becomes
// NaN, so no invalid value can travel on as a number; optional x2 decimation (median of the valid
// pixels of each 2x2 block) and hole filling, the RealSense post-processing the paper applies on
// hardware (Sec. IV-B "Domain Alignment").
//
// NormalEstimator: Nakagawa et al.'s depth-image-gradient normals (paper eqs. for p_u, p_v, n, with
// docs/architecture.md s.5's correction dy/du = (v - v0)/f dz/du). Expanding n = p_v x p_u gives, up to
// the positive factor z / (fx fy),
//     n ~ ( fx z_u,  fy z_v,  -z - (u - cx) z_u - (v - cy) z_v ),
// which always points toward the camera (n . p = -z^2 < 0). radius 0 takes the paper's forward
// differences z_u = z(u+1,v) - z(u,v); radius r >= 1 takes the least-squares slope of the inverse
// depth w = 1/z over a (2r+1)^2 window (z_u = -z^2 w_u): exact on planes, where w is linear in
// (u, v), and far less noisy. A normal is NaN where any pixel it uses is invalid or where two
// neighbours differ by more than max_jump * depth (a discontinuity).
//
// Both are allocation-free after construction, single-threaded, bounded.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "common/msg/messages.hpp"

namespace quadpips::config {
class Node;
}

namespace quadpips::perception {

enum class HoleFilling : std::uint8_t {
  kOff = 0,
  kFromLeft,  // every hole takes the last valid pixel on its left in the row
  kFarthest,  // one pass: a hole takes the farthest of its valid 4-neighbours
  kNearest,   // one pass: a hole takes the nearest of its valid 4-neighbours
};

struct DepthConditioningConfig {
  float min_range = 0.1f;   // m
  float max_range = 10.0f;  // m
  int decimation = 1;       // 1 or 2
  HoleFilling hole_filling = HoleFilling::kOff;
};

// Reads a `depth_conditioning:` map (keys in config/README-perception.md); missing keys keep the
// defaults above. Throws config::ConfigError naming file, line and key.
DepthConditioningConfig depth_conditioning_from_yaml(const config::Node& map);

class DepthConditioner {
 public:
  explicit DepthConditioner(const DepthConditioningConfig& cfg);
  DepthConditioner(const DepthConditioner&) = delete;
  DepthConditioner& operator=(const DepthConditioner&) = delete;
  ~DepthConditioner();

  // Writes the conditioned frame (size and intrinsics scaled by the decimation, pose and time
  // copied) into `out`; `in` and `out` may be the same object.
  void condition(const msg::DepthImage& in, msg::DepthImage& out);

  const DepthConditioningConfig& config() const { return cfg_; }
  std::size_t last_invalid() const { return last_invalid_; }  // NaN pixels left in the last output
  std::size_t last_filled() const { return last_filled_; }    // holes the last call filled

 private:
  DepthConditioningConfig cfg_;
  std::unique_ptr<float[]> scratch_;  // one full frame
  std::size_t last_invalid_ = 0;
  std::size_t last_filled_ = 0;
};

struct NormalsConfig {
  int radius = 2;          // 0: paper's forward differences; r >= 1: (2r+1)^2 window
  float max_jump = 0.05f;  // |z1 - z0| / min(z0, z1) between neighbours above this: discontinuity
};

// Reads a `normals:` map; missing keys keep the defaults above.
NormalsConfig normals_from_yaml(const config::Node& map);

// I_normal: unit normals in the camera optical frame, toward the camera; NaN where invalid.
struct NormalImage {
  static constexpr std::size_t kPixels =
      static_cast<std::size_t>(msg::kDepthMaxWidth) * msg::kDepthMaxHeight;
  int width = 0;
  int height = 0;
  std::array<std::array<float, 3>, kPixels> n{};
  bool valid(std::size_t i) const { return n[i][0] == n[i][0]; }  // NaN != NaN
};

class NormalEstimator {
 public:
  explicit NormalEstimator(const NormalsConfig& cfg);
  NormalEstimator(const NormalEstimator&) = delete;
  NormalEstimator& operator=(const NormalEstimator&) = delete;
  ~NormalEstimator();

  void compute(const msg::DepthImage& depth, NormalImage& out);

  const NormalsConfig& config() const { return cfg_; }
  std::size_t last_valid() const { return last_valid_; }

 private:
  void compute_forward(const msg::DepthImage& depth, NormalImage& out);
  void compute_window(const msg::DepthImage& depth, NormalImage& out);
  template <int R>
  std::size_t window_impl(const msg::DepthImage& depth, NormalImage& out);

  NormalsConfig cfg_;
  std::unique_ptr<float[]> w_;   // inverse depth, NaN where invalid or at a discontinuity
  std::unique_ptr<float[]> h0_;  // row sums of w over the window
  std::unique_ptr<float[]> h1_;  // row sums of k * w
  std::unique_ptr<float[]> rows_;  // row accumulators
  std::size_t last_valid_ = 0;
};

}  // namespace quadpips::perception
