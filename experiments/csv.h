// Tidy CSV tables: a header row and one row per observation, values without commas or quotes (labels
// are validated), numbers printed with 10 significant digits. Written atomically.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace pathlab::experiments {

struct Table {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;

  std::size_t column(const std::string& name) const;  // throws std::out_of_range when absent
  bool has(const std::string& name) const;
  void add(std::map<std::string, std::string> row);  // every column must be present
};

std::string fmt(double v);
std::string fmt(std::uint64_t v);
void write_csv(const std::filesystem::path& file, const Table& t);
// Reads a table written by write_csv; an unreadable or malformed file yields an empty table.
Table read_csv(const std::filesystem::path& file);

}  // namespace pathlab::experiments
