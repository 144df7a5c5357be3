// The lane driver: queue, refill, each lane's reference and pilot, metrics; the step itself is
// lanes_impl.cpp (loop_kernel.hpp's step on packs), picked at run time from the CPU's features.
// Built with the library's baseline flags (no -mavx*), so it runs on every x86-64.
#include "hexapilot/lanes.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "lanes_internal.hpp"
#include "thread_pool.hpp"

namespace hexapilot {

using namespace detail;

namespace {

bool cpu_has(int w) {
#if defined(HEXAPILOT_LANES_X86)
  __builtin_cpu_init();
  if (w == 8) return __builtin_cpu_supports("avx512f");
  if (w == 4) return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return w == 2;
#else
  return w == 2;
#endif
}

StepFunction step_for(int w) {
#if defined(HEXAPILOT_LANES_X86)
  if (w == 8) return step_w8;
  if (w == 4) return step_w4;
#endif
  return step_w2;
}

// Work sharing: rows are claimed one at a time from one counter. The first fill splits the rows
// evenly between the threads; after that an idle lane claims the next row at the next step (a
// step costs the same with idle lanes, so taking work greedily never slows a thread down).
struct Queue {
  std::atomic<int> next{0};
  int n_rows = 0, threads = 1;
  int claim() {
    const int i = next.fetch_add(1, std::memory_order_relaxed);
    return i < n_rows ? i : -1;
  }
  bool empty() const { return next.load(std::memory_order_relaxed) >= n_rows; }
  int first_share() const { return (n_rows + threads - 1) / threads; }  // the first fill: an even split
};

// One thread's lanes. Aligned to a cache line, and every lane's result is written to `runs`
// once, when its run ends.
class alignas(64) Worker final : public LaneHost {
 public:
  Worker(const Platform& plant, const std::vector<Controller>& ctrls, const Trajectory& traj,
         const LoopSettings& s, const Mechanism& plant_m, const Mechanism& model_m, int width,
         std::vector<Metrics>& runs, Queue& queue)
      : ctrls_(ctrls),
        traj_(traj),
        s_(s),
        plant_m_(plant_m),
        model_m_(model_m),
        W_(width),
        step_(step_for(width)),
        runs_(runs),
        queue_(queue) {
    N_ = step_count(s);
    ls_ = step_settings(s, plant, ctrls.empty() ? plant : ctrls[0].model());
    u0_ = s.use_start ? s.start_u : plant.params().home_pose;
    v0_ = s.use_start ? s.start_u_dot : Vec6::Zero();
    // Size each lane's pilot delay line now (its reset at a run's first sample reuses it).
    if (s.use_pilot)
      for (PilotFilter& p : pilot_) p.reset(s.pilot, s.dt, Vec6::Zero(), Vec6::Zero());
  }

  void run() {
    for (int l = 0; l < kMaxWidth; ++l) row_[l] = -1, b_.active[l] = false, park(l);
    refill(queue_.first_share());
    while (true) {
      bool any = false;
      for (int l = 0; l < W_; ++l) any |= row_[l] >= 0;
      if (!any) break;
      prepare();
      step_(plant_m_, model_m_, ls_, b_, *this);
      bool idle = false;
      for (int l = 0; l < W_; ++l) {
        if (row_[l] < 0) {
          idle = true;
          continue;
        }
        if (b_.sampled[l]) samples_[l] = k_[l] + 1;
        if (b_.status[l] == kOk && k_[l] < N_) {
          ++k_[l];
        } else {
          finish(l);
          idle = true;
        }
      }
      if (idle && !queue_.empty()) refill(W_);
    }
  }

  void pilot_sample(int lane, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                    double (&y_dot)[6]) override {
    Vec6 es, eds;
    for (int i = 0; i < 6; ++i) es[i] = e[i], eds[i] = e_dot[i];
    if (k_[lane] == 0)
      pilot_[lane].reset(s_.pilot, s_.dt, es, eds);
    else
      pilot_[lane].advance(es, eds);
    for (int i = 0; i < 6; ++i) y[i] = pilot_[lane].seen()[i], y_dot[i] = pilot_[lane].seen_dot()[i];
  }

  void pilot_stage(int lane, double c, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                   double (&y_dot)[6]) override {
    Vec6 es, eds, ys, yds;
    for (int i = 0; i < 6; ++i) es[i] = e[i], eds[i] = e_dot[i];
    pilot_[lane].at_stage(c, es, eds, ys, yds);
    for (int i = 0; i < 6; ++i) y[i] = ys[i], y_dot[i] = yds[i];
  }

 private:
  // An idle lane holds the start state (finite, reachable) so that its arithmetic stays ordinary.
  void park(int l) {
    for (int i = 0; i < 6; ++i) {
      b_.u[i][l] = u0_[i], b_.v[i][l] = v0_[i];
      for (int w = 0; w < 3; ++w)
        for (int j = 0; j < 3; ++j) b_.des[w][j][i][l] = 0.0;
      b_.des[0][0][i][l] = b_.des[1][0][i][l] = b_.des[2][0][i][l] = u0_[i];
    }
    b_.last[l] = true;
  }

  void start(int l, int row) {
    row_[l] = row, k_[l] = 0, samples_[l] = 0;
    b_.active[l] = true;
    b_.cost[l] = 0.0;
    const GainsData g = gains_data(ctrls_[row].gains());
    b_.alpha1[l] = g.alpha1, b_.alpha2[l] = g.alpha2, b_.delta1[l] = g.delta1, b_.delta2[l] = g.delta2;
    for (int i = 0; i < 6; ++i) {
      b_.kv[i][l] = g.kv[i], b_.kp[i][l] = g.kp[i];
      b_.u[i][l] = u0_[i], b_.v[i][l] = v0_[i];
      b_.torque_squared[i][l] = b_.max_error[i][l] = b_.e2_sum[i][l] = 0.0;
    }
  }

  void refill(int budget) {
    budget = std::max(1, budget);
    for (int l = 0; l < W_ && budget > 0; ++l) {
      if (row_[l] >= 0) continue;
      const int row = queue_.claim();
      if (row < 0) break;
      start(l, row);
      --budget;
    }
  }

  // Each lane's reference over its step, evaluated where simulate evaluates it (nothing is
  // stored per sample: the memory of a batch does not grow with its length). Lanes at the same
  // sample (all of them, until a run ends early) share one evaluation.
  void prepare() {
    int evaluated = -1;  // the sample whose segment r holds
    ReferenceSegment r;
    for (int l = 0; l < W_; ++l) {
      if (row_[l] < 0) continue;
      const int k = k_[l];
      b_.last[l] = k == N_;
      if (k != evaluated) {
        r = ReferenceSegment::of(traj_, k * s_.dt, s_.dt, !s_.hold && k < N_);
        evaluated = k;
      }
      const Desired* d[3] = {&r.start, &r.middle, &r.end};
      for (int w = 0; w < 3; ++w)
        for (int i = 0; i < 6; ++i) {
          b_.des[w][0][i][l] = d[w]->u[i];
          b_.des[w][1][i][l] = d[w]->u_dot[i];
          b_.des[w][2][i][l] = d[w]->u_ddot[i];
        }
    }
  }

  void finish(int l) {
    Metrics m;
    const int st = b_.status[l];
    m.status = static_cast<RunStatus>(st);
    m.samples = samples_[l];
    const double n = std::max(m.samples, 1);
    m.cost = b_.cost[l];
    for (int i = 0; i < 6; ++i) {
      m.max_error[i] = b_.max_error[i][l];
      m.rms_error[i] = std::sqrt(b_.e2_sum[i][l] / n);
      m.torque_squared[i] = b_.torque_squared[i][l];
    }
    if (st != kOk) {
      const double t = k_[l] * s_.dt, c[4] = {0.0, 0.5, 0.5, 1.0};
      const int stage = b_.fail_stage[l];
      m.cost = INFINITY;
      m.failure_time = stage == 0 ? t : t + c[stage] * s_.dt;  // as simulate's fail_t
    }
    runs_[row_[l]] = m;
    row_[l] = -1;
    b_.active[l] = false;
    park(l);
  }

  const std::vector<Controller>& ctrls_;
  const Trajectory& traj_;
  const LoopSettings& s_;
  const Mechanism &plant_m_, &model_m_;
  const int W_;
  const StepFunction step_;
  std::vector<Metrics>& runs_;
  Queue& queue_;
  int N_ = 0;
  StepSettings ls_{};
  Vec6 u0_, v0_;
  LaneBlock b_{};
  int row_[kMaxWidth], k_[kMaxWidth], samples_[kMaxWidth];
  PilotFilter pilot_[kMaxWidth];
};

}  // namespace

StepFunction detail::lane_step(int w) { return step_for(w); }

int best_lane_width() {
  static const int w = cpu_has(8) ? 8 : cpu_has(4) ? 4 : 2;
  return w;
}

bool lane_width_supported(int w) { return (w == 2 || w == 4 || w == 8) && cpu_has(w); }

const char* lane_isa(int w) {
  if (w == 8) return "avx512f";
  if (w == 4) return "avx2+fma";
  if (w == 2) return "sse2";
  return "none";
}

const char* build_isa() {
#if defined(__AVX512F__)
  return "avx512f";
#elif defined(__AVX2__)
  return "avx2";
#else
  return "sse2";
#endif
}

void simulate_lanes(const Platform& plant, const std::vector<Controller>& controllers,
                    const Trajectory& trajectory, const LoopSettings& settings, std::vector<Metrics>& runs,
                    int threads, int width) {
  validate_settings(settings);
  if (width <= 0) width = best_lane_width();
  if (!lane_width_supported(width))
    throw std::invalid_argument("lane width " + std::to_string(width) + " (" + lane_isa(width) +
                                ") is not supported by this CPU; best is " +
                                std::to_string(best_lane_width()));
  const int n_rows = static_cast<int>(controllers.size());
  runs.assign(n_rows, Metrics());
  if (n_rows == 0) return;
  for (const Controller& c : controllers)
    if (!same_params(c.model().params(), controllers[0].model().params()))
      throw std::invalid_argument("simulate_lanes: all controllers must share one model");
  const Mechanism plant_m = mechanism_of(plant), model_m = mechanism_of(controllers[0].model());
  threads = pool_threads(threads, n_rows);
  Queue queue;
  queue.n_rows = n_rows;
  queue.threads = threads;
  run_pool(threads, [&] {
    auto w = std::make_unique<Worker>(plant, controllers, trajectory, settings, plant_m, model_m, width, runs,
                                      queue);
    w->run();
  });
}

}  // namespace hexapilot
