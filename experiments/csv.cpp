#include "csv.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "fileio.h"

namespace pathlab::experiments {

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  throw std::out_of_range("csv: no column " + name);
}

bool Table::has(const std::string& name) const {
  for (const auto& c : columns)
    if (c == name) return true;
  return false;
}

void Table::add(std::map<std::string, std::string> row) {
  std::vector<std::string> r;
  r.reserve(columns.size());
  for (const auto& c : columns) {
    const auto it = row.find(c);
    if (it == row.end()) throw std::logic_error("csv: row lacks column " + c);
    r.push_back(it->second);
  }
  rows.push_back(std::move(r));
}

std::string fmt(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.10g", v);
  return buf;
}

std::string fmt(std::uint64_t v) { return std::to_string(v); }

void write_csv(const std::filesystem::path& file, const Table& t) {
  std::ostringstream os;
  for (std::size_t i = 0; i < t.columns.size(); ++i) os << (i ? "," : "") << t.columns[i];
  os << "\n";
  for (const auto& r : t.rows) {
    for (std::size_t i = 0; i < r.size(); ++i) os << (i ? "," : "") << r[i];
    os << "\n";
  }
  write_text_atomically(file, os.str());
}

Table read_csv(const std::filesystem::path& file) {
  Table t;
  std::ifstream in(file);
  if (!in) return t;
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
    if (!line.empty() && line.back() == ',') out.emplace_back();
    return out;
  };
  std::string line;
  if (!std::getline(in, line)) return t;
  t.columns = split(line);
  while (std::getline(in, line)) {
    auto r = split(line);
    if (r.size() != t.columns.size()) return Table{};  // not ours: start over rather than guess
    t.rows.push_back(std::move(r));
  }
  return t;
}

}  // namespace pathlab::experiments
