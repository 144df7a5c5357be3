// Model-predictive motion cueing: a washout that minimises the pilot's perceived error over a
// horizon, subject to the platform's real workspace, by solving one quadratic program (QP) per
// control period (docs/cueing.md, "Model-predictive cueing"; after Dagdelen et al. 2009, Fang and
// Kemeny 2012, Bruschetta et al. 2017, Katliar et al. 2017).
//
// Frames and samples as in washout.hpp: inputs are the aircraft's specific force f and angular
// velocity w at the pilot's head, pilot's frame (x forward, y left, z up; trim is f = (0, 0, +g));
// the output is the platform's reference pose u = [X Y Z theta phi psi] with its rate and its
// acceleration held over the sample, so that Trajectory::sampled of the output is exactly the plan.
//
// The prediction model (continuous time, exactly discretised with the inputs held over each step):
//   platform:  u'' = a, the commanded pose acceleration (a double integrator per pose axis);
//   head:      the specific force and angular velocity at the head point h, linearised about
//              neutral: f - g e_z = X'' + alpha x h + g (-theta, phi, 0), w = (phi', theta', psi'),
//              alpha = (phi'', theta'', psi''), plus the exact head motion's departure from that
//              line along the previous plan (head_motion below), so that the tilt's full effect on
//              the specific force is predicted to first order about the plan;
//   perception: the otolith and canal models of vestibular.hpp, driven by the difference between
//              the platform's and the aircraft's head motion (the models are linear, so their
//              states' difference is the perceived error's state).
// The cost over the horizon, in units a threshold gives meaning to (tau_j the step lengths):
//   J = sum_j tau_j [ sum_c w_e,c (e_c / theta_c)^2 + sum_i w_p,i (du_i / r_i)^2 + w_v,i (u'_i / r_i)^2 ]
//     + sum_b tau_b sum_i w_a,i (a_i / alpha_i)^2 + sum_b sum_i w_j,i ((a_b,i - a_b-1,i) / alpha_i)^2
// with e the perceived error per channel (x, y, z, roll, pitch, yaw), theta_c its threshold,
// du = u - home, r_i the pure-axis range of pose axis i (workspace_ranges, the smaller side; a
// velocity term in ranges per second), alpha_i an acceleration scale (the force threshold for
// X, Y, Z; the rotation threshold per second for the angles), a_b the acceleration of input block b
// and a_-1 the acceleration applied last.
// Constraints: the accelerations within +-acceleration_limit; at every node of the horizon:
//   workspace: each leg's reach ratio kappa_n(u) (leg_reach below: +-1 where the leg is stretched or
//              folded, the edge of the workspace), linearised about the previous plan's pose at
//              that node, within +-(1 - workspace_margin); soft, with an exact (L1) penalty on a
//              slack per leg, so that the QP is always feasible and the bound holds whenever it can
//              (the tilt-rate rows can conflict with it after a violent input);
//   cranks:    each crank angle beta_n(u) (crank_angles below), linearised the same way, within
//              1 - workspace_margin of its travel from home to each stop (Limits, the envelope's
//              crank-angle share, envelope.hpp), soft on the same slacks; the legs' reach alone let
//              plans reach poses where the cranks were past their stops and the loop singular;
//   tilt rate: theta' and phi' within [min(0, w_a) - tilt_rate_limit, max(0, w_a) + tilt_rate_limit],
//              w_a the aircraft's pitch (roll) rate: a rotation the aircraft does not make stays
//              below the rotation threshold, any share of the aircraft's own rotation is allowed
//              (a rate outside the band at a solve's start, after a safe command, is given 0.5 s
//              to come back).
// A solve starts only from inside: a leg beyond 1 - workspace_margin / 2 or a crank past its stop is
// an infeasible start.
// Structure: the first step is one control period T_c (what is applied before the next solve),
// then horizon_steps steps of prediction_step, the inputs after the first held over block_steps
// steps each (move blocking). The QP is condensed (the inputs are its only variables): its Hessian
// is constant and computed once; each solve updates the gradient (from the state and the aircraft's
// future) and the workspace rows, and warm-starts ProxQP (proxsuite's dense solver) from the last
// solution.
//
// The aircraft's future over the horizon: held constant at the current sample (what a real-time
// computer knows), or the recorded future (the upper bound of a recorded run, "look-ahead").
//
// Use, one sample at a time (no allocation after construction; statuses, not exceptions):
//   MpcWashout mpc(platform, params, dt, head);   // validates; throws std::invalid_argument naming the field
//   mpc.reset(f0, w0);                             // the aircraft's trim: the platform tilted to cue f0
//   for each sample k (t_k = k dt):
//     MpcSample s;
//     MpcStatus st = mpc.step(f_k, w_k, s);       // or mpc.step(f_k, w_k, future, s)
//     // s.u, s.u_dot at t_k and s.u_ddot held over [t_k, t_k + dt): the loop's reference sample
// A QP is solved on the samples where k is a multiple of control_period / dt; between them the
// plan's first block continues. A solver failure or a start outside the constraints gives the
// safe command (a critically damped decay to the neutral pose at fallback_frequency) and a status,
// counted in counters().
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hexapilot/cueing.hpp"
#include "hexapilot/kinematics.hpp"
#include "hexapilot/params.hpp"
#include "hexapilot/types.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

struct MpcParams {
  // Timing and structure of the horizon.
  double control_period = 0.01;  // T_c: one QP per control period [s] (a multiple of the sample dt)
  double prediction_step = 0.1;  // h_p: the prediction's step after the first [s] (>= control_period)
  int horizon_steps = 15;        // N_p: horizon T_c + N_p h_p [s]
  int block_steps = 1;           // inputs after the first held over this many prediction steps [-]
  // Cost weights (>= 0; see the cost above).
  Vec6 perceived_weight = Vec6::Ones();  // w_e per channel, some > 0
  // w_p per pose axis [1/s]: 3 on X, Y, Z (1 let a look-ahead run on the turns reach poses where
  // the loop turned singular), 0.3 on the tilts (0.1 let a sustained surge drive X to 130 % of its
  // range); docs/cueing.md, "Model-predictive cueing", the defaults measured.
  Vec6 position_weight = (Vec6() << 3, 3, 3, 0.3, 0.3, 1).finished();
  Vec6 velocity_weight = Vec6::Constant(0.1);       // w_v [s]
  Vec6 acceleration_weight = Vec6::Constant(0.01);  // w_a [1/s]
  Vec6 jerk_weight = Vec6::Constant(0.01);          // w_j [-]
  // Constraints.
  // |a_i| per pose axis [m/s^2, rad/s^2], > 0 (inf for none): what the actuators are asked for, and
  // a bound on the speed between the nodes where the workspace is checked.
  Vec6 acceleration_limit = (Vec6() << 5, 5, 5, 3, 3, 3).finished();
  bool workspace_constraints = true;  // false: an unbounded workspace (for tests and studies)
  double workspace_margin =
      0.05;  // |kappa_n| and each crank's share of its travel <= 1 - margin, in (0, 1) [-]
  // The classical washout's (WashoutParams), below the roll and pitch thresholds [rad/s], > 0.
  double tilt_rate_limit = WashoutParams().tilt_rate_limit;
  // The aircraft's future: false holds the current sample over the horizon; true uses the future
  // given to step() (the batch run passes the recorded samples).
  bool lookahead = false;
  // Solver (ProxQP) and the safe command.
  int max_iterations = 100;         // ProxQP's outer iterations (50 inner each) [-], >= 1
  double tolerance = 1e-6;          // ProxQP's eps_abs on the scaled problem [-], > 0
  double fallback_frequency = 1.0;  // w_f of the decay to neutral after a failure [rad/s], > 0
};

// The size of the QP a parameter set makes, and the largest the solve-time budget allows: a dense
// solve within 2 ms at p99 on the reference machine (bench/bench_mpc.py, docs/cueing.md).
struct MpcSize {
  int steps;        // prediction steps (the first of T_c, then horizon_steps)
  int blocks;       // input blocks
  int variables;    // 6 per block, and 12 slacks of the legs' rows (with workspace_constraints)
  int constraints;  // 6 legs' reach, 6 cranks and 2 tilt rates per node
  double horizon;   // [s]
};
MpcSize mpc_size(const MpcParams& p);
constexpr int kMpcMaxVariables = 120;    // 20 input blocks
constexpr int kMpcMaxConstraints = 320;  // 22 nodes

// Throws std::invalid_argument naming the field, e.g. "mpc.jerk_weight_x must be >= 0, got -1", or
// "mpc.horizon_steps: 40 steps of 1 make 246 QP variables, more than the 120 the 2 ms solve budget
// allows (raise block_steps or prediction_step)".
void validate_mpc(const MpcParams& p);
// The parameters as a flat list (for bindings, reports and command-line settings), per-axis fields
// expanded (perceived_weight_x .. _yaw, position_weight_x .. _psi, ...); integers and flags as
// numbers. from_vector refuses a fractional integer or a flag other than 0 or 1 naming the field;
// then call validate_mpc.
constexpr int kMpcParameters = 47;
const std::vector<std::string>& mpc_parameter_names();
void mpc_to_vector(const MpcParams& p, double* out);
MpcParams mpc_from_vector(const double* v);

enum class MpcStatus {
  ok = 0,            // the QP was solved (or no solve was due on this sample)
  solver_failed,     // ProxQP did not converge: the safe command
  infeasible_start,  // the state was already outside the constraints: the safe command
};
const char* mpc_status_name(MpcStatus s);  // "ok", "solver_failed", "infeasible_start"

// One reference sample: the pose at t_k, its rate, and the acceleration held over [t_k, t_k + dt).
struct MpcSample {
  Vec6 u, u_dot, u_ddot;
};

// The aircraft's future from the current sample on (row k: t_k + k dt), row-major (samples x 3)
// force [m/s^2] and rate [rad/s]; beyond `samples` the last row is held.
struct AircraftFuture {
  const double* force = nullptr;
  const double* rate = nullptr;
  int samples = 0;
};

struct MpcCounters {
  long solves = 0;             // QPs attempted
  long solver_failures = 0;    // solves that gave the safe command
  long infeasible_starts = 0;  // solves skipped because the start was outside the constraints
  long iterations = 0;         // ProxQP iterations, summed
  int last_iterations = 0;
  int last_solver_status = 0;    // ProxQP's QPSolverOutput of the last solve (0 solved, 1 iteration limit,
                                 // 2 primal infeasible, 4 dual infeasible; -1 no solve)
  long cold_restarts = 0;        // solves retried from a cold start (and then solved or failed)
  double last_solve_time = 0.0;  // wall time of the last solve, building the QP included [s]
  double last_solve_cpu_time = 0.0;  // the same in the thread's CPU time (no preemption) [s]
  double max_solve_time = 0.0;       // wall [s]
};

// A washout of the cueing pipeline (washout.hpp's Washout interface): reset(sample 0) is the trim,
// step(sample k + 1) returns sample k's reference (the MPC solves with what is known at t_k: sample
// k, or with look-ahead the recorded future of set_recording; sample k + 1 is only kept for the next
// step), finish() returns the last sample's. The status of the last solve: last_status().
class MpcWashout final : public Washout {
 public:
  // dt: the sample period of step() [s]; head: the head point in the platform's frame [m].
  MpcWashout(const Platform& platform, const MpcParams& params, double dt, const Vec3& head);
  ~MpcWashout();
  MpcWashout(MpcWashout&&) noexcept;
  MpcWashout& operator=(MpcWashout&&) noexcept;
  MpcWashout(const MpcWashout&) = delete;
  MpcWashout& operator=(const MpcWashout&) = delete;

  // The Washout interface (see above). reset(first) is reset(first.force, first.rate) and returns
  // non_finite_input for a non-finite sample instead of throwing.
  StageStatus reset(const AircraftSample& first) override;
  StageStatus step(const AircraftSample& next, Desired& out) override;
  StageStatus finish(Desired& out) override;
  const Vec6& next_pose() const override;
  int emitted() const override;
  // tilt_target the static tilt of the aircraft's force; tilt and tilt_rate the reference's (theta,
  // phi) from home; force_scaled the aircraft's force (the MPC does not scale it).
  const WashoutTrace* trace() const override;
  std::unique_ptr<Washout> clone() const override;
  MpcStatus last_status() const;
  // The motion computer's use (docs/online.md): the Washout interface's failure() of the last
  // sample (solver_failed: failed, infeasible_start: infeasible, a plan not given: late).
  WashoutFailure failure() const override;

  // --- The solve apart from the stepping, for a solve on a thread of its own (motion_mpc.hpp) ---
  // What a solve starts from: the reference's pose and rate, the acceleration applied last, the
  // perceived error's filter state, and the aircraft's sample the horizon holds.
  static constexpr int kFilterStates = 15;
  struct Start {
    Vec6 u = Vec6::Zero(), u_dot = Vec6::Zero(), a_prev = Vec6::Zero();
    double e[kFilterStates] = {};
    Vec3 force = Vec3::Zero(), rate = Vec3::Zero();
  };
  // A solve's first block: the acceleration applied over the control period (the safe command's
  // after a failure), its status and cost.
  struct Plan {
    Vec6 a = Vec6::Zero();
    MpcStatus status = MpcStatus::ok;
    double solve_time = 0.0, solve_cpu_time = 0.0;  // wall and thread CPU time [s]
    int iterations = 0;
  };
  // External plans: step() does not solve; at a solve sample it applies the plan given last
  // (give_plan, taken once), or without one its safe command, reported late (failure()).
  void set_external_plans(bool on);
  void give_plan(const Plan& plan);
  // The start of the solve due `samples` samples from now: the state advanced with the current
  // acceleration held, the perceived error with the aircraft's sample (force, rate) held.
  void predicted_start(int samples, const Vec3& force, const Vec3& rate, Start& out) const;
  // A solve from `start` (this washout's state set from it; its warm start and last plan kept).
  void solve_from(const Start& start, Plan& out);
  int samples_per_solve() const;
  // The recorded aircraft motion (row-major samples x 3, not copied: it must outlive the run) from
  // which a washout with params.lookahead takes its future at each sample; null for none (the
  // current sample is then held over the horizon).
  void set_recording(const double* force, const double* rate, int samples);

  // The aircraft's trim (f0, w0): the platform at home tilted so that its head feels f0's direction
  // (theta = -asin(f_x / g), phi = asin(f_y / (g cos theta))), at rest, the perceived error's
  // filters in steady state. Clears the counters. Finite input required (else std::invalid_argument).
  void reset(const Vec3& force, const Vec3& rate);
  // One sample (see the top of this header). Non-finite input gives the safe command and
  // solver_failed; nothing throws.
  MpcStatus step(const Vec3& force, const Vec3& rate, MpcSample& out);
  MpcStatus step(const Vec3& force, const Vec3& rate, const AircraftFuture& future, MpcSample& out);

  const MpcCounters& counters() const;
  const MpcParams& params() const;
  MpcSize size() const;
  const Vec6& ranges() const;  // r_i of the cost: the smaller side of workspace_ranges [m, rad]
  // The last plan (for inspection and tests): node times from the last solve [s], and the pose and
  // rate at each node [m, rad, /s]; `steps` + 1 entries, the first the solve's start.
  void plan(std::vector<double>& t, RowsX6& u, RowsX6& u_dot) const;

  // The QP of the last solve (for tests against an independent solver): minimise
  // 1/2 z^T H z + g^T z subject to l <= C z <= u and lb <= z <= ub, z the stacked block
  // accelerations, then (with workspace_constraints) the legs' slacks s+ (6) and s- (6).
  struct Qp {
    Eigen::MatrixXd H, C;
    Eigen::VectorXd g, l, u, lb, ub, z;  // z: ProxQP's solution
  };
  Qp last_qp() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Each leg's reach ratio at pose u: kappa_n = (|d_n|^2 + l^2 - l'^2) / (2 l rho_n), d_n the base
// joint to the platform joint, rho_n the length of its projection on the crank's plane. The leg
// closes (inverse kinematics exists) iff |kappa_n| <= 1; +-1 where the crank tip's circle just
// touches the rod's sphere (stretched or folded). `gradient` (optional): d kappa_n / d u, row n.
Vec6 leg_reach(const Platform& platform, const Vec6& u, Mat6* gradient = nullptr);

// The crank angles beta_n at pose u (inverse kinematics) and, optionally, d beta_n / d u (row n:
// the beta row of -A_vn^-1 A_un, Eq. 20, the same map that takes u_dot to beta_dot). Returns false
// (beta and gradient untouched) where some leg cannot close.
bool crank_angles(const Platform& platform, const Vec6& u, Vec6& beta, Mat6* gradient = nullptr);

// The static tilt whose gravity the head feels along f (the trim's tilt coordination):
// theta = -asin(f_x / g), phi = asin(f_y / (g cos theta)), each ratio clipped to [-1, 1] [rad].
void static_tilt(const Vec3& force, double gravity, double& theta, double& phi);

// The specific force f and angular velocity w at a head point h fixed in the platform's frame, in
// the pilot's frame, for the pose u, its rate and acceleration: f = R_p^T (a_h + g e_z),
// w = R_p^T omega (hexapilot.cueing.head_motion's formulas, Eq. A5).
void head_motion(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, const Vec3& head, double gravity,
                 Vec3& force, Vec3& rate);

// The MPC over a recorded series (n + 1 samples at dt, row-major (n + 1) x 3 force and rate): reset
// to the first sample, then step() on every sample, with the recorded future when
// params.lookahead. Throws std::invalid_argument for bad parameters or input (naming it); the
// statuses are counted, never thrown.
struct MpcSeries {
  RowsX6 u, u_dot, u_ddot;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> tilt_target;  // static_tilt of each sample
  std::vector<double> solve_times;                                        // per solve, wall time [s]
  std::vector<double> solve_cpu_times;  // per solve, the thread's CPU time [s]
  std::vector<int> iterations;          // per solve
  std::vector<int> statuses;            // per solve, MpcStatus
  MpcCounters counters;
};
void run_mpc_washout(const Platform& platform, const MpcParams& params, double dt, const Vec3& head,
                     const double* force, const double* rate, int samples, MpcSeries& out);

}  // namespace hexapilot
