// The JSON files of the host executables: nlohmann::ordered_json (the keys in
// the order they were set, as the readers and the diffs of results/ see them),
// written with two-space indentation and a newline at the end; numbers in the
// shortest form that reads back to the same double, non-finite ones as null.
#pragma once

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

namespace osftde::cli {

inline std::string json_text(const nlohmann::ordered_json& j) {
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

// False if the file could not be written.
inline bool write_json_file(const std::string& path, const nlohmann::ordered_json& j) {
  std::ofstream f(path);
  f << json_text(j);
  f.close();
  return static_cast<bool>(f);
}

}  // namespace osftde::cli
