// The cueing stages one sample at a time (washout.hpp, vestibular.hpp, cueing.hpp) against
// independent routes: the washout stepped against one run over the series and its refusals; the
// Tustin sections against the bilinear recursion's closed form and the vestibular models against
// their continuous-time step responses; the head motion against finite differences of the head
// point; the metrics against their two-pass formulas over stored series; the workspace ranges
// against inverse kinematics. The pipeline stepped a sample at a time against the route over
// whole series (run_washout, simulate on its sampled trajectory, the stages over the stored
// series), its refusals and failures, the measured source, and the batch in lanes against the
// scalar loop and one pipeline.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/cueing.hpp"
#include "hexapilot/lanes.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/pipeline.hpp"
#include "hexapilot/preset.hpp"
#include "hexapilot/vestibular.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot::test {
namespace {

constexpr double g = 9.81;

// A smooth manoeuvre on every axis, n samples at step h.
std::vector<AircraftSample> manoeuvre(int n, double h) {
  std::vector<AircraftSample> s(n);
  for (int k = 0; k < n; ++k) {
    const double t = k * h;
    for (int i = 0; i < 3; ++i) {
      s[k].force[i] =
          (i == 2 ? g : 0.0) + (i + 1) * 1.5 * std::sin((1.0 + i) * t) * (1.0 - std::cos(2.0 * t));
      s[k].rate[i] = 0.1 * (i + 1) * std::sin((2.0 + i) * t);
    }
  }
  return s;
}

WashoutSeries series_of(const WashoutParams& w, const std::vector<AircraftSample>& s, double h) {
  std::vector<double> f, r;
  for (const AircraftSample& x : s)
    for (int i = 0; i < 3; ++i) f.push_back(x.force[i]), r.push_back(x.rate[i]);
  WashoutSeries out;
  run_washout(w, Params().home_pose, g, h, f.data(), r.data(), static_cast<int>(s.size()), out);
  return out;
}

TEST(WashoutStage, SteppingEqualsOneRunOverTheSeries) {
  const double h = 1e-3;
  const std::vector<AircraftSample> s = manoeuvre(3001, h);
  const WashoutSeries batch = series_of(WashoutParams(), s, h);
  ClassicalWashout w(WashoutParams(), Params().home_pose, g, h);
  ASSERT_EQ(w.reset(s[0]), StageStatus::ok);
  Desired r;
  for (int k = 0; k < static_cast<int>(s.size()); ++k) {
    EXPECT_EQ(w.next_pose(), Vec6(batch.u.row(k).transpose())) << k;  // known before the step
    ASSERT_EQ(k + 1 < static_cast<int>(s.size()) ? w.step(s[k + 1], r) : w.finish(r), StageStatus::ok);
    EXPECT_EQ(w.emitted(), k + 1);
    ASSERT_EQ(r.u, Vec6(batch.u.row(k).transpose())) << k;
    ASSERT_EQ(r.u_dot, Vec6(batch.u_dot.row(k).transpose())) << k;
    ASSERT_EQ(r.u_ddot, Vec6(batch.u_ddot.row(k).transpose())) << k;
    ASSERT_EQ(w.trace()->tilt[0], batch.tilt(k, 0));
    ASSERT_EQ(w.trace()->tilt_rate[1], batch.tilt_rate(k, 1));
  }
  EXPECT_EQ(w.step(s[0], r), StageStatus::finished);
  EXPECT_EQ(w.finish(r), StageStatus::finished);
}

TEST(WashoutStage, RefusesANonFiniteSampleAndKeepsItsState) {
  const double h = 1e-3;
  const std::vector<AircraftSample> s = manoeuvre(400, h);
  ClassicalWashout a(WashoutParams(), Params().home_pose, g, h), b = a;
  Desired ra, rb;
  EXPECT_EQ(a.step(s[1], ra), StageStatus::not_reset);
  AircraftSample bad = s[0];
  bad.force[1] = NAN;
  EXPECT_EQ(a.reset(bad), StageStatus::non_finite_input);
  a.reset(s[0]), b.reset(s[0]);
  for (int k = 1; k < 400; ++k) {
    if (k == 200) {  // a NaN rate and an infinite force in between, refused
      AircraftSample nan_rate = s[k], inf_force = s[k];
      nan_rate.rate[2] = NAN, inf_force.force[0] = INFINITY;
      EXPECT_EQ(a.step(nan_rate, ra), StageStatus::non_finite_input);
      EXPECT_EQ(a.step(inf_force, ra), StageStatus::non_finite_input);
      EXPECT_EQ(a.emitted(), k - 1);
    }
    ASSERT_EQ(a.step(s[k], ra), StageStatus::ok);
    b.step(s[k], rb);
    ASSERT_EQ(ra.u, rb.u) << k;
    ASSERT_EQ(ra.u_ddot, rb.u_ddot) << k;
  }
}

TEST(WashoutStage, ConstructionValidatesLikeTheRun) {
  WashoutParams w;
  w.hp_break[1] = -1.0;
  try {
    ClassicalWashout(w, Params().home_pose, g, 1e-3);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("washout.hp_break_y"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ClassicalWashout(WashoutParams(), Params().home_pose, g, 0.2),
               std::invalid_argument);  // > servo
  EXPECT_THROW(ClassicalWashout(WashoutParams(), Params().home_pose, -1.0, 1e-3), std::invalid_argument);
}

TEST(Vestibular, TustinSectionIsTheBilinearRecursion) {
  // A low-pass 1 / (tau s + 1) under a unit step from rest: y_k = 1 + p^k (b0 - 1), with the
  // bilinear pole p = (2 tau / h - 1) / (2 tau / h + 1) and b0 = 1 / (2 tau / h + 1).
  const double tau = 0.66, h = 1e-3, c = 2.0 * tau / h;
  vestibular::TustinSection s(0.0, 1.0, tau, 1.0, h);
  EXPECT_EQ(s.reset(0.0), 0.0);
  const double p = (c - 1.0) / (c + 1.0), b0 = 1.0 / (c + 1.0);
  for (int k = 0; k < 5000; ++k) ASSERT_NEAR(s.step(1.0), 1.0 + std::pow(p, k) * (b0 - 1.0), 1e-13) << k;
  // Steady state: reset at x holds the output at the static gain, here 1, to the conditioning of
  // w = x (n1 - d1 n0) / (1 + d1): 1 + d1 = 2 h / (2 tau + h), so about eps 2 tau / h = 1.2e-12.
  vestibular::TustinSection lead(13.2, 1.0, 5.33, 1.0, h);  // (1 + 13.2 s) / (1 + 5.33 s)
  EXPECT_NEAR(lead.reset(2.5), 2.5, 1e-11 * 2.5);
  for (int k = 0; k < 100; ++k) ASSERT_NEAR(lead.step(2.5), 2.5, 1e-11 * 2.5);
}

TEST(Vestibular, PerceptionFollowsTheContinuousStepResponses) {
  const double h = 1e-3;
  vestibular::Perception per(h);
  EXPECT_THROW(vestibular::Perception(0.0), std::invalid_argument);
  // Trim: (0, 0, g) and no rotation; the otolith holds K g (to the steady state's conditioning,
  // see above), the canals 0.
  per.reset(Vec3(0.0, 0.0, g), Vec3::Zero());
  Vec3 pf, pw;
  for (int k = 0; k < 10; ++k) {
    per.step(Vec3(0.0, 0.0, g), Vec3::Zero(), pf, pw);
    ASSERT_NEAR(pf.z(), vestibular::kOtolith.K * g, 1e-11 * g);
    ASSERT_NEAR(pw.norm(), 0.0, 1e-15);
  }
  // A unit step in f_x and in the roll rate at sample 0 (from zero): the trapezoid rule sees a
  // ramp over [-h, 0], so sample k answers the continuous step response at t_k + h / 2, to the
  // rule's h^2 y'' / 8 (y'' <= K / tau_S^2 ~ 1 for the otolith, 1 / T_S^2 = 100 for the canal at
  // the start: 1e-6 and 2e-5).
  const vestibular::OtolithConstants& o = vestibular::kOtolith;
  const vestibular::CanalConstants& cc = vestibular::kCanal;
  per.reset(Vec3::Zero(), Vec3::Zero());
  for (int k = 0; k < 20000; ++k) {
    per.step(Vec3(1.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0), pf, pw);
    const double t = k * h + 0.5 * h;
    const double oto = o.K * (1.0 - (o.tau_L - o.tau_a) / (o.tau_L - o.tau_S) * std::exp(-t / o.tau_L) -
                              (o.tau_S - o.tau_a) / (o.tau_S - o.tau_L) * std::exp(-t / o.tau_S));
    // H_scc T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s)) times 1/s: sum of residues at the poles.
    const double tl = cc.T_L[0], ts = cc.T_S, ta = cc.T_a;
    auto residue = [&](double tp, double t1, double t2) {  // pole -1/tp; the other poles -1/t1, -1/t2
      const double s = -1.0 / tp;
      return tl * ta * s / (tp * (1.0 + t1 * s) * (1.0 + t2 * s)) * std::exp(s * t);
    };
    const double canal = residue(tl, ts, ta) + residue(ts, tl, ta) + residue(ta, tl, ts);
    ASSERT_NEAR(pf.x(), oto, 1e-6) << k;
    ASSERT_NEAR(pw.x(), canal, 2e-5) << k;
  }
}

// A smooth pose trajectory and its analytic derivatives.
struct PosePath {
  Vec6 home;
  Vec6 at(double t) const {
    Vec6 u = home;
    u[0] += 0.03 * std::sin(1.3 * t), u[1] += 0.02 * std::cos(0.7 * t), u[2] += 0.01 * std::sin(2.1 * t);
    u[3] += 0.2 * std::sin(0.9 * t), u[4] += -0.15 * std::cos(1.1 * t), u[5] += 0.1 * std::sin(1.7 * t);
    return u;
  }
  Vec6 d1(double t, double e) const { return (at(t + e) - at(t - e)) / (2 * e); }
  Vec6 d2(double t, double e) const { return (at(t + e) - 2 * at(t) + at(t - e)) / (e * e); }
};

TEST(HeadMotion, EqualsFiniteDifferencesOfTheHeadPoint) {
  const Vec3 h(0.05, -0.1, 0.3);
  const HeadMotion head(h, g);
  const PosePath path{Params().home_pose};
  for (double t : {0.0, 0.4, 1.3, 2.9}) {
    // Analytic derivatives of the path (5-point stencils at a coarse step are exact enough).
    const double e = 1e-4;
    const Vec6 u = path.at(t);
    const Vec6 ud =
        (path.at(t - 2 * e) - 8 * path.at(t - e) + 8 * path.at(t + e) - path.at(t + 2 * e)) / (12 * e);
    const Vec6 udd =
        (-path.at(t - 2 * e) + 16 * path.at(t - e) - 30 * u + 16 * path.at(t + e) - path.at(t + 2 * e)) /
        (12 * e * e);
    Vec3 f, w;
    head.evaluate(u, ud, udd, f, w);
    // Independent route: the head point P = X + R_p h differentiated twice, and R^T R_dot.
    auto point = [&](double s) {
      Mat3 R, E;
      const Vec6 q = path.at(s);
      platform_rotation(q, R, E);
      return Vec3(q.head<3>() + R * h);
    };
    auto rot = [&](double s) {
      Mat3 R, E;
      platform_rotation(path.at(s), R, E);
      return R;
    };
    const double d = 1e-3;
    const Vec3 a =
        (-point(t - 2 * d) + 16 * point(t - d) - 30 * point(t) + 16 * point(t + d) - point(t + 2 * d)) /
        (12 * d * d);
    const Mat3 R = rot(t);
    const Vec3 f_ref = R.transpose() * (a + Vec3(0.0, 0.0, g));
    const Mat3 W = R.transpose() * (rot(t + d) - rot(t - d)) / (2 * d);  // [w]x in the body frame
    const Vec3 w_ref(W(2, 1), W(0, 2), W(1, 0));
    EXPECT_LT((f - f_ref).norm(), 1e-6) << t;
    EXPECT_LT((w - w_ref).norm(), 1e-6) << t;
  }
  EXPECT_THROW(HeadMotion(Vec3(0.0, NAN, 0.0), g), std::invalid_argument);
}

AxisRanges some_ranges() {
  AxisRanges r;
  r << -0.2, 0.14, -0.15, 0.15, -0.8, 0.11, -0.3, 0.3, -0.25, 0.25, -0.5, 0.5;
  return r;
}

TEST(CueingScore, EqualsTheTwoPassFormulas) {
  const int n = 4000;
  const double dt = 2e-3;
  const Vec6 home = Params().home_pose;
  const AxisRanges ranges = some_ranges();
  CueingScore score(home, ranges, dt);
  std::mt19937 rng(3);
  std::normal_distribution<double> N(0.0, 1.0);
  std::vector<Vec6> pa(n), ps(n), u(n), tau(n);
  const Vec6 trim(0.1, 0.0, 0.4 * g, 0.0, 0.0, 0.0);  // the otolith's K g on z
  for (int k = 0; k < n; ++k) {
    const double t = k * dt;
    for (int i = 0; i < 6; ++i) {
      const double th = vestibular::kThresholds[i];
      pa[k][i] = trim[i] + 3 * th * std::sin((0.5 + i) * t);
      ps[k][i] = trim[i] + 2 * th * std::sin((0.5 + i) * t - 0.3) + 0.2 * th * N(rng);
      u[k][i] = home[i] + 0.05 * std::sin((0.3 + 0.1 * i) * t);
      tau[k][i] = 20 * std::cos(t + i);
    }
    score.add(pa[k], ps[k], u[k], tau[k]);
  }
  const CueingMetrics m = score.result(true);
  double total = 0.0;
  for (int i = 0; i < 6; ++i) {
    const double th = vestibular::kThresholds[i];
    double se = 0.0, false_n = 0.0, ma = 0.0, ms = 0.0, dmax = -1e9, dmin = 1e9, peak = 0.0;
    for (int k = 0; k < n; ++k) {
      se += (ps[k][i] - pa[k][i]) * (ps[k][i] - pa[k][i]);
      const double ca = pa[k][i] - pa[0][i], cs = ps[k][i] - ps[0][i];
      if (std::fabs(cs) > th && (std::fabs(ca) <= th || (cs > 0) != (ca > 0))) false_n += 1;
      ma += pa[k][i] / n, ms += ps[k][i] / n;
      dmax = std::max(dmax, u[k][i] - home[i]), dmin = std::min(dmin, u[k][i] - home[i]);
      peak = std::max(peak, std::fabs(tau[k][i]));
    }
    double sab = 0.0, saa = 0.0, sbb = 0.0;
    for (int k = 0; k < n; ++k) {
      const double a = ps[k][i] - ms, b = pa[k][i] - ma;
      sab += a * b, saa += a * a, sbb += b * b;
    }
    const double rms = std::sqrt(se / n) / th, fct = false_n * dt;
    EXPECT_NEAR(m.rms_error[i], rms, 1e-12 * rms) << i;
    EXPECT_EQ(m.false_cue_time[i], fct) << i;
    EXPECT_NEAR(m.correlation[i], sab / std::sqrt(saa * sbb), 1e-12) << i;
    EXPECT_EQ(m.workspace_used[i], std::max(dmax / ranges(i, 1), dmin / ranges(i, 0))) << i;
    EXPECT_EQ(m.peak_torque[i], peak) << i;
    total += rms + fct / ((n - 1) * dt);
  }
  EXPECT_NEAR(m.cost, total / 6, 1e-12 * total);
  EXPECT_EQ(m.duration, (n - 1) * dt);
  EXPECT_EQ(score.result(false).cost, INFINITY);
}

TEST(CueingScore, NoPerceptionInARunOfOneSampleAndNoCorrelationWithoutACue) {
  CueingScore score(Params().home_pose, some_ranges(), 1e-3);
  Vec6 pa = Vec6::Constant(1.0), ps = Vec6::Constant(2.0), tau = Vec6::Constant(-3.0);
  score.add(pa, ps, Params().home_pose, tau);
  CueingMetrics m = score.result(false);
  EXPECT_EQ(m.rms_error, Vec6::Zero());
  EXPECT_TRUE(std::isnan(m.correlation[0]));
  EXPECT_EQ(m.peak_torque, Vec6::Constant(3.0));
  // The aircraft's cue never above threshold: no correlation (NaN), whatever the platform does.
  score.reset();
  for (int k = 0; k < 100; ++k) {
    Vec6 a = Vec6::Constant(1.0), s = Vec6::Constant(1.0 + 0.01 * k);
    a[0] += 0.5 * vestibular::kThresholds[0] * std::sin(0.1 * k);
    score.add(a, s, Params().home_pose, tau);
  }
  m = score.result(true);
  EXPECT_TRUE(std::isnan(m.correlation[0]));
  EXPECT_THROW(CueingScore(Params().home_pose, -some_ranges(), 1e-3), std::invalid_argument);
}

TEST(CueingScore, TheCostScopeKeepsTheCostExactlyAndNothingElse) {
  const Vec6 home = Params().home_pose;
  CueingScore all(home, some_ranges(), 1e-3), cost(home, some_ranges(), 1e-3, ScoreScope::cost);
  std::mt19937 rng(11);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < 3000; ++k) {
    Vec6 pa, ps, u, tau;
    for (int i = 0; i < 6; ++i) {
      const double th = vestibular::kThresholds[i];
      pa[i] = 3 * th * std::sin(0.002 * (1 + i) * k), ps[i] = pa[i] + th * N(rng);
      u[i] = home[i] + 0.01 * N(rng), tau[i] = 10 * N(rng);
    }
    all.add(pa, ps, u, tau), cost.add(pa, ps, u, tau);
  }
  const CueingMetrics a = all.result(true), c = cost.result(true);
  EXPECT_EQ(c.cost, a.cost);
  EXPECT_EQ(c.rms_error, a.rms_error);
  EXPECT_EQ(c.false_cue_time, a.false_cue_time);
  EXPECT_EQ(c.duration, a.duration);
  EXPECT_EQ(c.samples, a.samples);
  EXPECT_EQ(c.workspace_used, Vec6::Zero());
  EXPECT_EQ(c.peak_torque, Vec6::Zero());
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(std::isnan(c.correlation[i])) << i;
  EXPECT_GT(a.peak_torque.minCoeff(), 0.0);
  EXPECT_EQ(cost.result(false).cost, INFINITY);
}

TEST(FailedAxis, IsTheLargestShareOfAchievedAndCommanded) {
  const Vec6 home = Params().home_pose;
  const AxisRanges r = some_ranges();
  Vec6 achieved = home, commanded = home;
  achieved[2] += 0.1;    // heave: 0.1 / 0.11 of its range
  commanded[0] -= 0.19;  // surge: 0.19 / 0.2
  commanded[5] += 0.3;   // yaw: 0.6
  const FailedAxis f = failed_axis(achieved, commanded, home, r);
  EXPECT_EQ(f.axis, 0);
  EXPECT_NEAR(f.commanded_share, 0.95, 1e-12);
  EXPECT_NEAR(f.commanded_offset, -0.19, 1e-12);
  EXPECT_EQ(failure_message("workspace", 1.23456, f, "workspace at t = 1.23456 s"),
            "workspace at t = 1.235 s: x (surge) ran out, at +0 from home (0% of its range) with -0.19 (95%) "
            "commanded; workspace at t = 1.23456 s");
}

TEST(WorkspaceRanges, BoundTheReachablePureAxisPoses) {
  for (const char* name : {"prototype", "full_scale"}) {
    const Platform p(preset(name));
    const double tol = 1e-4;
    const AxisRanges r = workspace_ranges(p, tol);
    Configuration c;
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 2; ++j) {
        const double sign = j == 0 ? -1.0 : 1.0;
        Vec6 u = p.params().home_pose;
        u[i] += r(i, j);
        EXPECT_TRUE(inverse_kinematics(p, u, c)) << name << " axis " << i;
        u[i] += sign * 2 * tol;
        // Up to 1 m or 1 rad: an axis reachable that far ends within tol of 1.
        if (std::fabs(r(i, j)) < 1.0 - 2 * tol)
          EXPECT_FALSE(inverse_kinematics(p, u, c)) << name << " axis " << i;
      }
  }
  EXPECT_THROW(workspace_ranges(Platform(), 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace hexapilot::test

// --- The pipeline -------------------------------------------------------------------------------

namespace hexapilot::test {
namespace {

Controller default_ctc(const Platform& p) { return Controller(p, Gains()); }

PipelineSettings pipeline_settings(bool hold) {
  PipelineSettings s;
  s.loop.dt = 1e-3;
  s.loop.hold = hold;
  return s;
}

// The route over whole series: the washout over the series (run_washout), its sampled trajectory
// through simulate from rest at its first pose, then head motion, perception and the score over
// the stored series.
struct SeriesRoute {
  WashoutSeries wo;
  Series loop;
  Metrics run;
  std::vector<Vec3> pf, pw;
  CueingMetrics metrics;
};

SeriesRoute series_route(const Platform& p, const std::vector<AircraftSample>& s, bool hold) {
  SeriesRoute r;
  r.wo = series_of(WashoutParams(), s, 1e-3);
  const Trajectory traj = washout_trajectory(r.wo, 1e-3);
  LoopSettings ls;
  ls.dt = 1e-3, ls.hold = hold, ls.t_span = (s.size() - 1) * 1e-3;
  ls.use_start = true, ls.start_u = r.wo.u.row(0).transpose(), ls.start_u_dot.setZero();
  r.run = simulate(p, default_ctc(p), traj, ls, &r.loop);
  const HeadMotion head(default_head(), p.params().gravity);
  vestibular::Perception pa(1e-3), ps(1e-3);
  CueingScore score(p.params().home_pose, workspace_ranges(p), 1e-3);
  for (int k = 0; k < r.run.samples; ++k) {
    Vec3 f, w, a1, a2, b1, b2;
    head.evaluate(r.loop.u.row(k), r.loop.u_dot.row(k), r.loop.u_ddot.row(k), f, w);
    if (k == 0) pa.reset(s[0].force, s[0].rate), ps.reset(f, w);
    pa.step(s[k].force, s[k].rate, a1, a2);
    ps.step(f, w, b1, b2);
    r.pf.push_back(b1), r.pw.push_back(b2);
    Vec6 x, y;
    x << a1, a2;
    y << b1, b2;
    score.add(x, y, r.loop.u.row(k), r.loop.tau.row(k));
  }
  r.metrics = score.result(r.run.status == RunStatus::ok);
  return r;
}

std::vector<CueingSample> stream(CueingPipeline& p, const std::vector<AircraftSample>& s) {
  std::vector<CueingSample> out;
  EXPECT_EQ(p.reset(s[0]), PipelineStatus::ok);
  CueingSample o;
  for (size_t k = 1; k < s.size() && !p.ended(); ++k) {
    p.push(s[k]);
    while (p.pop(o)) out.push_back(o);
  }
  if (!p.ended()) p.finish();
  while (p.pop(o)) out.push_back(o);
  return out;
}

TEST(Pipeline, StreamingEqualsTheRouteOverWholeSeries) {
  const Platform p(preset("prototype"));
  const std::vector<AircraftSample> s = manoeuvre(2001, 1e-3);
  for (bool hold : {true, false}) {
    const SeriesRoute r = series_route(p, s, hold);
    ASSERT_EQ(r.run.status, RunStatus::ok);
    CueingPipeline pipe(p, default_ctc(p), WashoutParams(), pipeline_settings(hold));
    EXPECT_EQ(pipe.latency(), hold ? 1 : 2);
    const std::vector<CueingSample> out = stream(pipe, s);
    ASSERT_EQ(static_cast<int>(out.size()), r.run.samples);
    // Round-off apart: the trajectory evaluates sample k at t_k through t_k - k dt, which its
    // fused multiply-add leaves at the product's rounding (1e-19 s) instead of 0; without hold the
    // loop's mid-step reference is the quadratic at dt / 2 exactly (ReferenceSegment::held) where
    // the trajectory takes (t_k + dt / 2) - t_k. Tolerances relative to each vector's magnitude
    // (at least 1 in SI units).
    const double tol = hold ? 1e-12 : 1e-11;
    for (size_t k = 0; k < out.size(); ++k) {
      const CueingSample& o = out[k];
      ASSERT_EQ(o.k, static_cast<long>(k));
      ASSERT_EQ(o.reference.u, Vec6(r.wo.u.row(k).transpose())) << k;
      ASSERT_EQ(o.reference.u_ddot, Vec6(r.wo.u_ddot.row(k).transpose())) << k;
      ASSERT_EQ(o.trace.tilt[0], r.wo.tilt(k, 0));
      auto near = [&](const auto& a, const auto& b) {
        return (a - b).cwiseAbs().maxCoeff() <= tol * std::max(1.0, b.cwiseAbs().maxCoeff());
      };
      ASSERT_TRUE(near(o.u, Vec6(r.loop.u.row(k).transpose()))) << k;
      ASSERT_TRUE(near(o.u_dot, Vec6(r.loop.u_dot.row(k).transpose()))) << k;
      ASSERT_TRUE(near(o.u_ddot, Vec6(r.loop.u_ddot.row(k).transpose())))
          << k << " hold " << hold << " " << (o.u_ddot - Vec6(r.loop.u_ddot.row(k).transpose())).transpose()
          << " / " << r.loop.u_ddot.row(k);
      ASSERT_TRUE(near(o.tau, Vec6(r.loop.tau.row(k).transpose()))) << k;
      ASSERT_TRUE(near(o.perceived_platform_force, r.pf[k])) << k;
      ASSERT_TRUE(near(o.perceived_platform_rate, r.pw[k])) << k;
    }
    const CueingMetrics m = pipe.metrics();
    EXPECT_NEAR(m.cost, r.metrics.cost, 1e-12 * r.metrics.cost);
    EXPECT_EQ(m.false_cue_time, r.metrics.false_cue_time);
    // run_cueing over the series is the same stream.
    std::vector<double> f, w;
    for (const AircraftSample& x : s)
      for (int i = 0; i < 3; ++i) f.push_back(x.force[i]), w.push_back(x.rate[i]);
    CueingPipeline again(p, default_ctc(p), WashoutParams(), pipeline_settings(hold));
    CueingSeries series;
    const CueingRun run = run_cueing(again, f.data(), w.data(), static_cast<int>(s.size()), &series);
    EXPECT_EQ(run.metrics.cost, m.cost);
    for (size_t k = 0; k < out.size(); ++k) ASSERT_EQ(Vec6(series.u.row(k).transpose()), out[k].u);
  }
}

TEST(Pipeline, RefusesANonFiniteSampleAndKeepsItsState) {
  const Platform p(preset("prototype"));
  const std::vector<AircraftSample> s = manoeuvre(600, 1e-3);
  CueingPipeline clean(p, default_ctc(p), WashoutParams(), pipeline_settings(true));
  const std::vector<CueingSample> expected = stream(clean, s);
  CueingPipeline pipe(p, default_ctc(p), WashoutParams(), pipeline_settings(true));
  CueingSample o;
  EXPECT_EQ(pipe.push(s[1]), PipelineStatus::not_reset);
  pipe.reset(s[0]);
  std::vector<CueingSample> out;
  for (size_t k = 1; k < s.size(); ++k) {
    if (k == 250) {
      AircraftSample bad = s[k];
      bad.rate[0] = NAN;
      EXPECT_EQ(pipe.push(bad), PipelineStatus::non_finite_input);
      EXPECT_EQ(pipe.pushed(), 250);
      EXPECT_FALSE(pipe.pop(o));
    }
    ASSERT_EQ(pipe.push(s[k]), PipelineStatus::ok);
    while (pipe.pop(o)) out.push_back(o);
  }
  pipe.finish();
  while (pipe.pop(o)) out.push_back(o);
  ASSERT_EQ(out.size(), expected.size());
  for (size_t k = 0; k < out.size(); ++k)
    ASSERT_EQ(out[k].perceived_platform_force, expected[k].perceived_platform_force);
  EXPECT_EQ(pipe.metrics().cost, clean.metrics().cost);
  EXPECT_EQ(pipe.push(s[0]), PipelineStatus::ended);
  EXPECT_EQ(pipe.push(s[0], PlantState()), PipelineStatus::wrong_source);
  PipelineSettings bad = pipeline_settings(true);
  bad.loop.dt = 0.5;  // above the washout's tilt servo time
  EXPECT_THROW(CueingPipeline(p, default_ctc(p), WashoutParams(), bad), std::invalid_argument);
  bad = pipeline_settings(true);
  bad.head[0] = INFINITY;
  EXPECT_THROW(CueingPipeline(p, default_ctc(p), WashoutParams(), bad), std::invalid_argument);
}

TEST(Pipeline, ARunThePlatformCannotFollowEndsWithItsStatusAndAxis) {
  const Platform p(preset("prototype"));
  std::vector<AircraftSample> s(3001);
  for (int k = 0; k < 3001; ++k) s[k].force = Vec3(0.0, 0.0, g + (k > 300 ? 6.0 : 0.0));
  WashoutParams w;
  w.force_scale.setConstant(1.0), w.force_limit.setConstant(5.0);
  w.hp_frequency.setConstant(0.5), w.hp_break.setConstant(0.1);
  CueingPipeline pipe(p, default_ctc(p), w, pipeline_settings(true));
  const std::vector<CueingSample> out = stream(pipe, s);
  ASSERT_NE(pipe.status(), RunStatus::ok);
  EXPECT_TRUE(pipe.ended());
  EXPECT_EQ(pipe.failed().axis, 2);  // heave
  EXPECT_EQ(static_cast<long>(out.size()), pipe.samples());
  EXPECT_LT(out.size(), s.size());
  EXPECT_EQ(pipe.metrics().cost, INFINITY);
  const std::string msg = pipe.message();
  EXPECT_NE(msg.find("z (heave) ran out"), std::string::npos) << msg;
  EXPECT_EQ(pipe.push(s[0]), PipelineStatus::ended);
}

TEST(Pipeline, AMeasuredPlatformIsScoredAsTheSimulatedOne) {
  const Platform p(preset("full_scale"));
  const std::vector<AircraftSample> s = manoeuvre(1500, 1e-3);
  CueingPipeline sim(p, default_ctc(p), WashoutParams(), pipeline_settings(true));
  const std::vector<CueingSample> expected = stream(sim, s);
  PipelineSettings ms = pipeline_settings(true);
  ms.source = PlantSource::measured;
  CueingPipeline meas(p, default_ctc(p), WashoutParams(), ms);
  meas.reset(s[0]);
  EXPECT_EQ(meas.push(s[1]), PipelineStatus::wrong_source);
  CueingSample o;
  for (size_t k = 1; k <= s.size(); ++k) {
    const CueingSample& e = expected[k - 1];
    PlantState st{e.u, e.u_dot, e.u_ddot};
    ASSERT_EQ(k < s.size() ? meas.push(s[k], st) : meas.finish(st), PipelineStatus::ok);
    ASSERT_TRUE(meas.pop(o));
    ASSERT_EQ(o.perceived_platform_force, e.perceived_platform_force) << k;
    ASSERT_LE((o.tau - e.tau).cwiseAbs().maxCoeff(), 1e-9 * e.tau.cwiseAbs().maxCoeff()) << k;
  }
  EXPECT_NEAR(meas.metrics().cost, sim.metrics().cost, 1e-12 * sim.metrics().cost);
}

// The batch of cueing runs in lanes of `width` against the scalar loop and one pipeline per run.
void check_batch_against_pipelines(bool hold, int width) {
  const Platform p(preset("prototype"));
  const std::vector<AircraftSample> a = manoeuvre(1200, 1e-3), b = manoeuvre(700, 1e-3);
  std::vector<double> fa, wa, fb, wb;
  for (const AircraftSample& x : a)
    for (int i = 0; i < 3; ++i) fa.push_back(x.force[i]), wa.push_back(x.rate[i]);
  for (const AircraftSample& x : b)
    for (int i = 0; i < 3; ++i) fb.push_back(x.force[i] * 0.7), wb.push_back(-x.rate[i]);
  const std::vector<CueingMotion> motions = {{fa.data(), wa.data(), 1200}, {fb.data(), wb.data(), 700}};
  // Nine rows: the defaults, eight varied ones, one refused (a negative frequency).
  std::vector<double> rows;
  double v[kWashoutParameters];
  for (int r = 0; r < 10; ++r) {
    WashoutParams w;
    w.hp_frequency *= 1.0 + 0.1 * r, w.force_scale.x() = 0.2 + 0.05 * r, w.rot_frequency *= 0.5 + 0.2 * r;
    if (r == 7) w.hp_break.y() = -1.0;
    washout_to_vector(w, v);
    rows.insert(rows.end(), v, v + kWashoutParameters);
  }
  const Controller ctc = default_ctc(p);
  const PipelineSettings s = pipeline_settings(hold);
  const CueingBatchResult lanes = cueing_batch(p, p, ctc, rows.data(), nullptr, 10, motions, s, 2, width);
  const CueingBatchResult scalar = cueing_batch(p, p, ctc, rows.data(), nullptr, 10, motions, s, 1, kScalar);
  for (int r = 0; r < 10; ++r) {
    EXPECT_EQ(lanes.refused[r], r == 7);
    for (int j = 0; j < 2; ++j) {
      const double c = lanes.cost[r * 2 + j];
      if (r == 7) {
        EXPECT_EQ(c, INFINITY);
        EXPECT_EQ(scalar.cost[r * 2 + j], INFINITY);
        continue;
      }
      EXPECT_NEAR(c, scalar.cost[r * 2 + j], 1e-12 * c) << r << " " << j;
      CueingPipeline one(p, ctc, washout_from_vector(rows.data() + r * kWashoutParameters), s);
      const CueingRun run = run_cueing(one, motions[j].force, motions[j].rate, motions[j].samples);
      EXPECT_EQ(scalar.cost[r * 2 + j], run.metrics.cost) << r << " " << j;
    }
  }
}

TEST(CueingBatch, LanesEqualTheScalarLoopAndOnePipeline) { check_batch_against_pipelines(true, kLanesBest); }

// The loop reading the next reference at the step's end (hold = false), and every lane width this
// CPU runs: the head motion from the step's own rotation, the cost-only score.
TEST(CueingBatch, EveryLaneWidthWithAndWithoutHoldEqualsThePipelines) {
  for (const bool hold : {true, false})
    for (const int width : {2, 4, 8}) {
      if (!lane_width_supported(width)) continue;
      SCOPED_TRACE("hold " + std::to_string(hold) + ", width " + std::to_string(width));
      check_batch_against_pipelines(hold, width);
    }
}

}  // namespace
}  // namespace hexapilot::test
