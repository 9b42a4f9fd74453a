// --thesis-options, shared by the planner's side (the thesis planners' options)
// and the twin's (how the recorded profile they plan on is derived).
#pragma once

#include <string>

#include "twin/limiter/derivation.hpp"
#include "twin/planner/thesis_planners.hpp"

namespace twin::app {

// cutoff, order and causal (1: one causal pass) are the thesis's Butterworth
// (eq. 2-4), whose numbers and kind it does not give. Throws std::invalid_argument naming --thesis-options.
struct ThesisSettings {
  planner::ThesisOptions planner;
  limiter::DerivationOptions derivation;
  int delay = 0;              // cycles the oracle's samples arrive late
  bool profile_vmax = false;  // v_adm_max = the recorded profile's peak |v| (else the rated velocity)
};
ThesisSettings parse_thesis_options(const std::string& text);

}  // namespace twin::app
