// One CSV writer for the scenarios' per-step rows (host only): a header of
// column names, then one line per row, each value printed with `digits`
// significant digits (%.*g).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace osftde::sim {

inline bool write_rows_csv(const std::string& path, const std::vector<std::string>& columns,
                           const std::vector<std::vector<double>>& rows, int digits) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  for (std::size_t i = 0; i < columns.size(); ++i) std::fprintf(f, "%s%s", i ? "," : "", columns[i].c_str());
  std::fprintf(f, "\n");
  for (const auto& row : rows) {
    for (std::size_t i = 0; i < row.size(); ++i) std::fprintf(f, "%s%.*g", i ? "," : "", digits, row[i]);
    std::fprintf(f, "\n");
  }
  const bool written = std::ferror(f) == 0;
  return std::fclose(f) == 0 && written;
}

}  // namespace osftde::sim
