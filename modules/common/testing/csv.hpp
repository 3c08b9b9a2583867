#pragma once
// Test support: reading back the CSV files the stack writes (traces, eval results): plain
// comma-separated fields, no quoting, one header line.
#include <map>
#include <string>
#include <vector>

namespace quadpips::testing {

// The fields of one line.
std::vector<std::string> split_csv_line(const std::string& line);
// Every data line of a CSV file as a map from the header's names to its fields; a file that
// cannot be read gives no rows.
std::vector<std::map<std::string, std::string>> read_csv_rows(const std::string& path);

}  // namespace quadpips::testing
