// The properties every PTP of the emulated controller must have, checked cycle by
// cycle against the Limiter it was planned with (shared by the PTP tests).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "twin/sim/ptp.hpp"

namespace twin::sim::testing {

struct Profile {
  std::vector<CycleSetpoint> cycles;
  CycleSetpoint final;
};

inline Profile run(PtpMotion& motion) {
  Profile p;
  CycleSetpoint sp;
  PtpStatus st;
  while ((st = motion.step(&sp)) == PtpStatus::kOk) {
    p.cycles.push_back(sp);
    if (p.cycles.size() > 100000) break;
  }
  EXPECT_EQ(st, PtpStatus::kFinished);
  p.final = sp;
  return p;
}

// Checks the four properties every PTP must have, for one random case.
inline void check_properties(const JointVector& start, const JointVector& target, limiter::Limiter& lim,
                      double speed, int* cycles_checked) {
  PtpOptions options;
  options.speed = speed;
  PtpMotion motion(start, target, lim, options);
  ASSERT_EQ(motion.status(), PtpStatus::kOk) << motion.error();
  const Profile p = run(motion);
  ASSERT_FALSE(p.cycles.empty());
  const double dt = options.cycle;
  // 1. Lands exactly on the target, at rest.
  for (int i = 0; i < kAxes; ++i) {
    const AxisSetpoint end = p.cycles.back().at(i, dt);
    EXPECT_NEAR(end.q, target[i], 1e-9);
    EXPECT_NEAR(end.v, 0, 1e-9);
    EXPECT_NEAR(end.a, 0, 1e-7);
    EXPECT_EQ(p.final.axis[i].q, target[i]);
  }
  // Each cycle: its state, limits at that state (from the Limiter itself).
  const size_t n = p.cycles.size();
  const double tol = 1e-6;
  for (size_t k = 0; k < n; ++k) {
    const CycleSetpoint& c = p.cycles[k];
    limiter::LimiterInput in;
    for (int i = 0; i < kAxes; ++i) in.q[i] = c.axis[i].q;
    limiter::Limits l;
    lim.limits(in, &l);
    double best = 0;
    std::string detail;
    for (int i = 0; i < kAxes; ++i) {
      if (!motion.moving(i)) {
        EXPECT_EQ(c.axis[i].v, 0);
        continue;
      }
      const limiter::AxisLimits& a = l.axis[i];
      // Every piece of the cycle: its jerk, and the state at its start and end,
      // against the limits at that state.
      for (int k2 = 0; k2 <= c.pieces; ++k2) {
        const AxisSetpoint s = c.at(i, k2 * c.piece_duration);
        for (int m = 0; m < kAxes; ++m) in.q[m] = c.at(m, k2 * c.piece_duration).q;
        lim.limits(in, &l);
        const double acc_lim = a.accel_towards(s.a) * speed;
        const double jerk = k2 < c.pieces ? c.jerk[k2][i] : 0.0;
        // 2. Never exceeds its own limits (with the interpolation of the limit table).
        EXPECT_LE(std::abs(s.v), a.velocity * speed * (1 + 1e-3) + tol) << "cycle " << k << " axis " << i;
        EXPECT_LE(std::abs(s.a), acc_lim * (1 + 5e-3) + tol) << "cycle " << k << " axis " << i;
        EXPECT_LE(std::abs(jerk), a.jerk * speed * (1 + 1e-3) + tol) << "cycle " << k << " axis " << i;
        best = std::max({best, std::abs(s.v) / (a.velocity * speed), std::abs(s.a) / acc_lim,
                         std::abs(jerk) / (a.jerk * speed)});
      }
      char buf[160];
      std::snprintf(buf, sizeof buf, " [axis %d v %.3f a %.3f j %.3f]", i, c.axis[i].v / (a.velocity * speed),
                    c.axis[i].a / a.accel_towards(c.axis[i].a) / speed, c.axis[i].j / (a.jerk * speed));
      detail += buf;
    }
    // 3. Rides a limit: within 2 % of one, except in the final landing cycles.
    if (k + 3 < n) {
      EXPECT_GE(best, 0.98) << "cycle " << k << " of " << n << detail;
      ++*cycles_checked;
    }
  }
  // 4. Synchronized: every moving axis is a fixed fraction of its travel.
  for (const CycleSetpoint& c : p.cycles) {
    double s_ref = -1;
    for (int i = 0; i < kAxes; ++i) {
      if (!motion.moving(i)) continue;
      const double s = (c.axis[i].q - start[i]) / (target[i] - start[i]);
      if (s_ref < 0) s_ref = s;
      EXPECT_NEAR(s, s_ref, 1e-9);
    }
  }
}

}  // namespace twin::sim::testing
