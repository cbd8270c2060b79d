// levelscan: the offline command. Each subcommand registers itself (commands.hpp).
//
//   levelscan scan sim/data/office_door_flush.pcd            wall, door and the plane table
//   levelscan record sim/data/blank_wall.pcd --out scan.log  the CAN traffic of that scan
#include <cstdio>
#include <exception>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"

namespace {

int run(int argc, char** argv) {
  CLI::App app{"levelscan: 3D level scanning of point clouds (planes, wall and door areas)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "levelscan 0.1.0");
  // One line per error, naming the option; usage stays with --help.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("levelscan: ") + e.what() + " (see --help)\n";
  });

  levelscan::tools::add_scan_command(app);
  levelscan::tools::add_record_command(app);
  levelscan::tools::add_bench_command(app);
  levelscan::tools::add_decompose_command(app);

  CLI11_PARSE(app, argc, argv);
  return 0;
}

}  // namespace

/// CLI11_PARSE (in run) handles parse errors; anything else thrown while setting up or running a
/// command (bad_alloc, a filesystem error) ends as one line and exit status 1, not std::terminate.
int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "levelscan: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "levelscan: unknown exception\n");
  }
  return 1;
}
