#pragma once
/// FUZZ_CHECK(cond, what): an invariant of a fuzz target. A broken one prints the condition and
/// aborts, which libFuzzer records as a crash with the input that caused it (kept in artifacts).
#include <cstdio>
#include <cstdlib>

#define FUZZ_CHECK(cond, what)                                                                 \
  do {                                                                                        \
    if (!(cond)) {                                                                             \
      std::fprintf(stderr, "%s:%d: invariant broken: %s (%s)\n", __FILE__, __LINE__, #cond,   \
                   what);                                                                      \
      std::abort();                                                                            \
    }                                                                                         \
  } while (false)
