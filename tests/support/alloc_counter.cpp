#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>

namespace {
std::atomic<std::size_t> g_count{0};
std::atomic<bool> g_counting{false};
inline void note() {
  if (g_counting.load(std::memory_order_relaxed)) g_count.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void* __real_aligned_alloc(std::size_t, std::size_t);
int __real_posix_memalign(void**, std::size_t, std::size_t);

void* __wrap_malloc(std::size_t n) { note(); return __real_malloc(n); }
void* __wrap_calloc(std::size_t n, std::size_t s) { note(); return __real_calloc(n, s); }
void* __wrap_realloc(void* p, std::size_t n) { note(); return __real_realloc(p, n); }
void* __wrap_aligned_alloc(std::size_t a, std::size_t n) { note(); return __real_aligned_alloc(a, n); }
int __wrap_posix_memalign(void** p, std::size_t a, std::size_t n) { note(); return __real_posix_memalign(p, a, n); }
}

namespace osftde::test {
std::size_t allocation_count() { return g_count.load(); }
void set_counting(bool on) { g_counting.store(on); }
void allocate_once() {
  void* (*volatile allocate)(std::size_t) = std::malloc;
  void* p = allocate(64);
  std::free(p);
}
}  // namespace osftde::test
