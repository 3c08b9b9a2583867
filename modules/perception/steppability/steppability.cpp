// Steppability inference through OpenCV DNN (see steppability.hpp).
#include "perception/steppability/steppability.hpp"

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "common/math/se3.hpp"

namespace quadpips::perception {

namespace {
DepthConditioningConfig decimation_config(HoleFilling fill) {
  DepthConditioningConfig c;
  c.decimation = 2;
  c.hole_filling = fill;
  return c;
}
}  // namespace

std::string default_steppability_model(const std::string& source_dir) {
  return source_dir + "/modules/perception/steppability/model/steppability.onnx";
}

StepDepthConditioner::StepDepthConditioner(int input_width, int input_height)
    : w_(input_width),
      h_(input_height),
      decimate_(decimation_config(HoleFilling::kOff)),
      last_(decimation_config(HoleFilling::kFarthest)),
      same_([] {
        DepthConditioningConfig c;
        c.hole_filling = HoleFilling::kFarthest;
        return c;
      }()) {}

void StepDepthConditioner::condition(const msg::DepthImage& raw, msg::DepthImage& out) {
  int k = 0;
  for (int w = raw.width; w > w_; w /= 2) ++k;
  if ((w_ << k) != raw.width || (h_ << k) != raw.height) {
    throw std::invalid_argument("steppability: depth frame " + std::to_string(raw.width) + "x" +
                                std::to_string(raw.height) + " is not the model input " + std::to_string(w_) +
                                "x" + std::to_string(h_) + " times a power of two");
  }
  if (k == 0) {
    same_.condition(raw, out);  // same size: range check and hole filling only
    return;
  }
  const msg::DepthImage* src = &raw;
  for (int i = 0; i < k; ++i) {
    (i + 1 == k ? last_ : decimate_).condition(*src, out);
    src = &out;
  }
}

void make_step_input(const msg::DepthImage& d, float* chw) {
  const math::Quat q(d.world_T_camera.rotation[0], d.world_T_camera.rotation[1], d.world_T_camera.rotation[2],
                     d.world_T_camera.rotation[3]);
  // World up in the camera frame: elevation = up . p.
  const math::Vec3 up = q.conjugate() * math::Vec3::UnitZ();
  const auto ux = static_cast<float>(up.x()), uy = static_cast<float>(up.y()), uz = static_cast<float>(up.z());
  const int w = d.width, h = d.height;
  const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  float* c_depth = chw;
  float* c_elev = chw + n;
  float* c_valid = chw + 2 * n;
  float* c_nup = chw + 3 * n;
  auto at = [w](int u, int v) { return static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u); };
  auto point = [&](int u, int v, float z) {
    return Eigen::Vector3f((static_cast<float>(u) - d.cx) / d.fx * z, (static_cast<float>(v) - d.cy) / d.fy * z, z);
  };
  for (int v = 0; v < h; ++v) {
    const float ry = (static_cast<float>(v) - d.cy) / d.fy;
    for (int u = 0; u < w; ++u) {
      const std::size_t i = at(u, v);
      const float z = d.depth[i];
      c_nup[i] = 0.0f;
      if (!(z == z)) {
        c_depth[i] = c_elev[i] = c_valid[i] = 0.0f;
        continue;
      }
      const float rx = (static_cast<float>(u) - d.cx) / d.fx;
      c_depth[i] = z;
      c_elev[i] = z * (ux * rx + uy * ry + uz);
      c_valid[i] = 1.0f;
      if (u == 0 || v == 0 || u + 1 == w || v + 1 == h) continue;
      const float zl = d.depth[at(u - 1, v)], zr = d.depth[at(u + 1, v)];
      const float zt = d.depth[at(u, v - 1)], zb = d.depth[at(u, v + 1)];
      if (!(zl == zl) || !(zr == zr) || !(zt == zt) || !(zb == zb)) continue;
      const Eigen::Vector3f du = point(u + 1, v, zr) - point(u - 1, v, zl);
      const Eigen::Vector3f dv = point(u, v + 1, zb) - point(u, v - 1, zt);
      Eigen::Vector3f nn = du.cross(dv);
      const float len = nn.norm();
      if (!(len > 0.0f)) continue;
      if (nn.dot(point(u, v, z)) > 0.0f) nn = -nn;  // toward the camera
      c_nup[i] = (nn.x() * ux + nn.y() * uy + nn.z() * uz) / len;
    }
  }
}

void downsample_labels(const msg::LabelImage& in, int w, int h, msg::LabelImage& out) {
  const int sx = in.width / w, sy = in.height / h;
  out.t_sample = in.t_sample;
  out.width = w;
  out.height = h;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const int iu = u * sx + sx / 2, iv = v * sy + sy / 2;
      out.label[static_cast<std::size_t>(v * w + u)] = in.label[static_cast<std::size_t>(iv * in.width + iu)];
    }
  }
}

struct SteppabilityNet::Impl {
  cv::dnn::Net net;
  cv::Mat blob;
  std::vector<float> chw;
};

SteppabilityNet::SteppabilityNet(const SteppabilityConfig& cfg)
    : cfg_(cfg),
      impl_(std::make_unique<Impl>()),
      cond_(std::make_unique<msg::DepthImage>()),
      conditioner_(cfg.input_width, cfg.input_height) {
  try {
    impl_->net = cv::dnn::readNetFromONNX(cfg.model_path);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("steppability: cannot load model '" + cfg.model_path + "': " + e.what());
  }
  if (impl_->net.empty()) throw std::runtime_error("steppability: empty model '" + cfg.model_path + "'");
  impl_->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  impl_->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  const int dims[4] = {1, kStepInputChannels, cfg.input_height, cfg.input_width};
  impl_->blob.create(4, dims, CV_32F);
}

SteppabilityNet::~SteppabilityNet() = default;

void SteppabilityNet::infer(const msg::DepthImage& raw, msg::LabelImage& out) {
  conditioner_.condition(raw, *cond_);
  infer_conditioned(*cond_, out);
}

void SteppabilityNet::infer_conditioned(const msg::DepthImage& d, msg::LabelImage& out) {
  if (d.width != cfg_.input_width || d.height != cfg_.input_height) {
    throw std::invalid_argument("steppability: conditioned frame " + std::to_string(d.width) + "x" +
                                std::to_string(d.height) + ", model input " + std::to_string(cfg_.input_width) +
                                "x" + std::to_string(cfg_.input_height));
  }
  cv::setNumThreads(cfg_.threads);
  make_step_input(d, impl_->blob.ptr<float>());
  impl_->net.setInput(impl_->blob);
  const cv::Mat logits = impl_->net.forward();  // 1 x 3 x H x W
  const auto n = static_cast<std::size_t>(d.width) * static_cast<std::size_t>(d.height);
  const float* l = logits.ptr<float>();
  out.t_sample = d.t_sample;
  out.width = d.width;
  out.height = d.height;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(d.depth[i] == d.depth[i])) {
      out.label[i] = static_cast<std::uint8_t>(msg::Steppability::kUnknown);
      continue;
    }
    int best = 0;
    float bv = l[i];
    for (int c = 1; c < kStepClasses; ++c) {
      const float x = l[static_cast<std::size_t>(c) * n + i];
      if (x > bv) {
        bv = x;
        best = c;
      }
    }
    out.label[i] = static_cast<std::uint8_t>(best + 1);
  }
}

}  // namespace quadpips::perception
