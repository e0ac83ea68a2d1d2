// The result type of sim/'s host readers (URDF, bus file): a value, or an
// error message naming what was wrong; nothing throws across their APIs.
#pragma once

#include <string>

namespace osftde::sim {

template <typename T>
struct Expected {
  T value{};
  std::string error;  // empty on success
  bool ok() const { return error.empty(); }
  explicit operator bool() const { return ok(); }
};

}  // namespace osftde::sim
