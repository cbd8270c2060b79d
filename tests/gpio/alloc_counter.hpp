#pragma once
// Counts global operator new calls in this test binary, to prove hot paths do not allocate.
#include <cstddef>

namespace levelscan::test {
/// operator new calls since the program started.
std::size_t allocation_count();
}  // namespace levelscan::test
