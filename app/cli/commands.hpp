#pragma once
// Subcommands of `quadpips`. Each add_* registers one subcommand on the CLI11 app; its callback
// stores the process exit code in `exit_code`. A subcommand whose module has not landed says so
// and exits 2 (kNotBuilt); nothing is faked.
#include <CLI/CLI.hpp>

namespace quadpips::cli {

inline constexpr int kNotBuilt = 2;

void add_run(CLI::App& app, int& exit_code);
void add_replay(CLI::App& app, int& exit_code);
void add_eval(CLI::App& app, int& exit_code);
void add_timing(CLI::App& app, int& exit_code);
void add_version(CLI::App& app, int& exit_code);
void add_area_commands(CLI::App& app, int& exit_code);  // sim, egocan, ... (area_cmds.cpp)

// `quadpips bench [google-benchmark flags]`: handled before CLI11 so that every Google Benchmark
// flag passes through untouched.
int run_bench(int argc, char** argv);
const char* bench_help();

}  // namespace quadpips::cli
