#include "common/testing/source_tree.hpp"

#include <cstdlib>

namespace quadpips::testing {

std::string source_dir() {
  const char* s = std::getenv("QUADPIPS_SOURCE_DIR");
  return s != nullptr && *s != '\0' ? s : QUADPIPS_SOURCE_TREE;
}

std::string source_path(const std::string& relative) { return source_dir() + "/" + relative; }

}  // namespace quadpips::testing
