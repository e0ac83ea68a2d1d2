#include "semihosting.hpp"

#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>

namespace osftde::m7 {
namespace {

constexpr std::uint32_t kSysWrite0 = 0x04;
constexpr std::uint32_t kSysGetCmdline = 0x15;
constexpr std::uint32_t kSysExitExtended = 0x20;
constexpr std::uint32_t kAdpStoppedApplicationExit = 0x20026;

std::uint32_t semihost_call(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

// Output buffer of format(): a fixed array, never the heap.
struct Out {
  char* p;
  std::size_t size;
  std::size_t n = 0;
  void put(char c) {
    if (n + 1 < size) p[n] = c;
    ++n;
  }
  void put(const char* s, std::size_t len) {
    for (std::size_t i = 0; i < len; ++i) put(s[i]);
  }
};

struct Spec {
  bool left = false, zero = false, plus = false, space = false;
  int width = 0;
  int precision = -1;
};

void pad_and_put(Out& o, const Spec& s, const char* body, std::size_t len, bool numeric) {
  const std::size_t w = s.width > 0 ? static_cast<std::size_t>(s.width) : 0;
  const std::size_t fill = w > len ? w - len : 0;
  if (!s.left && s.zero && numeric) {
    // zero padding goes after the sign
    std::size_t i = 0;
    if (len > 0 && (body[0] == '-' || body[0] == '+' || body[0] == ' ')) o.put(body[i++]);
    for (std::size_t k = 0; k < fill; ++k) o.put('0');
    o.put(body + i, len - i);
    return;
  }
  if (!s.left)
    for (std::size_t k = 0; k < fill; ++k) o.put(' ');
  o.put(body, len);
  if (s.left)
    for (std::size_t k = 0; k < fill; ++k) o.put(' ');
}

std::size_t utoa(char* buf, unsigned long long v, unsigned base, bool upper) {
  char tmp[24];
  std::size_t n = 0;
  const char* digits = upper ? "0123456789ABCDEF" : "0123456789abcdef";
  do {
    tmp[n++] = digits[v % base];
    v /= base;
  } while (v != 0);
  for (std::size_t i = 0; i < n; ++i) buf[i] = tmp[n - 1 - i];
  return n;
}

double pow10i(int e) {
  // exact for |e| <= 22, then a product of exact factors
  static constexpr double kExact[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                                      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  double r = 1.0;
  int a = e < 0 ? -e : e;
  while (a > 22) {
    r *= 1e22;
    a -= 22;
  }
  r *= kExact[a];
  return e < 0 ? 1.0 / r : r;
}

// |v| = d.ddd x 10^exp with `prec` decimals; digits[0..prec] (prec <= 17).
void decompose(double v, int prec, unsigned long long& digits, int& exp10) {
  if (v == 0.0) {
    digits = 0;
    exp10 = 0;
    return;
  }
  int e = 0;
  double m = v;
  // coarse exponent, then exact-ish scaling
  while (m >= 1e16) { m /= 1e16; e += 16; }
  while (m < 1e-16) { m *= 1e16; e -= 16; }
  while (m >= 10.0) { m /= 10.0; ++e; }
  while (m < 1.0) { m *= 10.0; --e; }
  // scale the original value once (less error than the loop above)
  const double scaled = e >= 0 ? v / pow10i(e) * pow10i(prec) : v * pow10i(-e) * pow10i(prec);
  unsigned long long d = static_cast<unsigned long long>(scaled + 0.5);
  const unsigned long long limit = static_cast<unsigned long long>(pow10i(prec + 1));
  if (d >= limit) {
    d = static_cast<unsigned long long>(d / 10 + ((d % 10) >= 5 ? 1 : 0));
    ++e;
  }
  const unsigned long long low = static_cast<unsigned long long>(pow10i(prec));
  if (d < low) {  // scaling underestimated by one decade
    d = static_cast<unsigned long long>(scaled * 10.0 + 0.5);
    --e;
  }
  digits = d;
  exp10 = e;
}

std::size_t format_e(char* buf, double a, int prec, bool upper) {
  unsigned long long d;
  int e;
  decompose(a, prec, d, e);
  char digs[24];
  std::size_t nd = utoa(digs, d, 10, false);
  while (nd < static_cast<std::size_t>(prec + 1)) digs[nd++] = '0';  // a = 0
  std::size_t n = 0;
  buf[n++] = digs[0];
  if (prec > 0) {
    buf[n++] = '.';
    for (int i = 1; i <= prec; ++i) buf[n++] = digs[i];
  }
  buf[n++] = upper ? 'E' : 'e';
  buf[n++] = e < 0 ? '-' : '+';
  const int ae = e < 0 ? -e : e;
  if (ae < 10) buf[n++] = '0';
  n += utoa(buf + n, static_cast<unsigned long long>(ae), 10, false);
  return n;
}

std::size_t format_f(char* buf, double a, int prec) {
  const double scaled = a * pow10i(prec) + 0.5;
  const unsigned long long d = static_cast<unsigned long long>(scaled);
  const unsigned long long p = static_cast<unsigned long long>(pow10i(prec));
  std::size_t n = utoa(buf, d / p, 10, false);
  if (prec > 0) {
    buf[n++] = '.';
    char frac[24];
    const std::size_t nf = utoa(frac, d % p, 10, false);
    for (std::size_t i = nf; i < static_cast<std::size_t>(prec); ++i) buf[n++] = '0';
    for (std::size_t i = 0; i < nf; ++i) buf[n++] = frac[i];
  }
  return n;
}

void put_double(Out& o, const Spec& s, char conv, double v) {
  char buf[64];
  std::size_t n = 0;
  const bool neg = __builtin_signbit(v) != 0;
  double a = neg ? -v : v;
  if (neg) buf[n++] = '-';
  else if (s.plus) buf[n++] = '+';
  else if (s.space) buf[n++] = ' ';
  if (a != a) {
    std::memcpy(buf + n, "nan", 3);
    pad_and_put(o, s, buf, n + 3, false);
    return;
  }
  if (a > 1.7976931348623157e308) {
    std::memcpy(buf + n, "inf", 3);
    pad_and_put(o, s, buf, n + 3, false);
    return;
  }
  int prec = s.precision < 0 ? 6 : s.precision;
  if (prec > 17) prec = 17;
  const bool upper = conv == 'E' || conv == 'G';
  if (conv == 'f' || conv == 'F') {
    if (a >= 1e18) n += format_e(buf + n, a, prec, upper);
    else n += format_f(buf + n, a, prec);
  } else if (conv == 'e' || conv == 'E') {
    n += format_e(buf + n, a, prec, upper);
  } else {  // g
    const int p = prec == 0 ? 1 : prec;
    unsigned long long d;
    int x;
    decompose(a, p - 1, d, x);
    std::size_t start = n;
    if (a != 0.0 && (x < -4 || x >= p)) n += format_e(buf + n, a, p - 1, upper);
    else n += format_f(buf + n, a, a == 0.0 ? p - 1 : p - 1 - x);
    // strip trailing zeros of the fraction (no '#' flag)
    std::size_t mant_end = n;
    for (std::size_t i = start; i < n; ++i)
      if (buf[i] == 'e' || buf[i] == 'E') { mant_end = i; break; }
    bool has_point = false;
    for (std::size_t i = start; i < mant_end; ++i) has_point |= buf[i] == '.';
    if (has_point) {
      std::size_t cut = mant_end;
      while (cut > start && buf[cut - 1] == '0') --cut;
      if (cut > start && buf[cut - 1] == '.') --cut;
      std::memmove(buf + cut, buf + mant_end, n - mant_end);
      n -= mant_end - cut;
    }
  }
  pad_and_put(o, s, buf, n, true);
}

}  // namespace

void semihost_write(const char* s) { semihost_call(kSysWrite0, s); }

bool semihost_cmdline(char* buf, std::size_t size) {
  std::uint32_t block[2] = {static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(buf)),
                            static_cast<std::uint32_t>(size)};
  if (size == 0) return false;
  buf[0] = '\0';
  return semihost_call(kSysGetCmdline, block) == 0;
}

void semihost_exit(int status) {
  const std::uint32_t block[2] = {kAdpStoppedApplicationExit, static_cast<std::uint32_t>(status)};
  semihost_call(kSysExitExtended, block);
  for (;;) __asm__ volatile("bkpt 0");
}

std::size_t format(char* out, std::size_t size, const char* fmt, __builtin_va_list args) {
  Out o{out, size};
  va_list ap;
  va_copy(ap, args);
  for (const char* f = fmt; *f; ++f) {
    if (*f != '%') {
      o.put(*f);
      continue;
    }
    ++f;
    Spec s;
    for (;; ++f) {
      if (*f == '-') s.left = true;
      else if (*f == '0') s.zero = true;
      else if (*f == '+') s.plus = true;
      else if (*f == ' ') s.space = true;
      else break;
    }
    if (*f == '*') { s.width = va_arg(ap, int); ++f; }
    while (*f >= '0' && *f <= '9') s.width = s.width * 10 + (*f++ - '0');
    if (*f == '.') {
      ++f;
      s.precision = 0;
      if (*f == '*') { s.precision = va_arg(ap, int); ++f; }
      while (*f >= '0' && *f <= '9') s.precision = s.precision * 10 + (*f++ - '0');
    }
    int longs = 0;
    bool size_t_arg = false;
    for (;; ++f) {
      if (*f == 'l') ++longs;
      else if (*f == 'z') size_t_arg = true;
      else if (*f == 'h') {}
      else break;
    }
    char buf[32];
    switch (*f) {
      case 'd': case 'i': {
        long long v = size_t_arg ? static_cast<long long>(va_arg(ap, std::size_t))
                      : longs >= 2 ? va_arg(ap, long long)
                      : longs == 1 ? va_arg(ap, long) : va_arg(ap, int);
        std::size_t n = 0;
        unsigned long long u = v < 0 ? 0ULL - static_cast<unsigned long long>(v) : static_cast<unsigned long long>(v);
        if (v < 0) buf[n++] = '-';
        else if (s.plus) buf[n++] = '+';
        n += utoa(buf + n, u, 10, false);
        pad_and_put(o, s, buf, n, true);
        break;
      }
      case 'u': case 'x': case 'X': {
        unsigned long long v = size_t_arg ? va_arg(ap, std::size_t)
                               : longs >= 2 ? va_arg(ap, unsigned long long)
                               : longs == 1 ? va_arg(ap, unsigned long) : va_arg(ap, unsigned);
        const std::size_t n = utoa(buf, v, *f == 'u' ? 10 : 16, *f == 'X');
        pad_and_put(o, s, buf, n, true);
        break;
      }
      case 'p': {
        buf[0] = '0';
        buf[1] = 'x';
        const std::size_t n = 2 + utoa(buf + 2, reinterpret_cast<std::uintptr_t>(va_arg(ap, void*)), 16, false);
        pad_and_put(o, s, buf, n, false);
        break;
      }
      case 'c': buf[0] = static_cast<char>(va_arg(ap, int)); pad_and_put(o, s, buf, 1, false); break;
      case 's': {
        const char* str = va_arg(ap, const char*);
        if (str == nullptr) str = "(null)";
        std::size_t len = std::strlen(str);
        if (s.precision >= 0 && static_cast<std::size_t>(s.precision) < len) len = static_cast<std::size_t>(s.precision);
        pad_and_put(o, s, str, len, false);
        break;
      }
      case 'e': case 'E': case 'f': case 'F': case 'g': case 'G':
        put_double(o, s, *f, va_arg(ap, double));
        break;
      case '%': o.put('%'); break;
      case '\0': --f; break;
      default: o.put('%'); o.put(*f); break;
    }
  }
  va_end(ap);
  if (size > 0) out[o.n < size ? o.n : size - 1] = '\0';
  return o.n;
}

namespace {
void vprint(const char* fmt, va_list ap) {
  static char buf[512];
  format(buf, sizeof buf, fmt, ap);
  semihost_write(buf);
}
}  // namespace

void print(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vprint(fmt, ap);
  va_end(ap);
}

void print_hex_double(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  print("0x%016llx", static_cast<unsigned long long>(bits));
}

}  // namespace osftde::m7

// The C stdio entry points the portable loop code can reach (hal's
// CyclicExecutive::print_report, LatencyHistogram::print_summary), on the
// formatter above: every stream is the semihosting console. They replace
// newlib's stdio, whose buffers and float conversion (dtoa's Balloc) take
// memory from malloc, which this image does not have.
namespace {
int console_vprintf(const char* fmt, va_list ap) {
  static char buf[512];
  const std::size_t n = osftde::m7::format(buf, sizeof buf, fmt, ap);
  osftde::m7::semihost_write(buf);
  return static_cast<int>(n);
}
int console_putc(int c) {
  const char s[2] = {static_cast<char>(c), '\0'};
  osftde::m7::semihost_write(s);
  return c;
}
}  // namespace

extern "C" {
int vfprintf(FILE*, const char* fmt, va_list ap) { return console_vprintf(fmt, ap); }
int fprintf(FILE* f, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  const int n = vfprintf(f, fmt, ap);
  va_end(ap);
  return n;
}
int printf(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  const int n = console_vprintf(fmt, ap);
  va_end(ap);
  return n;
}
int fputs(const char* s, FILE*) {
  osftde::m7::semihost_write(s);
  return 0;
}
int puts(const char* s) {
  osftde::m7::semihost_write(s);
  osftde::m7::semihost_write("\n");
  return 0;
}
int fputc(int c, FILE*) { return console_putc(c); }
int putchar(int c) { return console_putc(c); }
std::size_t fwrite(const void* p, std::size_t size, std::size_t count, FILE*) {
  char chunk[65];
  const char* c = static_cast<const char*>(p);
  std::size_t left = size * count;
  while (left > 0) {
    const std::size_t k = left < 64 ? left : 64;
    std::memcpy(chunk, c, k);
    chunk[k] = '\0';
    osftde::m7::semihost_write(chunk);
    c += k;
    left -= k;
  }
  return count;
}
}
