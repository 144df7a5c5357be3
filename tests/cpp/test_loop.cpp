// The closed loop against the controller's own claims (Eqs. 27-33) and the pilot's (Eq. 44).
#include <cmath>
#include <string>
#include <vector>

#include "common.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/loop.hpp"

namespace hexapilot::test {
namespace {

Gains ctc_gains() {
  Gains g;  // kv = 60, kp = 900: critically damped, zeta = 60 / (2 sqrt(900)) = 1
  return g;
}

Gains nct_gains(double alpha1, double alpha2) {
  Gains g = ctc_gains();
  g.kind = ControllerKind::nct;
  g.alpha1 = alpha1, g.alpha2 = alpha2, g.delta1 = 0.03, g.delta2 = 0.3;
  return g;
}

LoopSettings on_trajectory(const Trajectory& traj, double t_span, bool hold) {
  LoopSettings s;
  s.t_span = t_span;
  s.hold = hold;
  Desired d;
  traj.evaluate(0.0, d);
  s.use_start = true;
  s.start_u = d.u;
  s.start_u_dot = d.u_dot;
  return s;
}

double worst_error(const Series& s) { return (s.u_d - s.u).cwiseAbs().maxCoeff(); }

TEST(Loop, ExactModelContinuousLawTracksToTruncationLevel) {
  // Plant == model, controller at every stage, start on the path: e'' + Kv e' + Kp e = 0 with
  // e(0) = 0, so e stays at RK4's truncation level (about 1e-11 at 1 ms).
  const Platform p;
  for (const char* name : {"path1", "path2", "path3"}) {
    const Trajectory traj = Trajectory::named(name, p.params().home_pose);
    for (const Gains& g : {ctc_gains(), nct_gains(0.9, 1.3)}) {
      Series s;
      const Metrics m = simulate(p, Controller(p, g), traj, on_trajectory(traj, 4.0, false), &s);
      ASSERT_EQ(m.status, RunStatus::ok);
      EXPECT_LT(worst_error(s), 1e-10) << name;
    }
  }
}

TEST(Loop, NctWithUnitExponentsIsCtc) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 1.0;
  Series a, b;
  simulate(p, Controller(p, ctc_gains()), traj, s, &a);
  simulate(p, Controller(p, nct_gains(1.0, 1.0)), traj, s, &b);
  EXPECT_EQ((a.u - b.u).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((a.tau - b.tau).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Loop, PilotWithoutDelayOrLagIsNoPilot) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  for (bool hold : {true, false}) {
    LoopSettings s;
    s.t_span = 1.0;
    s.hold = hold;
    Series a, b;
    const Metrics ma = simulate(p, Controller(p, ctc_gains()), traj, s, &a);
    s.use_pilot = true;
    s.pilot = Pilot{0.0, 0.0};
    const Metrics mb = simulate(p, Controller(p, ctc_gains()), traj, s, &b);
    EXPECT_EQ((a.u - b.u).cwiseAbs().maxCoeff(), 0.0) << "hold " << hold;
    EXPECT_EQ(ma.cost, mb.cost);
  }
}

TEST(Loop, PureDelayShiftsTheSeenErrorByTheDelay) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 1.0;
  s.use_pilot = true;
  s.pilot = Pilot{0.05, 0.0};  // 50 steps; gains survive it (delay margin 22 ms is for
  Gains g = ctc_gains();       // kv 60 kp 900; use a gentler loop)
  g.kv = Vec6::Constant(8.0);
  g.kp = Vec6::Constant(10.0);
  Series out;
  const Metrics m = simulate(p, Controller(p, g), traj, s, &out);
  ASSERT_EQ(m.status, RunStatus::ok);
  const RowsX6 e = out.u_d - out.u, e_dot = out.u_d_dot - out.u_dot;
  for (int k = 0; k < static_cast<int>(out.t.size()); ++k) {
    const int j = std::max(k - 50, 0);
    EXPECT_EQ((out.e_pilot.row(k) - e.row(j)).cwiseAbs().maxCoeff(), 0.0) << k;
    const Vec6 seen_dot = k >= 50 ? Vec6(e_dot.row(j).transpose()) : Vec6::Zero();
    EXPECT_EQ((out.e_pilot_dot.row(k).transpose() - seen_dot).cwiseAbs().maxCoeff(), 0.0) << k;
  }
}

TEST(Loop, BatchEqualsSingleRunsWhateverTheThreads) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path2", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.5;
  std::vector<double> genes;
  for (int i = 0; i < 5; ++i) {
    Gains g = nct_gains(0.8 + 0.04 * i, 1.1 + 0.05 * i);
    g.kp *= 1.0 + 0.3 * i;
    double row[16];
    genes_from_gains(g, row);
    genes.insert(genes.end(), row, row + 16);
  }
  // The scalar path (the lanes are held to it in test_lanes.cpp).
  const BatchResult one = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 5, s, 1, kScalar);
  const BatchResult two = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 5, s, 2, kScalar);
  for (int i = 0; i < 5; ++i) {
    const Metrics single =
        simulate(p, Controller(p, gains_from_genes(ControllerKind::nct, &genes[16 * i])), traj, s);
    EXPECT_EQ(one.runs[i].cost, single.cost);
    EXPECT_EQ(two.runs[i].cost, single.cost);
    EXPECT_EQ(two.runs[i].max_error, single.max_error);
  }
  genes[1] = -1.0;  // kp1 of row 0
  try {
    simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 5, s, 2);
    FAIL() << "invalid genes accepted";
  } catch (const InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("genes[0]: kp1"), std::string::npos) << e.what();
  }
}

TEST(Loop, FailuresAreOutcomesWithTheirCause) {
  const Platform p;
  const Gains g = ctc_gains();
  // Leaving the workspace: a path beyond the platform's vertical travel.
  {
    const Trajectory traj = Trajectory::named("path1", p.params().home_pose, 0.2);
    LoopSettings s;
    s.t_span = 1.0;
    const Metrics m = simulate(p, Controller(p, g), traj, s);
    EXPECT_EQ(m.status, RunStatus::workspace);
    EXPECT_TRUE(std::isinf(m.cost));
    EXPECT_GT(m.failure_time, 0.0);
  }
  // Error bound: a step larger than the bound.
  {
    const Trajectory traj = Trajectory::named("step", p.params().home_pose);
    LoopSettings s;
    s.t_span = 0.1;
    s.error_bound = 0.01;
    const Metrics m = simulate(p, Controller(p, g), traj, s);
    EXPECT_EQ(m.status, RunStatus::error_bound);
    EXPECT_EQ(m.failure_time, 0.0);
  }
  // Singular: a tighter condition limit than the tilted poses of path 3 allow.
  {
    Params q;
    ReducedDynamics d;
    reduced_dynamics(p, ik(p, q.home_pose), Vec6::Zero(), d);
    q.condition_limit = d.leg_condition * 1.0001;
    const Platform tight(q);
    const Trajectory traj = Trajectory::named("path3", q.home_pose);
    LoopSettings s;
    s.t_span = 1.0;
    const Metrics m = simulate(tight, Controller(tight, g), traj, s);
    EXPECT_EQ(m.status, RunStatus::singular);
  }
  // Diverged: gains so large that the torque overflows to infinity.
  {
    Gains huge = g;
    huge.kp = Vec6::Constant(1e308);
    const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
    LoopSettings s;
    s.t_span = 0.1;
    const Metrics m = simulate(p, Controller(p, huge), traj, s);
    EXPECT_EQ(m.status, RunStatus::diverged);
  }
  // Diverged from a non-finite state: only the C++ API can start there (Python rejects it).
  {
    LoopSettings s;
    s.t_span = 0.1;
    s.use_start = true;
    s.start_u = p.params().home_pose;
    s.start_u_dot = Vec6::Constant(NAN);
    EXPECT_THROW(validate_settings(s), std::invalid_argument);
  }
}

TEST(Loop, SettingsAreValidated) {
  LoopSettings s;
  s.dt = 3e-3;
  s.t_span = 1.0;
  EXPECT_THROW(step_count(s), std::invalid_argument);
  s.dt = 1e-3;
  s.use_pilot = true;
  s.pilot = Pilot{0.2005, 0.1};
  EXPECT_THROW(step_count(s), std::invalid_argument);
  s.pilot = Pilot{0.2, 0.1};
  EXPECT_EQ(step_count(s), 1000);
}

std::string refusal(const LoopSettings& s, void (*check)(const LoopSettings&)) {
  try {
    check(s);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Loop, TooManyStepsAreRefusedForThatReason) {
  LoopSettings s;
  s.dt = 1e-3;
  s.t_span = 3e6;  // 3e9 steps, a whole number of them
  const std::string why = refusal(s, validate_settings);
  EXPECT_NE(why.find("above the limit of 2000000000 steps"), std::string::npos) << why;
  EXPECT_EQ(why.find("does not divide"), std::string::npos) << why;
  s.t_span = 2e6;  // 2e9 steps: allowed
  EXPECT_EQ(refusal(s, validate_settings), "");
}

TEST(Loop, ASeriesAboveItsMemoryLimitIsRefusedBeforeAllocating) {
  LoopSettings s;
  s.dt = 1e-3;
  s.t_span = 4.0;
  EXPECT_DOUBLE_EQ(series_bytes(s), 4001 * 61 * 8.0);
  EXPECT_DOUBLE_EQ(series_bytes(s, 10), 4001 * (61 + 10) * 8.0);  // an augmented controller's estimates
  EXPECT_EQ(refusal(s, [](const LoopSettings& x) { validate_series(x); }), "");
  s.t_span = 3000.0;  // 3e6 samples, 1.36 GiB: above the 1 GiB default
  const std::string why = refusal(s, [](const LoopSettings& x) { validate_series(x); });
  EXPECT_NE(why.find("max_series_bytes"), std::string::npos) << why;
  EXPECT_NE(why.find("1.36 GiB"), std::string::npos) << why;
  // simulate refuses it too (before allocating 1.36 GiB), and without a series runs it.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  Series out;
  s.max_series_bytes = 1e4;  // 20 samples: a 4 s run is refused at once
  s.t_span = 4.0;
  EXPECT_THROW(simulate(p, Controller(p, ctc_gains()), traj, s, &out), std::invalid_argument);
  EXPECT_TRUE(out.t.empty());
  EXPECT_EQ(simulate(p, Controller(p, ctc_gains()), traj, s).status, RunStatus::ok);
}

}  // namespace
}  // namespace hexapilot::test

namespace hexapilot::test {
namespace {

TEST(Loop, ControllerOnTheTrajectoryAppliesTheInverseDynamicsOfTheFeedforward) {
  // With no error the PD part vanishes: tau = Bbar^-1 (Mbar u_ddot_d + hbar) at u = u_d.
  const Platform p;
  const Controller ctrl(p, ctc_gains());
  const Trajectory traj = Trajectory::named("path3", p.params().home_pose);
  for (const double t : {0.1, 0.37, 0.8}) {
    Desired d;
    traj.evaluate(t, d);
    Vec6 tau;
    ASSERT_EQ(ctrl.torque(d.u, d.u_dot, d, tau), ControlStatus::ok);
    const Vec6 expected = inverse_dynamics(reduced(p, d.u, d.u_dot), d.u_ddot);
    EXPECT_LT((tau - expected).cwiseAbs().maxCoeff(), 1e-10 * (1.0 + expected.cwiseAbs().maxCoeff()));
    // And an error changes it by the PD term through Mbar (Eq. 27): Bbar^-1 Mbar (kp e).
    Vec6 tau_e;
    Desired ahead = d;
    ahead.u[2] += 1e-3;
    ASSERT_EQ(ctrl.torque(d.u, d.u_dot, ahead, tau_e), ControlStatus::ok);
    const ReducedDynamics r = reduced(p, d.u, d.u_dot);
    Vec6 pd = Vec6::Zero();
    pd[2] = ctrl.gains().kp[2] * 1e-3;
    const Vec6 expected_e = r.Bbar.partialPivLu().solve(r.Mbar * (d.u_ddot + pd) + r.hbar);
    EXPECT_LT((tau_e - expected_e).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + expected_e.cwiseAbs().maxCoeff()));
  }
}

}  // namespace
}  // namespace hexapilot::test

// The closed loop one step at a time (ClosedLoop, loop.hpp).
namespace hexapilot::test {
namespace {

// RK4 on (u, u_dot) with the plant's forward dynamics (Eigen's LLT of Mbar) under the torque
// tau_at(stage, u, u_dot) (stage 0 at t, 1 and 2 at t + h/2, 3 at t + h): the loop's
// discretisation written with the public functions, independently of the loop's kernel.
template <class Torque>
void rk4_step(const Platform& plant, double h, Vec6& u, Vec6& v, Torque tau_at) {
  auto accel = [&](int stage, const Vec6& x, const Vec6& xd) {
    return forward_dynamics(reduced(plant, x, xd), tau_at(stage, x, xd));
  };
  const Vec6 a1 = accel(0, u, v);
  const Vec6 u2 = u + 0.5 * h * v, v2 = v + 0.5 * h * a1;
  const Vec6 a2 = accel(1, u2, v2);
  const Vec6 u3 = u + 0.5 * h * v2, v3 = v + 0.5 * h * a2;
  const Vec6 a3 = accel(2, u3, v3);
  const Vec6 u4 = u + h * v3, v4 = v + h * a3;
  const Vec6 a4 = accel(3, u4, v4);
  u += (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4);
  v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
}

// CTC's torque from the controller's model (Eq. 27) by Eigen's pivoted LU of Bbar.
Vec6 ctc_torque(const Platform& model, const Gains& g, const Vec6& u, const Vec6& v, const Desired& d) {
  const ReducedDynamics r = reduced(model, u, v);
  const Vec6 a = d.u_ddot + g.kv.cwiseProduct(d.u_dot - v) + g.kp.cwiseProduct(d.u - u);
  return inverse_dynamics(r, a);
}

double rel(const Vec6& a, const Vec6& b) { return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff(); }

TEST(ClosedLoop, AStepIsRk4OfTheForwardDynamicsUnderTheLaw) {
  // From a state off the path, with a plant heavier than the model: the held torque (hold) or
  // the law at every stage (hold = false), against RK4 written with the public functions.
  const Platform model;
  Params q;
  q.platform_mass = 2.2;
  q.platform_com = Vec3(0.003, -0.002, 0.01);
  const Platform plant(q);
  const Gains g = ctc_gains();
  const Trajectory traj = Trajectory::named("path2", model.params().home_pose);
  const double h = 1e-3, t0 = 0.25;
  Vec6 u0 = model.params().home_pose, v0;
  u0 += (Vec6() << 0.004, -0.003, 0.01, 0.02, -0.015, 0.03).finished();
  v0 << 0.05, -0.02, 0.1, 0.2, -0.1, 0.15;
  for (bool hold : {true, false}) {
    LoopSettings s;
    s.hold = hold;
    ClosedLoop loop(plant, Controller(model, g), s);
    loop.reset(u0, v0);
    const ReferenceSegment seg = ReferenceSegment::of(traj, t0, h);
    ASSERT_EQ(loop.step(seg), RunStatus::ok);
    Vec6 u = u0, v = v0;
    const Vec6 tau0 = ctc_torque(model, g, u0, v0, seg.start);
    rk4_step(plant, h, u, v, [&](int stage, const Vec6& x, const Vec6& xd) {
      if (hold || stage == 0) return tau0;
      return ctc_torque(model, g, x, xd, stage < 3 ? seg.middle : seg.end);
    });
    EXPECT_LT(rel(loop.pose() - u0, u - u0), 1e-10) << "hold " << hold;
    EXPECT_LT(rel(loop.rates() - v0, v - v0), 1e-10) << "hold " << hold;
    EXPECT_LT(rel(loop.sample().tau, tau0), 1e-12);
    EXPECT_LT(rel(loop.sample().u_ddot, forward_dynamics(reduced(plant, u0, v0), tau0)), 1e-12);
    EXPECT_EQ(loop.sample().u, u0);
    EXPECT_EQ(loop.sample().e_seen, seg.start.u - u0);
    EXPECT_LT(rel(loop.sample().crank_angles(), crank_angles(plant, u0)), 1e-14);
    EXPECT_EQ(loop.sample_index(), 1);
    EXPECT_EQ(loop.samples(), 1);
    EXPECT_DOUBLE_EQ(loop.time(), h);
  }
}

TEST(ClosedLoop, StreamingAHeldAccelerationReferenceEqualsSimulateOnItsTrajectory) {
  // Samples whose acceleration is held over each step (exact integrals, as the washout's), fed
  // one segment at a time, against simulate on Trajectory::sampled of the same samples, with a
  // plant heavier than the model (so that the loop has errors to measure).
  const Platform p;
  Params q;
  q.platform_mass = 2.5;
  const Platform plant(q);
  const double h = 1e-3;
  const int N = 600;
  RowsX6 U(N + 1, 6), V(N + 1, 6), A(N + 1, 6);
  Vec6 u = p.params().home_pose, v = Vec6::Zero();
  for (int k = 0; k <= N; ++k) {
    Vec6 a;
    for (int i = 0; i < 6; ++i) a[i] = (i < 3 ? 0.3 : 1.0) * std::sin(3.0 * k * h + i) * (k * h);
    U.row(k) = u, V.row(k) = v, A.row(k) = a;
    u += h * v + 0.5 * h * h * a;
    v += h * a;
  }
  const Trajectory traj = Trajectory::sampled(h, U, V, A);
  auto sample = [&](int k) {
    return Desired{U.row(k).transpose(), V.row(k).transpose(), A.row(k).transpose()};
  };
  for (bool hold : {true, false}) {
    LoopSettings s;
    s.t_span = N * h;
    s.hold = hold;
    s.use_pilot = true;
    s.pilot = Pilot{0.005, 0.02};
    Gains g = nct_gains(0.8, 1.2);
    const Controller ctrl(p, g);
    const Metrics batch = simulate(plant, ctrl, traj, s);
    ClosedLoop loop(plant, ctrl, s);
    for (int k = 0; k < N; ++k)
      ASSERT_EQ(loop.step(ReferenceSegment::held(sample(k), sample(k + 1), h)), RunStatus::ok);
    ASSERT_EQ(loop.finish(sample(N)), RunStatus::ok);
    const Metrics m = loop.metrics();
    ASSERT_EQ(batch.status, RunStatus::ok);
    EXPECT_EQ(m.samples, N + 1);
    EXPECT_LE(std::fabs(m.cost - batch.cost), 1e-12 * batch.cost) << "hold " << hold;
    EXPECT_LT(rel(m.rms_error, batch.rms_error), 1e-10) << "hold " << hold;
    EXPECT_LT(rel(m.torque_squared, batch.torque_squared), 1e-12) << "hold " << hold;
    // The segment's middle is the quadratic at dt/2, as the trajectory evaluates it.
    Desired mid;
    traj.evaluate(0.3 + 0.5 * h, mid);
    const ReferenceSegment seg = ReferenceSegment::held(sample(300), h);
    EXPECT_LT(rel(seg.middle.u, mid.u), 1e-15);
    EXPECT_LT(rel(seg.middle.u_dot, mid.u_dot), 1e-12);
    EXPECT_EQ(seg.middle.u_ddot, mid.u_ddot);
  }
}

TEST(ClosedLoop, AFailureEndsTheRunWhereItHappened) {
  // Path 1 at twice its amplitude leaves the workspace; then every call returns the status
  // and changes nothing, until reset starts the same run again.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose, 0.2);
  LoopSettings s;
  s.t_span = 1.0;
  const Controller ctrl(p, ctc_gains());
  const Metrics batch = simulate(p, ctrl, traj, s);
  ASSERT_EQ(batch.status, RunStatus::workspace);
  ClosedLoop loop(p, ctrl, s);
  for (int pass = 0; pass < 2; ++pass) {
    RunStatus st = RunStatus::ok;
    for (int k = 0; k < 1000 && st == RunStatus::ok; ++k)
      st = loop.step(ReferenceSegment::of(traj, k * s.dt, s.dt));
    EXPECT_EQ(st, RunStatus::workspace);
    EXPECT_EQ(loop.failure_time(), batch.failure_time);
    EXPECT_EQ(loop.metrics().samples, batch.samples);
    EXPECT_TRUE(std::isinf(loop.metrics().cost));
    EXPECT_TRUE(loop.finished());
    EXPECT_NE(loop.message().find("workspace at t = "), std::string::npos) << loop.message();
    const Vec6 u = loop.pose();
    const long k = loop.sample_index();
    EXPECT_EQ(loop.step(ReferenceSegment::of(traj, k * s.dt, s.dt)), RunStatus::workspace);
    Desired d;
    traj.evaluate(k * s.dt, d);
    EXPECT_EQ(loop.finish(d), RunStatus::workspace);
    EXPECT_EQ(loop.pose(), u);
    EXPECT_EQ(loop.sample_index(), k);
    EXPECT_EQ(loop.metrics().samples, batch.samples);
    loop.reset();
    EXPECT_EQ(loop.status(), RunStatus::ok);
    EXPECT_EQ(loop.pose(), p.params().home_pose);
    EXPECT_EQ(loop.samples(), 0);
  }
}

TEST(ClosedLoop, ResetStartsAFreshRun) {
  // An augmented law and a delayed pilot carry state from step to step: after reset the same
  // steps give the same run, bit for bit, and finish ends it.
  Params heavy;
  heavy.platform_mass = 3.0;
  const Platform model, plant(heavy);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  for (Augmentation kind : {Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy}) {
    Adaptation ad;
    ad.kind = kind;
    LoopSettings s;
    s.use_pilot = true;
    s.pilot = Pilot{0.004, 0.01};  // (a longer delay destabilises these gains on this plant)
    ClosedLoop loop(plant, Controller(model, ctc_gains(), ad), s);
    Metrics first;
    LoopSample sample;
    for (int pass = 0; pass < 2; ++pass) {
      if (pass) loop.reset();
      for (int k = 0; k < 300; ++k)
        ASSERT_EQ(loop.step(ReferenceSegment::of(traj, k * s.dt, s.dt, false)), RunStatus::ok);
      Desired d;
      traj.evaluate(300 * s.dt, d);
      ASSERT_EQ(loop.finish(d), RunStatus::ok);
      EXPECT_TRUE(loop.finished());
      EXPECT_EQ(loop.step(ReferenceSegment::of(traj, 300 * s.dt, s.dt)), RunStatus::ok);
      EXPECT_EQ(loop.samples(), 301) << "a step after finish does nothing";
      const Metrics m = loop.metrics();
      if (pass == 0) {
        first = m, sample = loop.sample();
        continue;
      }
      EXPECT_EQ(m.cost, first.cost) << static_cast<int>(kind);
      EXPECT_EQ(m.max_error, first.max_error);
      EXPECT_EQ(loop.sample().estimates, sample.estimates);
      EXPECT_EQ(loop.sample().tau, sample.tau);
    }
  }
}

// One case of a run stepped by hand against simulate.
struct SteppedCase {
  const char* name;
  Params plant;
  Gains gains;
  Augmentation kind;
  LoopSettings settings;
  double amplitude;  // of path 1 [m] (0.1: the paper's)
  bool fails;        // the run ends before its last sample
};

std::vector<SteppedCase> stepped_cases() {
  std::vector<SteppedCase> cases;
  Params heavy;
  heavy.platform_mass = 2.4;
  heavy.platform_com = Vec3(0.002, -0.001, 0.008);
  LoopSettings s;
  s.t_span = 0.6;
  cases.push_back({"ctc, hold", Params(), ctc_gains(), Augmentation::none, s, 0.1, false});
  LoopSettings c = s;
  c.hold = false;
  c.use_pilot = true;
  c.pilot = Pilot{0.004, 0.02};
  cases.push_back({"nct, continuous law, delayed pilot, heavy plant", heavy, nct_gains(0.8, 1.2),
                   Augmentation::none, c, 0.1, false});
  LoopSettings t = s;
  t.saturate = true;
  t.torque_limit = Vec6::Constant(2.5);
  t.use_start = true;
  t.start_u = Params().home_pose + Vec6::Constant(0.002);
  t.start_u_dot = Vec6::Constant(0.01);
  for (Augmentation kind : {Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy})
    cases.push_back(
        {"augmented, saturated, own start, heavy plant", heavy, ctc_gains(), kind, t, 0.1, false});
  LoopSettings f = s;
  f.t_span = 1.0;
  f.error_bound = 0.01;
  cases.push_back({"a run that fails", heavy, nct_gains(1.0, 1.0), Augmentation::none, f, 0.2, true});
  return cases;
}

TEST(ClosedLoop, SteppingItIsSimulateBitForBit) {
  // simulate is a loop over ClosedLoop: N steps with the trajectory's segments and the last
  // sample give its metrics and every row of its series exactly, including a run that fails.
  for (const SteppedCase& c : stepped_cases()) {
    const Platform model, plant(c.plant);
    Adaptation ad;
    ad.kind = c.kind;
    const Controller ctrl(model, c.gains, ad);
    const Trajectory traj = Trajectory::named("path1", model.params().home_pose, c.amplitude);
    const LoopSettings& s = c.settings;
    Series series;
    const Metrics batch = simulate(plant, ctrl, traj, s, &series);
    const std::string what =
        std::string(c.name) + ", augmentation " + std::to_string(static_cast<int>(c.kind));
    ASSERT_EQ(batch.status != RunStatus::ok, c.fails) << what << ": " << status_name(batch.status);
    ClosedLoop loop(plant, ctrl, s);
    const int N = static_cast<int>(std::lround(s.t_span / s.dt));
    EXPECT_EQ(loop.pose(), s.use_start ? s.start_u : plant.params().home_pose);
    for (int k = 0; k <= N; ++k) {
      RunStatus st;
      if (k < N) {
        st = loop.step(ReferenceSegment::of(traj, k * s.dt, s.dt, !s.hold));
      } else {
        Desired d;
        traj.evaluate(k * s.dt, d);
        st = loop.finish(d);
      }
      if (loop.samples() == k + 1) {
        const LoopSample& x = loop.sample();
        ASSERT_LT(k, static_cast<int>(series.t.size())) << what;
        EXPECT_EQ(x.t, series.t[k]) << what;
        EXPECT_EQ(x.u, series.u.row(k).transpose()) << what << ", sample " << k;
        EXPECT_EQ(x.u_dot, series.u_dot.row(k).transpose()) << what << ", sample " << k;
        EXPECT_EQ(x.u_ddot, series.u_ddot.row(k).transpose()) << what << ", sample " << k;
        EXPECT_EQ(x.tau, series.tau.row(k).transpose()) << what << ", sample " << k;
        EXPECT_EQ(x.e_seen, series.e_pilot.row(k).transpose()) << what << ", sample " << k;
        EXPECT_EQ(x.desired.u, series.u_d.row(k).transpose()) << what << ", sample " << k;
        for (int j = 0; j < loop.estimate_count(); ++j)
          EXPECT_EQ(x.estimates[j], series.estimates(k, j)) << what;
      }
      if (st != RunStatus::ok) break;
    }
    const Metrics m = loop.metrics();
    EXPECT_EQ(m.status, batch.status) << what;
    EXPECT_EQ(m.samples, batch.samples) << what;
    EXPECT_EQ(m.samples, static_cast<int>(series.t.size())) << what;
    EXPECT_EQ(m.failure_time, batch.failure_time) << what;
    EXPECT_EQ(m.cost, batch.cost) << what;
    EXPECT_EQ(m.max_error, batch.max_error) << what;
    EXPECT_EQ(m.rms_error, batch.rms_error) << what;
    EXPECT_EQ(m.torque_squared, batch.torque_squared) << what;
    EXPECT_EQ(loop.estimate_count(), estimate_count(c.kind)) << what;
  }
}

TEST(ClosedLoop, ItRunsOnASnapshotOfItsInputs) {
  // The plant, the controller and the settings are copied at construction: changing them
  // afterwards (another payload, other gains, another dt) does not reach a run in progress.
  const Trajectory traj = Trajectory::named("path1", Params().home_pose);
  Platform plant, model;
  Gains g = nct_gains(0.9, 1.1);
  Controller ctrl(model, g);
  LoopSettings s;
  s.t_span = 0.3;
  const Metrics expected = simulate(plant, ctrl, traj, s);
  ClosedLoop loop(plant, ctrl, s);
  Params heavier = plant.params();
  heavier.platform_mass *= 3.0;
  plant.set_params(heavier);
  model.set_params(heavier);
  g.kp *= 2.0;
  ctrl = Controller(model, g);
  s.dt = 2e-3;
  s.hold = false;
  const int N = 300;
  for (int k = 0; k < N; ++k)
    ASSERT_EQ(loop.step(ReferenceSegment::of(traj, k * 1e-3, 1e-3, false)), RunStatus::ok);
  Desired d;
  traj.evaluate(N * 1e-3, d);
  ASSERT_EQ(loop.finish(d), RunStatus::ok);
  EXPECT_EQ(loop.metrics().cost, expected.cost);
  EXPECT_EQ(loop.metrics().torque_squared, expected.torque_squared);
}

TEST(ClosedLoop, BadSettingsAndStatesAreRefused) {
  const Platform p;
  const Controller ctrl(p, ctc_gains());
  LoopSettings s;
  s.t_span = -1.0;  // a step does not read it
  EXPECT_NO_THROW(ClosedLoop(p, ctrl, s));
  s.dt = 0.0;
  try {
    ClosedLoop loop(p, ctrl, s);
    FAIL() << "dt = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dt"), std::string::npos) << e.what();
  }
  s.dt = 1e-3;
  s.use_pilot = true;
  s.pilot = Pilot{0.0105, 0.1};
  EXPECT_THROW(ClosedLoop(p, ctrl, s), std::invalid_argument);
  s.use_pilot = false;
  ClosedLoop loop(p, ctrl, s);
  EXPECT_THROW(loop.reset(p.params().home_pose, Vec6::Constant(NAN)), std::invalid_argument);
}

}  // namespace
}  // namespace hexapilot::test
