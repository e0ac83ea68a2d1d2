// The no-heap rule's link probe (tests/target: target.m7_new_fails_link): an
// image that allocates with operator new. It must fail to link, since the
// image links no operator new (no libstdc++, no libsupc++; no_heap.cpp).
extern "C" int image_main() {
  int* volatile p = new int(42);
  return *p;
}
