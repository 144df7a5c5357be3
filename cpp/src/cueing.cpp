// The cueing stages after the platform (cueing.hpp). Compiled with -ffp-contract=off
// (CMakeLists.txt): the metrics' compensated sums need exact rounding of each operation, and the
// stages round as the NumPy reference of tests/reference/ does.
#include "hexapilot/cueing.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hexapilot/kinematics.hpp"

namespace hexapilot {

namespace {

constexpr std::array<const char*, kPoseAxes> kAxisNames = {"x (surge)",     "y (sway)",   "z (heave)",
                                                           "theta (pitch)", "phi (roll)", "psi (yaw)"};

// Neumaier's compensated sum: sum + comp carries the rounding error of every addition.
inline void add_compensated(double& sum, double& comp, double x) {
  const double t = sum + x;
  if (std::fabs(sum) >= std::fabs(x))
    comp += (sum - t) + x;
  else
    comp += (x - t) + sum;
  sum = t;
}

inline double sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

inline double share(double d, int i, const AxisRanges& r) { return d >= 0.0 ? d / r(i, 1) : d / r(i, 0); }

}  // namespace

const std::array<const char*, kPoseAxes>& pose_axis_names() { return kAxisNames; }

void validate_ranges(const AxisRanges& r) {
  for (int i = 0; i < kPoseAxes; ++i)
    if (!(r(i, 0) < 0.0 && r(i, 1) > 0.0 && std::isfinite(r(i, 0)) && std::isfinite(r(i, 1)))) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "ranges[%d] (%s) must be [lower < 0, upper > 0], got [%g, %g]", i,
                    kAxisNames[i], r(i, 0), r(i, 1));
      throw std::invalid_argument(buf);
    }
}

AxisRanges workspace_ranges(const Platform& platform, double tol) {
  if (!(std::isfinite(tol) && tol > 0.0))
    throw std::invalid_argument("workspace range tolerance must be > 0, got " + std::to_string(tol));
  const Vec6 home = platform.params().home_pose;
  Configuration c;
  if (!inverse_kinematics(platform, home, c))
    throw std::invalid_argument("the home pose is outside the workspace");
  AxisRanges out;
  for (int i = 0; i < kPoseAxes; ++i)
    for (int j = 0; j < 2; ++j) {
      const double sign = j == 0 ? -1.0 : 1.0;
      double lo = 0.0, hi = 1.0;
      while (hi - lo > tol) {
        const double m = 0.5 * (lo + hi);
        Vec6 u = home;
        u[i] += sign * m;
        if (inverse_kinematics(platform, u, c))
          lo = m;
        else
          hi = m;
      }
      out(i, j) = sign * lo;
    }
  return out;
}

HeadMotion::HeadMotion(const Vec3& head, double gravity) : head_(head), g_(gravity) {
  if (!head.allFinite())
    throw std::invalid_argument("head must be a finite point in the platform's frame [m]");
  if (!(std::isfinite(gravity) && gravity > 0.0)) throw std::invalid_argument("gravity must be > 0");
}

void HeadMotion::evaluate(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, Vec3& force,
                          Vec3& rate) const {
  Mat3 R, E;
  platform_rotation(u, R, E);  // E's columns: e_y, Ry e_x, Ry Rx e_z
  evaluate(R, E, u_dot, u_ddot, force, rate);
}

void HeadMotion::evaluate(const Mat3& R, const Mat3& E, const Vec6& u_dot, const Vec6& u_ddot, Vec3& force,
                          Vec3& rate) const {
  const Vec3 e1 = E.col(0), e2 = E.col(1), e3 = E.col(2);
  const double bd0 = u_dot[3], bd1 = u_dot[4], bd2 = u_dot[5];
  const Vec3 omega = e1 * bd0 + e2 * bd1 + e3 * bd2;
  // E_dot beta_dot: e1 is constant; e2 turns with theta_dot e_y; e3 with theta_dot e_y + phi_dot e2.
  const Vec3 w01 = e1 * bd0;
  const Vec3 w02 = w01 + e2 * bd1;
  Vec3 alpha = e1 * u_ddot[3] + e2 * u_ddot[4] + e3 * u_ddot[5];
  alpha += w01.cross(e2) * bd1 + w02.cross(e3) * bd2;
  const Vec3 r = R * head_;
  const Vec3 a = Vec3(u_ddot[0], u_ddot[1], u_ddot[2]) + alpha.cross(r) + omega.cross(omega.cross(r));
  const Vec3 a_minus_g = a + Vec3(0.0, 0.0, g_);
  force = R.transpose() * a_minus_g;
  rate = R.transpose() * omega;
}

CueingScore::CueingScore(const Vec6& home, const AxisRanges& ranges, double dt, ScoreScope scope)
    : home_(home), ranges_(ranges), dt_(dt), scope_(scope) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument("dt must be > 0, got " + std::to_string(dt));
  if (!home.allFinite()) throw std::invalid_argument("home must be finite");
  validate_ranges(ranges);
  reset();
}

void CueingScore::reset() {
  n_ = 0;
  for (Vec6* v : {&pa0_, &ps0_, &sq_sum_, &sq_comp_, &false_count_, &mean_a_, &mean_s_, &m2_a_, &m2_s_,
                  &c_as_, &d_max_, &d_min_, &peak_})
    v->setZero();
  for (bool& f : felt_) f = false;
}

void CueingScore::add(const Vec6& pa, const Vec6& ps, const Vec6& u, const Vec6& tau) {
  const std::array<double, vestibular::kChannels>& theta = vestibular::kThresholds;
  if (n_ == 0) pa0_ = pa, ps0_ = ps;
  ++n_;
  for (int i = 0; i < 6; ++i) {  // what the cost reads
    const double e = ps[i] - pa[i];
    add_compensated(sq_sum_[i], sq_comp_[i], e * e);
    const double ca = pa[i] - pa0_[i], cs = ps[i] - ps0_[i];  // the cues: changes from trim
    const bool felt = std::fabs(cs) > theta[i];
    const bool wrong = std::fabs(ca) <= theta[i] || sign(cs) != sign(ca);
    if (felt && wrong) false_count_[i] += 1.0;
  }
  if (scope_ == ScoreScope::cost) return;
  const Vec6 d = u - home_;
  const double inv_n = 1.0 / static_cast<double>(n_);
  for (int i = 0; i < 6; ++i) {
    const double ca = pa[i] - pa0_[i], cs = ps[i] - ps0_[i];
    felt_[i] = felt_[i] || std::fabs(ca) > theta[i];
    const double da = ca - mean_a_[i], ds = cs - mean_s_[i];
    mean_a_[i] += da * inv_n;
    mean_s_[i] += ds * inv_n;
    m2_a_[i] += da * (ca - mean_a_[i]);
    m2_s_[i] += ds * (cs - mean_s_[i]);
    c_as_[i] += da * (cs - mean_s_[i]);
    if (n_ == 1) {
      d_max_[i] = d_min_[i] = d[i];
      peak_[i] = std::fabs(tau[i]);
    } else {
      d_max_[i] = std::fmax(d_max_[i], d[i]);
      d_min_[i] = std::fmin(d_min_[i], d[i]);
      peak_[i] = std::fmax(peak_[i], std::fabs(tau[i]));
    }
  }
}

CueingMetrics CueingScore::result(bool ok) const {
  const std::array<double, vestibular::kChannels>& theta = vestibular::kThresholds;
  CueingMetrics m;
  m.samples = n_;
  const bool perceived = n_ >= 2;
  const double dt = perceived ? dt_ : 0.0;
  m.duration = perceived ? static_cast<double>(n_ - 1) * dt_ : 0.0;
  double total = 0.0;
  for (int i = 0; i < 6; ++i) {
    if (perceived) {
      m.rms_error[i] = std::sqrt((sq_sum_[i] + sq_comp_[i]) / static_cast<double>(n_)) / theta[i];
      m.false_cue_time[i] = false_count_[i] * dt;
      const double d = std::sqrt(m2_s_[i] * m2_a_[i]);
      m.correlation[i] = !felt_[i] ? NAN : (d > 1e-300 ? c_as_[i] / d : 0.0);
    } else {
      m.rms_error[i] = m.false_cue_time[i] = 0.0;
      m.correlation[i] = NAN;
    }
    if (n_ > 0 && scope_ == ScoreScope::all) {
      m.workspace_used[i] = std::fmax(d_max_[i] / ranges_(i, 1), d_min_[i] / ranges_(i, 0));
      m.peak_torque[i] = peak_[i];
    }
    total += m.rms_error[i] + m.false_cue_time[i] / std::fmax(m.duration, dt);
  }
  m.cost = ok ? total / 6.0 : INFINITY;
  return m;
}

FailedAxis failed_axis(const Vec6& achieved, const Vec6& commanded, const Vec6& home,
                       const AxisRanges& ranges) {
  FailedAxis f;
  double best = -INFINITY;
  for (int i = 0; i < kPoseAxes; ++i) {
    const double da = achieved[i] - home[i], dc = commanded[i] - home[i];
    const double sa = share(da, i, ranges), sc = share(dc, i, ranges);
    const double s = std::fmax(sa, sc);
    if (s > best) {
      best = s;
      f.axis = i;
      f.achieved_share = sa, f.achieved_offset = da;
      f.commanded_share = sc, f.commanded_offset = dc;
    }
  }
  return f;
}

std::string failure_message(const char* status, double failure_time, const FailedAxis& a,
                            const std::string& loop_message) {
  char buf[400];
  std::snprintf(buf, sizeof buf,
                "%s at t = %.3f s: %s ran out, at %+.4g from home (%.0f%% of its range) with %+.4g (%.0f%%) "
                "commanded; %s",
                status, failure_time, kAxisNames[a.axis], a.achieved_offset, 100.0 * a.achieved_share,
                a.commanded_offset, 100.0 * a.commanded_share, loop_message.c_str());
  return buf;
}

}  // namespace hexapilot
