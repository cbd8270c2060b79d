// `levelscan record POINTS --out FILE.log`: the candump log a rangefinder would send for a point
// file (ScanStart, Points or PointsFd frames, ScanEnd with the CRC-32), stamped as the bus would
// carry it, so any recorded scan can be replayed (`levelscan-fw --replay`, canplayer).
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "cloud_input.hpp"
#include "commands.hpp"
#include "levelscan/sim/candump.hpp"
#include "progress.hpp"
#include "scan_recording.hpp"

namespace levelscan::tools {

namespace {

struct RecordCliOptions {
  std::string file, out;
  bool fd = false, no_brs = false, extended = false;
  std::string iface = "can0";
  unsigned node = 0;
  std::uint32_t base_id = protocol::kDefaultBaseId;
  double rate_hz = 0;
  std::uint32_t bitrate = 1'000'000, data_bitrate = 5'000'000;
  unsigned seq = 0;
  std::string axis_hint = "x";
  double t0_s = 0;
  std::uint32_t decimate = 1;
  std::string units = "m";
  bool file_frame = false;
  bool progress = false, quiet = false;
};

[[noreturn]] void fail(const std::string& message, int code = 1) {
  std::fprintf(stderr, "levelscan record: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

protocol::AxisHint parse_hint(const std::string& s) {
  return s == "x" ? protocol::AxisHint::kX
         : s == "y" ? protocol::AxisHint::kY
         : s == "z" ? protocol::AxisHint::kZ
                    : protocol::AxisHint::kNone;
}

void run_record(const RecordCliOptions& o) {
  sim::Units units = sim::Units::kMetres;
  if (std::string error; !parse_units_option(o.units, units, error)) fail(error);
  if (o.node > 255) fail("--node must be 0..255 (got " + std::to_string(o.node) + ")");
  if (o.seq > 65535) fail("--seq must be 0..65535 (got " + std::to_string(o.seq) + ")");
  if (!(o.rate_hz >= 0) || o.rate_hz > 1e7) fail("--rate-hz must be 0 (bus timing) or up to 1e7");
  if (o.bitrate < 10'000 || o.bitrate > 1'000'000) fail("--bitrate must be 10000..1000000 bit/s");
  if (o.data_bitrate < o.bitrate || o.data_bitrate > 12'000'000) {
    fail("--data-bitrate must be between --bitrate and 12000000 bit/s");
  }
  if (o.decimate == 0) fail("--decimate must be >= 1");
  if (!(o.t0_s >= 0) || o.t0_s > 9.9e9) fail("--t0 must be 0..9.9e9 s");

  RecordOptions opt;
  opt.cfg.base_id = o.base_id;
  opt.cfg.node_id = static_cast<std::uint8_t>(o.node);
  opt.cfg.fd = o.fd;
  opt.cfg.brs = !o.no_brs;
  opt.cfg.extended_ids = o.extended;
  if (protocol::validate(opt.cfg) != Status::kOk) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "--base-id 0x%X --node %u: the node's ids (up to 0x%X) do not fit %s bits",
                  o.base_id, o.node,
                  static_cast<unsigned>(o.base_id + o.node * protocol::kNodeIdStride + 0x1F),
                  o.extended ? "29" : "11 (use --extended-ids)");
    fail(buf);
  }
  opt.scan_seq = static_cast<std::uint16_t>(o.seq);
  opt.axis_hint = parse_hint(o.axis_hint);
  opt.interface = o.iface;
  opt.t0_us = static_cast<std::uint64_t>(std::llround(o.t0_s * 1e6));
  opt.nominal_bps = o.bitrate;
  opt.data_bps = o.data_bitrate;
  opt.rate_hz = o.rate_hz;
  opt.decimate = o.decimate;

  const Progress progress = Progress::from_flags(o.progress, o.quiet);
  LoadedCloud in;
  std::string error;
  if (!load_cloud(o.file, units, progress, in, error)) fail(error);
  // A rangefinder sends its own frame: a PCD's VIEWPOINT says where that was.
  if (!o.file_frame && !move_to_sensor_frame(in, progress, error)) fail(error);

  sim::LogWriter writer;
  if (writer.open(o.out.c_str()) != Status::kOk) fail(o.out + ": cannot create");
  progress.note("writing %s", o.out.c_str());
  RecordSummary sum;
  const Status s = record_scan(
      in.cloud.view(), opt, [&writer](const sim::LogRecord& r) { return writer.write(r); }, sum,
      error);
  const Status closed = writer.close();
  if (s != Status::kOk || closed != Status::kOk) {
    std::remove(o.out.c_str());  // no partial log
    fail(s != Status::kOk ? (error.empty() ? o.out + ": write failed" : in.path + ": " + error)
                          : o.out + ": write failed");
  }
  const double span_s = static_cast<double>(sum.last_us - opt.t0_us) / 1e6;
  std::printf("%s: %u points in %u frames (ScanStart, %u %s, ScanEnd), crc32 0x%08X, %.3f s on the "
              "bus%s\n",
              o.out.c_str(), sum.points, sum.frames, sum.point_frames, o.fd ? "PointsFd" : "Points",
              sum.crc32, span_s,
              o.rate_hz > 0 ? " (fixed rate)"
              : o.fd        ? " (CAN FD)"
                            : " (classic CAN)");
  // The wire has no NaN: such records of the file are not sent, and the user must hear of it.
  if (in.stats.nan_skipped > 0) {
    std::fprintf(stderr, "levelscan record: %s: %llu NaN/Inf records not sent\n", in.path.c_str(),
                 static_cast<unsigned long long>(in.stats.nan_skipped));
  }
}

}  // namespace

void add_record_command(CLI::App& app) {
  auto o = std::make_shared<RecordCliOptions>();
  CLI::App* cmd = app.add_subcommand(
      "record", "Write the candump log a rangefinder would send for a point file");
  cmd->footer(
      "Frames: ScanStart, one Points frame per point (or PointsFd with 10 points a frame with\n"
      "--fd), ScanEnd with the count and CRC-32 (drivers/protocol/levelscan.dbc). Each line is\n"
      "stamped when its frame has gone over the bus: back to back at --bitrate (and\n"
      "--data-bitrate for the FD data phase), bit stuffing counted; or at --rate-hz frames/s.\n"
      "Points are rounded to the wire's 1 mm; one beyond +-32.767 m is an error.");
  cmd->add_option("POINTS", o->file, "point file: PCD, PLY, XYZ or CSV")->required();
  cmd->add_option("--out", o->out, "candump log to write (candump -l format)")
      ->required()
      ->type_name("FILE.log");
  cmd->add_flag("--fd", o->fd, "CAN FD: PointsFd frames, 10 points each (BRS set)");
  cmd->add_flag("--no-brs", o->no_brs, "FD frames without bit-rate switch (all at --bitrate)");
  cmd->add_option("--iface", o->iface, "interface name written in the log")->default_val(o->iface);
  cmd->add_option("--node", o->node, "node id (ids = base + node * 0x20 + offset)")->default_val(0);
  cmd->add_option("--base-id", o->base_id, "base CAN id (0x... accepted)")->default_str("0x300");
  cmd->add_flag("--extended-ids", o->extended, "29-bit identifiers");
  cmd->add_option("--rate-hz", o->rate_hz, "fixed frame rate, frames/s (0: as fast as the bus)")
      ->default_val(0);
  cmd->add_option("--bitrate", o->bitrate, "nominal bit rate, bit/s")->default_val(o->bitrate);
  cmd->add_option("--data-bitrate", o->data_bitrate, "CAN FD data-phase bit rate, bit/s")
      ->default_val(o->data_bitrate);
  cmd->add_option("--seq", o->seq, "scan sequence number")->default_val(0);
  cmd->add_option("--axis-hint", o->axis_hint, "ScanStart axis hint")
      ->check(CLI::IsMember({"x", "y", "z", "none"}))
      ->default_str("x");
  cmd->add_option("--t0", o->t0_s, "timestamp of the first frame's start, s")->default_val(0);
  cmd->add_option("--decimate", o->decimate, "keep every Nth point (smaller logs)")->default_val(1);
  cmd->add_option("--units", o->units, "length unit of the file's coordinates")
      ->check(CLI::IsMember({"m", "cm", "mm"}))
      ->default_str("m");
  cmd->add_flag("--file-frame", o->file_frame, "ignore a PCD's VIEWPOINT (sensor pose); send the file's frame");
  cmd->add_flag("--progress", o->progress, "progress notes on stderr (default: when a terminal)");
  cmd->add_flag("--quiet", o->quiet, "no progress notes");
  cmd->callback([o] { run_record(*o); });
}

}  // namespace levelscan::tools
