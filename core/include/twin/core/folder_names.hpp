// The names these types had before they moved into the core (twin::models::
// JointVector, twin::limiter::Limiter, ...): code written against the models,
// limiter or planner headers keeps compiling when it sees only the core, as the
// planner's users do.
#pragma once

#include "twin/core/axes.hpp"
#include "twin/core/limits.hpp"

namespace twin::models {
using core::axis_index;
using core::axis_name;
using core::from_kuka;
using core::is_linear;
using core::JointVector;
using core::kAxes;
using core::kE1;
using core::kuka_per_si;
using core::to_kuka;
}  // namespace twin::models

namespace twin::limiter {
using core::AxisLimits;
using core::JointVector;
using core::kAxes;
using core::Limiter;
using core::LimiterInput;
using core::Limits;
using core::Status;
using core::to_string;
}  // namespace twin::limiter
