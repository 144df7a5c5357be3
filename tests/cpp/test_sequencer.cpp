// The profile and the sequencer: boundary conditions, the velocity, acceleration and jerk bounds
// checked by finite differences of the sampled output (not by the profile's own maxima), the
// closed-form rest-to-rest duration, and every state transition of docs/online.md's table.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "hexapilot/sequencer.hpp"

namespace hexapilot::test {
namespace {

const MotionBounds kT{0.1, 0.25, 1.0}, kR{0.2, 0.5, 2.0};

// The largest |v|, |a|, |j| per group (translation, rotation) of a sampled reference, by finite
// differences of the positions alone: v = dp/dt, a = d2p/dt2, j = d3p/dt3 (central, step h).
struct Peaks {
  double v[2] = {0, 0}, a[2] = {0, 0}, j[2] = {0, 0};
};
Peaks peaks_by_differences(const std::vector<Vec6>& p, double h) {
  Peaks k;
  for (std::size_t n = 2; n + 2 < p.size(); ++n) {
    const Vec6 v = (p[n + 1] - p[n - 1]) / (2 * h);
    const Vec6 a = (p[n + 1] - 2 * p[n] + p[n - 1]) / (h * h);
    const Vec6 j = (p[n + 2] - 2 * p[n + 1] + 2 * p[n - 1] - p[n - 2]) / (2 * h * h * h);
    for (int i = 0; i < 6; ++i) {
      const int g = i < 3 ? 0 : 1;
      k.v[g] = std::fmax(k.v[g], std::fabs(v[i]));
      k.a[g] = std::fmax(k.a[g], std::fabs(a[i]));
      k.j[g] = std::fmax(k.j[g], std::fabs(j[i]));
    }
  }
  return k;
}

void expect_within(const Peaks& k, double slack = 1.0 + 1e-3) {
  EXPECT_LE(k.v[0], kT.velocity * slack);
  EXPECT_LE(k.a[0], kT.acceleration * slack);
  EXPECT_LE(k.j[0], kT.jerk * slack);
  EXPECT_LE(k.v[1], kR.velocity * slack);
  EXPECT_LE(k.a[1], kR.acceleration * slack);
  EXPECT_LE(k.j[1], kR.jerk * slack);
}

std::vector<Vec6> sample(const MotionProfile& m, double h, double extra = 0.0) {
  std::vector<Vec6> p;
  Desired d;
  for (double t = 0.0; t <= m.duration() + extra + 2 * h; t += h) {  // from t = 0: a moving start
    m.evaluate(t, d);
    p.push_back(d.u);
  }
  return p;
}

TEST(MotionProfile, RestToRestMeetsTheBoundsWithTheClosedFormDuration) {
  const Vec6 p0 = (Vec6() << 0, 0, 0.25, 0, 0, 0).finished();
  const Vec6 p1 = (Vec6() << 0.01, -0.02, 0.346, 0.05, 0, -0.03).finished();
  MotionProfile m;
  ASSERT_TRUE(m.plan(p0, Vec6::Zero(), Vec6::Zero(), p1, kT, kR));
  // Closed form for the largest axis (heave, D = 0.096 m): max of the three bounds' durations.
  const double D = 0.096;
  const double T =
      std::fmax(1.875 * D / kT.velocity,
                std::fmax(std::sqrt(5.7735026918962576 * D / kT.acceleration), std::cbrt(60 * D / kT.jerk)));
  EXPECT_GE(m.duration(), T * (1 - 1e-12));
  EXPECT_LE(m.duration(), T * 1.1 + 1e-12);  // the grid's ratio
  Desired d;
  m.evaluate(0.0, d);
  EXPECT_NEAR((d.u - p0).norm(), 0.0, 1e-15);
  EXPECT_NEAR(d.u_dot.norm(), 0.0, 1e-15);
  m.evaluate(m.duration() * (1 - 1e-12), d);
  EXPECT_NEAR((d.u - p1).norm(), 0.0, 1e-9);
  EXPECT_NEAR(d.u_dot.norm(), 0.0, 1e-9);
  EXPECT_NEAR(d.u_ddot.norm(), 0.0, 1e-7);
  expect_within(peaks_by_differences(sample(m, 1e-3), 1e-3));
}

TEST(MotionProfile, FromAMovingStartIsContinuousAndWithinTheBounds) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 30; ++trial) {
    Vec6 p0, v0, a0, p1;
    for (int i = 0; i < 6; ++i) {
      const MotionBounds& b = i < 3 ? kT : kR;
      p0[i] = 0.05 * U(rng);
      p1[i] = 0.05 * U(rng);
      v0[i] = 0.5 * b.velocity * U(rng);
      a0[i] = 0.5 * b.acceleration * U(rng);
    }
    MotionProfile m;
    ASSERT_TRUE(m.plan(p0, v0, a0, p1, kT, kR)) << trial;
    Desired d;
    m.evaluate(0.0, d);
    EXPECT_NEAR((d.u - p0).norm(), 0, 1e-14);
    EXPECT_NEAR((d.u_dot - v0).norm(), 0, 1e-14);
    EXPECT_NEAR((d.u_ddot - a0).norm(), 0, 1e-13);
    expect_within(peaks_by_differences(sample(m, 1e-3), 1e-3));
    EXPECT_LE(m.worst_ratio(), 1.0);
  }
}

TEST(MotionProfile, AStartBeyondTheBoundsSaysSo) {
  MotionProfile m;
  Vec6 v0 = Vec6::Zero();
  v0[0] = 3 * kT.velocity;
  EXPECT_FALSE(m.plan(Vec6::Zero(), v0, Vec6::Zero(), Vec6::Zero(), kT, kR));
  EXPECT_GT(m.worst_ratio(), 1.0);
}

// A sequencer driven tick by tick, its reference fed back as the last one (a perfect plant).
struct SequencedRun {
  SequencerSettings s;
  double dt = 1e-3;
  Vec6 park = (Vec6() << 0, 0, 0.28, 0, 0, 0).finished();
  Vec6 neutral = (Vec6() << 0, 0, 0.346, 0, 0, 0).finished();
  std::unique_ptr<Sequencer> seq;
  Desired last;
  std::vector<Vec6> poses;
  std::vector<MotionState> states;
  SequencedRun() {
    s.translation = kT;
    s.rotation = kR;
    s.fade_time = 0.2;
    s.engage_after = 0;
    seq = std::make_unique<Sequencer>(s, dt, park, neutral);
    last = Desired{park, Vec6::Zero(), Vec6::Zero()};
  }
  void reset_with(const SequencerSettings& ns) {
    s = ns;
    seq = std::make_unique<Sequencer>(s, dt, park, neutral);
  }
  // The cueing reference: neutral plus a sway scaled by the fade.
  const SequencerOutput& step(SequencerInput in) {
    const SequencerOutput& o = seq->step(in, last);
    Desired d{park, Vec6::Zero(), Vec6::Zero()};
    if (o.source == ReferenceSource::profile) seq->profile_reference(d);
    if (o.source == ReferenceSource::cueing) d = Desired{neutral, Vec6::Zero(), Vec6::Zero()};
    if (o.source == ReferenceSource::stopped) d = Desired{last.u, Vec6::Zero(), Vec6::Zero()};
    last = d;
    poses.push_back(d.u);
    states.push_back(o.state);
    return o;
  }
  int run_until(MotionState want, SequencerInput in, int max_ticks) {
    for (int k = 0; k < max_ticks; ++k) {
      if (step(in).state == want) return k;
      in.engage = in.park = in.reset = false;
    }
    return -1;
  }
};

SequencerInput fresh() {
  SequencerInput in;
  in.host_fresh = true;
  in.valid_run = 100;
  return in;
}

TEST(Sequencer, EngageCueParkAndSettleWithinTheBounds) {
  SequencedRun r;
  EXPECT_EQ(r.step(fresh()).state, MotionState::settled);  // nothing asked
  SequencerInput in = fresh();
  in.engage = true;
  const SequencerOutput& o = r.step(in);
  EXPECT_EQ(o.state, MotionState::engaging);
  EXPECT_TRUE(o.transition);
  const double T = r.seq->profile().duration();
  const int k = r.run_until(MotionState::engaged, fresh(), 100000);
  ASSERT_GE(k, 0);
  EXPECT_NEAR((k + 1) * r.dt, T, 2 * r.dt);  // engaged one tick after the profile's end
  EXPECT_NEAR((r.last.u - r.neutral).norm(), 0, 1e-12);
  // The fade rises linearly over fade_time.
  std::vector<double> fades;
  for (int i = 0; i < 300; ++i) fades.push_back(r.step(fresh()).fade);
  EXPECT_NEAR(fades[0], 2.0 / 200, 1.0 / 200 + 1e-12);
  EXPECT_DOUBLE_EQ(fades[250], 1.0);
  in = fresh();
  in.park = true;
  EXPECT_EQ(r.step(in).state, MotionState::parking);
  const int settle = r.run_until(MotionState::settled, fresh(), 100000);
  ASSERT_GE(settle, 0);
  EXPECT_NEAR((r.last.u - r.park).norm(), 0, 1e-12);
  expect_within(peaks_by_differences(r.poses, r.dt));
}

TEST(Sequencer, TheWatchdogParksAndAFreshHostIsNeededToEngage) {
  SequencedRun r;
  SequencerInput stale;
  stale.engage = true;
  EXPECT_EQ(r.step(stale).state, MotionState::settled);  // no host: no engage
  SequencerInput in = fresh();
  in.engage = true;
  r.step(in);
  ASSERT_GE(r.run_until(MotionState::engaged, fresh(), 100000), 0);
  for (int i = 0; i < 500; ++i) r.step(fresh());
  EXPECT_EQ(r.step(SequencerInput()).state, MotionState::parking);  // host gone
  const int k = r.run_until(MotionState::settled, SequencerInput(), 100000);
  ASSERT_GE(k, 0);
  // fade_out (0.2 s) then the lowering profile.
  EXPECT_NEAR(k * r.dt, 0.2 + r.seq->profile().duration(), 3 * r.dt);
  expect_within(peaks_by_differences(r.poses, r.dt));
}

TEST(Sequencer, AutoEngageAfterARunOfValidSamplesOnceUntilTheRunRestarts) {
  SequencedRun r;
  SequencerSettings s = r.s;
  s.engage_after = 30;
  r.reset_with(s);
  SequencerInput in;
  in.host_fresh = true;
  for (int n = 0; n < 29; ++n) {
    in.valid_run = n;
    EXPECT_EQ(r.step(in).state, MotionState::settled);
  }
  in.valid_run = 30;
  EXPECT_EQ(r.step(in).state, MotionState::engaging);
  ASSERT_GE(r.run_until(MotionState::engaged, in, 100000), 0);
  SequencerInput park = in;
  park.park = true;
  r.step(park);
  ASSERT_GE(r.run_until(MotionState::settled, in, 100000), 0);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(r.step(in).state, MotionState::settled);  // parked: stays
  in.valid_run = 0;  // the host's run restarts (a watchdog lapse)
  r.step(in);
  in.valid_run = 31;
  EXPECT_EQ(r.step(in).state, MotionState::engaging);
}

TEST(Sequencer, AParkingFaultParksThenLatchesUntilReset) {
  SequencedRun r;
  SequencerInput in = fresh();
  in.engage = true;
  r.step(in);
  ASSERT_GE(r.run_until(MotionState::engaged, fresh(), 100000), 0);
  in = fresh();
  in.fault = FaultCause::envelope;
  const SequencerOutput& o = r.step(in);
  EXPECT_EQ(o.state, MotionState::parking);
  EXPECT_EQ(o.fault, FaultCause::envelope);
  EXPECT_EQ(o.source, ReferenceSource::profile);  // no fade: straight down
  ASSERT_GE(r.run_until(MotionState::fault, fresh(), 100000), 0);
  EXPECT_NEAR((r.last.u - r.park).norm(), 0, 1e-12);
  in = fresh();
  in.engage = true;
  EXPECT_EQ(r.step(in).state, MotionState::fault);  // latched: engage ignored
  in = fresh();
  in.reset = true;
  EXPECT_EQ(r.step(in).state, MotionState::settled);
  EXPECT_EQ(r.seq->output().fault, FaultCause::none);
  expect_within(peaks_by_differences(r.poses, r.dt));
}

TEST(Sequencer, AStoppingFaultStopsAtOnceAndAResetParksFromThere) {
  SequencedRun r;
  SequencerInput in = fresh();
  in.engage = true;
  r.step(in);
  for (int i = 0; i < 300; ++i) r.step(fresh());  // part way up
  ASSERT_EQ(r.seq->output().state, MotionState::engaging);
  const Vec6 where = r.last.u;
  in = fresh();
  in.fault = FaultCause::adapter;
  const SequencerOutput& o = r.step(in);
  EXPECT_EQ(o.state, MotionState::fault);
  EXPECT_EQ(o.source, ReferenceSource::stopped);
  EXPECT_EQ(r.last.u, where);
  in = fresh();
  in.reset = true;
  EXPECT_EQ(r.step(in).state, MotionState::parking);
  ASSERT_GE(r.run_until(MotionState::settled, fresh(), 100000), 0);
  EXPECT_NEAR((r.last.u - r.park).norm(), 0, 1e-12);
}

TEST(Sequencer, RefusesBadSettings) {
  SequencerSettings s;
  s.translation.jerk = 0;
  EXPECT_THROW(validate(s), std::invalid_argument);
  s = SequencerSettings();
  s.fade_time = NAN;
  EXPECT_THROW(validate(s), std::invalid_argument);
}

}  // namespace
}  // namespace hexapilot::test
