// levelscan-fw's flags: every flag lands in the configuration, every bad value is refused with a
// message naming it.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "levelscan/firmware/cli_options.hpp"

namespace levelscan::firmware {
namespace {

struct Parsed {
  Status status;
  CliOptions opt;
  std::string error;
};

Parsed parse(std::vector<const char*> args) {
  args.insert(args.begin(), "levelscan-fw");
  Parsed p;
  char err[256];
  p.status = parse_cli(static_cast<int>(args.size()), args.data(), p.opt, err, sizeof err);
  p.error = err;
  return p;
}

TEST(Cli, ReplayWithEverything) {
  const Parsed p = parse({"--replay", "scan.log", "--realtime", "--emit", "out.log", "--node", "2",
                          "--base-id", "0x200", "--heartbeat-ms", "250", "--scan-timeout-ms", "500",
                          "--max-points", "100000", "--max-planes", "12", "--no-plane-details",
                          "--deterministic", "--quiet", "--faults", "drop=0.1", "--fault-seed",
                          "77", "--gpio-chip", "sim", "--trigger-line", "trig", "--trigger-edge",
                          "both", "--trigger-action", "close", "--status-line", "busy",
                          "--ready-line", "ready", "--active-low"});
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  const CliOptions& o = p.opt;
  EXPECT_STREQ(o.replay_path, "scan.log");
  EXPECT_TRUE(o.realtime);
  EXPECT_STREQ(o.emit_path, "out.log");
  EXPECT_EQ(o.config.protocol.node_id, 2);
  EXPECT_EQ(o.config.protocol.base_id, 0x200u);
  EXPECT_TRUE(o.config.protocol.fd) << "a replay accepts PointsFd";
  EXPECT_EQ(o.config.heartbeat_period_us, 250'000u);
  EXPECT_EQ(o.config.scan_timeout_us, 500'000u);
  EXPECT_EQ(o.config.capacities.max_points, 100000u);
  EXPECT_EQ(o.config.max_published_planes, 12);
  EXPECT_FALSE(o.config.plane_details);
  EXPECT_TRUE(o.config.deterministic);
  EXPECT_TRUE(o.quiet);
  EXPECT_STREQ(o.faults, "drop=0.1");
  EXPECT_EQ(o.fault_seed, 77u);
  EXPECT_STREQ(o.gpio_chip, "sim");
  EXPECT_STREQ(o.trigger_line, "trig");
  EXPECT_EQ(o.trigger_edge, gpio::EdgeSelect::kBoth);
  EXPECT_EQ(o.config.trigger_action, TriggerAction::kClose);
  EXPECT_STREQ(o.status_line, "busy");
  EXPECT_STREQ(o.ready_line, "ready");
  EXPECT_TRUE(o.active_low);
}

TEST(Cli, CanWithDefaults) {
  const Parsed p = parse({"--can", "vcan0"});
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_STREQ(p.opt.can_iface, "vcan0");
  EXPECT_EQ(p.opt.trigger_edge, gpio::EdgeSelect::kRising);
  EXPECT_EQ(p.opt.config.trigger_action, TriggerAction::kStart);
  EXPECT_EQ(p.opt.config.protocol.base_id, 0x300u);
  EXPECT_EQ(p.opt.config.heartbeat_period_us, 1'000'000u);
  EXPECT_EQ(p.opt.config.scan_timeout_us, 250'000u);
  EXPECT_FALSE(p.opt.fd);
  EXPECT_EQ(p.opt.rx_buffer_kb, 4096u);
  EXPECT_EQ(parse({"--can", "c", "--rx-buffer-kb", "0"}).opt.rx_buffer_kb, 0u);
  EXPECT_TRUE(p.opt.config.plane_details);
  EXPECT_EQ(parse({"--can", "can0", "--fd"}).opt.fd, true);
  EXPECT_EQ(parse({"--help"}).status, Status::kOk);
  EXPECT_TRUE(parse({"-h"}).opt.help);
  EXPECT_NE(std::string(usage_text()).find("--trigger-action"), std::string::npos);
}

TEST(Cli, RefusesBadUsageWithAMessageNamingIt) {
  const struct {
    std::vector<const char*> args;
    const char* says;
  } cases[] = {
      {{}, "exactly one of --can"},
      {{"--can", "a", "--replay", "b"}, "exactly one of --can"},
      {{"--can"}, "--can needs a value"},
      {{"--replay", "x", "--bogus"}, "unknown argument '--bogus'"},
      {{"--can", "c", "--realtime"}, "--realtime needs --replay"},
      {{"--can", "c", "--faults", "drop=1"}, "--faults needs --replay"},
      {{"--can", "c", "--node", "64"}, "--node"},
      {{"--can", "c", "--node", "-1"}, "--node"},
      {{"--can", "c", "--node", "1x"}, "--node"},
      {{"--can", "c", "--base-id", "zz"}, "--base-id"},
      {{"--can", "c", "--base-id", "0x7F0", "--node", "1"}, "do not fit 11 bits"},
      {{"--can", "c", "--heartbeat-ms", "abc"}, "--heartbeat-ms"},
      {{"--can", "c", "--scan-timeout-ms", "0"}, "--scan-timeout-ms"},
      {{"--can", "c", "--max-points", "0"}, "--max-points"},
      {{"--can", "c", "--max-points", "99999999"}, "--max-points"},
      {{"--can", "c", "--max-planes", "4096"}, "--max-planes"},
      {{"--can", "c", "--trigger-edge", "up"}, "--trigger-edge"},
      {{"--can", "c", "--trigger-action", "go"}, "--trigger-action"},
      {{"--can", "c", "--trigger-line", "t"}, "need --gpio-chip"},
      {{"--can", "c", "--gpio-chip", "g"}, "--gpio-chip needs"},
      {{"--can", "c", "--gpio-chip", "g", "--trigger-line", "t", "--ready-line", "r"},
       "--ready-line needs --status-line"},
      {{"--replay", "x", "--fault-seed", "-3"}, "--fault-seed"},
      {{"--can", "c", "--rx-buffer-kb", "lots"}, "--rx-buffer-kb"},
  };
  for (const auto& c : cases) {
    const Parsed p = parse(c.args);
    EXPECT_EQ(p.status, Status::kInvalidArgument) << c.says;
    EXPECT_NE(p.error.find(c.says), std::string::npos) << "'" << p.error << "' lacks '" << c.says << "'";
  }
  EXPECT_EQ(parse({"--can", "c", "--base-id", "0x1FFFFF00", "--extended-ids"}).status, Status::kOk);
}

}  // namespace
}  // namespace levelscan::firmware
