// The Limiter: what the KR C4 allows each axis at the current state.
//
// The interface and its limits are the core's (twin/core/limits.hpp), named here
// as twin::limiter::Limiter, Limits, Status, ... as they always were.
#pragma once

#include "twin/core/folder_names.hpp"
#include "twin/models/robot.hpp"
