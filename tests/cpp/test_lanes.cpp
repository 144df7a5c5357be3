// The SIMD lanes (lanes.hpp) against the scalar loop simulate, run by run: metrics to 1e-12
// relative, identical statuses, failure times and sample counts, for every lane width this CPU
// runs, for CTC and NCT, the pilot, hold on and off, saturation, a plant differing from the
// model, and batches whose runs end at different times (so that lanes are refilled).
#include <cmath>
#include <sstream>

#include "common.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/lanes.hpp"

namespace hexapilot::test {
namespace {

// The bounds a lane's metrics are held to: kRel relative (errors and torques relative to the
// largest axis, or kAbs absolute for errors at round-off level, e.g. 1e-13 m when the model is
// exact and the law continuous). A failed run has grown its round-off before failing: its
// metrics are held to kRelFailed (its status, failure time and samples still exactly).
constexpr double kRel = 1e-12, kAbs = 1e-12, kRelFailed = 1e-9;

std::vector<int> widths() {
  std::vector<int> w;
  for (int x : {2, 4, 8})
    if (lane_width_supported(x)) w.push_back(x);
  return w;
}

// |a - b| <= kRel max(|a|_inf, |b|_inf) entry by entry (axes the path does not move carry
// round-off noise only, relative to the axes it moves).
void expect_close(const Vec6& a, const Vec6& b, double rel, double abs, const std::string& what) {
  const double floor = std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
  for (int i = 0; i < 6; ++i)
    if (a[i] != b[i])
      EXPECT_LE(std::fabs(a[i] - b[i]), std::max(abs, rel * floor))
          << what << "[" << i << "]: " << a[i] << " vs " << b[i];
}

// Runs the controllers through the lanes of every width and through simulate, and compares.
// Returns the scalar statuses (so that a test can check it covered what it meant to).
std::vector<RunStatus> compare(const Platform& plant, const std::vector<Controller>& ctrls,
                               const Trajectory& traj, const LoopSettings& s, const std::string& label) {
  std::vector<Metrics> ref;
  for (const Controller& c : ctrls) ref.push_back(simulate(plant, c, traj, s));
  for (int w : widths()) {
    std::vector<Metrics> lanes;
    simulate_lanes(plant, ctrls, traj, s, lanes, 1, w);
    EXPECT_EQ(lanes.size(), ref.size());
    if (lanes.size() != ref.size()) break;
    for (size_t i = 0; i < ref.size(); ++i) {
      std::ostringstream where;
      where << label << ", width " << w << ", run " << i;
      const Metrics &a = lanes[i], &b = ref[i];
      EXPECT_EQ(a.status, b.status) << where.str();
      EXPECT_EQ(a.failure_time, b.failure_time) << where.str();
      EXPECT_EQ(a.samples, b.samples) << where.str();
      if (std::isfinite(b.cost))
        EXPECT_LE(std::fabs(a.cost - b.cost), kRel * std::fabs(b.cost))
            << where.str() << ": " << a.cost << " vs " << b.cost;
      else
        EXPECT_TRUE(std::isinf(a.cost)) << where.str();
      const double rel = b.status == RunStatus::ok ? kRel : kRelFailed;
      expect_close(a.max_error, b.max_error, rel, kAbs, where.str() + " max_error");
      expect_close(a.rms_error, b.rms_error, rel, kAbs, where.str() + " rms_error");
      expect_close(a.torque_squared, b.torque_squared, rel, 0.0, where.str() + " torque_squared");
    }
  }
  std::vector<RunStatus> st;
  for (const Metrics& m : ref) st.push_back(m.status);
  return st;
}

// n controllers around (kv, kp), each axis scaled differently per run.
std::vector<Controller> family(const Platform& model, ControllerKind kind, int n, double kp0 = 900.0) {
  std::vector<Controller> out;
  for (int i = 0; i < n; ++i) {
    Gains g;
    g.kind = kind;
    for (int a = 0; a < 6; ++a) {
      g.kp[a] = kp0 * (0.5 + 0.1 * ((i * 7 + a * 3) % 11));
      g.kv[a] = 2.0 * std::sqrt(g.kp[a]) * (0.7 + 0.05 * ((i + a) % 7));
    }
    if (kind == ControllerKind::nct) {
      g.alpha1 = 0.55 + 0.04 * (i % 11), g.alpha2 = 1.0 + 0.045 * (i % 11);
      g.delta1 = 0.002 + 0.001 * (i % 5), g.delta2 = 0.02 + 0.01 * (i % 3);
    }
    out.emplace_back(model, g);
  }
  return out;
}

TEST(Lanes, TheBestWidthIsSupportedAndNamed) {
  const int w = best_lane_width();
  EXPECT_TRUE(lane_width_supported(w));
  EXPECT_TRUE(lane_width_supported(2));  // SSE2: every x86-64
  EXPECT_FALSE(lane_width_supported(3));
  EXPECT_STRNE(lane_isa(w), "none");
  const Platform p;
  std::vector<Metrics> out;
  const std::vector<Controller> c = family(p, ControllerKind::ctc, 1);
  LoopSettings s;
  s.t_span = 0.01;
  EXPECT_THROW(simulate_lanes(p, c, Trajectory::named("path1", p.params().home_pose), s, out, 1, 3),
               std::invalid_argument);
}

TEST(Lanes, CtcAndNctWithHoldEqualTheScalarLoop) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.6;
  for (ControllerKind kind : {ControllerKind::ctc, ControllerKind::nct}) {
    const auto st = compare(p, family(p, kind, 11), traj, s, kind == ControllerKind::ctc ? "ctc" : "nct");
    for (RunStatus x : st) EXPECT_EQ(x, RunStatus::ok);
  }
}

TEST(Lanes, ContinuousLawAndPilotEqualTheScalarLoop) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path2", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.4;
  for (bool hold : {true, false})
    for (double delay : {0.0, 0.02}) {
      s.hold = hold;
      s.use_pilot = true;
      s.pilot.delay = delay;
      s.pilot.lag = 0.01;
      std::ostringstream label;
      label << "nct, pilot " << delay << " s, hold " << hold;
      compare(p, family(p, ControllerKind::nct, 9, 400.0), traj, s, label.str());
    }
  s.use_pilot = false;
  s.hold = false;
  compare(p, family(p, ControllerKind::ctc, 5), Trajectory::named("path3", p.params().home_pose), s,
          "ctc, no hold");
}

TEST(Lanes, SaturationAndAPlantDifferentFromTheModel) {
  const Platform model;
  Params q = model.params();
  q.platform_mass *= 1.3;
  q.rod_mass *= 0.8;
  q.platform_com = Vec3(0.004, -0.002, 0.01);  // the platform block's COM terms
  const Platform plant(q);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  LoopSettings s;
  s.t_span = 0.5;
  s.saturate = true;
  s.torque_limit = Vec6::Constant(0.9);  // holding at home takes about 0.6 N m
  const auto st = compare(plant, family(model, ControllerKind::nct, 7), traj, s, "saturated, other plant");
  s.hold = false;
  compare(plant, family(model, ControllerKind::ctc, 5), traj, s, "saturated, other plant, no hold");
  (void)st;
}

TEST(Lanes, RunsEndingAtDifferentTimesRefillTheLanes) {
  // Path 1 at twice its amplitude leaves the workspace; a tight error bound stops the slack
  // controllers earlier, each at its own time; kp = 1e308 overflows the torque at t = 0.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose, 0.2);
  LoopSettings s;
  s.t_span = 0.8;
  s.error_bound = 0.01;
  std::vector<Controller> ctrls;
  for (int i = 0; i < 23; ++i) {
    Gains g;
    const double kp = 20.0 * std::pow(1.35, i);
    g.kp = Vec6::Constant(kp);
    g.kv = Vec6::Constant(1.6 * std::sqrt(kp));
    if (i % 9 == 4) g.kp = Vec6::Constant(1e308);
    ctrls.emplace_back(p, g);
  }
  const auto st = compare(p, ctrls, traj, s, "mixed failures");
  int workspace = 0, bound = 0, diverged = 0;
  for (RunStatus x : st)
    workspace += x == RunStatus::workspace, bound += x == RunStatus::error_bound,
        diverged += x == RunStatus::diverged;
  EXPECT_GT(workspace, 0);
  EXPECT_GT(bound, 1);
  EXPECT_GT(diverged, 1);
}

TEST(Lanes, SingularRunsEndAsTheScalarOnes) {
  Params q;
  const Platform p;
  ReducedDynamics d;
  reduced_dynamics(p, ik(p, q.home_pose), Vec6::Zero(), d);
  q.condition_limit = d.leg_condition * 1.0001;
  const Platform tight(q);
  LoopSettings s;
  s.t_span = 0.6;
  const auto st = compare(tight, family(tight, ControllerKind::ctc, 6),
                          Trajectory::named("path3", q.home_pose), s, "singular");
  for (RunStatus x : st) EXPECT_EQ(x, RunStatus::singular);
}

TEST(Lanes, AnIllConditionedBbarEndsTheRunsAsTheScalarOnes) {
  // Lowering the platform by 0.15 m makes Bbar worse conditioned (1/rcond from 6.7 at home to
  // about 10.5) while the legs' A_vn get better (9.2 to about 5): with condition_limit = 10.3
  // the controller's rcond check ends the runs, not the legs' (checked on the scalar runs).
  Params q;
  q.condition_limit = 10.3;
  const Platform p(q);
  std::vector<double> coefficients(24, 0.0);  // one cubic segment: u_d(t) = home + t [0, 0, -0.15, 0, 0, 0]
  for (int i = 0; i < 6; ++i) coefficients[18 + i] = q.home_pose[i];
  coefficients[12 + 2] = -0.15;
  const Trajectory down = Trajectory::piecewise_cubic({0.0, 1.0}, coefficients);
  LoopSettings s;
  s.t_span = 1.0;
  const std::vector<Controller> ctrls = family(p, ControllerKind::nct, 9);
  const auto st = compare(p, ctrls, down, s, "ill-conditioned Bbar");
  for (size_t i = 0; i < ctrls.size(); ++i) {
    EXPECT_EQ(st[i], RunStatus::singular) << i;
    const Metrics m = simulate(p, ctrls[i], down, s);
    EXPECT_GT(m.failure_time, 0.5) << i;
    Desired d;
    down.evaluate(m.failure_time, d);
    ReducedDynamics dyn;
    EXPECT_TRUE(reduced_dynamics(p, ik(p, d.u), Vec6::Zero(), dyn)) << "the legs are fine there";
  }
}

TEST(Lanes, BatchIsTheSameWhateverTheThreads) {
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.3;
  std::vector<double> genes;
  for (const Controller& c : family(p, ControllerKind::nct, 19)) {
    double row[16];
    genes_from_gains(c.gains(), row);
    genes.insert(genes.end(), row, row + 16);
  }
  const BatchResult one = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 19, s, 1);
  const BatchResult two = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 19, s, 2);
  const BatchResult scalar = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), 19, s, 2, kScalar);
  for (int i = 0; i < 19; ++i) {
    EXPECT_EQ(one.runs[i].cost, two.runs[i].cost) << i;
    EXPECT_EQ(one.runs[i].max_error, two.runs[i].max_error) << i;
    EXPECT_LE(std::fabs(one.runs[i].cost - scalar.runs[i].cost), kRel * scalar.runs[i].cost) << i;
  }
}

TEST(Lanes, TheBatchTakesTheScalarLoopWhereLanesCannotPay) {
  // Fewer rows than lanes: the default kernel is the scalar loop (a mostly empty block of lanes
  // costs more than the runs alone); from a full block on, the lanes. An explicit width is
  // honoured; an augmented controller always runs on the scalar loop.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.2;
  const int W = best_lane_width();
  std::vector<double> genes;
  for (const Controller& c : family(p, ControllerKind::nct, W)) {
    double row[16];
    genes_from_gains(c.gains(), row);
    genes.insert(genes.end(), row, row + 16);
  }
  for (int n : {1, W - 1, W}) {
    const BatchResult best = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), n, s, 1);
    EXPECT_EQ(best.lanes, n < W ? kScalar : W) << n << " rows";
    EXPECT_EQ(batch_kernel(kLanesBest, n, false), n < W ? kScalar : W);
    const BatchResult lanes = simulate_batch(p, p, ControllerKind::nct, traj, genes.data(), n, s, 1, W);
    EXPECT_EQ(lanes.lanes, W);
    for (int i = 0; i < n; ++i)
      EXPECT_LE(std::fabs(best.runs[i].cost - lanes.runs[i].cost), kRel * lanes.runs[i].cost) << i;
  }
  EXPECT_EQ(batch_kernel(kLanesBest, 100, true), kScalar);
  EXPECT_EQ(batch_kernel(2, 1, false), 2);
  EXPECT_THROW(batch_kernel(3, 100, false), std::invalid_argument);
}

}  // namespace
}  // namespace hexapilot::test
