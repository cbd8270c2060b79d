// Issue 7's memory goal: the firmware within 16 MB for the default 262,144-point capacity. The
// fixed buffers are all the App allocates (no_alloc_test.cpp proves nothing is allocated once it
// runs); the rest of levelscan-fw's peak resident memory is the program itself (0.85 MiB for the
// static `levelscan-fw --help`, /usr/bin/time -v) and the replay's file buffers, about 1.1 MiB in
// all. tests/firmware/CMakeLists.txt checks the whole program's peak on the bundled scans.
#include <gtest/gtest.h>

#include "support/rig.hpp"

namespace levelscan::fwtest {
namespace {

constexpr std::size_t kMiB = 1024u * 1024u;
constexpr std::size_t kGoalBytes = 16'000'000u;
constexpr std::size_t kProgramBytes = kMiB + kMiB / 2u;  // measured, with a little room

TEST(Memory, DefaultWorkspaceLeavesRoomForTheProgramIn16MB) {
  const firmware::FirmwareConfig cfg;
  ASSERT_EQ(cfg.capacities.max_points, 262144u);
  Rig rig(cfg);
  ASSERT_EQ(rig.app->config_status(), Status::kOk);
  const firmware::App::WorkspaceBytes ws = rig.app->workspace();
  EXPECT_EQ(ws.scan_buffer, 12u * 262144u);
  EXPECT_EQ(ws.forward_view, rig.app->forward_view().workspace_bytes());
  EXPECT_GT(ws.tx_queue, 0u);
  EXPECT_EQ(rig.app->workspace_bytes(), ws.scan_buffer + ws.forward_view + ws.tx_queue);
  EXPECT_LE(ws.total(), kGoalBytes - kProgramBytes) << "workspace " << ws.total() << " bytes";
}

TEST(Memory, ForwardViewHoldsNoCopyOfTheCloud) {
  // Its scanner sorts the points once (16 bytes each, per-point scratch and labels beside);
  // the self-alignment scans the cloud turned in place, so nothing else grows with the points.
  Capacities small, large;
  small.max_points = 1u << 16;
  large.max_points = 1u << 18;
  const ForwardView a(small), b(large);
  const LevelScanner sa(small), sb(large);
  EXPECT_EQ(b.workspace_bytes() - a.workspace_bytes(), sb.workspace_bytes() - sa.workspace_bytes());
}

}  // namespace
}  // namespace levelscan::fwtest
