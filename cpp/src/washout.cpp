#include "hexapilot/washout.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hexapilot/kinematics.hpp"

namespace hexapilot {

namespace {

constexpr std::array<const char*, kWashoutParameters> kNames = {
    "force_scale_x",     "force_scale_y",      "force_scale_z",       "force_limit_x",     "force_limit_y",
    "force_limit_z",     "hp_frequency_x",     "hp_frequency_y",      "hp_frequency_z",    "hp_damping_x",
    "hp_damping_y",      "hp_damping_z",       "hp_break_x",          "hp_break_y",        "hp_break_z",
    "tilt_frequency",    "tilt_damping",       "tilt_limit",          "tilt_rate_limit",   "tilt_servo_time",
    "rate_scale_roll",   "rate_scale_pitch",   "rate_scale_yaw",      "rate_limit_roll",   "rate_limit_pitch",
    "rate_limit_yaw",    "rot_frequency_roll", "rot_frequency_pitch", "rot_frequency_yaw", "rot_damping_roll",
    "rot_damping_pitch", "rot_damping_yaw"};

const char* unit_of(int i) {
  const std::string n = kNames[i];
  if (n.rfind("force_limit", 0) == 0) return "m/s^2";
  if (n.find("frequency") != std::string::npos || n.rfind("hp_break", 0) == 0 ||
      n.find("rate_limit") != std::string::npos)
    return "rad/s";
  if (n == "tilt_limit") return "rad";
  if (n == "tilt_servo_time") return "s";
  return "";  // scales and dampings
}

bool is_scale(int i) { return std::string(kNames[i]).find("scale") != std::string::npos; }

// Step a double integrator x'' = a with a held over h: exact position and velocity.
inline void integrate(double& x, double& v, double a, double h) {
  x += v * h + 0.5 * a * h * h;
  v += a * h;
}

}  // namespace

const std::array<const char*, kWashoutParameters>& washout_parameter_names() { return kNames; }

void washout_parameter_bounds(int i, double& lower, double& upper, bool& lower_inclusive) {
  if (i < 0 || i >= kWashoutParameters) throw std::out_of_range("washout parameter index out of range");
  lower = 0.0;
  upper = INFINITY;
  lower_inclusive = is_scale(i);
  const std::string n = kNames[i];
  if (n == "tilt_limit") upper = 1.5707963267948966;  // asin's range: below 90 deg
}

void washout_to_vector(const WashoutParams& w, double* o) {
  int k = 0;
  for (const Vec3* v : {&w.force_scale, &w.force_limit, &w.hp_frequency, &w.hp_damping, &w.hp_break})
    for (int i = 0; i < 3; ++i) o[k++] = (*v)[i];
  o[k++] = w.tilt_frequency, o[k++] = w.tilt_damping, o[k++] = w.tilt_limit, o[k++] = w.tilt_rate_limit,
  o[k++] = w.tilt_servo_time;
  for (const Vec3* v : {&w.rate_scale, &w.rate_limit, &w.rot_frequency, &w.rot_damping})
    for (int i = 0; i < 3; ++i) o[k++] = (*v)[i];
}

WashoutParams washout_from_vector(const double* o) {
  WashoutParams w;
  int k = 0;
  for (Vec3* v : {&w.force_scale, &w.force_limit, &w.hp_frequency, &w.hp_damping, &w.hp_break})
    for (int i = 0; i < 3; ++i) (*v)[i] = o[k++];
  w.tilt_frequency = o[k++], w.tilt_damping = o[k++], w.tilt_limit = o[k++], w.tilt_rate_limit = o[k++],
  w.tilt_servo_time = o[k++];
  for (Vec3* v : {&w.rate_scale, &w.rate_limit, &w.rot_frequency, &w.rot_damping})
    for (int i = 0; i < 3; ++i) (*v)[i] = o[k++];
  return w;
}

void validate_washout(const WashoutParams& w) {
  double v[kWashoutParameters];
  washout_to_vector(w, v);
  for (int i = 0; i < kWashoutParameters; ++i) {
    double lo, hi;
    bool incl;
    washout_parameter_bounds(i, lo, hi, incl);
    const bool ok = std::isfinite(v[i]) && (incl ? v[i] >= lo : v[i] > lo) && v[i] < hi;
    if (!ok) {
      char buf[200];
      const char* u = unit_of(i);
      if (std::isfinite(hi))
        std::snprintf(buf, sizeof buf, "washout.%s must be in (%g, %g) %s, got %g", kNames[i], lo, hi, u,
                      v[i]);
      else
        std::snprintf(buf, sizeof buf, "washout.%s must be %s %g%s%s, got %g", kNames[i], incl ? ">=" : ">",
                      lo, *u ? " " : "", u, v[i]);
      throw std::invalid_argument(buf);
    }
  }
}

const char* stage_status_name(StageStatus s) {
  switch (s) {
    case StageStatus::ok:
      return "ok";
    case StageStatus::non_finite_input:
      return "non_finite_input";
    case StageStatus::not_reset:
      return "not_reset";
    case StageStatus::finished:
      return "finished";
  }
  return "unknown";
}

namespace {

bool finite(const AircraftSample& s) { return s.force.allFinite() && s.rate.allFinite(); }

}  // namespace

ClassicalWashout::ClassicalWashout(const WashoutParams& w, const Vec6& home, double g, double h)
    : w_(w), home_(home), g_(g), h_(h) {
  validate_washout(w);
  if (!(std::isfinite(h) && h > 0.0)) throw std::invalid_argument("washout dt must be finite and > 0");
  if (h > w.tilt_servo_time)
    throw std::invalid_argument("washout.tilt_servo_time must be >= dt (" + std::to_string(h) +
                                " s), or the tilt-rate limit cannot hold");
  if (!(std::isfinite(g) && g > 0.0)) throw std::invalid_argument("gravity must be > 0");
  if (!home.allFinite()) throw std::invalid_argument("the washout's home pose must be finite");
  // Translational high-pass per axis: den(s) = (s^2 + 2 zeta w_n s + w_n^2)(s + w_b)
  // = s^3 + d2 s^2 + d1 s + d0; states z (Z = A_in / den), p = z', v = z''; a = z''' (p = s Z).
  for (int i = 0; i < 3; ++i) {
    const double wn = w.hp_frequency[i], ze = w.hp_damping[i], wb = w.hp_break[i];
    d2_[i] = 2.0 * ze * wn + wb, d1_[i] = wn * wn + 2.0 * ze * wn * wb, d0_[i] = wn * wn * wb;
  }
  // Rotational high-pass per Euler axis (theta, phi, psi) <- (pitch, roll, yaw): angle'' = alpha -
  // 2 zeta_r w_r angle' - w_r^2 angle, with alpha = dW/dt (beta_hp = s / den W = alpha / den).
  const int rot_axis[3] = {1, 0, 2};  // u[3 + j] is driven by pilot-frame axis rot_axis[j]
  for (int j = 0; j < 3; ++j) {
    const int a = rot_axis[j];
    r1_[j] = 2.0 * w.rot_damping[a] * w.rot_frequency[a], r0_[j] = w.rot_frequency[a] * w.rot_frequency[a];
  }
  k_r_ = 1.0 / w.tilt_servo_time, k_th_ = 0.25 * k_r_;  // servo: s^2 + k_r s + k_r k_th, critical
  s_lim_ = std::sin(w.tilt_limit);
  pose_ = home;
}

// Scaled and limited inputs.
Vec3 ClassicalWashout::scaled_force(const AircraftSample& s) const {
  const Vec3 ez(0.0, 0.0, 1.0);
  const Vec3 dev =
      (w_.force_scale.cwiseProduct(s.force - g_ * ez)).cwiseMax(-w_.force_limit).cwiseMin(w_.force_limit);
  return Vec3(g_ * ez + dev);
}

Vec3 ClassicalWashout::scaled_rate(const AircraftSample& s) const {
  return Vec3(w_.rate_scale.cwiseProduct(s.rate).cwiseMax(-w_.rate_limit).cwiseMin(w_.rate_limit));
}

// Tilt target from the low-pass state (x, x_dot) of one axis: sign -1 for pitch, +1 for roll.
void ClassicalWashout::target(double x, double x_dot, double sign, double& ang, double& ang_dot) const {
  const double r = x / g_;
  if (r >= s_lim_ || r <= -s_lim_) {
    ang = sign * std::copysign(w_.tilt_limit, r), ang_dot = 0.0;
  } else {
    ang = sign * std::asin(r), ang_dot = sign * x_dot / std::sqrt(g_ * g_ - x * x);
  }
}

void ClassicalWashout::update_pose() {
  Vec6 uk = home_;
  uk.head<3>() += p_;
  uk[3] += tilt_[0] + hb_[0], uk[4] += tilt_[1] + hb_[1], uk[5] += hb_[2];
  pose_ = uk;
  platform_rotation(uk, R_p_, E_);
}

StageStatus ClassicalWashout::reset(const AircraftSample& first) {
  if (!finite(first)) return StageStatus::non_finite_input;
  // Steady state for the first sample: a = 0 with z = a_in / d0; the low-pass at its input; the
  // tilt at its target; the rotational channel at rest (its input is the rate's derivative).
  const Vec3 ez(0.0, 0.0, 1.0);
  fk_ = scaled_force(first);
  wk_ = scaled_rate(first);
  p_.setZero(), v_.setZero(), hb_.setZero(), hb_dot_.setZero();
  lx_[0] = fk_.x(), lx_[1] = fk_.y(), lxd_[0] = lxd_[1] = 0.0;
  double ttd;
  target(lx_[0], 0.0, -1.0, tilt_[0], ttd);
  target(lx_[1], 0.0, +1.0, tilt_[1], ttd);
  tilt_dot_[0] = tilt_dot_[1] = 0.0;
  update_pose();  // at p = 0, hb = 0: home with the trim's tilt
  z_ = (R_p_ * fk_ - g_ * ez).cwiseQuotient(d0_);
  trace_ = WashoutTrace();
  k_ = 0;
  started_ = true, done_ = false;
  return StageStatus::ok;
}

void ClassicalWashout::emit(const Vec3& dw, Desired& out) {
  const Vec3 ez(0.0, 0.0, 1.0);
  // Translational: a_in in the inertial frame, high-passed acceleration a_p.
  const Vec3 a_in = R_p_ * fk_ - g_ * ez;
  a_ = a_in - d2_.cwiseProduct(v_) - d1_.cwiseProduct(p_) - d0_.cwiseProduct(z_);

  // Tilt: low-pass, target, servo with its rate limit. The commanded rate r lies within
  // +-tilt_rate_limit and tilt_dot moves towards it by the fraction h k_r <= 1 per step, so
  // tilt_dot stays within the limit (and is linear in between).
  const double lw = w_.tilt_frequency, lz = w_.tilt_damping;
  double tt[2], ttd[2];
  for (int i = 0; i < 2; ++i) {
    const double fin = i == 0 ? fk_.x() : fk_.y();
    la_[i] = lw * lw * (fin - lx_[i]) - 2.0 * lz * lw * lxd_[i];
    target(lx_[i], lxd_[i], i == 0 ? -1.0 : 1.0, tt[i], ttd[i]);
    const double r = std::clamp(ttd[i] + k_th_ * (tt[i] - tilt_[i]), -w_.tilt_rate_limit, w_.tilt_rate_limit);
    ta_[i] = k_r_ * (r - tilt_dot_[i]);
  }

  // Rotational: the Euler-rate derivative of the scaled rate over [t_k, t_k+1), high-passed:
  // E^-1 R_p w~_dot with E = [e_y, Ry e_x, Ry Rx e_z] = [[0, ct, st cf], [1, 0, -sf], [0, -st, ct cf]]
  // (kinematics.hpp), whose inverse is closed: x2 = (st b0 + ct b2) / cf, x1 = ct b0 - st b2,
  // x0 = b1 + sf x2 (cf = cos(phi) != 0 within the workspace).
  const Vec3 b = R_p_ * dw;
  const double ct = E_(0, 1), st = -E_(2, 1), sf = -E_(1, 2);
  const double cf = ct * E_(2, 2) + st * E_(0, 2);  // ct (ct cf) + st (st cf)
  Vec3 euler_alpha;                                 // (theta, phi, psi)
  euler_alpha[2] = (st * b[0] + ct * b[2]) / cf;
  euler_alpha[1] = ct * b[0] - st * b[2];
  euler_alpha[0] = b[1] + sf * euler_alpha[2];
  ra_ = euler_alpha - r1_.cwiseProduct(hb_dot_) - r0_.cwiseProduct(hb_);

  // Sample k: pose, rate and the acceleration held over [t_k, t_k+1). Written element by
  // element: GCC 12's -Warray-bounds misreads Eigen's packet copy of a Vec3 into a Vec6 on
  // AVX2-only targets (-march=znver1).
  out.u = pose_;
  for (int i = 0; i < 3; ++i) out.u_dot[i] = v_[i], out.u_ddot[i] = a_[i];
  out.u_dot[3] = tilt_dot_[0] + hb_dot_[0], out.u_dot[4] = tilt_dot_[1] + hb_dot_[1],
  out.u_dot[5] = hb_dot_[2];
  out.u_ddot[3] = ta_[0] + ra_[0], out.u_ddot[4] = ta_[1] + ra_[1], out.u_ddot[5] = ra_[2];
  trace_.force_scaled = fk_;
  for (int i = 0; i < 2; ++i)
    trace_.tilt_target[i] = tt[i], trace_.tilt[i] = tilt_[i], trace_.tilt_rate[i] = tilt_dot_[i];
}

void ClassicalWashout::advance() {
  const double h = h_;
  for (int i = 0; i < 3; ++i) {
    z_[i] += p_[i] * h + 0.5 * v_[i] * h * h + a_[i] * h * h * h / 6.0;
    integrate(p_[i], v_[i], a_[i], h);
    integrate(hb_[i], hb_dot_[i], ra_[i], h);
  }
  for (int i = 0; i < 2; ++i) {
    integrate(lx_[i], lxd_[i], la_[i], h);
    integrate(tilt_[i], tilt_dot_[i], ta_[i], h);
  }
}

StageStatus ClassicalWashout::step(const AircraftSample& next, Desired& out) {
  if (!started_) return StageStatus::not_reset;
  if (done_) return StageStatus::finished;
  if (!finite(next)) return StageStatus::non_finite_input;
  const Vec3 w_next = scaled_rate(next);
  const Vec3 f_next = scaled_force(next);
  emit(Vec3((w_next - wk_) / h_), out);
  advance();
  fk_ = f_next, wk_ = w_next;
  ++k_;
  update_pose();
  return StageStatus::ok;
}

StageStatus ClassicalWashout::finish(Desired& out) {
  if (!started_) return StageStatus::not_reset;
  if (done_) return StageStatus::finished;
  emit(Vec3::Zero(), out);
  ++k_;
  done_ = true;
  return StageStatus::ok;
}

void run_washout(const WashoutParams& w, const Vec6& home, double g, double h, const double* force,
                 const double* rate, int samples, WashoutSeries& out) {
  ClassicalWashout stage(w, home, g, h);  // validates
  if (samples < 2) throw std::invalid_argument("the washout needs at least two samples");
  for (int k = 0; k < samples; ++k)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(force[3 * k + i]) || !std::isfinite(rate[3 * k + i]))
        throw std::invalid_argument("aircraft motion has a non-finite entry at sample " + std::to_string(k));
  const Eigen::Index n = samples;
  out.u.resize(n, 6), out.u_dot.resize(n, 6), out.u_ddot.resize(n, 6);
  out.force_scaled.resize(n, 3), out.tilt_target.resize(n, 2), out.tilt.resize(n, 2),
      out.tilt_rate.resize(n, 2);
  auto sample = [&](int k) {
    AircraftSample s;
    s.force = Vec3(force[3 * k], force[3 * k + 1], force[3 * k + 2]);
    s.rate = Vec3(rate[3 * k], rate[3 * k + 1], rate[3 * k + 2]);
    return s;
  };
  stage.reset(sample(0));
  Desired r;
  for (int k = 0; k < samples; ++k) {
    if (k + 1 < samples)
      stage.step(sample(k + 1), r);
    else
      stage.finish(r);
    const WashoutTrace& tr = *stage.trace();
    out.u.row(k) = r.u.transpose();
    out.u_dot.row(k) = r.u_dot.transpose();
    out.u_ddot.row(k) = r.u_ddot.transpose();
    out.force_scaled.row(k) = tr.force_scaled.transpose();
    for (int i = 0; i < 2; ++i)
      out.tilt_target(k, i) = tr.tilt_target[i], out.tilt(k, i) = tr.tilt[i],
                         out.tilt_rate(k, i) = tr.tilt_rate[i];
  }
}

Trajectory washout_trajectory(const WashoutSeries& s, double dt) {
  return Trajectory::sampled(dt, s.u, s.u_dot, s.u_ddot);
}

}  // namespace hexapilot
