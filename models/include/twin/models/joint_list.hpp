// Lists as the command line and the CSV files give them: "A1,A2" for axes, and
// comma-separated fields. Shared by the libraries that read options and files.
#pragma once

#include <string>
#include <vector>

namespace twin::models {

// "a,b," -> {"a", "b", ""}: the fields of a line or list (an empty last one kept).
std::vector<std::string> split_text(const std::string& text, char separator);
// "A1,A2" -> {0, 1}; throws std::invalid_argument naming --joint and the bad entry.
std::vector<int> parse_joints(const std::string& text);

}  // namespace twin::models
