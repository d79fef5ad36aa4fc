#pragma once
// Readers of a world run's outputs shared by the world emulator's multi-process tests: the world's
// CSV (a finger's contact share) and its one-line JSON summary (a number field).

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

namespace palm::testing {

// The share of recorded steps in which finger `id` touched the object (column f<id>_contact).
inline double ContactShare(const std::string& csv, std::uint32_t id) {
  std::ifstream in(csv);
  if (!in) return -1;
  std::string line;
  std::getline(in, line);
  std::stringstream header(line);
  std::string cell;
  int column = -1;
  for (int c = 0; std::getline(header, cell, ','); ++c) {
    if (cell == "f" + std::to_string(id) + "_contact") column = c;
  }
  if (column < 0) return -1;
  std::size_t rows = 0, touching = 0;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    for (int c = 0; std::getline(s, cell, ','); ++c) {
      if (c == column) {
        ++rows;
        touching += std::stod(cell) > 0.5 ? 1 : 0;
        break;
      }
    }
  }
  return rows == 0 ? -1 : static_cast<double>(touching) / static_cast<double>(rows);
}

// A number field of a one-line JSON text ("key":value), NaN if absent.
inline double Field(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\":");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 3, nullptr);
}

}  // namespace palm::testing
