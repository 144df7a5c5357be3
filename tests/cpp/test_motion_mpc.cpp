// The MPC washout in the motion computer (motion_mpc.hpp): its solves on a thread of their own give
// the references the same protocol gives with its solves in the caller's thread (within rounding),
// when no plan is late (the test waits for each plan); a plan not back by its solve sample is reported
// late (Washout::failure()) and counted; and the protocol's references stay near the MPC's own
// (solving at each sample from the exact state) on a brisk manoeuvre.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "hexapilot/motion_mpc.hpp"

namespace hexapilot::test {
namespace {

AircraftSample sample(double t, double g) {
  AircraftSample s;
  s.force = Vec3(1.5 * std::sin(1.1 * t), 0.8 * std::sin(0.6 * t), g + 0.5 * std::sin(0.9 * t));
  s.rate = Vec3(0.05 * std::sin(0.8 * t), 0.04 * std::cos(0.5 * t), 0.03);
  return s;
}

TEST(ThreadedMpcWashout, ItsThreadGivesTheSameReferencesAsSolvingInTheCallersThread) {
  const Platform p;
  const double dt = 1e-3, g = p.params().gravity;
  const MpcParams params;
  ThreadedMpcWashout threaded(p, params, dt, default_head(), true),
      inline_(p, params, dt, default_head(), false);
  AircraftSample trim;
  trim.force = Vec3(0.0, 0.0, g);
  ASSERT_EQ(threaded.reset(trim), StageStatus::ok);
  ASSERT_EQ(inline_.reset(trim), StageStatus::ok);
  Desired a, b;
  const int n = 3000;
  for (int k = 1; k <= n; ++k) {
    while (threaded.plan_pending()) std::this_thread::yield();  // never late here
    const AircraftSample s = sample(k * dt, g);
    ASSERT_EQ(threaded.step(s, a), StageStatus::ok);
    ASSERT_EQ(inline_.step(s, b), StageStatus::ok);
    // To the bit: the two solvers live at different addresses, which does not change a solve
    // (docs/cueing.md, "Reproducible to the bit").
    ASSERT_EQ((a.u - b.u).cwiseAbs().maxCoeff(), 0.0) << k;
    ASSERT_EQ((a.u_dot - b.u_dot).cwiseAbs().maxCoeff(), 0.0) << k;
    ASSERT_EQ((a.u_ddot - b.u_ddot).cwiseAbs().maxCoeff(), 0.0) << k;
    ASSERT_EQ(threaded.failure(), WashoutFailure::none) << k;
  }
  const int per = static_cast<int>(std::lround(params.control_period / dt));
  EXPECT_EQ(threaded.stats().solves.load(), static_cast<uint64_t>(n / per));
  EXPECT_EQ(threaded.stats().late.load(), 0u);
  EXPECT_EQ(threaded.stats().failures.load(), 0u);
  EXPECT_GT(threaded.stats().percentile_us(99, false), 0.0);
}

TEST(ThreadedMpcWashout, APlanNotBackByItsSolveSampleIsLateAndCounted) {
  const Platform p;
  const double dt = 1e-3, g = p.params().gravity;
  ThreadedMpcWashout mpc(p, MpcParams(), dt, default_head(), true);
  AircraftSample trim;
  trim.force = Vec3(0.0, 0.0, g);
  mpc.reset(trim);
  Desired d;
  const MpcParams params;
  const double w = params.fallback_frequency;
  const Vec6 home = p.params().home_pose;
  uint64_t late_seen = 0;
  for (int k = 1; k <= 200; ++k) {  // as fast as the loop runs, far faster than 1 kHz: plans late
    mpc.step(sample(k * dt, g), d);
    EXPECT_TRUE(d.u.allFinite() && d.u_dot.allFinite() && d.u_ddot.allFinite());
    if (mpc.failure() != WashoutFailure::late) continue;
    ++late_seen;
    // A late tick's sample is the MPC's safe command: the critically damped decay to neutral
    // (mpc.hpp), from the pose and rate of this very sample.
    const Vec6 safe = (-w * w * (d.u - home) - 2.0 * w * d.u_dot)
                          .cwiseMax(-params.acceleration_limit)
                          .cwiseMin(params.acceleration_limit);
    EXPECT_LT((d.u_ddot - safe).cwiseAbs().maxCoeff(), 1e-12) << k;
  }
  EXPECT_GT(late_seen, 0u);  // the first plan needs ~0.3 ms; ten unpaced steps take microseconds
  EXPECT_EQ(late_seen, mpc.stats().late.load());
  // Reset (cueing starts again) and wait for every plan: nothing late from then on.
  const uint64_t late = mpc.stats().late.load();
  mpc.reset(trim);
  for (int k = 1; k <= 200; ++k) {
    while (mpc.plan_pending()) std::this_thread::yield();
    mpc.step(sample(k * dt, g), d);
    EXPECT_EQ(mpc.failure(), WashoutFailure::none) << k;
  }
  EXPECT_EQ(mpc.stats().late.load(), late);
}

TEST(ThreadedMpcWashout, ItsReferencesStayNearTheMpcSolvingAtEachSample) {
  // The protocol solves from the state predicted one control period ahead with the aircraft's
  // sample of then: against MpcWashout solving at each solve sample from its exact state.
  const Platform p;
  const double dt = 1e-3, g = p.params().gravity;
  ThreadedMpcWashout ahead(p, MpcParams(), dt, default_head(), false);
  MpcWashout own(p, MpcParams(), dt, default_head());
  AircraftSample trim;
  trim.force = Vec3(0.0, 0.0, g);
  ahead.reset(trim);
  own.reset(trim);
  Desired a, b;
  double worst = 0.0, range = 0.0;
  for (int k = 1; k <= 4000; ++k) {
    const AircraftSample s = sample(k * dt, g);
    ahead.step(s, a);
    own.step(s, b);
    worst = std::fmax(worst, (a.u - b.u).cwiseAbs().maxCoeff());
    range = std::fmax(range, (b.u - p.params().home_pose).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(range, 1e-3);          // the manoeuvre moves the platform
  EXPECT_LT(worst, 0.25 * range);  // and the protocol's plan follows the MPC's own closely
}

}  // namespace
}  // namespace hexapilot::test
