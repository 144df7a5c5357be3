#include "hexapilot/loop.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "loop_kernel.hpp"

namespace hexapilot {

namespace {

using Loop = LoopStateT<double>;
using Status = StatusT<double>;
using Sample = SampleT<double>;

void copy(const Desired& d, DesiredT<double>& out) {
  for (int i = 0; i < 6; ++i) out.u[i] = d.u[i], out.u_dot[i] = d.u_dot[i], out.u_ddot[i] = d.u_ddot[i];
}

inline Vec6 vec6(const double (&x)[6]) { return Vec6(x[0], x[1], x[2], x[3], x[4], x[5]); }

// What the scalar loop adds to the step (loop_kernel.hpp's host): the pilot (one PilotFilter,
// restarted at the first sample) and the force, Mbar a + hbar or an augmentation's.
struct ScalarHost {
  PilotFilter& pilot;
  const LoopSettings& settings;
  bool first_sample;
  AdaptiveState* adaptive;  // null: plain CTC or NCT

  void pilot_at_sample(const double (&e)[6], const double (&ed)[6], bool, double (&y)[6], double (&yd)[6]) {
    if (first_sample)
      pilot.reset(settings.pilot, settings.dt, vec6(e), vec6(ed));
    else
      pilot.advance(vec6(e), vec6(ed));
    for (int i = 0; i < 6; ++i) y[i] = pilot.seen()[i], yd[i] = pilot.seen_dot()[i];
  }
  void pilot_at_stage(double c, const double (&e)[6], const double (&ed)[6], bool, double (&y)[6],
                      double (&yd)[6]) const {
    Vec6 ys, yds;
    pilot.at_stage(c, vec6(e), vec6(ed), ys, yds);
    for (int i = 0; i < 6; ++i) y[i] = ys[i], yd[i] = yds[i];
  }
  void force(const ModelT<double>& d, const double (&ud)[6], const double (&y)[6], const double (&yd)[6],
             const double (&a)[6], bool record, double (&f)[6]) {
    if (!adaptive) return model_force(d, a, f);
    Mat6 Mbar;
    Mat3 R, E;
    Vec6 hbar;
    for (int i = 0; i < 6; ++i) {
      hbar[i] = d.hbar[i];
      for (int j = 0; j < 6; ++j) Mbar(i, j) = d.Mbar[i][j];
    }
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) R(i, j) = d.R[i][j], E(i, j) = d.E[i][j];
    const Vec6 F = adaptive->force(Mbar, hbar, R, E, vec6(ud), vec6(y), vec6(yd), vec6(a), record);
    for (int i = 0; i < 6; ++i) f[i] = F[i];
  }
};

void allocate(Series& out, int rows, int estimate_columns) {
  out.t.assign(rows, 0.0);
  for (RowsX6* m : {&out.u, &out.u_dot, &out.u_ddot, &out.u_d, &out.u_d_dot, &out.u_d_ddot, &out.e_pilot,
                    &out.e_pilot_dot, &out.tau, &out.beta})
    m->setZero(rows, 6);
  out.estimates.setZero(rows, estimate_columns);
}

void truncate(Series& out, int rows) {
  out.t.resize(rows);
  for (RowsX6* m : {&out.u, &out.u_dot, &out.u_ddot, &out.u_d, &out.u_d_dot, &out.u_d_ddot, &out.e_pilot,
                    &out.e_pilot_dot, &out.tau, &out.beta})
    m->conservativeResize(rows, 6);
  out.estimates.conservativeResize(rows, out.estimates.cols());
}

void record(Series& out, int k, const LoopSample& s) {
  out.t[k] = s.t;
  out.u.row(k) = s.u;
  out.u_dot.row(k) = s.u_dot;
  out.u_ddot.row(k) = s.u_ddot;
  out.u_d.row(k) = s.desired.u;
  out.u_d_dot.row(k) = s.desired.u_dot;
  out.u_d_ddot.row(k) = s.desired.u_ddot;
  out.e_pilot.row(k) = s.e_seen;
  out.e_pilot_dot.row(k) = s.e_seen_dot;
  out.tau.row(k) = s.tau;
  out.beta.row(k) = s.crank_angles();
  for (Eigen::Index j = 0; j < out.estimates.cols(); ++j) out.estimates(k, j) = s.estimates[j];
}

}  // namespace

namespace detail {

StepSettings step_settings(const LoopSettings& s, const Platform& plant, const Platform& model) {
  StepSettings o{};
  o.h = s.dt;
  const Vec6 w = s.use_weights ? s.weights : cost_weights(plant);
  for (int i = 0; i < 6; ++i) o.w[i] = w[i], o.torque_limit[i] = s.torque_limit[i];
  o.error_bound = s.error_bound;
  o.hold = s.hold;
  o.same = same_params(plant.params(), model.params());
  o.use_pilot = s.use_pilot;
  o.saturate = s.saturate;
  return o;
}

}  // namespace detail

// --- ReferenceSegment and LoopSample ---------------------------------------------------------

ReferenceSegment ReferenceSegment::of(const Trajectory& trajectory, double t, double dt, bool stages) {
  ReferenceSegment r;
  trajectory.evaluate(t, r.start);
  if (stages) {
    trajectory.evaluate(t + 0.5 * dt, r.middle);
    trajectory.evaluate(t + 1.0 * dt, r.end);
  } else {
    r.middle = r.end = r.start;
  }
  return r;
}

namespace {

// The quadratic of a held-acceleration sample at tau into the step (as Trajectory::sampled).
Desired held_at(const Desired& s, double tau) {
  Desired d;
  d.u_ddot = s.u_ddot;
  d.u_dot = s.u_dot + d.u_ddot * tau;
  d.u = s.u + s.u_dot * tau + 0.5 * tau * tau * d.u_ddot;
  return d;
}

}  // namespace

ReferenceSegment ReferenceSegment::held(const Desired& sample, double dt) {
  return {sample, held_at(sample, 0.5 * dt), held_at(sample, dt)};
}

ReferenceSegment ReferenceSegment::held(const Desired& sample, const Desired& next, double dt) {
  return {sample, held_at(sample, 0.5 * dt), next};
}

Vec6 LoopSample::crank_angles() const {
  Vec6 beta;
  for (int n = 0; n < kLegs; ++n) beta[n] = std::atan2(sin_beta[n], cos_beta[n]);
  return beta;
}

// --- ClosedLoop ------------------------------------------------------------------------------

struct ClosedLoop::Impl {
  Impl(const Platform& plant_, const Controller& controller_, const LoopSettings& settings_)
      : plant(plant_),
        controller(controller_),
        settings(settings_),
        plant_m(detail::mechanism_of(plant)),
        model_m(detail::mechanism_of(controller.model())),
        step(detail::step_settings(settings, plant, controller.model())),
        gains(detail::gains_data(controller.gains())),
        augmented(controller.adaptation().kind != Augmentation::none),
        n_estimates(hexapilot::estimate_count(controller.adaptation().kind)) {}

  const Platform plant;
  const Controller controller;
  const LoopSettings settings;
  const detail::Mechanism plant_m, model_m;
  const detail::StepSettings step;
  const detail::GainsData gains;
  const bool augmented;
  const int n_estimates;
  AdaptiveState adaptive;  // the augmentation's z, theta_hat or phi
  PilotFilter pilot;
  Loop x{};         // the state at t_k and the metrics
  Vec6 u, v;        // the state, for pose() and rates()
  long k = 0;       // sample index of the current time
  int samples = 0;  // samples taken
  RunStatus status = RunStatus::ok;
  double fail_t = 0.0;  // [s]
  bool ended = false;   // finish() was called
  LoopSample sample;

  void reset(const Vec6& u0, const Vec6& v0) {
    x = Loop{};
    for (int i = 0; i < 6; ++i) x.u[i] = u0[i], x.v[i] = v0[i];
    u = u0, v = v0;
    k = 0, samples = 0, status = RunStatus::ok, fail_t = 0.0, ended = false;
    sample = LoopSample();
    if (augmented) adaptive.reset(controller.adaptation(), controller.gains(), controller.model().params());
  }

  // One step of the kernel from t_k (last: the sample only).
  RunStatus run(const ReferenceT<double>& ref, const Desired& desired, bool last) {
    if (status != RunStatus::ok || ended) return status;
    const double h = step.h, t = k * h;
    Status st{{kOk}, {0}, {false}};
    Sample out;
    ScalarHost host{pilot, settings, k == 0, augmented ? &adaptive : nullptr};
    closed_loop_step(plant_m, model_m, step, gains, ref, last, host, x, st, out);
    if (st.sampled[0]) {
      ++samples;
      sample.t = t;
      sample.u = u, sample.u_dot = v;
      sample.u_ddot = vec6(out.u_ddot);
      sample.desired = desired;
      sample.e_seen = vec6(out.e_seen), sample.e_seen_dot = vec6(out.e_dot_seen);
      sample.tau = vec6(out.tau);
      sample.cos_beta = vec6(out.cb), sample.sin_beta = vec6(out.sb);
      if (n_estimates) adaptive.estimates(sample.estimates.data());
    }
    if (st.code[0] != kOk) {
      const double c[4] = {0.0, 0.5, 0.5, 1.0};  // the RK4 stage at fault
      status = static_cast<RunStatus>(st.code[0]);
      fail_t = st.stage[0] == 0 ? t : t + c[st.stage[0]] * h;
      return status;
    }
    if (last) {
      ended = true;
      return status;
    }
    if (augmented) adaptive.advance(h);  // the law's update from sample k, held over the step
    ++k;
    u = vec6(x.u), v = vec6(x.v);
    return status;
  }
};

ClosedLoop::ClosedLoop(const Platform& plant, const Controller& controller, const LoopSettings& settings) {
  validate_step_settings(settings);
  impl_ = std::make_unique<Impl>(plant, controller, settings);
  // Size the pilot's delay line now (its reset at the first sample then reuses it).
  if (settings.use_pilot) impl_->pilot.reset(settings.pilot, settings.dt, Vec6::Zero(), Vec6::Zero());
  reset();
}

ClosedLoop::~ClosedLoop() = default;
ClosedLoop::ClosedLoop(ClosedLoop&&) noexcept = default;
ClosedLoop& ClosedLoop::operator=(ClosedLoop&&) noexcept = default;

void ClosedLoop::reset() {
  const LoopSettings& s = impl_->settings;
  impl_->reset(s.use_start ? s.start_u : impl_->plant.params().home_pose,
               s.use_start ? s.start_u_dot : Vec6::Zero());
}

void ClosedLoop::reset(const Vec6& u, const Vec6& u_dot) {
  if (!(u.allFinite() && u_dot.allFinite())) throw std::invalid_argument("start state must be finite");
  impl_->reset(u, u_dot);
}

RunStatus ClosedLoop::step(const ReferenceSegment& segment) {
  ReferenceT<double> ref;
  copy(segment.start, ref.at[0]);
  copy(segment.middle, ref.at[1]);
  copy(segment.end, ref.at[2]);
  return impl_->run(ref, segment.start, false);
}

RunStatus ClosedLoop::finish(const Desired& desired) {
  ReferenceT<double> ref;
  copy(desired, ref.at[0]);
  ref.at[1] = ref.at[2] = ref.at[0];
  return impl_->run(ref, desired, true);
}

long ClosedLoop::sample_index() const { return impl_->k; }
double ClosedLoop::time() const { return impl_->k * impl_->step.h; }
const Vec6& ClosedLoop::pose() const { return impl_->u; }
const Vec6& ClosedLoop::rates() const { return impl_->v; }
int ClosedLoop::samples() const { return impl_->samples; }
const LoopSample& ClosedLoop::sample() const { return impl_->sample; }
RunStatus ClosedLoop::status() const { return impl_->status; }
double ClosedLoop::failure_time() const { return impl_->fail_t; }
bool ClosedLoop::finished() const { return impl_->ended || impl_->status != RunStatus::ok; }
int ClosedLoop::estimate_count() const { return impl_->n_estimates; }

Metrics ClosedLoop::metrics() const {
  const Impl& L = *impl_;
  Metrics m;
  m.cost = L.x.cost;
  for (int i = 0; i < 6; ++i) {
    m.max_error[i] = L.x.max_error[i];
    m.torque_squared[i] = L.x.torque_squared[i];
    m.rms_error[i] = std::sqrt(L.x.e2_sum[i] / std::max(L.samples, 1));
  }
  m.status = L.status;
  m.samples = L.samples;
  if (L.status != RunStatus::ok) {
    m.cost = INFINITY;
    m.failure_time = L.fail_t;
  }
  return m;
}

std::string ClosedLoop::message() const {
  if (impl_->status == RunStatus::ok) return "";
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s at t = %.6g s", status_name(impl_->status), impl_->fail_t);
  return buf;
}

const char* status_name(RunStatus s) {
  switch (s) {
    case RunStatus::ok:
      return "ok";
    case RunStatus::diverged:
      return "diverged";
    case RunStatus::error_bound:
      return "error_bound";
    case RunStatus::workspace:
      return "workspace";
    case RunStatus::singular:
      return "singular";
  }
  return "unknown";
}

Vec6 cost_weights(const Platform& platform) {
  const double r = platform.radius();
  Vec6 w;
  w << 1.0, 1.0, 1.0, r, r, r;
  return w;
}

namespace {

void validate_dt(const LoopSettings& s) {
  if (!(std::isfinite(s.dt) && s.dt > 0.0)) {
    char buf[240];
    std::snprintf(buf, sizeof buf, "dt must be > 0, got %g s", s.dt);
    throw std::invalid_argument(buf);
  }
}

// What a step reads apart from dt.
void validate_step_rest(const LoopSettings& s) {
  if (!(s.error_bound > 0.0)) throw std::invalid_argument("error_bound must be > 0");
  if (s.saturate && !(s.torque_limit.minCoeff() > 0.0))
    throw std::invalid_argument("torque_limit must be > 0 on every actuator");
  if (s.use_start && !(s.start_u.allFinite() && s.start_u_dot.allFinite()))
    throw std::invalid_argument("start state must be finite");
  if (s.use_weights && !(s.weights.allFinite() && s.weights.minCoeff() >= 0.0))
    throw std::invalid_argument("cost weights must be finite and >= 0");
  if (s.use_pilot) pilot_delay_steps(s.pilot, s.dt);
}

}  // namespace

void validate_step_settings(const LoopSettings& s) {
  validate_dt(s);
  validate_step_rest(s);
}

void validate_settings(const LoopSettings& s) {
  char buf[240];
  validate_dt(s);
  if (!(std::isfinite(s.t_span) && s.t_span > 0.0)) {
    std::snprintf(buf, sizeof buf, "t_span must be > 0, got %g s", s.t_span);
    throw std::invalid_argument(buf);
  }
  const double steps = s.t_span / s.dt;
  if (!(steps <= kMaxSteps)) {
    std::snprintf(buf, sizeof buf,
                  "t_span / dt = %g s / %g s = %.4g steps, above the limit of %.0f steps per run: "
                  "shorten t_span or take a larger dt",
                  s.t_span, s.dt, steps, kMaxSteps);
    throw std::invalid_argument(buf);
  }
  if (std::fabs(steps - std::round(steps)) > 1e-6 * std::fmax(1.0, steps)) {
    std::snprintf(buf, sizeof buf, "dt = %g s does not divide t_span = %g s (%.4f steps)", s.dt, s.t_span,
                  steps);
    throw std::invalid_argument(buf);
  }
  if (!(s.max_series_bytes > 0.0)) throw std::invalid_argument("max_series_bytes must be > 0");
  validate_step_rest(s);
}

double series_bytes(const LoopSettings& s, int estimate_columns) {
  return (std::round(s.t_span / s.dt) + 1.0) * (kSeriesBytesPerSample + estimate_columns * sizeof(double));
}

void validate_series(const LoopSettings& s, int estimate_columns) {
  validate_settings(s);
  const double bytes = series_bytes(s, estimate_columns);
  if (bytes > s.max_series_bytes) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the time series of %.0f samples would take %.3g GiB (%.0f bytes a sample), above "
                  "max_series_bytes = %.4g bytes (%.3g GiB); raise max_series_bytes, take a larger dt "
                  "or a shorter t_span, or use simulate_batch, which keeps no series",
                  std::round(s.t_span / s.dt) + 1.0, bytes / kDefaultMaxSeriesBytes,
                  kSeriesBytesPerSample + estimate_columns * sizeof(double), s.max_series_bytes,
                  s.max_series_bytes / kDefaultMaxSeriesBytes);
    throw std::invalid_argument(buf);
  }
}

int step_count(const LoopSettings& s) {
  validate_settings(s);
  return static_cast<int>(std::lround(s.t_span / s.dt));
}

bool same_params(const Params& a, const Params& b) {
  for (int n = 0; n < kLegs; ++n)
    if (a.base_joints[n] != b.base_joints[n] || a.platform_joints[n] != b.platform_joints[n] ||
        a.crank_axis_angles[n] != b.crank_axis_angles[n])
      return false;
  return a.crank_length == b.crank_length && a.crank_mass == b.crank_mass && a.crank_com == b.crank_com &&
         a.crank_inertia == b.crank_inertia && a.rod_length == b.rod_length && a.rod_mass == b.rod_mass &&
         a.rod_com == b.rod_com && a.rod_inertia == b.rod_inertia && a.platform_mass == b.platform_mass &&
         a.platform_com == b.platform_com && a.platform_inertia == b.platform_inertia &&
         a.gravity == b.gravity && a.condition_limit == b.condition_limit;
}

Metrics simulate(const Platform& plant, const Controller& controller, const Trajectory& trajectory,
                 const LoopSettings& settings, Series* series, std::string* message) {
  if (series) validate_series(settings, estimate_count(controller.adaptation().kind));
  const int N = step_count(settings);
  const double h = settings.dt;
  ClosedLoop loop(plant, controller, settings);
  if (series) allocate(*series, N + 1, loop.estimate_count());
  for (int k = 0; k <= N; ++k) {
    const double t = k * h;
    RunStatus st;
    if (k < N) {
      st = loop.step(ReferenceSegment::of(trajectory, t, h, !settings.hold));
    } else {
      Desired d;
      trajectory.evaluate(t, d);
      st = loop.finish(d);
    }
    if (series && loop.samples() == k + 1) record(*series, k, loop.sample());
    if (st != RunStatus::ok) break;
  }
  const Metrics m = loop.metrics();
  if (m.status != RunStatus::ok) {
    if (series) truncate(*series, m.samples);
    if (message) *message = loop.message();
  }
  return m;
}

}  // namespace hexapilot
