#include "progress.hpp"

#include <cstdio>

#include <unistd.h>

namespace levelscan::tools {

Progress::Progress(int mode) : enabled_(mode > 0 || (mode == 0 && isatty(STDERR_FILENO) == 1)) {}

void Progress::note(const char* fmt, ...) const {
  if (!enabled_) return;
  std::fputs("levelscan: ", stderr);
  va_list args;
  va_start(args, fmt);
  std::vfprintf(stderr, fmt, args);
  va_end(args);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

}  // namespace levelscan::tools
