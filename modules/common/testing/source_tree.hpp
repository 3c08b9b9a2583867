#pragma once
// Test support: files of the source tree (configs, robots, worlds, fixtures). The tree is
// $QUADPIPS_SOURCE_DIR, which ctest sets, or else the one this library was built from where it
// exists (a test binary run by hand finds its files too), or else the working directory.
#include <string>

namespace quadpips::testing {

std::string source_dir();
// `relative` inside the source tree.
std::string source_path(const std::string& relative);

}  // namespace quadpips::testing
