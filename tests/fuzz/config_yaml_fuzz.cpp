// libFuzzer target: the YAML readers of the configuration (stack, world, planning, swing TO, MPC,
// gaits) on arbitrary text. Each either reads it or stops with a ConfigError (the error that
// names file, line and key); any other exception, a crash or a hang is a finding. The text is
// written beside links to everything in config/, so the files a stack file names resolve as
// they do for config/stack.yaml and the readers behind them are reached.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cli/stack_config.hpp"
#include "common/config/config.hpp"
#include "common/testing/source_tree.hpp"
#include "control/gait/gait.hpp"
#include "control/monitor/monitor.hpp"
#include "control/mpc/mpc.hpp"
#include "planning/foothold_search/foothold_search.hpp"
#include "planning/swing_to/swing_to.hpp"
#include "planning/torso_search/torso_search.hpp"
#include "sim_stub/world.hpp"

namespace {
const std::string& path() {
  static const std::string p = [] {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() / ("quadpips_config_fuzz_" + std::to_string(::getpid()));
    fs::create_directories(dir);
    for (const auto& e : fs::directory_iterator(quadpips::testing::source_path("config"))) {
      const fs::path link = dir / e.path().filename();
      std::error_code ec;
      if (!fs::exists(fs::symlink_status(link))) fs::create_symlink(e.path(), link, ec);
    }
    return (dir / "fuzz.yaml").string();
  }();
  return p;
}
template <typename F>
void refused_or_read(F&& f) {
  try {
    f();
  } catch (const quadpips::config::ConfigError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace quadpips;
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::FILE* f = std::fopen(path().c_str(), "wb");
  if (f == nullptr) __builtin_trap();
  if (std::fwrite(text.data(), 1, text.size(), f) != text.size()) __builtin_trap();
  std::fclose(f);
  refused_or_read([&] { (void)sim::load_world_string(text, "fuzz"); });
  refused_or_read([&] { (void)cli::load_stack_config(path()); });
  refused_or_read([&] { (void)planning::FootholdSearchParams::load(path(), "go2"); });
  refused_or_read([&] { (void)planning::TorsoSearchParams::load(path(), "anymal_c"); });
  refused_or_read([&] { (void)planning::swing_to::load_swing_to_config(path(), "go2"); });
  refused_or_read([&] { (void)control::mpc::load_mpc_config(path(), "anymal_c"); });
  refused_or_read([&] { (void)control::load_monitor_tunables(path(), "go2"); });
  refused_or_read([&] { (void)control::load_gait(path(), "trot"); });
  return 0;
}
