// quadpips_stepp_gen: writes the synthetic steppability data set (scene_generator.hpp), or frames
// rendered from the benchmark worlds.
//   quadpips_stepp_gen --robot config/robots/go2.yaml --out /tmp/stepp --seed 1 --scenes 400
//   quadpips_stepp_gen --robot config/robots/go2.yaml --out /tmp/bench --worlds config/worlds/go2/*.yaml
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "common/robot/robot_description.hpp"
#include "perception/steppability/scene_generator.hpp"

int main(int argc, char** argv) {
  using namespace quadpips;
  CLI::App app{"Synthetic steppability data (paper Sec. IV-B)"};
  std::string robot_yaml = "config/robots/go2.yaml", out;
  std::vector<std::string> worlds;
  perception::stepp::GeneratorOptions opt;
  int frames_per_world = 8;
  bool no_corruption = false;
  app.add_option("--robot", robot_yaml, "robot YAML (camera mount and intrinsics, nominal height)");
  app.add_option("--out", out, "output directory")->required();
  app.add_option("--seed", opt.seed, "data set seed");
  app.add_option("--scenes", opt.scenes, "number of scenes")->check(CLI::Range(1, 100000));
  app.add_option("--frames-per-scene", opt.frames_per_scene, "camera frames per scene")->check(CLI::Range(1, 100));
  app.add_option("--width", opt.input_width, "written frame width (the model's input)");
  app.add_option("--height", opt.input_height, "written frame height");
  app.add_flag("--no-corruption", no_corruption, "skip the boundary noise, oil painting and voids");
  app.add_option("--worlds", worlds, "benchmark world files: render these instead of synthetic scenes");
  app.add_option("--frames-per-world", frames_per_world, "frames per benchmark world")->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  opt.corruption = !no_corruption;
  try {
    const robot::RobotDescription robot = robot::load_robot(robot_yaml);
    const int n = worlds.empty()
                      ? perception::stepp::generate_dataset(robot, opt, out)
                      : perception::stepp::render_benchmark_frames(robot, worlds, frames_per_world, opt.seed,
                                                                   opt.input_width, opt.input_height, out);
    std::printf("wrote %d frames to %s\n", n, out.c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadpips_stepp_gen: %s\n", e.what());
    return 1;
  }
  return 0;
}
