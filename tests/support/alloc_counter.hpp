#pragma once
// Counts the allocations of a test binary, to prove hot paths allocate nothing. Linking
// levelscan::alloc_counter replaces every global operator new (and, in a dynamically linked
// binary, malloc, calloc and realloc) with one that counts; a test compares two counts.
#include <cstddef>

namespace levelscan::test {
/// Allocation calls since the program started: operator new in every form, plus malloc, calloc
/// and realloc where the binary is dynamically linked (a static glibc cannot have them replaced).
std::size_t allocation_count();
}  // namespace levelscan::test
