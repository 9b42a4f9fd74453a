// The thesis's chapter 2 findings, reproduced on the twin. Every figure comes from
// a recording (measured MuJoCo positions, 4 ms, FFD + Butterworth as in section
// 2-2), as the thesis measured its cell, and is printed with the verdict.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "mujoco_test_env.hpp"
#include "twin/limiter/derivation.hpp"
#include "twin/limiter/reference_limiter.hpp"
#include "twin/sim/experiment.hpp"

namespace twin {
namespace {

struct Profile {
  double max_v = 0, max_a = 0, max_j = 0, duration = 0;
  limiter::Derivatives d;
};

Profile measure(const limiter::Recording& rec, int axis) {
  std::vector<double> x;
  for (const auto& q : rec.position_kuka) x.push_back(q[axis]);
  Profile p;
  p.d = limiter::derive(x, rec.meta.dt_s);
  for (size_t k = 0; k < x.size(); ++k) {
    p.max_v = std::max(p.max_v, std::abs(p.d.v[k]));
    p.max_a = std::max(p.max_a, std::abs(p.d.a[k]));
    p.max_j = std::max(p.max_j, std::abs(p.d.j[k]));
  }
  p.duration = rec.time_s.back();
  return p;
}

class Chapter2 : public twin::testing::MujocoTest {
 protected:
  static const models::RobotDescription& robot() {
    static const models::RobotDescription r = models::load_default_robot();
    return r;
  }
  Profile run(int joint, const std::string& pose, double payload, std::vector<double> target = {},
              std::vector<double> start = {}, double speed = 100, double disc_offset = 0) {
    sim::ExperimentSpec spec;
    spec.joints = {joint};
    spec.pose = pose;
    spec.payload_kg = payload;
    spec.target_kuka = target;
    spec.start_kuka = start;
    spec.speed_percent = speed;
    spec.disc_offset_m = disc_offset;
    const sim::ExperimentResult r = sim::run_experiment(robot(), spec);
    return measure(r.recording, joint);
  }
};

const std::vector<double> kPayloads = {0, 36, 76, 126, 176};

TEST_F(Chapter2, A1AndA2LimitsFallWithPayloadAndInExtendedPoses) {
  // Figures 2-20 and 2-21.
  for (int joint : {0, 1}) {
    std::map<std::string, std::vector<Profile>> by_pose;
    for (const std::string& pose : sim::pose_names())
      for (double payload : kPayloads) by_pose[pose].push_back(run(joint, pose, payload));
    for (const std::string& pose : sim::pose_names()) {
      std::printf("[ measured ] %s %-7s max|a| deg/s^2 / max|j| deg/s^3 at 0/36/76/126/176 kg:",
                  models::axis_name(joint), pose.c_str());
      for (const Profile& p : by_pose[pose]) std::printf("  %.0f/%.0f", p.max_a, p.max_j);
      std::printf("\n");
    }
    for (const std::string pose : {"transp", "conf1"}) {
      const auto& p = by_pose[pose];
      for (size_t k = 1; k < p.size(); ++k) {
        EXPECT_LT(p[k].max_a, p[k - 1].max_a) << models::axis_name(joint) << " " << pose << " at " << kPayloads[k];
        EXPECT_LT(p[k].max_j, p[k - 1].max_j) << models::axis_name(joint) << " " << pose << " at " << kPayloads[k];
      }
    }
    for (size_t k = 0; k < kPayloads.size(); ++k)
      for (const std::string extended : {"conf1", "conf2"})
        for (const std::string compact : {"transp", "shorter"}) {
          EXPECT_LT(by_pose[extended][k].max_a, by_pose[compact][k].max_a)
              << models::axis_name(joint) << " " << extended << " vs " << compact << " at " << kPayloads[k];
          EXPECT_LT(by_pose[extended][k].max_j, by_pose[compact][k].max_j)
              << models::axis_name(joint) << " " << extended << " vs " << compact << " at " << kPayloads[k];
        }
  }
}

TEST_F(Chapter2, WristAndTrackHardlyFeelThePayload) {
  // Section 2-3-2: A1..A3 strongly affected, A5/A6 less, A4/E1 hardly.
  std::array<double, models::kAxes> change{};
  for (int joint = 0; joint < models::kAxes; ++joint) {
    for (const std::string pose : {"transp", "conf1"}) {
      const Profile light = run(joint, pose, 0), heavy = run(joint, pose, 176);
      const double da = std::abs(light.max_a - heavy.max_a) / light.max_a;
      const double dj = std::abs(light.max_j - heavy.max_j) / light.max_j;
      change[joint] = std::max({change[joint], da, dj});
    }
    std::printf("[ measured ] %s: largest change of max|a| or max|j| from 0 to 176 kg: %.1f %%\n",
                models::axis_name(joint), 100 * change[joint]);
  }
  EXPECT_LT(change[3], 0.05);
  EXPECT_LT(change[6], 0.05);
  const double weakest_main = std::min({change[0], change[1], change[2]});
  EXPECT_LT(change[4], weakest_main);
  EXPECT_LT(change[5], weakest_main);
}

TEST_F(Chapter2, PayloadCentreOfMassBarelyChangesA1) {
  // Figure 2-17: 20 kg, discs moved out along the bar (r from 0.105 m to about 0.3 m).
  const Profile base = run(0, "transp", 20);
  double worst = 0;
  for (double offset : {0.1, 0.19}) {
    const Profile p = run(0, "transp", 20, {}, {}, 100, offset);
    const double change = std::max({std::abs(p.max_a - base.max_a) / base.max_a,
                                    std::abs(p.max_j - base.max_j) / base.max_j,
                                    std::abs(p.duration - base.duration) / base.duration});
    std::printf("[ measured ] A1 transp 20 kg, disc offset %.2f m: max|a| %.1f (%.1f), max|j| %.0f (%.0f), "
                "change %.2f %%\n", offset, p.max_a, base.max_a, p.max_j, base.max_j, 100 * change);
    worst = std::max(worst, change);
  }
  // A true CoM shift: the whole 20 kg 0.3 m further out along the flange normal.
  models::Payload shifted = models::barbell_payload(20);
  shifted.com.z() += 0.3;
  for (const std::string pose : {"transp", "conf1"}) {
    const sim::PoseDefinition* def = sim::find_pose(0, pose);
    sim::JointVector start, target;
    for (int i = 0; i < models::kAxes; ++i) start[i] = target[i] = models::from_kuka(i, def->position[i]);
    target[0] = models::from_kuka(0, def->target);
    std::array<Profile, 2> profiles;
    for (int k = 0; k < 2; ++k) {
      sim::Twin twin(robot(), k == 0 ? models::barbell_payload(20) : shifted);
      limiter::ReferenceLimiter lim(twin.model(), robot());
      sim::KrC4 controller(twin, lim);
      const sim::ProgramResult r = controller.run(start, {target}, {});
      limiter::Recording rec;
      for (size_t c = 0; c < r.time.size(); ++c) {
        rec.time_s.push_back(r.time[c]);
        models::JointVector q;
        for (int i = 0; i < models::kAxes; ++i) q[i] = models::to_kuka(i, r.measured[c][i]);
        rec.position_kuka.push_back(q);
      }
      profiles[k] = measure(rec, 0);
    }
    const double change = std::max({std::abs(profiles[1].max_a - profiles[0].max_a) / profiles[0].max_a,
                                    std::abs(profiles[1].max_j - profiles[0].max_j) / profiles[0].max_j,
                                    std::abs(profiles[1].duration - profiles[0].duration) / profiles[0].duration});
    std::printf("[ measured ] A1 %s 20 kg, CoM 0.3 m further out: change %.2f %%\n", pose.c_str(), 100 * change);
    worst = std::max(worst, change);
  }
  EXPECT_LT(worst, 0.03);
}

TEST_F(Chapter2, LongMotionsReachTheRatedVelocityShortOnesDoNot) {
  // Table 2-8 and section 2-3-1 ("about 60 degrees" for A1).
  const double rated[] = {123, 115, 112, 179, 172, 219, 1960};
  for (int joint = 0; joint < models::kAxes; ++joint) {
    const Profile p = run(joint, "transp", 76);
    std::printf("[ measured ] %s long motion: max|v| %.2f (rated %.0f), %.2f %% off\n", models::axis_name(joint),
                p.max_v, rated[joint], 100 * (p.max_v / rated[joint] - 1));
    EXPECT_NEAR(p.max_v / rated[joint], 1.0, 0.005);
  }
  // The shortest A1 motion that still reaches 99.5 % of the rated velocity.
  double lo = 10, hi = 180;
  for (int it = 0; it < 7; ++it) {
    const double mid = 0.5 * (lo + hi);
    const Profile p = run(0, "transp", 76, {-90 + mid}, {-90});
    (p.max_v >= 0.995 * rated[0] ? hi : lo) = mid;
  }
  std::printf("[ measured ] A1 transp 76 kg reaches the rated velocity from %.1f deg of travel on\n", hi);
  EXPECT_GT(hi, 40);
  EXPECT_LT(hi, 80);
  EXPECT_LT(run(0, "transp", 76, {-90 + 0.8 * hi}, {-90}).max_v, 0.98 * rated[0]);
}

TEST_F(Chapter2, LongMotionsShareTheirAccelerationAndDecelerationPhases) {
  // Figure 2-19: the velocity profiles overlap at the start and at the end.
  std::vector<Profile> p;
  const std::vector<double> lengths = {120, 200, 368};
  for (double length : lengths) p.push_back(run(0, "transp", 76, {-184 + length}, {-184}));
  // Align on the first move's start and end: where |v| leaves and returns to rest.
  auto first_move = [](const Profile& q) {
    size_t begin = 0;
    while (std::abs(q.d.v[begin]) < 1.0) ++begin;
    size_t end = begin;
    while (std::abs(q.d.v[end]) >= 1.0) ++end;
    return std::pair<size_t, size_t>{begin, end};
  };
  const int phase = 100;  // 0.4 s: the whole acceleration (deceleration) phase
  double worst = 0;
  const auto [b0, e0] = first_move(p[0]);
  for (size_t k = 1; k < p.size(); ++k) {
    const auto [bk, ek] = first_move(p[k]);
    for (int s = 0; s < phase; ++s) {
      worst = std::max(worst, std::abs(p[k].d.v[bk + s] - p[0].d.v[b0 + s]));
      worst = std::max(worst, std::abs(p[k].d.v[ek - s] - p[0].d.v[e0 - s]));
    }
  }
  std::printf("[ measured ] A1 transp 76 kg, travel 120/200/368 deg: largest velocity difference in the "
              "acceleration and deceleration phases %.3f deg/s\n", worst);
  EXPECT_LT(worst, 0.01 * 123);
}

TEST_F(Chapter2, LowerSpeedLevelsAreNotAScaledCopy) {
  // Figure 2-18. The emulated controller scales every limit by the speed level p;
  // a time-scaled copy would scale max|v|, max|a|, max|j| by p, p^2, p^3.
  const Profile full = run(0, "transp", 76), half = run(0, "transp", 76, {}, {}, 50);
  const double rv = half.max_v / full.max_v, ra = half.max_a / full.max_a, rj = half.max_j / full.max_j;
  const double rt = half.duration / full.duration;
  std::printf("[ measured ] A1 50 %% / 100 %%: max|v| x%.3f, max|a| x%.3f, max|j| x%.3f, duration x%.3f\n", rv, ra,
              rj, rt);
  EXPECT_NEAR(rv, 0.5, 0.01);
  EXPECT_NEAR(ra, 0.5, 0.03);
  EXPECT_NEAR(rj, 0.5, 0.05);
  EXPECT_GT(std::abs(ra - 0.25), 0.2);  // not a time-scaled copy
  EXPECT_LT(rt, 1.95);                  // nor simply twice as long
}

}  // namespace
}  // namespace twin
