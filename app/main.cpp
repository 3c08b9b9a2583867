// quadpips: the one onboard binary. Subcommands: run, eval, bench, replay, timing, version (and the
// areas' tools). `quadpips <subcommand> --help` documents each.
#include <cstdio>
#include <cstring>
#include <exception>

#include "cli/commands.hpp"

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "bench") == 0) {
    return quadpips::cli::run_bench(argc - 1, argv + 1);
  }
  CLI::App app{"QuadPiPS: perception-informed footstep planning onboard stack"};
  app.require_subcommand(1);
  int exit_code = 0;
  quadpips::cli::add_run(app, exit_code);
  app.add_subcommand("bench", quadpips::cli::bench_help());  // parsed above; listed for --help
  quadpips::cli::add_eval(app, exit_code);
  quadpips::cli::add_replay(app, exit_code);
  quadpips::cli::add_timing(app, exit_code);
  quadpips::cli::add_version(app, exit_code);
  quadpips::cli::add_area_commands(app, exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "quadpips: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
