// A string formatted as printf formats it (host code: the results' JSON
// documents carry descriptions with numbers in them).
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

namespace osftde::sim {

[[gnu::format(printf, 1, 2)]] inline std::string printf_text(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

}  // namespace osftde::sim
