// The closed loop: the plant's reduced dynamics (Eq. 24) integrated with fixed-step classical RK4
// on (u, u_dot), the dependent coordinates from inverse kinematics at every stage; a CTC or NCT
// controller with its own model (optionally augmented for unknown payloads, adaptive.hpp: its
// state is updated at the samples); optionally the pilot block (Eqs. 44-45) and torque saturation.
//
// hold = true (default): the controller is sampled at t_k and its torque held over the step (a
//   digital controller at 1/dt). hold = false: it is evaluated at every RK4 stage (the
//   continuous-time law of the paper's analysis).
// Cost (Eq. 39): F = sum_n w_n int |u_ddot_d,n - u_ddot_n| dt as the sum over the steps of
//   dt * w . |u_ddot_d(t_k) - u_ddot(t_k)| (left rectangle rule), where u_ddot(t_k) is the plant's
//   acceleration under the torque applied from t_k (RK4's first stage); int tau^2 dt likewise.
//   Failure is an outcome: the run ends with a status and F = inf.
//
// One implementation: ClosedLoop below is the loop, one step at a time; simulate is a loop over
// it, and the batch lanes (lanes.hpp) run the same step (cpp/src/loop_kernel.hpp, written once on
// a scalar type) on W runs at once.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "hexapilot/adaptive.hpp"
#include "hexapilot/control.hpp"
#include "hexapilot/pilot.hpp"
#include "hexapilot/trajectory.hpp"

namespace hexapilot {

enum class RunStatus { ok = 0, diverged, error_bound, workspace, singular };
const char* status_name(RunStatus s);

// The most steps a run may take (sample indices are int).
constexpr double kMaxSteps = 2e9;
// A run's time series: ten (n_steps + 1, 6) arrays and the times, in doubles.
constexpr double kSeriesBytesPerSample = (10 * 6 + 1) * sizeof(double);
constexpr double kDefaultMaxSeriesBytes = 1024.0 * 1024.0 * 1024.0;  // 1 GiB

struct LoopSettings {
  double t_span = 4.0;     // [s]
  double dt = 1e-3;        // fixed step [s]; must divide t_span
  bool hold = true;        // sample-and-hold controller (see above)
  bool use_pilot = false;  // pilot block between the real and the seen error
  Pilot pilot;
  bool use_start = false;  // otherwise at rest at the plant's home pose
  Vec6 start_u = Vec6::Zero(), start_u_dot = Vec6::Zero();
  bool saturate = false;                         // clip each crank torque to +-torque_limit
  Vec6 torque_limit = Vec6::Constant(INFINITY);  // [N m]
  double error_bound = 0.5;                      // divergence: max_n w_n |e_n| above this [m]
  bool use_weights = false;                      // otherwise w = [1, 1, 1, r, r, r], r the plant's radius
  Vec6 weights = Vec6::Ones();
  // Only for a run that records its time series: the most memory the series may take (see
  // series_bytes); a longer run is refused before anything is allocated. 1 GiB by default.
  double max_series_bytes = kDefaultMaxSeriesBytes;
};

// Number of steps; throws std::invalid_argument naming the bad setting.
int step_count(const LoopSettings& s);
void validate_settings(const LoopSettings& s);
// The settings a single step reads (all but t_span and max_series_bytes); throws
// std::invalid_argument naming the bad setting.
void validate_step_settings(const LoopSettings& s);
// Bytes of the time series of a run with these settings (n_steps + 1 samples), with
// `estimate_columns` more doubles a sample for an augmented controller's estimates.
double series_bytes(const LoopSettings& s, int estimate_columns = 0);
// Throws std::invalid_argument if the series would exceed s.max_series_bytes, naming the size,
// the limit and how to raise it (simulate checks it before allocating when asked for a series).
void validate_series(const LoopSettings& s, int estimate_columns = 0);
Vec6 cost_weights(const Platform& platform);  // [1, 1, 1, r, r, r]

// Scalars of one run.
struct Metrics {
  double cost = 0.0;                   // F of Eq. 39 [m/s] (inf on failure)
  Vec6 max_error = Vec6::Zero();       // max |e_n| over the samples [m, rad]
  Vec6 rms_error = Vec6::Zero();       // RMS of e_n over the samples [m, rad]
  Vec6 torque_squared = Vec6::Zero();  // int tau_n^2 dt [N^2 m^2 s]
  RunStatus status = RunStatus::ok;
  double failure_time = 0.0;  // [s], when status != ok
  int samples = 0;            // samples completed (n_steps + 1 when ok)
};

// Time series, one row per sample (n_steps + 1 rows; cut at a failure).
struct Series {
  std::vector<double> t;
  RowsX6 u, u_dot, u_ddot, u_d, u_d_dot, u_d_ddot, e_pilot, e_pilot_dot, tau, beta;
  // An augmented controller's state at each sample, before its update there (adaptive.hpp,
  // estimate_count columns; none for CTC and NCT): z = int e dt, theta_hat, or the fuzzy f.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> estimates;
};

// What the controller follows over one step [t_k, t_k + dt]: the desired motion at the sample,
// at the middle and at the end of the step. With hold = true only `start` is read (the
// controller is sampled once); with hold = false the controller is also evaluated at RK4's
// stages, where it sees `middle` (stages 2 and 3, t_k + dt/2) and `end` (stage 4, t_k + dt).
// A non-finite entry ends the run at the first check it trips (a non-finite error is above the
// error bound; a non-finite acceleration makes a non-finite torque: diverged).
struct ReferenceSegment {
  Desired start, middle, end;
  // A trajectory evaluated at t, t + dt/2 and t + dt, as simulate does; stages = false
  // evaluates only `start` (middle and end copy it: enough with hold = true).
  static ReferenceSegment of(const Trajectory& trajectory, double t, double dt, bool stages = true);
  // One sample of a piecewise-quadratic reference whose acceleration is held over the step (the
  // washout's sampled reference, Trajectory::sampled): middle is the quadratic at dt/2; end is
  // the next sample where it is known, else the quadratic's value at dt (the same pose and rate
  // when the samples are exact integrals of the held acceleration; its acceleration is the held
  // one instead of the next sample's).
  static ReferenceSegment held(const Desired& sample, double dt);
  static ReferenceSegment held(const Desired& sample, const Desired& next, double dt);
};

// The most estimates an augmented controller records per sample (adaptive.hpp's estimate_count).
constexpr int kMaxEstimates = 10;

// What one step saw and applied at its sample t_k (one row of a run's Series).
struct LoopSample {
  double t = 0.0;              // t_k [s]
  Vec6 u = Vec6::Zero();       // the plant's pose at t_k [m, rad]
  Vec6 u_dot = Vec6::Zero();   // its rate [m/s, rad/s]
  Vec6 u_ddot = Vec6::Zero();  // its acceleration under tau (RK4's first stage) [m/s^2, rad/s^2]
  Desired desired{Vec6::Zero(), Vec6::Zero(), Vec6::Zero()};  // u_d, u_d_dot, u_d_ddot at t_k
  Vec6 e_seen = Vec6::Zero();      // the error the controller saw (the pilot's output, else u_d - u)
  Vec6 e_seen_dot = Vec6::Zero();  // its rate
  Vec6 tau = Vec6::Zero();         // crank torques applied from t_k [N m] (held over the step if hold)
  Vec6 cos_beta = Vec6::Ones();    // cos and sin of the crank angles at t_k
  Vec6 sin_beta = Vec6::Zero();
  std::array<double, kMaxEstimates> estimates{};  // an augmentation's state at t_k, before its update
  Vec6 crank_angles() const;                      // beta at t_k [rad] (atan2 of the above)
};

// The closed loop one step at a time: the plant (RK4 on Eq. 24), the controller and the pilot,
// advanced from sample k to k + 1 by step() with the reference over that step, for a caller that
// has the reference one sample at a time (a streaming pipeline, a real-time computer at 1/dt).
// simulate is the loop over it, and its metrics are the ones of Metrics below.
//
// The contract:
// - Construction copies the plant, the controller and the settings (a snapshot: later changes to
//   them do not reach the loop), validates the settings a step reads (validate_step_settings:
//   std::invalid_argument naming the setting; t_span is not used) and allocates the pilot's delay
//   line. After that nothing allocates and nothing throws: step and finish return a status.
// - reset() starts a run at the settings' start state (use_start) or at rest at the plant's home
//   pose, at t = 0 with sample index 0, zero metrics and a fresh controller and pilot (the pilot's
//   history starts from the first sample's error); reset(u, u_dot) starts from the given state
//   (std::invalid_argument unless finite). The constructor resets.
// - step(segment) takes sample k at t_k = k dt (the real error, what the controller sees, the
//   error bound, the torque, the plant's acceleration, the metrics, sample()), then integrates
//   to t_{k+1} and advances the controller's state. finish(desired) takes the last sample of a
//   run without a step after it (only its errors enter the metrics, as the last row of simulate).
// - A failure (diverged, error_bound, workspace, singular) ends the run: status() and
//   failure_time() say what and when (t_k, t_k + dt/2 or t_k + dt, the RK4 stage at fault), the
//   state stays where it was, and step and finish return the status without doing anything until
//   the next reset. So do they after finish.
// - After step or finish: pose()/rates() are the state at the current time (t_{k+1} after a step,
//   t_k after finish or a failure), sample() what the step saw and applied at t_k (valid when
//   samples() > 0), metrics() the metrics of the samples taken so far (cost inf after a failure).
class ClosedLoop {
 public:
  ClosedLoop(const Platform& plant, const Controller& controller, const LoopSettings& settings);
  ~ClosedLoop();
  ClosedLoop(ClosedLoop&&) noexcept;
  ClosedLoop& operator=(ClosedLoop&&) noexcept;

  void reset();
  void reset(const Vec6& u, const Vec6& u_dot);
  RunStatus step(const ReferenceSegment& segment);
  RunStatus finish(const Desired& desired);

  long sample_index() const;  // k: the current time is k dt
  double time() const;        // k dt [s]
  const Vec6& pose() const;   // u at the current time [m, rad]
  const Vec6& rates() const;  // u_dot [m/s, rad/s]
  int samples() const;        // samples taken (the rows of a series)
  const LoopSample& sample() const;
  RunStatus status() const;
  double failure_time() const;  // [s], when status() != ok
  bool finished() const;        // finish() was called (or the run failed)
  Metrics metrics() const;
  std::string message() const;  // "<status> at t = <time> s", or "" while ok (formats a string)
  int estimate_count() const;   // the entries of sample().estimates in use

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One closed-loop run: ClosedLoop from the settings' start over the trajectory's segments, n_steps
// steps and the last sample. `series` and `message` may be null (the batch path). No allocation
// inside a step; the pilot's delay line and the series are allocated once before the loop (after
// validate_series when a series is asked for). Throws std::invalid_argument for bad settings.
Metrics simulate(const Platform& plant, const Controller& controller, const Trajectory& trajectory,
                 const LoopSettings& settings, Series* series = nullptr, std::string* message = nullptr);

bool same_params(const Params& a, const Params& b);

}  // namespace hexapilot
