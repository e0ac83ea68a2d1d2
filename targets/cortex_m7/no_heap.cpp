// No heap in this image. The linker script gives malloc no memory and the
// image links no _sbrk; what is left to decide is what a reference to the
// allocator does:
//  - operator new (any form) has no definition here and the image links
//    neither libstdc++ nor libsupc++: a `new` in the image fails the link
//    ("undefined reference to `operator new(unsigned int)'"; tests/target checks it).
//  - malloc, calloc, realloc, free are defined below and trap: report through
//    semihosting, exit with status 4. They must exist because Eigen's blocked
//    triangular solver (llt().solve() of a matrix, sim's TDE-norm probe) refers
//    to aligned_malloc on the path for operands without a static buffer; the
//    fixed-size operands here always come with one, so the call never happens
//    (and newlib's own malloc, which these replace, would fail the link on
//    _sbrk). `osftde_m7 --heap-trap-check` calls malloc once to show the trap.
//  - operator delete is referred to by the deleting destructors of classes
//    with a virtual destructor (hal::TraceSink); it can only be called on
//    memory from operator new, which cannot exist. It traps too.
#include <cstddef>

#include "semihosting.hpp"

namespace {
[[noreturn]] void heap_use(const char* what, std::size_t bytes) {
  osftde::m7::print("HEAP: %s(%zu) called; this image has no heap\n", what, bytes);
  osftde::m7::semihost_exit(4);
}
}  // namespace

extern "C" {
void* malloc(std::size_t n) { heap_use("malloc", n); }
void* calloc(std::size_t n, std::size_t size) { heap_use("calloc", n * size); }
void* realloc(void*, std::size_t n) { heap_use("realloc", n); }
void free(void* p) {
  if (p != nullptr) heap_use("free", 0);
}
}

void operator delete(void*) noexcept { heap_use("operator delete", 0); }
void operator delete(void*, std::size_t n) noexcept { heap_use("operator delete", n); }
