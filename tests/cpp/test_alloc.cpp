// No heap allocation inside one reduced-dynamics evaluation, one IK or one closed-loop step:
// every malloc of the process is counted (the link wraps malloc, calloc, realloc and the test
// replaces operator new), and the count must not move across the calls.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

#include "common.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/lanes.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/pipeline.hpp"
#include "hexapilot/preset.hpp"
#include "hexapilot/washout.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<long> g_bytes{0};  // bytes asked for
}  // namespace

extern "C" {
void* __real_malloc(size_t);
void* __real_calloc(size_t, size_t);
void* __real_realloc(void*, size_t);
void* __wrap_malloc(size_t n) {
  ++g_allocations;
  g_bytes += static_cast<long>(n);
  return __real_malloc(n);
}
void* __wrap_calloc(size_t a, size_t b) {
  ++g_allocations;
  g_bytes += static_cast<long>(a * b);
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, size_t n) {
  ++g_allocations;
  g_bytes += static_cast<long>(n);
  return __real_realloc(p, n);
}
}

void* operator new(size_t n) {
  ++g_allocations;
  g_bytes += static_cast<long>(n);
  if (void* p = __real_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace hexapilot::test {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  const long before = g_allocations;
  static void* volatile sink;
  std::vector<double>* v = new std::vector<double>(100);
  sink = v->data();
  delete v;
  void* m = std::malloc(64);
  sink = m;
  std::free(sink);
  Eigen::MatrixXd dynamic(7, 7);  // Eigen's own heap path
  sink = dynamic.data();
  EXPECT_GE(g_allocations - before, 4);  // the check itself can fail
}

TEST(NoAllocation, InverseKinematicsAndReducedDynamics) {
  const Platform p;
  const std::vector<Vec6> poses = random_poses(p, 20);
  Configuration c;
  ReducedDynamics d;
  const Vec6 v = Vec6::Constant(0.1);
  const long before = g_allocations;
  for (const Vec6& u : poses) {
    inverse_kinematics(p, u, c);
    reduced_dynamics(p, c, v, d);
  }
  EXPECT_EQ(g_allocations - before, 0);
}

TEST(NoAllocation, LegMarginsAllocateNothing) {
  // The envelope's check of a command, once per real-time tick.
  const Platform p;
  const std::vector<Vec6> poses = random_poses(p, 20);
  LegMargins m;
  const Vec6 v = Vec6::Constant(0.1), tau = Vec6::Constant(-0.7);
  bool inside = true;
  const long before = g_allocations;
  for (const Vec6& u : poses) inside = leg_margins(p, u, v, tau, m) && inside;
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_TRUE(inside);
}

TEST(NoAllocation, ClosedLoopAllocatesOnlyBeforeTheSteps) {
  // The run allocates once (pilot delay line) whatever its length: steps allocate nothing.
  const Platform p;
  const Controller ctrl(p, Gains());
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  auto count = [&](double t_span, bool hold) {
    LoopSettings s;
    s.t_span = t_span;
    s.hold = hold;
    s.use_pilot = true;
    s.pilot = Pilot{0.01, 0.05};
    const long before = g_allocations;
    simulate(p, ctrl, traj, s);
    return g_allocations - before;
  };
  for (bool hold : {true, false}) EXPECT_EQ(count(0.1, hold), count(1.0, hold));
}

TEST(NoAllocation, LaneStepsAllocateNothing) {
  // The lanes allocate before the steps (the desired-motion table, the worker, each lane's pilot
  // delay line on its first run): the count must not depend on the number of steps, with
  // lanes refilled (more runs than lanes) and for every width this CPU runs.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  std::vector<Controller> ctrls;
  for (int i = 0; i < 19; ++i) {
    Gains g;
    g.kp *= 1.0 + 0.05 * i;
    ctrls.emplace_back(p, g);
  }
  std::vector<Metrics> runs;
  for (int w : {2, 4, 8}) {
    if (!lane_width_supported(w)) continue;
    auto count = [&](double t_span, bool hold) {
      LoopSettings s;
      s.t_span = t_span;
      s.hold = hold;
      s.use_pilot = true;
      s.pilot = Pilot{0.01, 0.05};
      runs.reserve(ctrls.size());
      const long before = g_allocations;
      simulate_lanes(p, ctrls, traj, s, runs, 1, w);
      return g_allocations - before;
    };
    for (bool hold : {true, false}) EXPECT_EQ(count(0.1, hold), count(0.5, hold)) << "width " << w;
  }
}

TEST(NoAllocation, WashoutAndItsSampledReferenceAllocateOnlyBeforeTheSteps) {
  // The washout sizes its output once; the loop on its reference allocates nothing per step.
  const Platform p;
  const int n = 2001;
  std::vector<double> f(3 * n), w(3 * n);
  for (int k = 0; k < n; ++k)
    f[3 * k] = std::sin(1e-3 * k), f[3 * k + 2] = 9.81, w[3 * k + 1] = 0.1 * std::sin(2e-3 * k);
  WashoutSeries s;
  const WashoutParams wp;
  auto washout = [&](int samples) {
    const long before = g_allocations;
    run_washout(wp, p.params().home_pose, 9.81, 1e-3, f.data(), w.data(), samples, s);
    return g_allocations - before;
  };
  EXPECT_EQ(washout(101), washout(n));
  const Trajectory traj = washout_trajectory(s, 1e-3);
  const Controller ctrl(p, Gains());
  auto loop = [&](double t_span) {
    LoopSettings st;
    st.t_span = t_span;
    st.hold = false;
    const long before = g_allocations;
    simulate(p, ctrl, traj, st);
    return g_allocations - before;
  };
  EXPECT_EQ(loop(0.1), loop(2.0));
}

TEST(NoAllocation, AugmentedControllersAllocateOnlyBeforeTheSteps) {
  // Integral, adaptive and neuro-fuzzy laws on a plant that differs from the model (so the
  // controller evaluates its own model), with the series recorded.
  Params heavy;
  heavy.platform_mass = 3.0;  // a run that stays in the workspace with every law
  heavy.platform_com = Vec3(0.005, 0.0, 0.01);
  const Platform model, plant(heavy);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  for (Augmentation kind : {Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy}) {
    Adaptation ad;
    ad.kind = kind;
    const Controller ctrl(model, Gains(), ad);
    auto count = [&](double t_span, bool hold, bool series) {
      LoopSettings s;
      s.t_span = t_span;
      s.hold = hold;
      Series out;
      const long before = g_allocations;
      const Metrics m = simulate(plant, ctrl, traj, s, series ? &out : nullptr);
      EXPECT_EQ(m.status, RunStatus::ok);
      return g_allocations - before;
    };
    for (bool hold : {true, false}) {
      EXPECT_EQ(count(0.1, hold, false), count(1.0, hold, false)) << static_cast<int>(kind);
      EXPECT_EQ(count(0.1, hold, true), count(1.0, hold, true)) << static_cast<int>(kind);
    }
  }
}

TEST(NoAllocation, ClosedLoopStepsAllocateNothing) {
  // The step object allocates when it is made; its steps, resets and reads allocate nothing,
  // with a delayed pilot, an augmented law and a plant that differs from the model.
  Params heavy;
  heavy.platform_mass = 3.0;
  const Platform model, plant(heavy);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  for (bool hold : {true, false}) {
    Adaptation ad;
    ad.kind = Augmentation::neuro_fuzzy;
    LoopSettings s;
    s.hold = hold;
    s.use_pilot = true;
    s.pilot = Pilot{0.004, 0.01};
    ClosedLoop loop(plant, Controller(model, Gains(), ad), s);
    double sink = 0.0;
    const long before = g_allocations;
    for (int pass = 0; pass < 2; ++pass) {
      loop.reset();
      for (int k = 0; k < 400; ++k) {
        EXPECT_EQ(loop.step(ReferenceSegment::of(traj, k * s.dt, s.dt, !hold)), RunStatus::ok);
        sink += loop.pose()[2] + loop.sample().tau[0] + loop.sample().crank_angles()[1] + loop.metrics().cost;
      }
    }
    EXPECT_EQ(g_allocations - before, 0) << "hold " << hold;
    EXPECT_TRUE(std::isfinite(sink));
  }
}

TEST(NoAllocation, TheLanesKeepNoPerSampleTable) {
  // The memory of a batch in lanes does not grow with its length: the reference is evaluated
  // step by step, nothing is stored per sample (a table of it took 432 bytes a step without
  // hold, 4 GiB for one row over 2e4 s).
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  std::vector<Controller> ctrls;
  std::vector<double> genes;
  for (int i = 0; i < 9; ++i) {
    Gains g;
    g.kp *= 1.0 + 0.05 * i;
    ctrls.emplace_back(p, g);
    double row[12];
    genes_from_gains(g, row);
    genes.insert(genes.end(), row, row + 12);
  }
  std::vector<Metrics> runs;
  runs.reserve(ctrls.size());
  for (int w : {2, 4, 8}) {
    if (!lane_width_supported(w)) continue;
    auto bytes = [&](double t_span, bool batch) {
      LoopSettings s;
      s.t_span = t_span;
      s.hold = false;
      const long before = g_bytes;
      if (batch)
        simulate_batch(p, p, ControllerKind::ctc, traj, genes.data(), 9, s, 1, w);
      else
        simulate_lanes(p, ctrls, traj, s, runs, 1, w);
      return g_bytes - before;
    };
    EXPECT_EQ(bytes(0.05, false), bytes(1.0, false)) << "width " << w;
    EXPECT_EQ(bytes(0.05, true), bytes(1.0, true)) << "width " << w;
  }
}

TEST(NoAllocation, CueingPipelineStepsAllocateNothing) {
  // Reset, push, pop and finish of the pipeline (simulated and measured platform), and its stages
  // on their own, after construction: the count must not move.
  const Platform p;
  const Controller ctc(p, Gains());
  auto sample = [](int k) {
    AircraftSample s;
    const double t = k * 1e-3;
    s.force = Vec3(0.5 * std::sin(t), 0.3 * std::cos(2 * t), 9.81 + std::sin(3 * t));
    s.rate = Vec3(0.05 * std::sin(t), 0.04 * std::cos(t), 0.03 * std::sin(2 * t));
    return s;
  };
  for (bool hold : {true, false}) {
    PipelineSettings s;
    s.loop.hold = hold;
    CueingPipeline pipe(p, ctc, WashoutParams(), s);
    PipelineSettings ms = s;
    ms.source = PlantSource::measured;
    CueingPipeline meas(p, ctc, WashoutParams(), ms);
    CueingSample o;
    const long before = g_allocations;
    for (int run = 0; run < 2; ++run) {
      pipe.reset(sample(0));
      meas.reset(sample(0));
      for (int k = 1; k < 300; ++k) {
        pipe.push(sample(k));
        while (pipe.pop(o)) {
          meas.push(sample(k), PlantState{o.u, o.u_dot, o.u_ddot});
          meas.pop(o);
        }
      }
      pipe.finish();
      while (pipe.pop(o)) {}
      const CueingMetrics m = pipe.metrics();
      EXPECT_TRUE(std::isfinite(m.cost));
    }
    EXPECT_EQ(g_allocations - before, 0) << "hold " << hold;
  }
}

}  // namespace
}  // namespace hexapilot::test
