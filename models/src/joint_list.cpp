#include "twin/models/joint_list.hpp"

#include <sstream>
#include <stdexcept>

#include "twin/models/robot.hpp"

namespace twin::models {

std::vector<std::string> split_text(const std::string& text, char separator) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, separator)) out.push_back(item);
  if (!text.empty() && text.back() == separator) out.emplace_back();
  return out;
}

std::vector<int> parse_joints(const std::string& text) {
  std::vector<int> joints;
  for (const std::string& item : split_text(text, ',')) {
    const int axis = axis_index(item);
    if (axis < 0) throw std::invalid_argument("--joint: unknown joint \"" + item + "\" (expected A1..A6 or E1)");
    joints.push_back(axis);
  }
  if (joints.empty()) throw std::invalid_argument("--joint: expected at least one of A1..A6, E1");
  return joints;
}

}  // namespace twin::models
