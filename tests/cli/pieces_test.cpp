// The levelscan command's pieces, tested directly: bus timing, scan recording (decoded back with
// the protocol's assembler), PNG writing (read back with libpng), plane JSON and table.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <png.h>

#include "bus_timing.hpp"
#include "canvas.hpp"
#include "cloud_input.hpp"
#include "levelscan/protocol/codec.hpp"
#include "levelscan/protocol/scan_assembler.hpp"
#include "plane_json.hpp"
#include "plane_table.hpp"
#include "png_image.hpp"
#include "scan_recording.hpp"

namespace levelscan::tools {
namespace {

namespace fs = std::filesystem;

bus::CanFrame classic(std::uint32_t id, std::vector<std::uint8_t> data) {
  bus::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), f.data.begin());
  return f;
}

TEST(BusTiming, ClassicFrameWithinTheStuffingBounds) {
  // 47 + 8n bits without stuffing, at most (34 + 8n - 1) / 4 stuff bits (standard ids).
  std::mt19937 rng(1);
  for (int n = 0; n <= 8; ++n) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<std::uint8_t> d(static_cast<std::size_t>(n));
      for (auto& b : d) b = static_cast<std::uint8_t>(rng());
      const FrameBits b = frame_bits(classic(rng() & 0x7FFu, d));
      EXPECT_GE(b.nominal, 47u + 8u * static_cast<unsigned>(n));
      EXPECT_LE(b.nominal, 47u + 8u * static_cast<unsigned>(n) + (34u + 8u * static_cast<unsigned>(n) - 1u) / 4u);
      EXPECT_EQ(b.data, 0u);
    }
  }
}

TEST(BusTiming, AllZeroFrameIsStuffedHeavily) {
  // id 0, 8 zero bytes: long runs of dominant bits, a stuff bit after every five.
  const FrameBits zero = frame_bits(classic(0, std::vector<std::uint8_t>(8, 0)));
  const FrameBits alt = frame_bits(classic(0x555, std::vector<std::uint8_t>(8, 0x55)));
  EXPECT_GT(zero.nominal, alt.nominal + 10);
  // 0x555 with 0x55 data alternates: only the control field and CRC can add stuff bits.
  EXPECT_LE(alt.nominal, 111u + 6u);
}

TEST(BusTiming, FdFrameCarriesPointsFasterThanClassic) {
  bus::CanFrame fd;
  fd.id = 0x303;
  fd.fd = true;
  fd.brs = true;
  fd.len = 64;
  const FrameBits b = frame_bits(fd);
  EXPECT_GT(b.data, 64u * 8u);
  EXPECT_LT(b.nominal, 40u);
  // Ten points in one FD frame at 1/5 Mbit/s vs ten classic frames at 1 Mbit/s.
  const std::uint64_t fd_ns = frame_time_ns(fd, 1'000'000, 5'000'000);
  const std::uint64_t classic_ns = 10 * frame_time_ns(classic(0x302, std::vector<std::uint8_t>(8, 0x12)), 1'000'000, 0);
  EXPECT_LT(fd_ns * 5, classic_ns);
  fd.brs = false;
  EXPECT_EQ(frame_bits(fd).data, 0u);
  EXPECT_GT(frame_time_ns(fd, 1'000'000, 5'000'000), fd_ns * 3);
}

std::vector<float> random_cloud(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-30.0f, 30.0f);
  std::vector<float> xyz(3 * n);
  for (auto& v : xyz) v = d(rng);
  return xyz;
}

/// Records `xyz` and feeds every frame to a ScanAssembler; returns the assembled points.
std::vector<float> round_trip(const std::vector<float>& xyz, const RecordOptions& opt,
                              std::vector<sim::LogRecord>& records) {
  RecordSummary sum;
  std::string error;
  const Status s = record_scan(
      CloudView::interleaved(xyz.data(), xyz.size() / 3), opt,
      [&records](const sim::LogRecord& r) {
        records.push_back(r);
        return Status::kOk;
      },
      sum, error);
  EXPECT_EQ(s, Status::kOk) << error;
  std::vector<float> buffer(xyz.size() + 3);
  protocol::ScanAssembler as(opt.cfg, buffer.data(), static_cast<std::uint32_t>(buffer.size() / 3));
  bool done = false;
  for (const sim::LogRecord& r : records) {
    const protocol::AssemblerEvents ev = as.consume(r.frame, r.t_us);
    EXPECT_EQ(ev.dropped(), nullptr);
    if (ev.completed() != nullptr) done = true;
  }
  EXPECT_TRUE(done);
  const protocol::ScanView v = as.scan();
  return std::vector<float>(v.xyz, v.xyz + 3 * std::size_t{v.count});
}

TEST(ScanRecording, ClassicRoundTripWithin1mm) {
  const std::vector<float> xyz = random_cloud(70'000, 3);  // point index wraps past 65535
  RecordOptions opt;
  std::vector<sim::LogRecord> records;
  const std::vector<float> got = round_trip(xyz, opt, records);
  ASSERT_EQ(got.size(), xyz.size());
  for (std::size_t i = 0; i < xyz.size(); ++i) ASSERT_NEAR(got[i], xyz[i], 0.00051f) << i;
  EXPECT_EQ(records.size(), 70'000u + 2u);
  EXPECT_EQ(records.front().interface_name(), "can0");
  for (std::size_t i = 1; i < records.size(); ++i) {
    const std::uint64_t dt = records[i].t_us - records[i - 1].t_us;
    ASSERT_GE(dt, 110u);  // an 8-byte frame needs at least 111 bits at 1 Mbit/s
    ASSERT_LE(dt, 136u);
  }
}

TEST(ScanRecording, FdRoundTripWithin1mmAndCustomIds) {
  const std::vector<float> xyz = random_cloud(1'234, 4);  // last frame holds 4 points
  RecordOptions opt;
  opt.cfg.fd = true;
  opt.cfg.base_id = 0x500;
  opt.cfg.node_id = 3;
  opt.interface = "canfd1";
  opt.scan_seq = 0x1234;
  std::vector<sim::LogRecord> records;
  const std::vector<float> got = round_trip(xyz, opt, records);
  ASSERT_EQ(got.size(), xyz.size());
  for (std::size_t i = 0; i < xyz.size(); ++i) ASSERT_NEAR(got[i], xyz[i], 0.00051f) << i;
  EXPECT_EQ(records.size(), 124u + 2u);
  EXPECT_EQ(records[0].frame.id, 0x500u + 3u * 0x20u);
  EXPECT_TRUE(records[1].frame.fd);
  EXPECT_TRUE(records[1].frame.brs);
  EXPECT_EQ(records[1].frame.id, 0x563u);
  EXPECT_EQ(records.back().frame.len, 8u);
  const Result<protocol::ScanEnd> end = protocol::decode_scan_end(records.back().frame);
  ASSERT_TRUE(end.ok());
  EXPECT_EQ(end->scan_seq_lo, 0x34u);
  EXPECT_EQ(end->point_count, 1234u);
}

TEST(ScanRecording, FixedRateAndStartTime) {
  const std::vector<float> xyz = random_cloud(99, 5);
  RecordOptions opt;
  opt.rate_hz = 1000;
  opt.t0_us = 5'000'000;
  std::vector<sim::LogRecord> records;
  (void)round_trip(xyz, opt, records);
  ASSERT_EQ(records.size(), 101u);
  for (std::size_t i = 0; i < records.size(); ++i) EXPECT_EQ(records[i].t_us, 5'001'000u + 1000u * i);
}

TEST(ScanRecording, RefusesWhatTheWireCannotCarry) {
  std::vector<float> xyz = random_cloud(10, 6);
  xyz[3 * 7 + 1] = 40.0f;
  RecordOptions opt;
  RecordSummary sum;
  std::string error;
  int lines = 0;
  const auto sink = [&lines](const sim::LogRecord&) {
    ++lines;
    return Status::kOk;
  };
  EXPECT_EQ(record_scan(CloudView::interleaved(xyz.data(), 10), opt, sink, sum, error),
            Status::kOutOfRange);
  EXPECT_NE(error.find("point 7"), std::string::npos) << error;
  EXPECT_EQ(lines, 0);  // nothing written before the check
  opt.interface = "an interface name too long";
  EXPECT_EQ(record_scan(CloudView::interleaved(xyz.data(), 5), opt, sink, sum, error),
            Status::kInvalidArgument);
  opt.interface = "can0";
  opt.cfg.base_id = 0x7F0;
  EXPECT_EQ(record_scan(CloudView::interleaved(xyz.data(), 5), opt, sink, sum, error),
            Status::kInvalidArgument);
  opt.cfg.base_id = 0x300;
  const auto failing = [](const sim::LogRecord&) { return Status::kUnavailable; };
  EXPECT_EQ(record_scan(CloudView::interleaved(xyz.data(), 5), opt, failing, sum, error),
            Status::kUnavailable);
}

/// Reads a PNG back with libpng: width, height, channels and the 8-bit samples.
struct PngRead {
  bool ok = false;
  std::uint32_t width = 0, height = 0, channels = 0;
  std::vector<std::uint8_t> pixels;
};

PngRead read_png(const std::string& path) {
  PngRead out;
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&img, path.c_str()) == 0) return out;
  out.channels = PNG_IMAGE_SAMPLE_CHANNELS(img.format);
  out.width = img.width;
  out.height = img.height;
  out.pixels.resize(PNG_IMAGE_SIZE(img));
  out.ok = png_image_finish_read(&img, nullptr, out.pixels.data(), 0, nullptr) != 0;
  return out;
}

TEST(PngImage, RgbAndBitImagesReadBack) {
  const fs::path dir = fs::temp_directory_path() / ("levelscan_cli_png_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  RgbImage img(40, 30, 10);
  fill_box(img, 5, 5, 9, 9, Rgb{200, 10, 20});
  draw_text(img, 12, 12, "WALL 1.5 m2", 1, Rgb{255, 255, 255});
  std::string error;
  ASSERT_TRUE(write_png((dir / "rgb.png").string(), img, error)) << error;
  const PngRead r = read_png((dir / "rgb.png").string());
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.width, 40u);
  EXPECT_EQ(r.height, 30u);
  ASSERT_EQ(r.channels, 3u);
  EXPECT_EQ(r.pixels[3 * (7 * 40 + 7)], 200);
  EXPECT_EQ(r.pixels[3 * (0 * 40 + 0)], 10);
  EXPECT_EQ(std::memcmp(r.pixels.data(), img.rgb.data(), img.rgb.size()), 0);

  std::vector<std::uint64_t> words(BitImage::words_for(70, 3), 0);
  const BitImage bits(words.data(), 70, 3);
  bits.set(0, 0);   // bottom row, u = 0: drawn bottom right when mirrored
  bits.set(69, 2);  // top row, last column: drawn top left when mirrored
  ASSERT_TRUE(write_png((dir / "bits.png").string(), bits, true, error)) << error;
  const PngRead b = read_png((dir / "bits.png").string());
  ASSERT_TRUE(b.ok);
  ASSERT_EQ(b.channels, 1u);
  EXPECT_EQ(b.width, 70u);
  EXPECT_EQ(b.pixels[2 * 70 + 69], 255);
  EXPECT_EQ(b.pixels[0], 255);
  EXPECT_EQ(b.pixels[1], 0);

  EXPECT_FALSE(write_png((dir / "missing_dir" / "x.png").string(), img, error));
  EXPECT_NE(error.find("missing_dir"), std::string::npos);
  EXPECT_FALSE(write_png((dir / "empty.png").string(), RgbImage(), error));
  fs::remove_all(dir);
}

TEST(Canvas, TextIsDrawnAndClipped) {
  RgbImage img(20, 10, 0);
  EXPECT_EQ(text_width("AB", 1), 11);
  draw_text(img, 1, 1, "1", 1, Rgb{255, 0, 0});
  // '1': the top row has its one pixel in the middle column.
  EXPECT_EQ(img.at(3, 1)[0], 255);
  EXPECT_EQ(img.at(1, 1)[0], 0);
  draw_text(img, -50, -50, "CLIPPED %", 3, Rgb{1, 2, 3});  // must not write out of bounds
  outline_box(img, -5, -5, 100, 100, 2, Rgb{9, 9, 9});
  EXPECT_EQ(img.at(0, 0)[0], 0);
}

TEST(PlaneJson, HasTheIssueKeys) {
  PlaneStats p;
  p.id = 4;
  p.area_m2 = 1.25f;
  p.mean_m = {3.0f, 0.5f, 1.0f};
  const nlohmann::json j = plane_json(p, RotationDeg{10, 20});
  for (const char* k : {"id", "level_m", "area_m2", "origin_m", "mean_m", "var_m2", "std_m",
                        "mode_m", "points", "pixels", "bbox_min_m", "bbox_max_m", "rotation_deg"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["rotation_deg"]["h"], 10.0);
  EXPECT_EQ(j["area_m2"], 1.25);
  EXPECT_EQ(j["mean_m"].size(), 3u);
  EXPECT_TRUE(json_number(std::nanf("")).is_null());
  EXPECT_TRUE(wall_json(WallReport{}).is_null());
  EXPECT_TRUE(door_json(DoorReport{}).is_null());
  DoorReport d;
  d.kind = DoorKind::kOpening;
  EXPECT_EQ(door_json(d)["kind"], "opening");
  EXPECT_TRUE(door_json(d)["plane"].is_null());
}

TEST(PlaneTable, OneRowPerPlane) {
  std::vector<PlaneStats> planes(3);
  for (std::uint16_t i = 0; i < 3; ++i) planes[i].id = i;
  char* buf = nullptr;
  std::size_t size = 0;
  std::FILE* f = open_memstream(&buf, &size);
  ASSERT_NE(f, nullptr);
  const RotationDeg rot[3] = {{0, 0}, {5, 10}, {0, 0}};
  print_plane_table(f, Span<const PlaneStats>(planes.data(), 3), Span<const RotationDeg>(rot, 3));
  std::fclose(f);
  const std::string text(buf, size);
  std::free(buf);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 4);
  EXPECT_NE(text.find("R(h;v)"), std::string::npos);
  EXPECT_NE(text.find("5;10"), std::string::npos);
}

LoadedCloud cloud_of(std::vector<float> xyz) {
  LoadedCloud c;
  c.path = "cloud.pcd";
  c.cloud.xyz = std::move(xyz);
  return c;
}

TEST(Capacities, SizedFromTheCloudAndTheParameters) {
  // A 10 m x 4 m x 3 m box of 1000 points.
  std::vector<float> xyz;
  for (int i = 0; i < 1000; ++i) {
    xyz.insert(xyz.end(), {0.01f * static_cast<float>(i), 4.0f * static_cast<float>(i % 7) / 6.0f,
                           3.0f * static_cast<float>(i % 5) / 4.0f});
  }
  const LoadedCloud in = cloud_of(xyz);
  ScanParams p;
  Capacities c;
  std::string error;
  ASSERT_TRUE(capacities_for(in, p, false, c, error)) << error;
  EXPECT_EQ(c.max_points, 1000u);
  EXPECT_TRUE(c.valid());
  EXPECT_GE(c.max_levels, kDefaultMaxLevels);
  EXPECT_EQ(c.max_image_pixels, kDefaultMaxImagePixels);  // 4.4 x 3.3 m at 2 cm fits the default
  p.qD_m = 0.001f;  // 4400 x 3300 pixels: more than the default, within the limit
  ASSERT_TRUE(capacities_for(in, p, false, c, error)) << error;
  EXPECT_GE(c.max_image_pixels, 4400u * 3300u);
  EXPECT_GE(c.max_image_side, 4400u);
  p.qD_m = 0.0001f;  // 44000 pixels a side: beyond the core's limit, named
  EXPECT_FALSE(capacities_for(in, p, false, c, error));
  EXPECT_EQ(error.rfind("--qD 0.0001:", 0), 0u) << error;
  // Auto-tuned qD: the forward view fits itself to the default image capacity.
  ASSERT_TRUE(capacities_for(in, p, true, c, error)) << error;
  EXPECT_EQ(c.max_image_pixels, kDefaultMaxImagePixels);
  p = ScanParams{};
  p.lvlS_m = 1e-6f;  // 10 m in 1 um steps: too many levels
  EXPECT_FALSE(capacities_for(in, p, false, c, error));
  EXPECT_EQ(error.rfind("--lvlS 1e-06:", 0), 0u) << error;
}

TEST(Capacities, MoreThanTheCoresPointLimitIsRefused) {
  const LoadedCloud in = cloud_of(std::vector<float>(3 * (std::size_t{kMaxPointsLimit} + 1), 1.0f));
  Capacities c;
  std::string error;
  EXPECT_FALSE(capacities_for(in, ScanParams{}, true, c, error));
  EXPECT_NE(error.find("cloud.pcd: 4194305 points exceed the core's limit of 4194304 (keep every k-th point: "
                       "--decimate 2)"),
            std::string::npos)
      << error;
  LoadedCloud big = in;
  decimate_cloud(big, 2);
  EXPECT_EQ(big.cloud.size(), std::size_t{kMaxPointsLimit / 2 + 1});
  EXPECT_EQ(big.decimated_out, std::uint64_t{kMaxPointsLimit / 2});
  EXPECT_TRUE(capacities_for(big, ScanParams{}, true, c, error)) << error;
}

}  // namespace
}  // namespace levelscan::tools
