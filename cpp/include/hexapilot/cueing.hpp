// The stages of the cueing pipeline after the platform (pipeline.hpp chains them): the motion at
// the pilot's head, the metrics of a run accumulated one sample at a time, the pose axis that ran
// out when a run fails, and the pure-axis workspace ranges the metrics are shares of
// (docs/cueing.md, "What the pilot perceives" and "Metrics and the cost").
//
// Compiled without floating-point contraction (cueing.cpp, CMakeLists.txt), as vestibular.cpp.
#pragma once

#include <array>
#include <string>

#include "hexapilot/params.hpp"
#include "hexapilot/vestibular.hpp"

namespace hexapilot {

// Pose axes of u, in order, as the metrics and messages name them.
constexpr int kPoseAxes = 6;
const std::array<const char*, kPoseAxes>& pose_axis_names();  // "x (surge)", ..., "psi (yaw)"

// Pure-axis ranges about home: row i = [lower < 0, upper > 0] of pose axis i [m or rad].
using AxisRanges = Eigen::Matrix<double, kPoseAxes, 2, Eigen::RowMajor>;

// The ranges by bisection on inverse kinematics along each axis of u alone (up to 1 m or 1 rad),
// to `tolerance` [m or rad] (> 0, else std::invalid_argument). A combined pose can leave the
// workspace earlier. Throws std::invalid_argument if the home pose itself is outside it.
AxisRanges workspace_ranges(const Platform& platform, double tolerance = 1e-4);
// std::invalid_argument naming the axis unless every lower bound is < 0 and every upper > 0.
void validate_ranges(const AxisRanges& ranges);

// The default head point in the platform's frame: above its centre [m].
inline Vec3 default_head() { return Vec3(0.0, 0.0, 0.25); }

// The platform's motion at a head point h fixed in its frame: with R_p = Ry(theta) Rx(phi) Rz(psi),
// omega = E beta_dot and alpha = E beta_ddot + E_dot beta_dot (Eq. A5),
//   a_h = X_ddot + alpha x (R_p h) + omega x (omega x (R_p h)),
// the specific force f = R_p^T (a_h - g) (g = (0, 0, -g)) and the angular velocity R_p^T omega, both
// in the pilot's frame. Stateless; no allocation.
class HeadMotion {
 public:
  HeadMotion(const Vec3& head, double gravity);  // std::invalid_argument for non-finite values, g <= 0
  void evaluate(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, Vec3& force, Vec3& rate) const;
  // The same given R_p and E at u (kinematics.hpp's platform_rotation, or the loop's own at the
  // sample): what evaluate computes after them.
  void evaluate(const Mat3& R, const Mat3& E, const Vec6& u_dot, const Vec6& u_ddot, Vec3& force,
                Vec3& rate) const;
  const Vec3& head() const { return head_; }

 private:
  Vec3 head_;
  double g_;
};

// The metrics of a run (docs/cueing.md): per perceived channel (x, y, z, roll, pitch, yaw) with p_a
// the aircraft's and p_s the platform's perceived series, theta the thresholds and c = p - p(0) the
// cues:
//   rms_error = sqrt(mean((p_s - p_a)^2)) / theta [thresholds];
//   false_cue_time = dt * #{k : |c_s| > theta and (|c_a| <= theta or sign c_s != sign c_a)} [s];
//   correlation = Pearson's of p_s and p_a (NaN when |c_a| never exceeds theta, 0 when p_s is
//     constant);
// per pose axis the workspace share max(max(u - home) / upper, min(u - home) / lower), per crank
// the peak |tau|, the duration (samples - 1) dt, and
//   cost = mean over the channels of (rms_error + false_cue_time / max(duration, dt)), inf unless ok.
// A run of fewer than two samples has no perception: rms_error and false_cue_time 0, correlation NaN.
struct CueingMetrics {
  Vec6 rms_error = Vec6::Zero(), false_cue_time = Vec6::Zero(), correlation = Vec6::Zero();
  Vec6 workspace_used = Vec6::Zero();  // per pose axis [-]
  Vec6 peak_torque = Vec6::Zero();     // per crank [N m]
  double duration = 0.0;               // [s]
  double cost = 0.0;
  int samples = 0;
};

// What a CueingScore accumulates: every metric, or only what the cost reads (the rms errors and
// the false-cue times: the tuning's batch, which keeps nothing else; its other metrics stay zero
// and its correlations NaN).
enum class ScoreScope { all, cost };

// The metrics accumulated one sample at a time, in constant memory: compensated sums (Neumaier)
// for the mean square errors, and Welford's updates of the cues' means and co-moments for the
// correlation (stable where the two-pass formula is, whatever the trim). No allocation.
class CueingScore {
 public:
  // std::invalid_argument for a dt that is not > 0, a non-finite home, ranges validate_ranges refuses.
  CueingScore(const Vec6& home, const AxisRanges& ranges, double dt, ScoreScope scope = ScoreScope::all);
  void reset();
  // One sample: the aircraft's and the platform's perceived channels, the achieved pose, the torque.
  void add(const Vec6& perceived_aircraft, const Vec6& perceived_platform, const Vec6& u, const Vec6& tau);
  // The metrics of the samples so far; `ok` whether the run completed (else the cost is inf).
  CueingMetrics result(bool ok) const;
  int samples() const { return n_; }
  const AxisRanges& ranges() const { return ranges_; }
  const Vec6& home() const { return home_; }

 private:
  Vec6 home_;
  AxisRanges ranges_;
  double dt_;
  ScoreScope scope_;
  int n_ = 0;
  Vec6 pa0_, ps0_;                             // the first sample (trim)
  Vec6 sq_sum_, sq_comp_;                      // sum of (p_s - p_a)^2 and its compensation
  Vec6 false_count_;                           // samples with a false cue
  Vec6 mean_a_, mean_s_, m2_a_, m2_s_, c_as_;  // Welford on the cues c_a, c_s
  bool felt_[kPoseAxes] = {};                  // |c_a| exceeded theta at some sample
  Vec6 d_max_, d_min_, peak_;
};

// The pose axis that ran out in a failed run: the largest share of its pure-axis range, in the last
// achieved pose or in the command of the failing step; with both shares and offsets from home.
struct FailedAxis {
  int axis = 0;
  double achieved_share = 0.0, achieved_offset = 0.0;    // [-], [m or rad]
  double commanded_share = 0.0, commanded_offset = 0.0;  // [-], [m or rad]
};
FailedAxis failed_axis(const Vec6& achieved, const Vec6& commanded, const Vec6& home,
                       const AxisRanges& ranges);
// "<status> at t = <failure time, 3 decimals> s: <axis> ran out, at <offset> from home (<share>% of
// its range) with <offset> (<share>%) commanded; <the loop's message>" (formats a string).
std::string failure_message(const char* status, double failure_time, const FailedAxis& axis,
                            const std::string& loop_message);

}  // namespace hexapilot
