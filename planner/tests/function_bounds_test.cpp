// FunctionBounds: a function in KUKA's units behind a planner. Safe-brake lands
// on its limits as it does on a Limiter's; what the function throws or answers
// wrong fails the planner's begin with kBoundsFailed, never through it, and is
// kept for the caller.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "twin/planner/function_bounds.hpp"
#include "twin/planner/safe_brake.hpp"

namespace twin::planner {
namespace {

// Constant limits in KUKA units: deg/s, deg/s^2, deg/s^3 (E1 mm).
FunctionBounds::Function constant(double v, double a, double j) {
  return [=](const JointVector&, const JointVector&, limiter::Limits* out) {
    for (int i = 0; i < kAxes; ++i) out->axis[i] = {v, a, a, j};
  };
}

InputParameter a6_motion(double distance_deg) {
  InputParameter in;
  in.active[5] = true;
  in.target[5] = models::from_kuka(5, distance_deg);
  for (int i = 0; i < kAxes; ++i) in.max_velocity[i] = 10;
  return in;
}

TEST(FunctionBounds, AnswersInSiWhatTheFunctionGivesInKukaUnits) {
  JointVector seen_q{}, seen_v{};
  FunctionBounds bounds([&](const JointVector& q, const JointVector& v, limiter::Limits* out) {
    seen_q = q, seen_v = v;
    for (int i = 0; i < kAxes; ++i) out->axis[i] = {180, 360, 90, 1800};
  });
  JointVector q{}, v{};
  q[0] = M_PI / 2, v[0] = M_PI, q[6] = 1.5, v[6] = 0.25;  // E1 in m
  limiter::Limits lim;
  ASSERT_EQ(bounds.limits(q, v, &lim), limiter::Status::kOk);
  EXPECT_NEAR(models::to_kuka(0, q[0]), seen_q[0], 1e-9);
  EXPECT_NEAR(seen_v[0], 180, 1e-9);
  EXPECT_NEAR(seen_v[6], 250, 1e-9);  // mm/s
  EXPECT_NEAR(lim.axis[0].velocity, M_PI, 1e-12);
  EXPECT_NEAR(lim.axis[0].accel_neg, M_PI / 2, 1e-12);
  EXPECT_NEAR(lim.axis[6].jerk, 1.8, 1e-12);  // 1800 mm/s^3
  EXPECT_EQ(bounds.calls(), 1);
  EXPECT_FALSE(bounds.error());
}

TEST(FunctionBounds, SafeBrakeLandsWithinTheFunctionsLimits) {
  FunctionBounds bounds(constant(60, 200, 2000));
  SafeBrakePlanner planner;
  InputParameter in = a6_motion(20);
  ASSERT_EQ(planner.begin(in, bounds), Result::kWorking);
  EXPECT_GT(bounds.calls(), 100);  // read along the whole path at the start
  OutputParameter out;
  Result r = Result::kWorking;
  double peak_v = 0;
  int cycles = 0;
  for (; r == Result::kWorking && cycles < 5000; ++cycles) {
    r = planner.step(in, bounds, &out);
    in.current = out.next;
    peak_v = std::max(peak_v, std::abs(out.next[5].v));
  }
  ASSERT_EQ(r, Result::kFinished);
  EXPECT_NEAR(models::to_kuka(5, in.current[5].q), 20, 1e-9);
  EXPECT_LE(peak_v, models::from_kuka(5, 60) + 1e-12);
  EXPECT_FALSE(bounds.error());
}

std::string failure(FunctionBounds& bounds) {
  SafeBrakePlanner planner;
  EXPECT_EQ(planner.begin(a6_motion(20), bounds), Result::kBoundsFailed);
  EXPECT_TRUE(bounds.error());
  try {
    bounds.rethrow_error();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(FunctionBounds, WhatTheFunctionThrowsIsKeptAndAskedNoMore) {
  FunctionBounds bounds([](const JointVector&, const JointVector&, limiter::Limits*) {
    throw std::runtime_error("my predictor broke");
  });
  EXPECT_EQ(failure(bounds), "my predictor broke");
  EXPECT_EQ(bounds.calls(), 1);
  EXPECT_FALSE(bounds.error());  // thrown once
  EXPECT_NO_THROW(bounds.rethrow_error());
  EXPECT_TRUE(bounds.failed());
  limiter::Limits lim;
  EXPECT_EQ(bounds.limits({}, {}, &lim), limiter::Status::kInvalidInput);
  EXPECT_EQ(bounds.calls(), 1);
}

TEST(FunctionBounds, AnAnswerThatIsNoLimitNamesItsAxis) {
  FunctionBounds nan(constant(60, std::numeric_limits<double>::quiet_NaN(), 2000));
  EXPECT_EQ(failure(nan), "bounds: A1 accel_pos: expected a finite limit >= 0, got nan");
  FunctionBounds negative([](const JointVector&, const JointVector&, limiter::Limits* out) {
    for (int i = 0; i < kAxes; ++i) out->axis[i] = {60, 200, 200, i == 6 ? -1.0 : 2000.0};
  });
  EXPECT_EQ(failure(negative), "bounds: E1 jerk: expected a finite limit >= 0, got -1");
}

TEST(FunctionBounds, RefusesNoFunction) { EXPECT_THROW(FunctionBounds(nullptr), std::invalid_argument); }

}  // namespace
}  // namespace twin::planner
