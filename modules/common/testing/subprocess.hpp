#pragma once
// Test support for the tests that drive the real `quadpips` binary (cli, eval, traversal): run a
// shell command, capture stdout and stderr together (files of the source tree: source_tree.hpp).
// Linked into every test through the quadpips_testing target.
#include <string>

#include "common/testing/source_tree.hpp"

namespace quadpips::testing {

struct CommandResult {
  int code = -1;    // the exit status; -1 when the command did not exit normally
  std::string out;  // stdout and stderr, interleaved
};

// Runs `command` under /bin/sh with stderr joined to stdout.
CommandResult run_command(const std::string& command);

}  // namespace quadpips::testing
