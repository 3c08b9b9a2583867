#include "common/testing/csv.hpp"

#include <fstream>
#include <sstream>

namespace quadpips::testing {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) out.push_back(field);
  return out;
}

std::vector<std::map<std::string, std::string>> read_csv_rows(const std::string& path) {
  std::ifstream f(path);
  std::string line;
  std::vector<std::map<std::string, std::string>> rows;
  if (!std::getline(f, line)) return rows;
  const std::vector<std::string> names = split_csv_line(line);
  while (std::getline(f, line)) {
    const std::vector<std::string> v = split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < names.size() && i < v.size(); ++i) row[names[i]] = v[i];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace quadpips::testing
