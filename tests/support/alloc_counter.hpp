// Counting allocator for the test binaries: every malloc-family call made from
// code linked into the binary goes through __wrap_malloc & co. (linker --wrap),
// which count while a CountAllocations scope is open.
#pragma once

#include <cstddef>

namespace osftde::test {

std::size_t allocation_count();
void set_counting(bool on);
// One heap allocation and its release that no optimiser can remove (malloc
// called through a volatile pointer, in this separate unit): the positive
// control of a no-allocation test, which a `std::vector` the test does not
// use is not (clang elides such allocations at -O1).
void allocate_once();

class CountAllocations {
 public:
  CountAllocations() : start_(allocation_count()) { set_counting(true); }
  ~CountAllocations() { set_counting(false); }
  std::size_t count() const { return allocation_count() - start_; }

 private:
  std::size_t start_;
};

}  // namespace osftde::test
