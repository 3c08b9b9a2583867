// The shipped steppability model (issue 8, items 2-3): per-class IoU through the C++ inference
// path (OpenCV DNN, one thread) on committed fixture frames: frames of the held-out synthetic
// test split, and frames rendered from the sim_stub benchmark worlds (a different distribution).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "perception/steppability/scene_generator.hpp"
#include "perception/steppability/steppability.hpp"
#include "tests/perception/steppability/stepp_test_util.hpp"

namespace quadpips::perception::stepp {
namespace {

struct Row {
  std::string depth, label, scene;
  float fx, fy, cx, cy;
  double qw, qx, qy, qz;
};

std::vector<Row> read_manifest(const std::string& dir) {
  std::ifstream f(dir + "/manifest.csv");
  std::vector<Row> rows;
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::stringstream s(line);
    std::vector<std::string> c;
    std::string cell;
    while (std::getline(s, cell, ',')) c.push_back(cell);
    if (c.size() != 14) continue;
    rows.push_back(Row{c[1], c[2], c[3], std::stof(c[6]), std::stof(c[7]), std::stof(c[8]), std::stof(c[9]),
                       std::stod(c[10]), std::stod(c[11]), std::stod(c[12]), std::stod(c[13])});
  }
  return rows;
}

struct Scores {
  std::array<double, 3> iou{};
  double miou = 0;
  std::size_t frames = 0;
};

Scores score(const std::string& set) {
  const std::string dir = testing::fixture_dir(set);
  const std::vector<Row> rows = read_manifest(dir);
  SteppabilityConfig cfg;
  cfg.model_path = default_steppability_model(testing::source_dir());
  SteppabilityNet net(cfg);
  auto d = std::make_unique<msg::DepthImage>();
  auto truth = std::make_unique<msg::LabelImage>();
  auto pred = std::make_unique<msg::LabelImage>();
  std::array<std::array<std::size_t, 4>, 4> conf{};
  Scores s;
  for (const Row& r : rows) {
    if (!read_frame(dir + "/" + r.depth, dir + "/" + r.label, *d, *truth)) {
      ADD_FAILURE() << "cannot read " << dir << "/" << r.depth;
      continue;
    }
    d->fx = r.fx;
    d->fy = r.fy;
    d->cx = r.cx;
    d->cy = r.cy;
    d->world_T_camera.rotation = {r.qw, r.qx, r.qy, r.qz};
    net.infer_conditioned(*d, *pred);
    for (std::size_t i = 0; i < static_cast<std::size_t>(d->width * d->height); ++i) {
      if (truth->label[i] == 0) continue;
      ++conf[truth->label[i]][pred->label[i]];
    }
    ++s.frames;
  }
  for (std::size_t c = 1; c <= 3; ++c) {
    std::size_t fp = 0, fn = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (k != c) fp += conf[k][c], fn += conf[c][k];
    }
    s.iou[c - 1] = static_cast<double>(conf[c][c]) / static_cast<double>(conf[c][c] + fp + fn);
  }
  s.miou = (s.iou[0] + s.iou[1] + s.iou[2]) / 3;
  std::printf("%s fixtures (%zu frames): IoU steppable %.3f, passable %.3f, non-passable %.3f; mean %.3f\n",
              set.c_str(), s.frames, s.iou[0], s.iou[1], s.iou[2], s.miou);
  return s;
}

// Issue 8: mean IoU of the three classes at least 0.85 on the held-out synthetic test split (here
// 100 of its 300 frames, every third; train.py reports the whole split in model/metrics.json).
TEST(StepModel, HeldOutSyntheticTestSplitMeanIoU) {
  const Scores s = score("synthetic");
  ASSERT_GE(s.frames, 100u);
  EXPECT_GE(s.miou, 0.85);
  EXPECT_GE(s.iou[0], 0.95) << "steppable";
  EXPECT_GE(s.iou[1], 0.60) << "passable, the rare class";
  EXPECT_GE(s.iou[2], 0.85) << "non-passable";
}

// Issue 8: at least 0.75 on frames of the benchmark worlds (a different distribution: 68 of the
// 136 frames, 17 worlds x 8); the shipped model's figure less a margin guards against regression.
TEST(StepModel, BenchmarkWorldFramesMeanIoU) {
  const Scores s = score("bench");
  ASSERT_GE(s.frames, 68u);
  EXPECT_GE(s.miou, 0.75);
  EXPECT_GE(s.miou, 0.85) << "regression against the shipped model";
}

TEST(StepModel, InvalidDepthIsUnknownAndSizesAreChecked) {
  SteppabilityConfig cfg;
  cfg.model_path = default_steppability_model(testing::source_dir());
  SteppabilityNet net(cfg);
  auto d = std::make_unique<msg::DepthImage>();
  auto out = std::make_unique<msg::LabelImage>();
  d->width = 160;
  d->height = 120;
  d->fx = d->fy = 95.65f;
  d->cx = 79.5f;
  d->cy = 59.5f;
  d->t_sample = 1234;
  for (std::size_t i = 0; i < 160u * 120u; ++i) d->depth[i] = (i % 7 == 0) ? NAN : 1.0f;
  net.infer_conditioned(*d, *out);
  EXPECT_EQ(out->t_sample, 1234);
  EXPECT_EQ(out->width, 160);
  for (std::size_t i = 0; i < 160u * 120u; ++i) {
    if (i % 7 == 0) {
      ASSERT_EQ(out->label[i], 0);
    } else {
      ASSERT_GE(out->label[i], 1);
      ASSERT_LE(out->label[i], 3);
    }
  }
  d->width = 100;
  EXPECT_THROW(net.infer(*d, *out), std::invalid_argument);
  cfg.model_path = "/nonexistent/steppability.onnx";
  EXPECT_THROW(SteppabilityNet bad(cfg), std::runtime_error);
}

TEST(StepModel, ConditioningDecimatesRawFramesToTheInputSize) {
  StepDepthConditioner c(160, 120);
  auto raw = std::make_unique<msg::DepthImage>();
  auto out = std::make_unique<msg::DepthImage>();
  raw->width = 640;
  raw->height = 480;
  raw->fx = raw->fy = 382.6f;
  raw->cx = 319.5f;
  raw->cy = 239.5f;
  for (std::size_t i = 0; i < 640u * 480u; ++i) raw->depth[i] = 2.0f;
  raw->depth[640 * 100 + 200] = NAN;  // one hole: the median of its block hides it
  c.condition(*raw, *out);
  EXPECT_EQ(out->width, 160);
  EXPECT_EQ(out->height, 120);
  EXPECT_FLOAT_EQ(out->cx, 79.5f);
  EXPECT_FLOAT_EQ(out->fx, 382.6f / 4);
  for (std::size_t i = 0; i < 160u * 120u; ++i) ASSERT_FLOAT_EQ(out->depth[i], 2.0f);
  raw->width = 600;
  EXPECT_THROW(c.condition(*raw, *out), std::invalid_argument);
}

}  // namespace
}  // namespace quadpips::perception::stepp
