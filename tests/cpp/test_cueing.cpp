// The cueing stages one sample at a time (washout.hpp, vestibular.hpp, cueing.hpp) against
// independent routes: the washout stepped against one run over the series and its refusals; the
// Tustin sections against the bilinear recursion's closed form and the vestibular models against
// their continuous-time step responses; the head motion against finite differences of the head
// point; the metrics against their two-pass formulas over stored series; the workspace ranges
// against inverse kinematics.
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "common.hpp"
#include "hexapilot/cueing.hpp"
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
