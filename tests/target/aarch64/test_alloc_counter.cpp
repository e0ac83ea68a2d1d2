// The counting allocator's positive control in the static aarch64 link: the
// linker's --wrap must reach malloc and operator new here too, or the
// cross-built tests that count allocations (test_gauss_controllers.cpp's
// steps) would pass without counting anything. The calls go through a
// volatile pointer so that -O1 cannot elide them.
#include <cstdlib>
#include <new>

#include "alloc_counter.hpp"

#include <CppUTest/TestHarness.h>

namespace {
void* (*volatile g_malloc)(std::size_t) = std::malloc;
void* volatile g_sink = nullptr;
}  // namespace

TEST_GROUP(CrossAllocCounter){};

TEST(CrossAllocCounter, SeesMallocAndOperatorNew) {
  osftde::test::CountAllocations count;
  void* p = g_malloc(64);
  g_sink = p;
  const std::size_t after_malloc = count.count();
  int* q = new int[16];
  g_sink = q;
  const std::size_t after_new = count.count();
  delete[] q;
  std::free(p);
  CHECK(after_malloc >= 1);
  CHECK(after_new >= after_malloc + 1);
}
