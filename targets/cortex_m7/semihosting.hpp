// ARM semihosting (the debugger's, here QEMU's, console and exit), called with
// BKPT 0xAB. Only what the image needs: write a string, exit with a status.
// No newlib stdio (its buffers and its float formatting allocate).
#pragma once

#include <cstddef>
#include <cstdint>

namespace osftde::m7 {

// SYS_WRITE0: a NUL-terminated string to the console.
void semihost_write(const char* s);
// SYS_GET_CMDLINE: the command line QEMU was given (-kernel FILE -append ARGS:
// "FILE ARGS"); false if the host has none.
bool semihost_cmdline(char* buf, std::size_t size);
// SYS_EXIT_EXTENDED: QEMU exits with `status` (semihosting v2; QEMU 7.2 has it).
[[noreturn]] void semihost_exit(int status);

// A small formatter into a fixed buffer, flushed to the console: the image's
// only output path. print() knows %s %d %u %ld %lu %lld %llu %zu %x (with l,
// ll, z), %c, %%, %e %f %g with a precision (default 6) and a width, '-' and
// '0' flags. Floating point is formatted by scaling in double (exact digits
// only to about 15 significant digits); print_hex_double() gives the exact
// bits, which is what the comparison with the host reads.
void print(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void print_hex_double(double v);  // "0x%016llx" of the IEEE bits

// The vprintf behind print(), into `out` (NUL-terminated, truncated to size).
std::size_t format(char* out, std::size_t size, const char* fmt, __builtin_va_list args);

}  // namespace osftde::m7
