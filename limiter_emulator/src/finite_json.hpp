// The model files' guard against NaN: nlohmann writes NaN and inf as null, which
// reads back as a missing value (a linear model's "null" scales), so a document is
// checked for them before it is written.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "twin/limiter/recording.hpp"

namespace twin::limiter {

// Throws through check_finite_output, naming the key path ("scale[2]") of the
// first number in `doc` that is not finite. null is left alone: the writers use it
// on purpose for a value that is not known (an envelope's peak a motion never reached).
inline void check_finite_json(const std::string& path, const nlohmann::json& doc, const std::string& key = "") {
  if (doc.is_number_float()) {
    check_finite_output(path, key.empty() ? "value" : key, doc.get<double>());
  } else if (doc.is_object()) {
    for (auto it = doc.begin(); it != doc.end(); ++it)
      check_finite_json(path, it.value(), key.empty() ? it.key() : key + "." + it.key());
  } else if (doc.is_array()) {
    for (size_t i = 0; i < doc.size(); ++i) check_finite_json(path, doc[i], key + "[" + std::to_string(i) + "]");
  }
}

}  // namespace twin::limiter
