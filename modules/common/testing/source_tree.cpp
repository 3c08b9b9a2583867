#include "common/testing/source_tree.hpp"

#include <cstdlib>
#include <filesystem>

namespace quadpips::testing {

std::string source_dir() {
  const char* s = std::getenv("QUADPIPS_SOURCE_DIR");
  if (s != nullptr && *s != '\0') return s;
  // A binary copied to another machine (the benchmarks on the Jetson) runs from a checkout there.
  std::error_code ec;
  return std::filesystem::is_directory(QUADPIPS_SOURCE_TREE "/config", ec) ? QUADPIPS_SOURCE_TREE : ".";
}

std::string source_path(const std::string& relative) { return source_dir() + "/" + relative; }

}  // namespace quadpips::testing
