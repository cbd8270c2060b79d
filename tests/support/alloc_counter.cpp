#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

#if LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC
// glibc's own allocator under the names it exports beside malloc, so the replacements below can
// reach it. A static link cannot use them: libc.a's malloc.o would then define malloc twice.
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
extern "C" void __libc_free(void*);
#endif

namespace {
std::atomic<std::size_t> g_allocations{0};

void note() { g_allocations.fetch_add(1, std::memory_order_relaxed); }

/// The allocator under operator new: uncounted, since operator new counts itself.
void* raw_malloc(std::size_t n) {
#if LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC
  return __libc_malloc(n);
#else
  return std::malloc(n);
#endif
}

void raw_free(void* p) {
#if LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC
  __libc_free(p);
#else
  std::free(p);
#endif
}
}  // namespace

namespace levelscan::test {
std::size_t allocation_count() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace levelscan::test

#if LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC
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
#endif

void* operator new(std::size_t n) {
  note();
  if (void* p = raw_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note();
  return raw_malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { raw_free(p); }
void operator delete[](void* p) noexcept { raw_free(p); }
void operator delete(void* p, std::size_t) noexcept { raw_free(p); }
void operator delete[](void* p, std::size_t) noexcept { raw_free(p); }
