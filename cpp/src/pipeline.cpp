#include "hexapilot/pipeline.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "hexapilot/batch.hpp"
#include "hexapilot/kinematics.hpp"
#include "hexapilot/lanes.hpp"
#include "lanes_internal.hpp"
#include "thread_pool.hpp"

namespace hexapilot {

const char* pipeline_status_name(PipelineStatus s) {
  switch (s) {
    case PipelineStatus::ok:
      return "ok";
    case PipelineStatus::non_finite_input:
      return "non_finite_input";
    case PipelineStatus::not_reset:
      return "not_reset";
    case PipelineStatus::ended:
      return "ended";
    case PipelineStatus::failed:
      return "failed";
    case PipelineStatus::start_outside_workspace:
      return "start_outside_workspace";
    case PipelineStatus::wrong_source:
      return "wrong_source";
    case PipelineStatus::forward_kinematics:
      return "forward_kinematics";
  }
  return "unknown";
}

namespace {

bool finite(const AircraftSample& s) { return s.force.allFinite() && s.rate.allFinite(); }
bool finite(const PlantState& s) { return s.u.allFinite() && s.u_dot.allFinite() && s.u_ddot.allFinite(); }

Vec6 stack(const Vec3& a, const Vec3& b) {
  Vec6 v;
  for (int i = 0; i < 3; ++i) v[i] = a[i], v[3 + i] = b[i];
  return v;
}

// A sample of the front half (washout) waiting for the platform.
struct Entry {
  long k = 0;
  AircraftSample aircraft;
  Desired reference;
  WashoutTrace trace;
};

// A first-in first-out ring of fixed capacity (no allocation).
template <class T, int N>
struct Ring {
  T items[N];
  int head = 0, count = 0;
  void clear() { head = count = 0; }
  bool full() const { return count == N; }
  void push(const T& x) { items[(head + count++) % N] = x; }
  T& front() { return items[head]; }
  T& at(int i) { return items[(head + i) % N]; }
  void pop() { head = (head + 1) % N, --count; }
};

}  // namespace

struct CueingPipeline::Impl {
  Impl(const Platform& plant_, const Controller& controller_, const Washout& washout_,
       const PipelineSettings& settings_)
      : plant(plant_),
        controller(controller_),
        washout(washout_.clone()),
        s(settings_),
        ranges(s.use_ranges ? s.ranges : workspace_ranges(plant_)),
        perception(s.head, plant_.params().gravity, s.loop.dt),
        score(plant_.params().home_pose, ranges, s.loop.dt) {
    validate_step_settings(s.loop);
    if (s.source == PlantSource::simulated) loop = std::make_unique<ClosedLoop>(plant, controller, s.loop);
  }

  const Platform plant;
  const Controller controller;
  std::unique_ptr<Washout> washout;
  const PipelineSettings s;
  const AxisRanges ranges;
  PerceptionStage perception;
  CueingScore score;
  std::unique_ptr<ClosedLoop> loop;  // simulated source

  Ring<Entry, 3> pending;  // washout samples waiting for the platform
  Ring<CueingSample, 3> out;
  AircraftSample last_input;  // sample pushed - 1
  long pushed = 0, samples = 0;
  bool started = false, done = false;
  RunStatus status = RunStatus::ok;
  double fail_t = 0.0;
  FailedAxis failed;
  Vec6 last_u = Vec6::Zero(), last_u_dot = Vec6::Zero();  // measured source: the last accepted state
  Vec6 last_u_out = Vec6::Zero();                         // the pose of the last sample output

  bool simulated() const { return s.source == PlantSource::simulated; }
  int latency() const { return simulated() && !s.loop.hold ? 2 : 1; }

  PipelineStatus guard(bool want_simulated) const {
    if (!started) return PipelineStatus::not_reset;
    if (want_simulated != simulated()) return PipelineStatus::wrong_source;
    if (status != RunStatus::ok || done) return PipelineStatus::ended;
    return PipelineStatus::ok;
  }

  // The washout's next sample: `next` in (push) or none (finish); the sample it completes queued.
  PipelineStatus front(const AircraftSample* next) {
    Entry e;
    e.k = pushed - 1;
    e.aircraft = last_input;
    const StageStatus st = next ? washout->step(*next, e.reference) : washout->finish(e.reference);
    if (st == StageStatus::non_finite_input) return PipelineStatus::non_finite_input;
    if (st != StageStatus::ok) return PipelineStatus::ended;
    if (const WashoutTrace* tr = washout->trace()) e.trace = *tr;
    pending.push(e);
    if (next) last_input = *next, ++pushed;
    return PipelineStatus::ok;
  }

  // The platform at entry e, then head motion, perception, metrics and the output (written in its
  // slot of the output ring; when the caller does not pop, the oldest is dropped).
  void output(const Entry& e, double t, const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot,
              const Vec6& tau) {
    if (out.full()) out.pop();
    CueingSample& o = out.items[(out.head + out.count++) % 3];
    o.k = e.k, o.t = t;
    o.aircraft = e.aircraft, o.reference = e.reference, o.trace = e.trace;
    o.u = u, o.u_dot = u_dot, o.u_ddot = u_ddot, o.tau = tau;
    perception.step(u, u_dot, u_ddot, e.aircraft.force, e.aircraft.rate, o, samples == 0);
    score.add(stack(o.perceived_aircraft_force, o.perceived_aircraft_rate),
              stack(o.perceived_platform_force, o.perceived_platform_rate), u, tau);
    ++samples;
    last_u_out = u;
  }

  // The run ends: what failed, when, and the axis (the last achieved pose, or the start; the command
  // of the failing step: the sample's own when it was not taken, else the next one's).
  void fail(RunStatus st, double t, const Entry& e, bool taken, const Vec6* next_pose) {
    status = st;
    fail_t = t;
    const Vec6 achieved = samples > 0 ? last_u_out : e.reference.u;
    const Vec6& commanded = !taken || !next_pose ? e.reference.u : *next_pose;
    failed = failed_axis(achieved, commanded, plant.params().home_pose, ranges);
    pending.clear();
  }

  // Simulated: step the loop over the front entry (the last one: its final sample).
  void process(bool flush) {
    const double h = s.loop.dt;
    while (pending.count > 0 && status == RunStatus::ok) {
      const bool have_next = pending.count >= 2;
      if (!flush && !s.loop.hold && !have_next) return;  // the step's end needs the next sample
      const Entry e = pending.front();
      const bool last = flush && pending.count == 1;
      RunStatus st;
      if (last)
        st = loop->finish(e.reference);
      else if (s.loop.hold)  // only the start is read
        st = loop->step(ReferenceSegment{e.reference, e.reference, e.reference});
      else
        st = loop->step(ReferenceSegment::held(e.reference, pending.at(1).reference, h));
      const bool taken = loop->samples() > samples;
      if (taken) {
        const LoopSample& ls = loop->sample();
        output(e, ls.t, ls.u, ls.u_dot, ls.u_ddot, ls.tau);
      }
      if (st != RunStatus::ok) {
        const Vec6* next = last ? nullptr : have_next ? &pending.at(1).reference.u : &washout->next_pose();
        const Vec6 next_pose = next ? *next : Vec6::Zero();
        fail(st, loop->failure_time(), e, taken, next ? &next_pose : nullptr);
        return;
      }
      pending.pop();
      if (!flush && s.loop.hold) return;
    }
  }

  // Measured: the controller's command at the measured state, then the output.
  void measured(const PlantState& m) {
    const Entry e = pending.front();
    pending.pop();
    const double t = static_cast<double>(e.k) * s.loop.dt;
    Vec6 tau;
    const ControlStatus cs = controller.torque(m.u, m.u_dot, e.reference, tau);
    RunStatus st = RunStatus::ok;
    if (cs == ControlStatus::workspace) st = RunStatus::workspace;
    if (cs == ControlStatus::singular) st = RunStatus::singular;
    if (st == RunStatus::ok && !tau.allFinite()) st = RunStatus::diverged;
    if (st != RunStatus::ok) {  // the platform is at m.u; the sample is not taken
      status = st;
      fail_t = t;
      failed = failed_axis(m.u, e.reference.u, plant.params().home_pose, ranges);
      pending.clear();
      return;
    }
    if (s.loop.saturate) tau = tau.cwiseMax(-s.loop.torque_limit).cwiseMin(s.loop.torque_limit);
    output(e, t, m.u, m.u_dot, m.u_ddot, tau);
    last_u = m.u, last_u_dot = m.u_dot;
  }

  // The measured state from crank angles and rates (forward kinematics, the crank Jacobian).
  PipelineStatus from_cranks(const Vec6& beta, const Vec6& beta_dot, PlantState& m) const {
    if (!beta.allFinite() || !beta_dot.allFinite()) return PipelineStatus::non_finite_input;
    const Vec6 guess = samples > 0 ? last_u : washout->next_pose();
    const ForwardKinematicsResult fk = forward_kinematics(plant, beta, guess);
    if (!fk.converged) return PipelineStatus::forward_kinematics;
    Configuration c;
    if (!inverse_kinematics(plant, fk.u, c)) return PipelineStatus::forward_kinematics;
    // beta_dot_n = dbeta_n/du u_dot: the first row of J_n = -A_vn^-1 A_un per leg.
    Mat6 J;
    Mat36 A_un;
    Mat3 A_vn;
    for (int n = 0; n < kLegs; ++n) {
      leg_jacobian(c, n, A_un, A_vn);
      const Mat36 Jn = -A_vn.partialPivLu().solve(A_un);
      J.row(n) = Jn.row(0);
    }
    m.u = fk.u;
    m.u_dot = J.partialPivLu().solve(beta_dot);
    m.u_ddot = samples > 0 ? Vec6((m.u_dot - last_u_dot) / s.loop.dt) : Vec6::Zero();
    if (!finite(m)) return PipelineStatus::forward_kinematics;
    return PipelineStatus::ok;
  }
};

CueingPipeline::CueingPipeline(const Platform& plant, const Controller& controller, const Washout& washout,
                               const PipelineSettings& settings)
    : impl_(std::make_unique<Impl>(plant, controller, washout, settings)) {}

CueingPipeline::CueingPipeline(const Platform& plant, const Controller& controller,
                               const WashoutParams& washout, const PipelineSettings& settings)
    : CueingPipeline(
          plant, controller,
          ClassicalWashout(washout, plant.params().home_pose, plant.params().gravity, settings.loop.dt),
          settings) {}

CueingPipeline::~CueingPipeline() = default;
CueingPipeline::CueingPipeline(CueingPipeline&&) noexcept = default;
CueingPipeline& CueingPipeline::operator=(CueingPipeline&&) noexcept = default;

PipelineStatus CueingPipeline::reset(const AircraftSample& first) {
  Impl& p = *impl_;
  if (!finite(first)) return PipelineStatus::non_finite_input;
  p.washout->reset(first);
  const Vec6 u0 = p.washout->next_pose();
  if (p.simulated()) {
    Configuration c;
    if (!inverse_kinematics(p.plant, u0, c)) {
      p.started = false;
      return PipelineStatus::start_outside_workspace;
    }
    p.loop->reset(u0, Vec6::Zero());
  }
  p.perception.reset_aircraft(first.force, first.rate);
  p.score.reset();
  p.pending.clear(), p.out.clear();
  p.last_input = first;
  p.pushed = 1, p.samples = 0;
  p.started = true, p.done = false;
  p.status = RunStatus::ok, p.fail_t = 0.0, p.failed = FailedAxis();
  p.last_u = u0, p.last_u_dot.setZero();
  return PipelineStatus::ok;
}

PipelineStatus CueingPipeline::push(const AircraftSample& sample) {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(true); g != PipelineStatus::ok) return g;
  if (!finite(sample)) return PipelineStatus::non_finite_input;
  if (const PipelineStatus f = p.front(&sample); f != PipelineStatus::ok) return f;
  p.process(false);
  return p.status == RunStatus::ok ? PipelineStatus::ok : PipelineStatus::failed;
}

PipelineStatus CueingPipeline::push(const AircraftSample& sample, const PlantState& measured) {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(false); g != PipelineStatus::ok) return g;
  if (!finite(sample) || !finite(measured)) return PipelineStatus::non_finite_input;
  if (const PipelineStatus f = p.front(&sample); f != PipelineStatus::ok) return f;
  p.measured(measured);
  return p.status == RunStatus::ok ? PipelineStatus::ok : PipelineStatus::failed;
}

PipelineStatus CueingPipeline::push_cranks(const AircraftSample& sample, const Vec6& beta,
                                           const Vec6& beta_dot) {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(false); g != PipelineStatus::ok) return g;
  if (!finite(sample)) return PipelineStatus::non_finite_input;
  PlantState m;
  if (const PipelineStatus f = p.from_cranks(beta, beta_dot, m); f != PipelineStatus::ok) return f;
  return push(sample, m);
}

PipelineStatus CueingPipeline::finish() {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(true); g != PipelineStatus::ok) return g;
  p.front(nullptr);
  p.process(true);
  p.done = true;
  return p.status == RunStatus::ok ? PipelineStatus::ok : PipelineStatus::failed;
}

PipelineStatus CueingPipeline::finish(const PlantState& measured) {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(false); g != PipelineStatus::ok) return g;
  if (!finite(measured)) return PipelineStatus::non_finite_input;
  p.front(nullptr);
  p.measured(measured);
  p.done = true;
  return p.status == RunStatus::ok ? PipelineStatus::ok : PipelineStatus::failed;
}

PipelineStatus CueingPipeline::finish_cranks(const Vec6& beta, const Vec6& beta_dot) {
  Impl& p = *impl_;
  if (const PipelineStatus g = p.guard(false); g != PipelineStatus::ok) return g;
  PlantState m;
  if (const PipelineStatus f = p.from_cranks(beta, beta_dot, m); f != PipelineStatus::ok) return f;
  return finish(m);
}

bool CueingPipeline::pop(CueingSample& out) {
  const CueingSample* s = pop();
  if (s) out = *s;
  return s != nullptr;
}

const CueingSample* CueingPipeline::pop() {
  Impl& p = *impl_;
  if (p.out.count == 0) return nullptr;
  const CueingSample* s = &p.out.front();
  p.out.pop();
  return s;
}

int CueingPipeline::latency() const { return impl_->latency(); }
long CueingPipeline::pushed() const { return impl_->pushed; }
long CueingPipeline::samples() const { return impl_->samples; }
bool CueingPipeline::ended() const { return impl_->done || impl_->status != RunStatus::ok; }
RunStatus CueingPipeline::status() const { return impl_->status; }
double CueingPipeline::failure_time() const { return impl_->fail_t; }
const FailedAxis& CueingPipeline::failed() const { return impl_->failed; }
const AxisRanges& CueingPipeline::ranges() const { return impl_->ranges; }
const PipelineSettings& CueingPipeline::settings() const { return impl_->s; }
const Washout& CueingPipeline::washout() const { return *impl_->washout; }
Washout& CueingPipeline::washout() { return *impl_->washout; }
const Platform& CueingPipeline::plant() const { return impl_->plant; }
const Controller& CueingPipeline::controller() const { return impl_->controller; }
CueingMetrics CueingPipeline::metrics() const { return impl_->score.result(impl_->status == RunStatus::ok); }

std::string CueingPipeline::message() const {
  const Impl& p = *impl_;
  if (p.status == RunStatus::ok) return "";
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s at t = %.6g s", status_name(p.status), p.fail_t);  // the loop's message
  return failure_message(status_name(p.status), p.fail_t, p.failed, buf);
}

// --- A recorded run ------------------------------------------------------------------------------

namespace {

void allocate(CueingSeries& s, int n) {
  s.t.assign(n, 0.0);
  for (RowsX6* m : {&s.u, &s.u_dot, &s.u_ddot, &s.u_d, &s.u_d_dot, &s.u_d_ddot, &s.tau}) m->setZero(n, 6);
  for (RowsX3* m :
       {&s.aircraft_force, &s.aircraft_rate, &s.platform_force, &s.platform_rate, &s.perceived_aircraft_force,
        &s.perceived_aircraft_rate, &s.perceived_platform_force, &s.perceived_platform_rate})
    m->setZero(n, 3);
  for (RowsX2* m : {&s.tilt, &s.tilt_rate, &s.tilt_target}) m->setZero(n, 2);
}

void truncate(CueingSeries& s, int n) {
  s.t.resize(n);
  for (RowsX6* m : {&s.u, &s.u_dot, &s.u_ddot, &s.u_d, &s.u_d_dot, &s.u_d_ddot, &s.tau})
    m->conservativeResize(n, 6);
  for (RowsX3* m :
       {&s.aircraft_force, &s.aircraft_rate, &s.platform_force, &s.platform_rate, &s.perceived_aircraft_force,
        &s.perceived_aircraft_rate, &s.perceived_platform_force, &s.perceived_platform_rate})
    m->conservativeResize(n, 3);
  for (RowsX2* m : {&s.tilt, &s.tilt_rate, &s.tilt_target}) m->conservativeResize(n, 2);
}

void record(CueingSeries& s, const CueingSample& o) {
  const Eigen::Index k = o.k;
  s.t[k] = o.t;
  s.u.row(k) = o.u, s.u_dot.row(k) = o.u_dot, s.u_ddot.row(k) = o.u_ddot;
  s.u_d.row(k) = o.reference.u, s.u_d_dot.row(k) = o.reference.u_dot, s.u_d_ddot.row(k) = o.reference.u_ddot;
  s.tau.row(k) = o.tau;
  s.aircraft_force.row(k) = o.aircraft.force, s.aircraft_rate.row(k) = o.aircraft.rate;
  s.platform_force.row(k) = o.platform_force, s.platform_rate.row(k) = o.platform_rate;
  s.perceived_aircraft_force.row(k) = o.perceived_aircraft_force;
  s.perceived_aircraft_rate.row(k) = o.perceived_aircraft_rate;
  s.perceived_platform_force.row(k) = o.perceived_platform_force;
  s.perceived_platform_rate.row(k) = o.perceived_platform_rate;
  for (int i = 0; i < 2; ++i)
    s.tilt(k, i) = o.trace.tilt[i], s.tilt_rate(k, i) = o.trace.tilt_rate[i],
              s.tilt_target(k, i) = o.trace.tilt_target[i];
}

}  // namespace

CueingRun run_cueing(CueingPipeline& pipeline, const double* force, const double* rate, int samples,
                     CueingSeries* series) {
  if (samples < 2) throw std::invalid_argument("a cueing run needs at least two samples");
  for (int k = 0; k < samples; ++k)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(force[3 * k + i]) || !std::isfinite(rate[3 * k + i]))
        throw std::invalid_argument("aircraft motion has a non-finite entry at sample " + std::to_string(k));
  auto sample = [&](int k) {
    AircraftSample s;
    s.force = Vec3(force[3 * k], force[3 * k + 1], force[3 * k + 2]);
    s.rate = Vec3(rate[3 * k], rate[3 * k + 1], rate[3 * k + 2]);
    return s;
  };
  if (series) allocate(*series, samples);
  CueingRun run;
  if (pipeline.reset(sample(0)) == PipelineStatus::start_outside_workspace) {
    WorkspaceFailure f;
    Configuration c;
    inverse_kinematics(pipeline.plant(), pipeline.washout().next_pose(), c, &f);
    run.started = false;
    run.message = "start pose is outside the workspace: " + f.message();
    return run;
  }
  for (int k = 1; k < samples && !pipeline.ended(); ++k) {
    pipeline.push(sample(k));
    while (const CueingSample* o = pipeline.pop())
      if (series) record(*series, *o);
  }
  if (!pipeline.ended()) pipeline.finish();
  while (const CueingSample* o = pipeline.pop())
    if (series) record(*series, *o);
  const int n = static_cast<int>(pipeline.samples());
  if (series) {
    truncate(*series, n);
    if (n < 2)
      for (RowsX3* m : {&series->perceived_aircraft_force, &series->perceived_aircraft_rate,
                        &series->perceived_platform_force, &series->perceived_platform_rate})
        m->setZero();
  }
  run.status = pipeline.status();
  run.failure_time = pipeline.failure_time();
  run.failed = pipeline.failed();
  run.message = pipeline.message();
  run.metrics = pipeline.metrics();
  return run;
}

// --- The tuning's batch --------------------------------------------------------------------------

namespace {

AircraftSample sample_of(const CueingMotion& m, int k) {
  AircraftSample s;
  s.force = Vec3(m.force[3 * k], m.force[3 * k + 1], m.force[3 * k + 2]);
  s.rate = Vec3(m.rate[3 * k], m.rate[3 * k + 1], m.rate[3 * k + 2]);
  return s;
}

// One (row, motion) run to its cost on a pipeline built for the row (the scalar loop).
double run_cost(CueingPipeline& p, const CueingMotion& m, RunStatus& status) {
  status = RunStatus::ok;
  if (p.reset(sample_of(m, 0)) != PipelineStatus::ok) {
    status = RunStatus::workspace;
    return INFINITY;
  }
  for (int k = 1; k < m.samples && !p.ended(); ++k) p.push(sample_of(m, k));
  if (!p.ended()) p.finish();
  status = p.status();
  const double c = p.metrics().cost;
  return std::isfinite(c) ? c : INFINITY;
}

// What every thread of a batch shares (read only).
struct BatchShared {
  const Platform& plant;
  const std::vector<Controller>& controllers;
  const std::vector<WashoutParams>& washouts;
  const std::vector<CueingMotion>& motions;
  const std::vector<std::vector<Vec6>>& aircraft;  // the aircraft's perceived channels per motion
  const PipelineSettings& s;
  int n_motions;
  CueingBatchResult& out;
  std::atomic<int>& next;
  int n_jobs;
  int claim() {
    for (;;) {
      const int j = next.fetch_add(1, std::memory_order_relaxed);
      if (j >= n_jobs) return -1;
      if (!out.refused[j / n_motions]) return j;
    }
  }
};

// One thread's cueing runs in SIMD lanes: W closed loops advance in lockstep through the lane step
// (loop_kernel.hpp on packs, as simulate_lanes), each lane with its own washout, reference,
// head motion, platform perception and score (the stages of CueingPipeline, a sample at a time).
// A lane whose run ends takes the next job. Allocates nothing after construction.
class alignas(64) CueingLanes final : public detail::LaneHost {
 public:
  CueingLanes(BatchShared& shared, int width)
      : sh_(shared),
        W_(width),
        step_(detail::lane_step(width)),
        plant_m_(detail::mechanism_of(shared.plant)),
        model_m_(detail::mechanism_of(shared.controllers.front().model())),
        ss_(detail::step_settings(shared.s.loop, shared.plant, shared.controllers.front().model())),
        head_(shared.s.head, shared.plant.params().gravity) {
    for (int l = 0; l < detail::kMaxWidth; ++l) {
      lanes_[l].per = vestibular::Perception(shared.s.loop.dt);
      lanes_[l].score.emplace(shared.plant.params().home_pose, shared.s.ranges, shared.s.loop.dt,
                              ScoreScope::cost);
    }
  }

  void run() {
    for (int l = 0; l < detail::kMaxWidth; ++l) idle(l);
    for (int l = 0; l < W_; ++l) start(l, sh_.claim());
    while (true) {
      bool any = false;
      for (int l = 0; l < W_; ++l) any |= lanes_[l].job >= 0;
      if (!any) break;
      for (int l = 0; l < W_; ++l)
        if (lanes_[l].job >= 0) prepare(l);
      step_(plant_m_, model_m_, ss_, b_, *this);
      for (int l = 0; l < W_; ++l)
        if (lanes_[l].job >= 0) after(l);
    }
  }

  // No pilot in the cueing batch (the scalar loop runs it): what the controller sees is the error.
  void pilot_sample(int, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                    double (&y_dot)[6]) override {
    for (int i = 0; i < 6; ++i) y[i] = e[i], y_dot[i] = e_dot[i];
  }
  void pilot_stage(int, double, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                   double (&y_dot)[6]) override {
    for (int i = 0; i < 6; ++i) y[i] = e[i], y_dot[i] = e_dot[i];
  }

 private:
  struct Lane {
    int job = -1, motion = 0, k = 0, last = 0;  // the job, its motion, the sample, the last sample
    std::optional<ClassicalWashout> washout;
    Desired refs[2];  // references k (and k + 1 when the loop reads the step's end)
    int n_refs = 0;
    vestibular::Perception per{1.0};
    std::optional<CueingScore> score;
    Vec6 u, v;  // the state at the sample, before the step
  };

  // An idle lane holds a finite, reachable state so that its arithmetic stays ordinary.
  void idle(int l) {
    b_.active[l] = false, b_.last[l] = true;
    const Vec6 home = sh_.plant.params().home_pose;
    for (int i = 0; i < 6; ++i) {
      b_.u[i][l] = home[i], b_.v[i][l] = 0.0;
      for (int w = 0; w < 3; ++w) {
        b_.des[w][0][i][l] = home[i];
        b_.des[w][1][i][l] = b_.des[w][2][i][l] = 0.0;
      }
    }
  }

  void feed(Lane& L) {  // one more reference from the washout
    const CueingMotion& m = sh_.motions[L.motion];
    const int j = L.washout->emitted();  // the sample it returns next
    if (j + 1 < m.samples)
      L.washout->step(sample_of(m, j + 1), L.refs[L.n_refs++]);
    else
      L.washout->finish(L.refs[L.n_refs++]);
  }

  void start(int l, int job) {
    Lane& L = lanes_[l];
    L.job = job;
    if (job < 0) return idle(l);
    const int r = job / sh_.n_motions;
    L.motion = job % sh_.n_motions;
    const CueingMotion& m = sh_.motions[L.motion];
    const Platform& p = sh_.plant;
    L.washout.emplace(sh_.washouts[r], p.params().home_pose, p.params().gravity, sh_.s.loop.dt);
    L.washout->reset(sample_of(m, 0));
    const Vec6 u0 = L.washout->next_pose();
    Configuration c;
    if (!inverse_kinematics(p, u0, c)) {  // the first pose is outside the workspace
      sh_.out.status[job] = RunStatus::workspace;
      return start(l, sh_.claim());
    }
    L.k = 0, L.last = m.samples - 1, L.n_refs = 0;
    L.score->reset();
    const detail::GainsData g = detail::gains_data(sh_.controllers[r].gains());
    b_.active[l] = true;
    b_.cost[l] = 0.0;
    b_.alpha1[l] = g.alpha1, b_.alpha2[l] = g.alpha2, b_.delta1[l] = g.delta1, b_.delta2[l] = g.delta2;
    for (int i = 0; i < 6; ++i) {
      b_.kv[i][l] = g.kv[i], b_.kp[i][l] = g.kp[i];
      b_.u[i][l] = u0[i], b_.v[i][l] = 0.0;
      b_.torque_squared[i][l] = b_.max_error[i][l] = b_.e2_sum[i][l] = 0.0;
    }
  }

  // The lane's reference over the step from sample k (as CueingPipeline: ReferenceSegment::held).
  // With hold (the tuning's case) the step reads only its start: the rest of the block is not
  // written.
  void prepare(int l) {
    Lane& L = lanes_[l];
    const bool last = L.k == L.last;
    const bool next = !ss_.hold && !last;
    while (L.n_refs < (next ? 2 : 1)) feed(L);
    b_.last[l] = last;
    for (int i = 0; i < 6; ++i) L.u[i] = b_.u[i][l], L.v[i] = b_.v[i][l];
    if (ss_.hold) return put(l, 0, L.refs[0]);
    // As CueingPipeline: the start only at the last sample, else held to the next.
    if (!next) {
      for (int w = 0; w < 3; ++w) put(l, w, L.refs[0]);
      return;
    }
    const ReferenceSegment seg = ReferenceSegment::held(L.refs[0], L.refs[1], ss_.h);
    put(l, 0, seg.start), put(l, 1, seg.middle), put(l, 2, seg.end);
  }

  void put(int l, int w, const Desired& d) {
    for (int i = 0; i < 6; ++i) {
      b_.des[w][0][i][l] = d.u[i];
      b_.des[w][1][i][l] = d.u_dot[i];
      b_.des[w][2][i][l] = d.u_ddot[i];
    }
  }

  void after(int l) {
    Lane& L = lanes_[l];
    if (b_.sampled[l]) {
      Vec6 u_ddot, tau;
      for (int i = 0; i < 6; ++i) u_ddot[i] = b_.u_ddot[i][l], tau[i] = b_.tau[i][l];
      Mat3 R, E;  // the plant's at the sample, from the step (as platform_rotation at L.u)
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) R(i, j) = b_.R[3 * i + j][l], E(i, j) = b_.E[3 * i + j][l];
      Vec3 f, w, pf, pw;
      head_.evaluate(R, E, L.v, u_ddot, f, w);
      if (L.k == 0) L.per.reset(f, w);
      L.per.step(f, w, pf, pw);
      L.score->add(sh_.aircraft[L.motion][L.k], stack(pf, pw), L.u, tau);
    }
    const int job = L.job;
    if (b_.status[l] != detail::kOk) {
      sh_.out.status[job] = static_cast<RunStatus>(b_.status[l]);
      sh_.out.cost[job] = INFINITY;
      return start(l, sh_.claim());
    }
    if (L.k == L.last) {
      const double c = L.score->result(true).cost;
      sh_.out.cost[job] = std::isfinite(c) ? c : INFINITY;
      return start(l, sh_.claim());
    }
    ++L.k;
    L.refs[0] = L.refs[1];
    --L.n_refs;
  }

  BatchShared& sh_;
  const int W_;
  const detail::StepFunction step_;
  const detail::Mechanism plant_m_, model_m_;
  const detail::StepSettings ss_;
  const HeadMotion head_;
  detail::LaneBlock b_{};
  Lane lanes_[detail::kMaxWidth];
};

}  // namespace

CueingBatchResult cueing_batch(const Platform& plant, const Platform& model, const Controller& controller,
                               const double* washout_rows, const double* controller_rows, int n_rows,
                               const std::vector<CueingMotion>& motions, const PipelineSettings& settings,
                               int threads, int lanes) {
  validate_step_settings(settings.loop);
  if (settings.source != PlantSource::simulated)
    throw std::invalid_argument("the cueing batch simulates the platform (source must be simulated)");
  const int n_motions = static_cast<int>(motions.size());
  for (int j = 0; j < n_motions; ++j) {
    const CueingMotion& m = motions[j];
    if (m.samples < 2)
      throw std::invalid_argument("motion " + std::to_string(j) + " has fewer than two samples");
    for (int k = 0; k < m.samples; ++k)
      for (int i = 0; i < 3; ++i)
        if (!std::isfinite(m.force[3 * k + i]) || !std::isfinite(m.rate[3 * k + i]))
          throw std::invalid_argument("motion " + std::to_string(j) + " has a non-finite entry at sample " +
                                      std::to_string(k));
  }
  if (lanes > 0 && !lane_width_supported(lanes))
    throw std::invalid_argument("lane width " + std::to_string(lanes) + " is not supported by this CPU");
  PipelineSettings s = settings;
  if (!s.use_ranges) s.ranges = workspace_ranges(plant), s.use_ranges = true;
  validate_ranges(s.ranges);
  const ControllerKind kind = controller.gains().kind;
  const int G = gene_count(kind);

  // Rows: each washout and controller built (and validated) once, before the threads start.
  std::vector<WashoutParams> washouts(n_rows);
  std::vector<Controller> controllers;
  controllers.reserve(n_rows);
  CueingBatchResult out;
  out.cost.assign(static_cast<size_t>(n_rows) * n_motions, INFINITY);
  out.status.assign(static_cast<size_t>(n_rows) * n_motions, RunStatus::ok);
  out.refused.assign(n_rows, 0);
  for (int r = 0; r < n_rows; ++r) {
    try {
      washouts[r] = washout_from_vector(washout_rows + static_cast<size_t>(r) * kWashoutParameters);
      const ClassicalWashout check(washouts[r], plant.params().home_pose, plant.params().gravity, s.loop.dt);
      (void)check;
      Gains g = controller.gains();
      if (controller_rows) g = gains_from_genes(kind, controller_rows + static_cast<size_t>(r) * G);
      controllers.emplace_back(model, g, controller.adaptation());
    } catch (const std::invalid_argument&) {  // InvalidParameter is one
      out.refused[r] = 1;
      controllers.emplace_back(controller);
    }
  }
  const int n_jobs = n_rows * n_motions;
  if (n_jobs == 0) return out;
  // The lanes hold CTC and NCT without a pilot; the rest runs on the scalar loop.
  const bool use_lanes =
      lanes != kScalar && controller.adaptation().kind == Augmentation::none && !s.loop.use_pilot;
  const int width = lanes > 0 ? lanes : best_lane_width();
  // The aircraft's perception, once per motion (every row's lane reads it).
  std::vector<std::vector<Vec6>> aircraft(n_motions);
  if (use_lanes)
    for (int j = 0; j < n_motions; ++j) {
      vestibular::Perception per(s.loop.dt);
      aircraft[j].resize(motions[j].samples);
      for (int k = 0; k < motions[j].samples; ++k) {
        const AircraftSample a = sample_of(motions[j], k);
        if (k == 0) per.reset(a.force, a.rate);
        Vec3 pf, pw;
        per.step(a.force, a.rate, pf, pw);
        aircraft[j][k] = stack(pf, pw);
      }
    }
  threads = detail::pool_threads(threads, n_jobs);
  std::atomic<int> next{0};
  BatchShared shared{plant, controllers, washouts, motions, aircraft, s, n_motions, out, next, n_jobs};
  detail::run_pool(threads, [&] {
    if (use_lanes) {
      auto w = std::make_unique<CueingLanes>(shared, width);
      w->run();
      return;
    }
    for (int job; (job = shared.claim()) >= 0;) {
      CueingPipeline p(plant, controllers[job / n_motions], washouts[job / n_motions], s);
      out.cost[job] = run_cost(p, motions[job % n_motions], out.status[job]);
    }
  });
  return out;
}

}  // namespace hexapilot
