// The motion computer's pipeline (motion_pipeline.hpp) against the offline route: its closed loop
// stepped one tick at a time on a washout's reference (ClosedLoop, ReferenceSegment::held) equals
// simulate() on the same reference as a sampled trajectory, sample by sample (poses, rates,
// torques, crank angles), from home and from a start away from it (use_start); the pipeline's
// cue() equals run_washout over the same samples.
#include <cmath>
#include <vector>

#include "common.hpp"
#include "hexapilot/motion_pipeline.hpp"

namespace hexapilot::test {
namespace {

// A brisk manoeuvre on every axis at step h: n samples of (force, rate), row-major.
void manoeuvre(int n, double h, double g, std::vector<double>& f, std::vector<double>& w) {
  f.assign(3 * n, 0.0);
  w.assign(3 * n, 0.0);
  for (int k = 0; k < n; ++k) {
    const double t = k * h;
    for (int i = 0; i < 3; ++i) {
      f[3 * k + i] = (i == 2 ? g : 0.0) + (i + 1) * 1.2 * std::sin((1.5 + i) * t) * (1.0 - std::cos(3.0 * t));
      w[3 * k + i] = 0.15 * (i + 1) * std::sin((2.5 + i) * t);
    }
  }
}

struct Offline {
  WashoutSeries wo;
  Series run;
  Metrics m;
};

Offline offline(const Platform& p, const Controller& ctrl, int n, double h, const std::vector<double>& f,
                const std::vector<double>& w, const LoopSettings& base) {
  Offline o;
  run_washout(WashoutParams(), p.params().home_pose, p.params().gravity, h, f.data(), w.data(), n, o.wo);
  LoopSettings st = base;
  st.t_span = (n - 1) * h;
  o.m = simulate(p, ctrl, washout_trajectory(o.wo, h), st, &o.run);
  return o;
}

TEST(MotionPipeline, TheLoopSteppedByTicksEqualsSimulateOnTheSameReference) {
  const Platform p;
  const Controller ctrl(p, Gains());
  const double h = 1e-3;
  const int n = 2001;
  std::vector<double> f, w;
  manoeuvre(n, h, p.params().gravity, f, w);
  const Offline o = offline(p, ctrl, n, h, f, w, motion_loop_settings(p, h));
  ASSERT_EQ(o.m.status, RunStatus::ok);

  MotionPipeline pipe(p, ctrl, ClassicalWashout(WashoutParams(), p.params().home_pose, p.params().gravity, h),
                      h);
  pipe.reset_plant(p.params().home_pose, Vec6::Zero());
  AchievedState s;
  for (int k = 0; k < n - 1; ++k) {
    const Desired d{o.wo.u.row(k).transpose(), o.wo.u_dot.row(k).transpose(), o.wo.u_ddot.row(k).transpose()};
    ASSERT_EQ(pipe.follow(d, s), PlantStatus::ok) << k;
    for (int i = 0; i < 6; ++i) {
      ASSERT_NEAR(s.u[i], o.run.u(k, i), 1e-13) << k << " " << i;
      ASSERT_NEAR(s.u_dot[i], o.run.u_dot(k, i), 1e-11) << k << " " << i;
      ASSERT_NEAR(s.u_ddot[i], o.run.u_ddot(k, i), 1e-8) << k << " " << i;
      ASSERT_NEAR(s.tau[i], o.run.tau(k, i), 1e-8) << k << " " << i;
      ASSERT_NEAR(s.beta[i], o.run.beta(k, i), 1e-13) << k << " " << i;
    }
  }
  // It moved: the reference left home by centimetres and degrees.
  EXPECT_GT((o.wo.u.col(0).maxCoeff() - o.wo.u.col(0).minCoeff()), 1e-3);
}

TEST(MotionPipeline, ItsCueingEqualsTheWashoutRunOverTheSameSamples) {
  const Platform p;
  const Controller ctrl(p, Gains());
  const double h = 1e-3;
  const int n = 1500;
  std::vector<double> f, w;
  manoeuvre(n, h, p.params().gravity, f, w);
  WashoutSeries wo;
  // The pipeline's washout starts in trim at the neutral sample: so does the offline run here.
  std::vector<double> f0(f), w0(w);
  f0.insert(f0.begin(), {0.0, 0.0, p.params().gravity});
  w0.insert(w0.begin(), {0.0, 0.0, 0.0});
  run_washout(WashoutParams(), p.params().home_pose, p.params().gravity, h, f0.data(), w0.data(), n + 1, wo);
  MotionPipeline pipe(p, ctrl, ClassicalWashout(WashoutParams(), p.params().home_pose, p.params().gravity, h),
                      h);
  pipe.reset_cueing();
  Desired r;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(
        pipe.cue(Vec3(f[3 * k], f[3 * k + 1], f[3 * k + 2]), Vec3(w[3 * k], w[3 * k + 1], w[3 * k + 2]), r),
        CueStatus::ok);
    ASSERT_EQ(r.u, Vec6(wo.u.row(k).transpose())) << k;  // sample k's reference comes with sample k + 1
    ASSERT_EQ(r.u_ddot, Vec6(wo.u_ddot.row(k).transpose())) << k;
  }
  EXPECT_EQ(pipe.cue(Vec3(NAN, 0.0, 9.81), Vec3::Zero(), r), CueStatus::refused);  // not a command
}

TEST(MotionPipeline, APlantStartedAwayFromHomeEqualsSimulateStartedThere) {
  // The computer resets the plant where it is (the park pose, the end of an engage): simulate's
  // use_start is the offline route of the same.
  const Platform p;
  const Controller ctrl(p, Gains());
  const double h = 1e-3;
  const int n = 801;
  std::vector<double> f, w;
  manoeuvre(n, h, p.params().gravity, f, w);
  LoopSettings st = motion_loop_settings(p, h);
  st.use_start = true;
  st.start_u = p.params().home_pose;
  st.start_u[2] -= 0.004;
  st.start_u[4] += 0.01;
  st.start_u_dot = Vec6::Constant(0.002);
  const Offline o = offline(p, ctrl, n, h, f, w, st);
  ASSERT_EQ(o.m.status, RunStatus::ok);
  MotionPipeline pipe(p, ctrl, ClassicalWashout(WashoutParams(), p.params().home_pose, p.params().gravity, h),
                      h);
  pipe.reset_plant(st.start_u, st.start_u_dot);
  AchievedState s;
  for (int k = 0; k < n - 1; ++k) {
    const Desired d{o.wo.u.row(k).transpose(), o.wo.u_dot.row(k).transpose(), o.wo.u_ddot.row(k).transpose()};
    ASSERT_EQ(pipe.follow(d, s), PlantStatus::ok) << k;
    for (int i = 0; i < 6; ++i) ASSERT_NEAR(s.u[i], o.run.u(k, i), 1e-13) << k << " " << i;
  }
}

}  // namespace
}  // namespace hexapilot::test
