#pragma once
// Test support for the tests that drive the real `quadpips` binary (cli, eval, traversal): run a
// shell command, capture stdout and stderr together, and locate files of the source tree.
// Linked into every test through the quadpips_testing target.
#include <string>

namespace quadpips::testing {

struct CommandResult {
  int code = -1;    // the exit status; -1 when the command did not exit normally
  std::string out;  // stdout and stderr, interleaved
};

// Runs `command` under /bin/sh with stderr joined to stdout.
CommandResult run_command(const std::string& command);

// `relative` inside the source tree ($QUADPIPS_SOURCE_DIR, which ctest sets; "." otherwise).
std::string source_path(const std::string& relative);

}  // namespace quadpips::testing
