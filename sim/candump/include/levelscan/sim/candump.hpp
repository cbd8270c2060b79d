#pragma once
/// The candump `-l` log format (can-utils), read and written: the project's recordings, golden
/// vectors and bug reports. Lines we write are read by can-utils' canplayer and python-can.
///
/// | line                                          | frame                                       |
/// |-----------------------------------------------|---------------------------------------------|
/// | `(1436509052.249713) vcan0 123#DEADBEEF`      | std id 0x123, 4 bytes                       |
/// | `(1436509052.249713) vcan0 12345678#00`       | ext id 0x12345678 (8 hex digits), 1 byte    |
/// | `(0000000001.000000) can0 7FF#`               | std id 0x7FF, no data                       |
/// | `(0000000001.000000) can0 123#R`              | remote, len 0                               |
/// | `(0000000001.000000) can0 123#R5`             | remote, len 5                               |
/// | `(0000000001.000000) can0 123##1DEADBEEF`     | FD, flags nibble 1 = BRS (2 = ESI), 4 bytes |
/// | `(0000000001.000000) can0 20000004#0004...00` | error frame (CAN_ERR_FLAG), class 0x4       |
/// | `(0000000001.000000) can0 123#11.22.33`       | '.' separators between bytes are allowed    |
/// | `(0000000001.000000) can0 123#1122334455667788_9` | len 8 with a raw DLC 9..F: DLC ignored  |
/// | `(0000000001.000000) can0 123#DEADBEEF R`     | trailing direction flag (' R' rx, ' T' tx)  |
///
/// Timestamps have exactly six fractional digits (canplayer reads them as microseconds). Runs of
/// spaces or tabs separate fields; a trailing CR is ignored. FD payloads must have a valid FD length.
/// Blank lines and lines starting with '#' are skipped (counted, not errors).
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "levelscan/bus/can_frame.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan::sim {

/// SocketCAN's CAN_ERR_FLAG: set in a logged id, the frame is an error frame.
inline constexpr std::uint32_t kCanErrFlag = 0x20000000u;
/// Longest interface name (IFNAMSIZ - 1).
inline constexpr std::size_t kMaxInterfaceLen = 15;
/// Longest log line accepted by LogReader (a 64-byte FD frame needs about 170).
inline constexpr std::size_t kMaxLineLen = 512;

/// The optional trailing direction flag newer candump versions write.
enum class Direction : std::uint8_t { kNone = 0, kRx = 1, kTx = 2 };

/// One log line: when, where, what.
struct LogRecord {
  std::uint64_t t_us = 0;  ///< timestamp, microseconds (seconds * 1e6 + fraction)
  std::array<char, kMaxInterfaceLen + 1> interface{};  ///< NUL-terminated
  bus::CanFrame frame;
  Direction direction = Direction::kNone;

  std::string_view interface_name() const { return std::string_view(interface.data()); }
  /// kInvalidArgument for an empty name, one with whitespace or longer than 15.
  Status set_interface(std::string_view name);
};

/// The outcome of parsing one line.
struct ParsedLine {
  Status status = Status::kOk;  ///< kOk, or kDataLoss for a malformed line
  bool skipped = false;         ///< blank or '#' comment line (status kOk, no record)
  const char* error = "";       ///< what was wrong, when status is not kOk
  LogRecord record;
};

/// Parses one line (with or without its newline).
ParsedLine parse_line(std::string_view line);

/// Writes the line (no newline) into out[0..cap); kResourceExhausted if it does not fit (then
/// out holds an empty string), kInvalidArgument for a frame no log line can represent.
Status format_line(const LogRecord& record, char* out, std::size_t cap, std::size_t& len);
/// The same, as a string (empty on failure).
std::string format_line(const LogRecord& record);

/// Reads a log file line by line with a fixed line buffer (no allocation per line).
class LogReader {
 public:
  LogReader() = default;
  ~LogReader();
  LogReader(const LogReader&) = delete;
  LogReader& operator=(const LogReader&) = delete;

  /// kNotFound if the file cannot be opened.
  Status open(const char* path);
  /// kOk with the next record; kDataLoss for a bad line (error() says "FILE: line N: ..."; call
  /// again to go on); kOutOfRange at the end of the file; kUnavailable if not open.
  Status next(LogRecord& out);
  /// The last bad line's message, "FILE: line N: what".
  const char* error() const { return error_.data(); }
  std::size_t line_number() const { return line_; }
  std::size_t bad_lines() const { return bad_lines_; }
  std::size_t skipped_lines() const { return skipped_lines_; }
  std::size_t records() const { return records_; }

 private:
  std::FILE* file_ = nullptr;
  std::array<char, 256> path_{};
  std::array<char, 320> error_{};
  std::array<char, kMaxLineLen + 2> line_buf_{};
  std::size_t line_ = 0, bad_lines_ = 0, skipped_lines_ = 0, records_ = 0;
};

/// A whole log file in memory (host side): its records and one message per bad line.
struct LogFile {
  Status status = Status::kOk;  ///< kNotFound if unreadable; kDataLoss if any line was bad
  std::vector<LogRecord> records;
  std::vector<std::string> errors;  ///< "FILE: line N: what", one per bad line
  std::size_t bad_lines = 0;
  std::size_t skipped_lines = 0;
};
LogFile read_log_file(const std::string& path);

/// Writes records as candump `-l` lines.
class LogWriter {
 public:
  LogWriter() = default;
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// kUnavailable if the file cannot be created.
  Status open(const char* path);
  Status write(const LogRecord& record);
  /// Flushes and closes; kUnavailable if a write failed at any point.
  Status close();
  std::size_t lines_written() const { return lines_; }

 private:
  std::FILE* file_ = nullptr;
  bool failed_ = false;
  std::size_t lines_ = 0;
};

}  // namespace levelscan::sim
