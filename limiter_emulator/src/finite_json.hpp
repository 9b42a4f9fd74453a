// The model files' guard against NaN: nlohmann writes NaN and inf as null, which
// reads back as a missing value (a linear model's "null" scales), so a document is
// checked for them before it is written.
#pragma once

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "twin/limiter/recording.hpp"

namespace twin::limiter {

// Throws through check_finite_output, naming the key path ("scale[2]") of the
// first number in `doc` that is not finite. null is left alone: the writers use it
// on purpose for a value that is not known (an envelope's peak a motion never reached).
// A model's trees hold many thousands of numbers: the key path is built only down
// the branch that holds the bad one.
inline bool all_finite(const nlohmann::json& doc) {
  if (doc.is_number_float()) return std::isfinite(doc.get<double>());
  if (doc.is_structured())
    for (const nlohmann::json& child : doc)
      if (!all_finite(child)) return false;
  return true;
}

inline void check_finite_json(const std::string& path, const nlohmann::json& doc, const std::string& key = "") {
  if (all_finite(doc)) return;
  if (doc.is_number_float()) non_finite_output(path, key.empty() ? "value" : key, doc.get<double>());
  if (doc.is_object())
    for (auto it = doc.begin(); it != doc.end(); ++it)
      if (!all_finite(it.value())) check_finite_json(path, it.value(), key.empty() ? it.key() : key + "." + it.key());
  if (doc.is_array())
    for (size_t i = 0; i < doc.size(); ++i)
      if (!all_finite(doc[i])) check_finite_json(path, doc[i], key + "[" + std::to_string(i) + "]");
}

}  // namespace twin::limiter
