// quadpips egocan view: runs the stack on a simulated world with the perception chain, then writes
// what the legged egocan holds as images a person looks at: the cylinder's range and the floor
// cap's |y| colour-mapped, floor normals as RGB, floor labels, and the floor's valid mask.
#include "cli/egocan_cmd.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "common/config/config.hpp"
#include "common/msg/messages.hpp"
#include "perception/egocan/egocan.hpp"
#include "stack/stack.hpp"

namespace quadpips::cli {

namespace {

// Colour-maps a key image (NaN/inf = no point, drawn black), robust range from the data.
cv::Mat colour_keys(const perception::SurfaceView& v) {
  cv::Mat key(v.height, v.width, CV_32F);
  float lo = 1e9f, hi = -1e9f;
  for (int i = 0; i < v.width * v.height; ++i) {
    const float k = v.key[i];
    key.at<float>(i / v.width, i % v.width) = k;
    if (std::isfinite(k)) {
      lo = std::min(lo, k);
      hi = std::max(hi, k);
    }
  }
  cv::Mat grey(v.height, v.width, CV_8U, cv::Scalar(0));
  const float span = hi > lo ? hi - lo : 1.0f;
  for (int i = 0; i < v.width * v.height; ++i) {
    const float k = key.at<float>(i / v.width, i % v.width);
    if (std::isfinite(k)) grey.at<std::uint8_t>(i / v.width, i % v.width) = static_cast<std::uint8_t>(1 + 254.0f * (k - lo) / span);
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), grey == 0);
  return colour;
}

int write_views(perception::LeggedEgocan& e, const std::string& dir) {
  std::filesystem::create_directories(dir);
  const auto path = [&](const char* name) { return (std::filesystem::path(dir) / name).string(); };
  bool ok = cv::imwrite(path("cylinder_range.png"), colour_keys(e.surface(perception::Surface::kCylinder)));
  ok = ok && cv::imwrite(path("floor_abs_y.png"), colour_keys(e.surface(perception::Surface::kLowerCap)));
  auto floor = std::make_unique<msg::EgocanFloorImage>();
  e.publish_floor(*floor);
  const int n = floor->size;
  cv::Mat normals(n, n, CV_8UC3, cv::Scalar(0, 0, 0)), labels(n, n, CV_8UC3, cv::Scalar(0, 0, 0)),
      mask(n, n, CV_8U, cv::Scalar(0));
  const cv::Vec3b label_colour[4] = {{128, 128, 128}, {0, 200, 0}, {0, 220, 255}, {0, 0, 230}};  // BGR
  for (int i = 0; i < n * n; ++i) {
    const auto idx = static_cast<std::size_t>(i);
    const int r = i / n, c = i % n;
    const bool valid = (floor->flags[idx] & msg::floor_flags::kValid) != 0;
    const bool observed = (floor->flags[idx] & msg::floor_flags::kObserved) != 0;
    mask.at<std::uint8_t>(r, c) = valid ? 255 : (observed ? 80 : 0);
    if (!valid) continue;
    const auto& nv = floor->normal[idx];
    normals.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<std::uint8_t>(127.5f * (nv[2] + 1.0f)),
                                            static_cast<std::uint8_t>(127.5f * (nv[1] + 1.0f)),
                                            static_cast<std::uint8_t>(127.5f * (nv[0] + 1.0f)));
    labels.at<cv::Vec3b>(r, c) = label_colour[floor->label[idx] & 3u];
  }
  ok = ok && cv::imwrite(path("floor_normals.png"), normals);
  ok = ok && cv::imwrite(path("floor_labels.png"), labels);
  ok = ok && cv::imwrite(path("floor_valid_mask.png"), mask);
  if (!ok) {
    std::fprintf(stderr, "quadpips egocan view: could not write the images into %s\n", dir.c_str());
    return 1;
  }
  std::printf("wrote cylinder_range.png, floor_abs_y.png, floor_normals.png, floor_labels.png, floor_valid_mask.png to %s\n",
              dir.c_str());
  return 0;
}

}  // namespace

void add_egocan(CLI::App& app, int& exit_code) {
  auto* eg = app.add_subcommand("egocan", "Legged egocan tools");
  eg->require_subcommand(1);
  auto* view = eg->add_subcommand("view", "Run a simulated world with the perception chain and write the egocan as PNGs");
  auto robot = std::make_shared<std::string>("go2");
  auto world = std::make_shared<std::string>("flat");
  auto out = std::make_shared<std::string>("out/egocan");
  auto duration = std::make_shared<double>(2.0);
  auto config_dir = std::make_shared<std::string>("config");
  view->add_option("--robot", *robot, "robot: config/robots/<robot>.yaml")->capture_default_str();
  view->add_option("--world", *world, "world: config/worlds/<robot>/<world>.yaml")->capture_default_str();
  view->add_option("--duration", *duration, "seconds of simulated time before the snapshot")->capture_default_str();
  view->add_option("--out", *out, "output folder")->capture_default_str();
  auto stand = std::make_shared<bool>(false);
  view->add_flag("--stand", *stand, "stand still (default: the MPC walks toward the world's goal, trotting at 0.5 m/s)");
  view->add_option("--config-dir", *config_dir, "the config folder")->capture_default_str();
  view->callback([=, &exit_code] {
    StackConfig c;
    c.robot_yaml = *config_dir + "/robots/" + *robot + ".yaml";
    c.world_yaml = *config_dir + "/worlds/" + *robot + "/" + *world + ".yaml";
    c.perception_yaml = *config_dir + "/perception.yaml";
    c.hal = "sim";
    c.mode = "deterministic";
    c.duration_s = *duration;
    c.walking = !*stand;
    c.gaits_yaml = *config_dir + "/gaits.yaml";
    c.walk_on_regions = false;  // no regions chain here: blind footholds
    for (const auto& f : {c.robot_yaml, c.world_yaml, c.perception_yaml, c.gaits_yaml}) {
      if (!std::filesystem::exists(f)) {
        std::fprintf(stderr, "quadpips egocan view: %s: no such file (--robot, --world, --config-dir)\n", f.c_str());
        exit_code = 1;
        return;
      }
    }
    try {
      app::Stack stack(c);
      stack.run();
      exit_code = stack.egocan() != nullptr ? write_views(*stack.egocan(), *out) : 1;
    } catch (const config::ConfigError& e) {
      std::fprintf(stderr, "quadpips egocan view: %s\n", e.what());
      exit_code = 1;
    }
  });
}

}  // namespace quadpips::cli
