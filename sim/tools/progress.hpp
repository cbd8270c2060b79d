#pragma once
/// Progress notes for long runs, on stderr so stdout stays the result (table or JSON).
/// On by default when stderr is a terminal; --progress forces it, --quiet silences it.
#include <chrono>
#include <cstdarg>

namespace levelscan::tools {

class Progress {
 public:
  /// `mode`: -1 quiet, 0 automatic (stderr is a terminal), 1 always.
  explicit Progress(int mode);
  /// The mode a command's --progress and --quiet flags ask for (--quiet wins; neither: automatic).
  static Progress from_flags(bool progress, bool quiet) {
    return Progress(quiet ? -1 : progress ? 1 : 0);
  }
  /// "levelscan: <printf text>" and a newline, when enabled.
  void note(const char* fmt, ...) const __attribute__((format(printf, 2, 3)));
  bool enabled() const { return enabled_; }

 private:
  bool enabled_ = false;
};

/// Milliseconds since construction (steady clock).
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  double ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace levelscan::tools
