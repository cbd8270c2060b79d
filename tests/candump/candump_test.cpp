#include "levelscan/sim/candump.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <string>

using levelscan::Status;
using levelscan::bus::CanFrame;
using levelscan::sim::Direction;
using levelscan::sim::format_line;
using levelscan::sim::LogRecord;
using levelscan::sim::parse_line;

namespace {

std::string data_dir() { return LEVELSCAN_CANDUMP_DATA_DIR; }

std::string hex_of(const CanFrame& f) {
  std::string s;
  char b[3];
  for (std::uint8_t i = 0; i < f.len && !f.remote; ++i) {
    std::snprintf(b, sizeof(b), "%02X", f.data[i]);
    s += b;
  }
  return s;
}

bool same(const LogRecord& a, const LogRecord& b) {
  const CanFrame &x = a.frame, &y = b.frame;
  return a.t_us == b.t_us && a.interface_name() == b.interface_name() &&
         a.direction == b.direction && x.id == y.id && x.len == y.len &&
         x.extended == y.extended && x.fd == y.fd && x.brs == y.brs && x.esi == y.esi &&
         x.remote == y.remote && x.error == y.error && hex_of(x) == hex_of(y);
}

}  // namespace

// The header's table of examples, line by line.
TEST(CandumpParse, TheHeaderTable) {
  auto p = parse_line("(1436509052.249713) vcan0 123#DEADBEEF");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.t_us, 1436509052249713ull);
  EXPECT_EQ(p.record.interface_name(), "vcan0");
  EXPECT_EQ(p.record.frame.id, 0x123u);
  EXPECT_FALSE(p.record.frame.extended);
  EXPECT_EQ(hex_of(p.record.frame), "DEADBEEF");
  EXPECT_EQ(p.record.direction, Direction::kNone);

  p = parse_line("(1436509052.249713) vcan0 12345678#00");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.extended);
  EXPECT_EQ(p.record.frame.id, 0x12345678u);
  EXPECT_EQ(p.record.frame.len, 1);

  p = parse_line("(0000000001.000000) can0 7FF#");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.t_us, 1'000'000u);
  EXPECT_EQ(p.record.frame.len, 0);

  p = parse_line("(0000000001.000000) can0 123#R");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.remote);
  EXPECT_EQ(p.record.frame.len, 0);
  p = parse_line("(0000000001.000000) can0 123#R5");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.remote);
  EXPECT_EQ(p.record.frame.len, 5);

  p = parse_line("(0000000001.000000) can0 123##1DEADBEEF");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.fd);
  EXPECT_TRUE(p.record.frame.brs);
  EXPECT_FALSE(p.record.frame.esi);
  EXPECT_EQ(hex_of(p.record.frame), "DEADBEEF");
  p = parse_line("(0000000001.000000) can0 123##2");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.esi);
  EXPECT_FALSE(p.record.frame.brs);

  p = parse_line("(0000000001.000000) can0 20000004#0004000000000000");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_TRUE(p.record.frame.error);
  EXPECT_EQ(p.record.frame.id, 0x4u);
  EXPECT_FALSE(p.record.frame.extended);
  EXPECT_EQ(p.record.frame.len, 8);

  p = parse_line("(0000000001.000000) can0 123#11.22.33");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(hex_of(p.record.frame), "112233");

  p = parse_line("(0000000001.000000) can0 123#1122334455667788_9");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.frame.len, 8);

  p = parse_line("(0000000001.000000) can0 123#DEADBEEF R");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.direction, Direction::kRx);
  p = parse_line("(0000000001.000000) can0 123#DEADBEEF T\r\n");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.direction, Direction::kTx);
}

TEST(CandumpParse, LowercaseHexAndRunsOfSpaces) {
  auto p = parse_line("  (1.000001)\t  vcan0   1ab#deadbeef  ");
  ASSERT_EQ(p.status, Status::kOk) << p.error;
  EXPECT_EQ(p.record.t_us, 1'000'001u);
  EXPECT_EQ(p.record.frame.id, 0x1ABu);
  EXPECT_EQ(hex_of(p.record.frame), "DEADBEEF");
}

TEST(CandumpParse, BlankAndCommentLinesAreSkipped) {
  for (const char* s : {"", "   ", "\n", "\r\n", "# recorded by hand", "  # indented"}) {
    const auto p = parse_line(s);
    EXPECT_EQ(p.status, Status::kOk) << s;
    EXPECT_TRUE(p.skipped) << s;
  }
}

TEST(CandumpParse, MalformedLinesSayWhat) {
  const std::pair<const char*, const char*> bad[] = {
      {"1436509052.249713 vcan0 123#00", "timestamp must be"},
      {"(1436509052) vcan0 123#00", "no '.'"},
      {"(1436509052.2497) vcan0 123#00", "exactly 6 fractional"},
      {"(1436509052.2497131) vcan0 123#00", "exactly 6 fractional"},
      {"(.249713) vcan0 123#00", "1 to 12 digits"},
      {"(14a6509052.249713) vcan0 123#00", "not decimal"},
      {"(1436509052.24971x) vcan0 123#00", "not decimal"},
      {"(1.000000)", "missing interface"},
      {"(1.000000) vcan0", "missing frame"},
      {"(1.000000) averyveryverylongname0 123#00", "longer than 15"},
      {"(1.000000) vcan0 12300", "no '#'"},
      {"(1.000000) vcan0 1234#00", "3 or 8 hex"},
      {"(1.000000) vcan0 12#00", "3 or 8 hex"},
      {"(1.000000) vcan0 12G#00", "bad hex digit in id"},
      {"(1.000000) vcan0 800#00", "above 7FF"},
      {"(1.000000) vcan0 40000000#00", "above 29 bits"},
      {"(1.000000) vcan0 A0000001#00", "beyond CAN_ERR_FLAG"},
      {"(1.000000) vcan0 123#DEADBEE", "odd number"},
      {"(1.000000) vcan0 123#DEADBEEG", "bad hex digit in data"},
      {"(1.000000) vcan0 123#112233445566778899", "longer than 8"},
      {"(1.000000) vcan0 123#R9", "0 to 8"},
      {"(1.000000) vcan0 123#R12", "trailing"},
      {"(1.000000) vcan0 20000004#R", "cannot be remote"},
      {"(1.000000) vcan0 20000004##100", "cannot be FD"},
      {"(1.000000) vcan0 123##", "no flags"},
      {"(1.000000) vcan0 123##4DEAD", "flags nibble"},
      {"(1.000000) vcan0 123##1112233445566778899", "not a valid FD length"},
      {"(1.000000) vcan0 123##0" "00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF"
       "00112233445566778899AABBCCDDEEFF00112233445566778899AABBCCDDEEFF00",
       "longer than 64"},
      {"(1.000000) vcan0 123##100_9", "not allowed on FD"},
      {"(1.000000) vcan0 123#1122_9", "'_' must follow 8"},
      {"(1.000000) vcan0 123#1122334455667788_3", "'_' must follow 8"},
      {"(1.000000) vcan0 123#00 X", "only a direction flag"},
      {"(1.000000) vcan0 123#00 R extra", "after the direction"},
  };
  for (const auto& [line, why] : bad) {
    const auto p = parse_line(line);
    EXPECT_EQ(p.status, Status::kDataLoss) << line;
    EXPECT_FALSE(p.skipped) << line;
    EXPECT_NE(std::string(p.error).find(why), std::string::npos)
        << line << " -> " << p.error << " (wanted " << why << ")";
  }
}

TEST(CandumpFormat, ExactlyAsCandumpWritesIt) {
  LogRecord r;
  r.t_us = 1436509052249713ull;
  ASSERT_EQ(r.set_interface("vcan0"), Status::kOk);
  r.frame.id = 0x123;
  r.frame.len = 4;
  r.frame.data = {0xDE, 0xAD, 0xBE, 0xEF};
  EXPECT_EQ(format_line(r), "(1436509052.249713) vcan0 123#DEADBEEF");
  r.t_us = 5;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 123#DEADBEEF");
  r.frame.extended = true;
  r.frame.id = 0x1ABCDEF;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 01ABCDEF#DEADBEEF");
  r.frame.fd = true;
  r.frame.brs = true;
  r.frame.esi = true;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 01ABCDEF##3DEADBEEF");
  r.frame = CanFrame{};
  r.frame.id = 0x7FF;
  r.frame.remote = true;
  r.frame.len = 3;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 7FF#R3");
  r.frame.len = 0;
  r.direction = Direction::kTx;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 7FF#R T");
  r.frame = CanFrame{};
  r.frame.error = true;
  r.frame.id = 0x4;
  r.frame.len = 8;
  r.direction = Direction::kNone;
  EXPECT_EQ(format_line(r), "(0000000000.000005) vcan0 20000004#0000000000000000");
}

TEST(CandumpFormat, RefusesWhatNoLineCanCarry) {
  LogRecord r;
  ASSERT_EQ(r.set_interface("can0"), Status::kOk);
  char buf[512];
  std::size_t len = 99;
  r.frame.id = 0x800;  // 12 bits, not extended
  EXPECT_EQ(format_line(r, buf, sizeof(buf), len), Status::kInvalidArgument);
  EXPECT_EQ(len, 0u);
  r.frame.id = 1;
  r.frame.len = 9;
  EXPECT_EQ(format_line(r, buf, sizeof(buf), len), Status::kInvalidArgument);
  r.frame.fd = true;
  r.frame.len = 13;  // not an FD length
  EXPECT_EQ(format_line(r, buf, sizeof(buf), len), Status::kInvalidArgument);
  r.frame.len = 12;
  r.frame.remote = true;
  EXPECT_EQ(format_line(r, buf, sizeof(buf), len), Status::kInvalidArgument);
  r.frame.remote = false;
  EXPECT_EQ(format_line(r, buf, 10, len), Status::kResourceExhausted);
  EXPECT_STREQ(buf, "");
  EXPECT_EQ(format_line(r, buf, sizeof(buf), len), Status::kOk);
  LogRecord no_iface;
  EXPECT_EQ(format_line(no_iface), "");
  EXPECT_EQ(r.set_interface(""), Status::kInvalidArgument);
  EXPECT_EQ(r.set_interface("has space"), Status::kInvalidArgument);
  EXPECT_EQ(r.set_interface("sixteen_chars_xx"), Status::kInvalidArgument);
}

TEST(CandumpRoundTrip, RandomFramesSurviveFormatThenParse) {
  std::mt19937 rng(1);
  const std::uint8_t fd_lens[] = {0, 1, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int i = 0; i < 5000; ++i) {
    LogRecord r;
    r.t_us = (static_cast<std::uint64_t>(rng()) << 20) ^ rng();
    ASSERT_EQ(r.set_interface(i % 2 ? "vcan0" : "can_long_name15"), Status::kOk);
    r.direction = static_cast<Direction>(rng() % 3);
    CanFrame& f = r.frame;
    switch (i % 5) {
      case 0: f.len = static_cast<std::uint8_t>(rng() % 9); break;
      case 1:
        f.remote = true;
        f.len = static_cast<std::uint8_t>(rng() % 9);
        break;
      case 2:
      case 3:
        f.fd = true;
        f.brs = rng() % 2;
        f.esi = rng() % 2;
        f.len = fd_lens[rng() % 11];
        break;
      default:
        f.error = true;
        f.len = static_cast<std::uint8_t>(rng() % 9);
        break;
    }
    f.extended = !f.error && rng() % 2;
    f.id = static_cast<std::uint32_t>(rng()) & (f.extended || f.error ? 0x1FFFFFFFu : 0x7FFu);
    if (!f.remote) {
      for (std::uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<std::uint8_t>(rng());
    }
    const std::string line = format_line(r);
    ASSERT_FALSE(line.empty()) << i;
    const auto p = parse_line(line);
    ASSERT_EQ(p.status, Status::kOk) << line << ": " << p.error;
    ASSERT_TRUE(same(p.record, r)) << line;
    ASSERT_EQ(format_line(p.record), line);
  }
}

TEST(CandumpFiles, HandWrittenCandumpLogsParse) {
  const std::pair<const char*, std::size_t> files[] = {{"candump_classic.log", 10},
                                                       {"candump_fd.log", 5},
                                                       {"candump_error.log", 3},
                                                       {"candump_direction.log", 4}};
  for (const auto& [name, count] : files) {
    const auto log = levelscan::sim::read_log_file(data_dir() + "/" + name);
    EXPECT_EQ(log.status, Status::kOk) << name;
    EXPECT_EQ(log.records.size(), count) << name;
    for (const auto& e : log.errors) ADD_FAILURE() << e;
    // What we write back is what candump wrote (these files use candump's exact format).
    std::ifstream in(data_dir() + "/" + name);
    std::string text;
    for (const auto& rec : log.records) {
      ASSERT_TRUE(std::getline(in, text));
      EXPECT_EQ(format_line(rec), text) << name;
    }
  }
  const auto fd = levelscan::sim::read_log_file(data_dir() + "/candump_fd.log");
  ASSERT_EQ(fd.records.size(), 5u);
  EXPECT_EQ(fd.records[2].frame.len, 64);
  EXPECT_TRUE(fd.records[2].frame.extended);
  EXPECT_EQ(fd.records[2].frame.data[63], 0x3F);
}

TEST(CandumpFiles, BadLinesAreCountedWithTheirLineNumbers) {
  const std::string path = data_dir() + "/broken.log";
  const auto log = levelscan::sim::read_log_file(path);
  EXPECT_EQ(log.status, Status::kDataLoss);
  EXPECT_EQ(log.records.size(), 2u) << "line 1 and line 14";
  EXPECT_EQ(log.skipped_lines, 2u);
  EXPECT_EQ(log.bad_lines, 10u);
  ASSERT_EQ(log.errors.size(), 10u);
  EXPECT_EQ(log.errors[0], path + ": line 4: timestamp needs exactly 6 fractional digits");
  EXPECT_EQ(log.errors[1].rfind(path + ": line 5: ", 0), 0u) << log.errors[1];
  EXPECT_EQ(log.errors[9].rfind(path + ": line 13: ", 0), 0u) << log.errors[9];
  for (const auto& e : log.errors) {
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line per error";
  }
}

TEST(CandumpFiles, ReaderSurvivesOverlongLinesAndMissingFiles) {
  const std::string path = testing::TempDir() + "candump_long.log";
  {
    std::ofstream out(path);
    out << "(1.000000) vcan0 123#00\n" << std::string(5000, 'A') << "\n"
        << "(2.000000) vcan0 124#01";  // last line without newline
  }
  levelscan::sim::LogReader reader;
  ASSERT_EQ(reader.open(path.c_str()), Status::kOk);
  LogRecord r;
  EXPECT_EQ(reader.next(r), Status::kOk);
  EXPECT_EQ(reader.next(r), Status::kDataLoss);
  EXPECT_NE(std::string(reader.error()).find("line 2: line longer than"), std::string::npos)
      << reader.error();
  EXPECT_EQ(reader.next(r), Status::kOk);
  EXPECT_EQ(r.frame.id, 0x124u);
  EXPECT_EQ(reader.line_number(), 3u);
  EXPECT_EQ(reader.next(r), Status::kOutOfRange);
  EXPECT_EQ(reader.records(), 2u);
  levelscan::sim::LogReader none;
  EXPECT_EQ(none.next(r), Status::kUnavailable);
  EXPECT_EQ(none.open("/nonexistent/dir/x.log"), Status::kNotFound);
  EXPECT_EQ(levelscan::sim::read_log_file("/nonexistent/x.log").status, Status::kNotFound);
}

TEST(CandumpFiles, WriterThenReaderGivesTheSameRecords) {
  const std::string path = testing::TempDir() + "candump_rt.log";
  std::vector<LogRecord> recs;
  {
    levelscan::sim::LogWriter w;
    ASSERT_EQ(w.open(path.c_str()), Status::kOk);
    for (int i = 0; i < 50; ++i) {
      LogRecord r;
      r.t_us = 1'000'000u * static_cast<std::uint64_t>(i) + 17u;
      ASSERT_EQ(r.set_interface("vcan0"), Status::kOk);
      r.frame.id = static_cast<std::uint32_t>(0x300 + i % 32);
      r.frame.fd = i % 3 == 0;
      r.frame.len = r.frame.fd ? 64 : 8;
      for (std::uint8_t k = 0; k < r.frame.len; ++k) {
        r.frame.data[k] = static_cast<std::uint8_t>(i + k);
      }
      ASSERT_EQ(w.write(r), Status::kOk);
      recs.push_back(r);
    }
    LogRecord bad;  // no interface: refused, not written
    EXPECT_EQ(w.write(bad), Status::kInvalidArgument);
    EXPECT_EQ(w.lines_written(), 50u);
    EXPECT_EQ(w.close(), Status::kOk);
  }
  const auto log = levelscan::sim::read_log_file(path);
  ASSERT_EQ(log.status, Status::kOk);
  ASSERT_EQ(log.records.size(), recs.size());
  for (std::size_t i = 0; i < recs.size(); ++i) EXPECT_TRUE(same(log.records[i], recs[i])) << i;
  levelscan::sim::LogWriter w;
  EXPECT_EQ(w.open("/nonexistent/dir/out.log"), Status::kUnavailable);
  EXPECT_EQ(w.write(recs[0]), Status::kUnavailable);
}
