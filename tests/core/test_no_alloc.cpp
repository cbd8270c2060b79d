// Proves that scans allocate nothing once the workspace exists: every allocation function of
// this binary is replaced by a counting one, and scans of several clouds must count zero.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "cloud_builders.hpp"
#include "levelscan/core/level_scanner.hpp"

extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(std::size_t n) {
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(std::size_t a, std::size_t b) {
  note();
  return __libc_calloc(a, b);
}
extern "C" void* realloc(void* p, std::size_t n) {
  note();
  return __libc_realloc(p, n);
}
extern "C" void free(void* p) { __libc_free(p); }
void* operator new(std::size_t n) {
  note();
  void* p = __libc_malloc(n ? n : 1);
  if (!p) std::abort();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return __libc_malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

namespace levelscan {
namespace {

TEST(NoAllocation, CountingWorks) {
  g_allocations = 0;
  g_counting = true;
  std::vector<int>* v = new std::vector<int>(10);
  g_counting = false;
  delete v;
  EXPECT_GE(g_allocations.load(), 2);  // the counter can fail
}

TEST(NoAllocation, WholeScansOfSeveralCloudsAllocateNothing) {
  std::vector<std::vector<float>> clouds;
  for (std::uint32_t seed = 1; seed <= 8; ++seed) clouds.push_back(testing::random_cloud(seed, 500));
  std::vector<float> wall;
  testing::add_wall_x(wall, 3.0f, -2.0f, -1.0f, 4.0f, 2.5f, 0.01f, 0.005f);
  clouds.push_back(wall);
  clouds.push_back({});
  clouds.push_back({1.0f, 2.0f, 3.0f});
  LevelScanner scanner;  // all allocation happens here
  ScanParams p;
  p.lvlS_m = 0.02f;
  p.qD_m = 0.01f;
  std::vector<std::uint64_t> words(1 << 16);
  std::vector<std::uint32_t> idx(1 << 16);
  Eigen::Matrix3f turn;  // 30 degrees about Z
  turn << 0.8660254f, -0.5f, 0.0f, 0.5f, 0.8660254f, 0.0f, 0.0f, 0.0f, 1.0f;
  g_allocations = 0;
  g_counting = true;
  for (int round = 0; round < 2; ++round) {
    for (const auto& c : clouds) {
      for (Axis a : {Axis::kX, Axis::kY, Axis::kZ}) {
        p.axis = a;
        const Status s = scanner.scan(CloudView::interleaved(c.data(), c.size() / 3), p);
        if (s != Status::kOk) std::abort();
        const Status sr = scanner.scan(CloudView::interleaved(c.data(), c.size() / 3), p, turn);
        if (sr != Status::kOk) std::abort();
        if (!scanner.planes().empty()) {
          BitImage img;
          (void)scanner.render_plane(0, Span<std::uint64_t>(words), img);
          (void)scanner.plane_points(0, Span<std::uint32_t>(idx));
        }
      }
    }
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace levelscan

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
