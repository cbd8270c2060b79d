#pragma once
/// The `levelscan` command's subcommands. main.cpp is a plain list of these calls; each lives in
/// its own <name>_command.cpp and registers its options and callback on the app.
#include <CLI/CLI.hpp>

namespace levelscan::tools {

/// `levelscan scan FILE ...`: one level scan (forward view along X: wall and door).
void add_scan_command(CLI::App& app);
/// `levelscan record POINTS --out FILE.log ...`: the candump log a rangefinder would send.
void add_record_command(CLI::App& app);
/// `levelscan bench [FILE...]`: forward view and decomposition timings, workspace, peak memory.
void add_bench_command(CLI::App& app);
/// `levelscan decompose FILE ...`: planes over all orientations (paper 2.4, Table 1).
void add_decompose_command(CLI::App& app);

/// A callback that failed prints its one-line message to stderr and throws
/// CLI::RuntimeError(code): CLI11's way to carry an exit code out of a callback.

}  // namespace levelscan::tools
