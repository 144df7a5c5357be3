// The classical washout (Reid and Nahon; Nahon and Reid 1990, J. Guidance 13(2), doi 10.2514/3.20557):
// the aircraft's specific force and angular velocity at the pilot's head become the platform's
// reference pose u_d with its first and second derivatives, sampled at the loop's step.
//
// Frames (docs/cueing.md): inputs are in the pilot's frame on the platform (x forward, y left,
// z up; a level, unaccelerated aircraft gives f = (0, 0, +g)); the output is the platform pose
// u = [X Y Z theta phi psi] of the inertial frame (Z up), R_p = Ry(theta) Rx(phi) Rz(psi), whose
// body frame is the pilot's frame.
//
// Channels, per step k (t_k = k dt):
//   scaled, limited:  f~ = g e_z + clamp(s_f (f - g e_z), +-f_lim),   w~ = clamp(s_w w, +-w_lim)
//   translational:    a_in = R_p f~ - g e_z (inertial), then the third-order high-pass
//                     a_p = [s^2 / (s^2 + 2 zeta w_n s + w_n^2)] [s / (s + w_b)] a_in per axis;
//                     the platform's position is a_p integrated twice, i.e. p = s / den(s) a_in, so
//                     a sustained a_in leaves p -> 0 (return to neutral).
//   tilt coordination: a second-order low-pass of f~_x, f~_y (w_lp, zeta_lp), the tilt targets
//                     theta_t = -asin(f_lp,x / g), phi_t = +asin(f_lp,y / g) limited to +-tilt_limit,
//                     followed by a critically damped tilt servo whose rate is limited to
//                     +-tilt_rate_limit (the rate limit holds exactly, see washout.cpp).
//   rotational:       the scaled rates turned into Euler-angle rates, W = E^-1 R_p w~, high-passed
//                     with s^2 / (s^2 + 2 zeta_r w_r s + w_r^2) and integrated: beta_hp = s / den W,
//                     so a sustained rate leaves the angle -> 0. It is added to the tilt.
// Discretisation: every channel ends in a double integrator whose acceleration is computed at t_k
// and held over [t_k, t_k+1); pose and velocity are its exact integrals. The reference handed to
// the loop (Trajectory::sampled) is that piecewise quadratic, so the derivatives are exactly those
// of the pose commanded.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hexapilot/trajectory.hpp"
#include "hexapilot/types.hpp"

namespace hexapilot {

// Parameters, per axis where the literature tunes per axis. Translational axes x, y, z; rotational
// axes roll (about x), pitch (about y), yaw (about z) of the pilot's frame. All SI.
struct WashoutParams {
  // Defaults: for the default (small) platform, chosen so that every shipped manoeuvre stays
  // inside its workspace (docs/cueing.md, "Defaults"); the published full-scale starting points
  // are w_n = 2.5 rad/s and a tilt low-pass of 5 rad/s, zeta = 1 (shoarai/WashoutFilter,
  // example/SampleWashoutFilter.cpp; docs/cueing.md).
  Vec3 force_scale = Vec3::Constant(0.5);    // s_f, on f - g e_z [-]
  Vec3 force_limit = Vec3::Constant(2.0);    // f_lim on the scaled deviation [m/s^2]
  Vec3 hp_frequency = Vec3(4.0, 4.0, 5.0);   // w_n of the 2nd-order high-pass [rad/s]
  Vec3 hp_damping = Vec3::Constant(1.0);     // zeta [-]
  Vec3 hp_break = Vec3(1.0, 1.0, 2.0);       // w_b of the 1st-order high-pass [rad/s]
  double tilt_frequency = 2.0;               // w_lp of the tilt low-pass [rad/s]
  double tilt_damping = 1.0;                 // zeta_lp [-]
  double tilt_limit = 0.174533;              // |theta_t|, |phi_t| <= 10 deg [rad]
  double tilt_rate_limit = 0.0349066;        // 2 deg/s, below the roll and pitch thresholds [rad/s]
  double tilt_servo_time = 0.1;              // 1 / k_r of the tilt servo [s] (>= dt)
  Vec3 rate_scale = Vec3::Constant(0.5);     // s_w (roll, pitch, yaw) [-]
  Vec3 rate_limit = Vec3::Constant(0.5);     // w_lim [rad/s]
  Vec3 rot_frequency = Vec3::Constant(1.0);  // w_r of the rotational high-pass [rad/s]
  Vec3 rot_damping = Vec3::Constant(1.0);    // zeta_r [-]
};

// The parameters as a flat vector (genes for tuning): names, bounds and conversions, in one order.
constexpr int kWashoutParameters = 32;
const std::array<const char*, kWashoutParameters>& washout_parameter_names();
// [lower, upper] of parameter i for validation (upper may be inf); lower bounds are exclusive for
// frequencies, dampings, limits and the servo time (must be > 0) and inclusive for scales (>= 0).
void washout_parameter_bounds(int i, double& lower, double& upper, bool& lower_inclusive);
void washout_to_vector(const WashoutParams& w, double* out);
WashoutParams washout_from_vector(const double* v);  // then call validate_washout
// Throws std::invalid_argument naming the field, e.g. "washout.hp_frequency_x must be > 0 rad/s, got -1".
void validate_washout(const WashoutParams& w);

// --- The stages' shared vocabulary (pipeline.hpp chains them) -----------------------------------

// One sample of the aircraft's motion at the pilot's head, pilot's frame (x forward, y left, z up).
struct AircraftSample {
  Vec3 force = Vec3::Zero();  // specific force f [m/s^2]
  Vec3 rate = Vec3::Zero();   // angular velocity (roll, pitch, yaw) [rad/s]
};

// What the classical washout computes beside the reference, per sample.
struct WashoutTrace {
  Vec3 force_scaled = Vec3::Zero();  // f~ (pilot's frame) [m/s^2]
  double tilt_target[2] = {0.0, 0.0}, tilt[2] = {0.0, 0.0}, tilt_rate[2] = {0.0, 0.0};  // (theta, phi)
};

// The outcome of one step of a stage. A refused step leaves the stage's state as it was.
enum class StageStatus {
  ok = 0,
  non_finite_input,  // the input has a NaN or an infinity (the step is refused)
  not_reset,         // step before reset
  finished,          // step or finish after finish
};
const char* stage_status_name(StageStatus s);

// A failure of a washout's own behind the sample it returned (Washout::failure()).
enum class WashoutFailure : uint8_t {
  none = 0,
  failed,      // its solver failed (the sample is the washout's own safe command)
  infeasible,  // its start was outside its constraints (the same)
  late,        // its solve missed its time budget (a solve on a thread of its own)
};

// A washout as the pipeline steps it: one aircraft sample in, one reference sample out (a Desired of
// trajectory.hpp: the pose u_d(t_k) commanded, its rate, and the acceleration held over
// [t_k, t_k+1), of which pose and rate are the exact integrals), with a latency of one sample. reset(sample
// 0) puts the filters in steady state (trim); step(sample k + 1) returns sample k's reference (the classical
// washout's rotational channel takes the rate's derivative over [t_k, t_k+1) from the next sample); finish()
// returns the last sample's reference (no next sample: that derivative is zero) and ends the run. No
// allocation in reset, step, finish.
class Washout {
 public:
  virtual ~Washout() = default;
  virtual StageStatus reset(const AircraftSample& first) = 0;
  virtual StageStatus step(const AircraftSample& next, Desired& out) = 0;
  virtual StageStatus finish(Desired& out) = 0;
  // The pose u_d of the sample the next step or finish returns (known before its acceleration).
  virtual const Vec6& next_pose() const = 0;
  // Samples returned since reset.
  virtual int emitted() const = 0;
  // The trace of the sample returned last, or null for a washout that keeps none.
  virtual const WashoutTrace* trace() const { return nullptr; }
  // Whether the sample returned last stands in for a failure of the washout's own (a solver that
  // failed, answered by a safe command of its own); the motion computer then falls back to its
  // own safe command (docs/online.md, "Washout failures"). Offline runs keep the sample.
  virtual WashoutFailure failure() const { return WashoutFailure::none; }
  // A copy in its current state (for one pipeline per thread or lane).
  virtual std::unique_ptr<Washout> clone() const = 0;
};

// The classical washout of the comment at the top, as a stage. Constructed from validated
// parameters (std::invalid_argument naming the field, a dt <= 0 or above tilt_servo_time, a
// gravity <= 0), stepped without allocation.
class ClassicalWashout final : public Washout {
 public:
  ClassicalWashout(const WashoutParams& params, const Vec6& home, double gravity, double dt);
  StageStatus reset(const AircraftSample& first) override;
  StageStatus step(const AircraftSample& next, Desired& out) override;
  StageStatus finish(Desired& out) override;
  const Vec6& next_pose() const override { return pose_; }
  int emitted() const override { return k_; }
  const WashoutTrace* trace() const override { return &trace_; }
  std::unique_ptr<Washout> clone() const override { return std::make_unique<ClassicalWashout>(*this); }
  const WashoutParams& params() const { return w_; }
  double dt() const { return h_; }

 private:
  Vec3 scaled_force(const AircraftSample& s) const;
  Vec3 scaled_rate(const AircraftSample& s) const;
  void target(double x, double x_dot, double sign, double& ang, double& ang_dot) const;
  void emit(const Vec3& dw, Desired& out);  // sample k's reference with the rate's derivative dw
  void advance();                           // every integrator over [t_k, t_k+1)
  void update_pose();                       // the pose at t_k, R_p and E there

  WashoutParams w_;
  Vec6 home_;
  double g_, h_;
  // Constants: the translational denominators, the rotational high-pass, the tilt servo.
  Vec3 d2_, d1_, d0_, r1_, r0_;
  double k_r_, k_th_, s_lim_;
  // State at sample k: translational (z, p, v), low-pass (lx, lxd), tilt, rotational (hb, hb_dot),
  // the scaled inputs of sample k, and the last sample's accelerations (held over the step).
  Vec3 z_ = Vec3::Zero(), p_ = Vec3::Zero(), v_ = Vec3::Zero(), hb_ = Vec3::Zero(), hb_dot_ = Vec3::Zero();
  double lx_[2] = {0.0, 0.0}, lxd_[2] = {0.0, 0.0}, tilt_[2] = {0.0, 0.0}, tilt_dot_[2] = {0.0, 0.0};
  Vec3 fk_ = Vec3::Zero(), wk_ = Vec3::Zero();
  Vec3 a_ = Vec3::Zero(), ra_ = Vec3::Zero();
  double la_[2] = {0.0, 0.0}, ta_[2] = {0.0, 0.0};
  Vec6 pose_ = Vec6::Zero();
  Mat3 R_p_ = Mat3::Identity(), E_ = Mat3::Identity();
  WashoutTrace trace_;
  int k_ = 0;
  bool started_ = false, done_ = false;
};

// Output series, one row per sample t_k = k dt, k = 0..n (allocated once by run_washout).
struct WashoutSeries {
  RowsX6 u, u_dot, u_ddot;  // reference pose u_d and its derivatives [m, rad, /s, /s^2]
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> force_scaled;  // f~ (pilot frame) [m/s^2]
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> tilt_target;   // (theta_t, phi_t) [rad]
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> tilt;          // tilt (theta, phi) [rad]
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> tilt_rate;     // its rate [rad/s]
};

// Run the washout (ClassicalWashout, stepped) over n + 1 samples of the aircraft's specific force and angular
// velocity at the pilot's head, pilot's frame, sampled at dt: `force` and `rate` are row-major (n + 1) x 3
// [m/s^2, rad/s]. `home` is the neutral pose, `gravity` g [m/s^2]. Filters start in steady state
// for the first sample (the aircraft is taken to be in trim before t = 0), so the first pose may
// carry a tilt and the rates are zero there. Throws std::invalid_argument for bad parameters, a dt
// <= 0 or above tilt_servo_time, fewer than two samples, or non-finite input (naming the sample).
void run_washout(const WashoutParams& w, const Vec6& home, double gravity, double dt, const double* force,
                 const double* rate, int samples, WashoutSeries& out);

// The reference as a Trajectory of kind `sampled` (piecewise quadratic, see trajectory.hpp).
Trajectory washout_trajectory(const WashoutSeries& s, double dt);

}  // namespace hexapilot
