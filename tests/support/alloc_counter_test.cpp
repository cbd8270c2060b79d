// Part of levelscan::alloc_counter, so every test binary that proves "no allocation" with the
// counter also proves the counter sees allocations in that binary (a test that can fail).
#include <gtest/gtest.h>

#include <cstdlib>
#include <new>
#include <vector>

#include "alloc_counter.hpp"

namespace levelscan::test {
namespace {

void* volatile g_sink = nullptr;  ///< keeps the compiler from eliding an allocation pair

TEST(AllocationCounter, CountsOperatorNewInThisBinary) {
  const std::size_t before = allocation_count();
  auto* v = new std::vector<int>(10);  // the vector and its buffer
  g_sink = v;
  const std::size_t after_new = allocation_count();
  delete v;
  g_sink = new (std::nothrow) int[4];
  const std::size_t after_nothrow = allocation_count();
  delete[] static_cast<int*>(g_sink);
  EXPECT_GE(after_new - before, 2u);
  EXPECT_EQ(after_nothrow - after_new, 1u);
}

#if LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC
TEST(AllocationCounter, CountsMallocCallocReallocInThisBinary) {
  const std::size_t before = allocation_count();
  g_sink = std::malloc(16);
  g_sink = std::realloc(g_sink, 64);
  std::free(g_sink);
  g_sink = std::calloc(4, 4);
  std::free(g_sink);
  EXPECT_EQ(allocation_count() - before, 3u);
}
#endif

}  // namespace
}  // namespace levelscan::test
