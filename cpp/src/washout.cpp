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

void run_washout(const WashoutParams& w, const Vec6& home, double g, double h, const double* force,
                 const double* rate, int samples, WashoutSeries& out) {
  validate_washout(w);
  if (!(std::isfinite(h) && h > 0.0)) throw std::invalid_argument("washout dt must be finite and > 0");
  if (h > w.tilt_servo_time)
    throw std::invalid_argument("washout.tilt_servo_time must be >= dt (" + std::to_string(h) +
                                " s), or the tilt-rate limit cannot hold");
  if (!(std::isfinite(g) && g > 0.0)) throw std::invalid_argument("gravity must be > 0");
  if (samples < 2) throw std::invalid_argument("the washout needs at least two samples");
  for (int k = 0; k < samples; ++k)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(force[3 * k + i]) || !std::isfinite(rate[3 * k + i]))
        throw std::invalid_argument("aircraft motion has a non-finite entry at sample " + std::to_string(k));
  const Eigen::Index n = samples;
  out.u.resize(n, 6), out.u_dot.resize(n, 6), out.u_ddot.resize(n, 6);
  out.force_scaled.resize(n, 3), out.tilt_target.resize(n, 2), out.tilt.resize(n, 2),
      out.tilt_rate.resize(n, 2);

  const Vec3 ez(0.0, 0.0, 1.0);
  // Scaled and limited inputs at sample k.
  auto scaled_force = [&](int k) {
    const Vec3 f(force[3 * k], force[3 * k + 1], force[3 * k + 2]);
    const Vec3 dev =
        (w.force_scale.cwiseProduct(f - g * ez)).cwiseMax(-w.force_limit).cwiseMin(w.force_limit);
    return Vec3(g * ez + dev);
  };
  auto scaled_rate = [&](int k) {
    const Vec3 r(rate[3 * k], rate[3 * k + 1], rate[3 * k + 2]);
    return Vec3(w.rate_scale.cwiseProduct(r).cwiseMax(-w.rate_limit).cwiseMin(w.rate_limit));
  };
  // Tilt target from the low-pass state (x, x_dot) of one axis: sign -1 for pitch, +1 for roll.
  const double s_lim = std::sin(w.tilt_limit);
  auto target = [&](double x, double x_dot, double sign, double& ang, double& ang_dot) {
    const double r = x / g;
    if (r >= s_lim || r <= -s_lim) {
      ang = sign * std::copysign(w.tilt_limit, r), ang_dot = 0.0;
    } else {
      ang = sign * std::asin(r), ang_dot = sign * x_dot / std::sqrt(g * g - x * x);
    }
  };

  // Translational high-pass per axis: den(s) = (s^2 + 2 zeta w_n s + w_n^2)(s + w_b)
  // = s^3 + d2 s^2 + d1 s + d0; states z (Z = A_in / den), p = z', v = z''; a = z''' (p = s Z).
  Vec3 d2, d1, d0;
  for (int i = 0; i < 3; ++i) {
    const double wn = w.hp_frequency[i], ze = w.hp_damping[i], wb = w.hp_break[i];
    d2[i] = 2.0 * ze * wn + wb, d1[i] = wn * wn + 2.0 * ze * wn * wb, d0[i] = wn * wn * wb;
  }
  // Rotational high-pass per Euler axis (theta, phi, psi) <- (pitch, roll, yaw): angle'' = alpha -
  // 2 zeta_r w_r angle' - w_r^2 angle, with alpha = dW/dt (beta_hp = s / den W = alpha / den).
  const int rot_axis[3] = {1, 0, 2};  // u[3 + j] is driven by pilot-frame axis rot_axis[j]
  Vec3 r1, r0;
  for (int j = 0; j < 3; ++j) {
    const int a = rot_axis[j];
    r1[j] = 2.0 * w.rot_damping[a] * w.rot_frequency[a], r0[j] = w.rot_frequency[a] * w.rot_frequency[a];
  }
  const double lw = w.tilt_frequency, lz = w.tilt_damping;
  const double k_r = 1.0 / w.tilt_servo_time, k_th = 0.25 * k_r;  // servo: s^2 + k_r s + k_r k_th, critical

  // Steady state for the first sample: a = 0 with z = a_in / d0; the low-pass at its input; the tilt
  // at its target; the rotational channel at rest (its input is the rate's derivative).
  Vec3 z, p = Vec3::Zero(), v = Vec3::Zero();
  Vec3 f0 = scaled_force(0);
  double lx[2] = {f0.x(), f0.y()}, lxd[2] = {0.0, 0.0};
  double tilt[2], tilt_dot[2] = {0.0, 0.0}, tt[2], ttd[2];
  target(lx[0], 0.0, -1.0, tt[0], ttd[0]);
  target(lx[1], 0.0, +1.0, tt[1], ttd[1]);
  tilt[0] = tt[0], tilt[1] = tt[1];
  Vec3 hb = Vec3::Zero(), hb_dot = Vec3::Zero();  // rotational high-pass angles (theta, phi, psi)
  Mat3 R_p, E;
  {
    Vec6 u0 = home;
    u0[3] += tilt[0], u0[4] += tilt[1];
    platform_rotation(u0, R_p, E);
    z = (R_p * f0 - g * ez).cwiseQuotient(d0);
  }

  Vec3 w_next = scaled_rate(0);
  for (int k = 0; k < samples; ++k) {
    // The pose at t_k, and R_p, E there.
    Vec6 uk = home;
    uk.head<3>() += p;
    uk[3] += tilt[0] + hb[0], uk[4] += tilt[1] + hb[1], uk[5] += hb[2];
    platform_rotation(uk, R_p, E);
    const Vec3 fk = k == 0 ? f0 : scaled_force(k);
    const Vec3 wk = w_next;
    if (k + 1 < samples) w_next = scaled_rate(k + 1);

    // Translational: a_in in the inertial frame, high-passed acceleration a_p.
    const Vec3 a_in = R_p * fk - g * ez;
    const Vec3 a = a_in - d2.cwiseProduct(v) - d1.cwiseProduct(p) - d0.cwiseProduct(z);

    // Tilt: low-pass, target, servo with its rate limit. The commanded rate r lies within
    // +-tilt_rate_limit and tilt_dot moves towards it by the fraction h k_r <= 1 per step, so
    // tilt_dot stays within the limit (and is linear in between).
    double la[2], ta[2];
    for (int i = 0; i < 2; ++i) {
      const double fin = i == 0 ? fk.x() : fk.y();
      la[i] = lw * lw * (fin - lx[i]) - 2.0 * lz * lw * lxd[i];
      target(lx[i], lxd[i], i == 0 ? -1.0 : 1.0, tt[i], ttd[i]);
      const double r = std::clamp(ttd[i] + k_th * (tt[i] - tilt[i]), -w.tilt_rate_limit, w.tilt_rate_limit);
      ta[i] = k_r * (r - tilt_dot[i]);
    }

    // Rotational: Euler-rate derivative alpha of the scaled rate over [t_k, t_k+1), high-passed.
    const Vec3 dw = k + 1 < samples ? Vec3((w_next - wk) / h) : Vec3::Zero();
    const Vec3 euler_alpha = E.partialPivLu().solve(R_p * dw);  // E^-1 R_p w~_dot: (theta, phi, psi)
    const Vec3 ra = euler_alpha - r1.cwiseProduct(hb_dot) - r0.cwiseProduct(hb);

    // Record sample k: pose, rate and the acceleration held over [t_k, t_k+1).
    out.u.row(k) = uk.transpose();
    // Written element by element: GCC 12's -Warray-bounds misreads Eigen's packet copy of a Vec3
    // into a Vec6 on AVX2-only targets (-march=znver1).
    Vec6 ud, udd;
    for (int i = 0; i < 3; ++i) ud[i] = v[i], udd[i] = a[i];
    ud[3] = tilt_dot[0] + hb_dot[0], ud[4] = tilt_dot[1] + hb_dot[1], ud[5] = hb_dot[2];
    udd[3] = ta[0] + ra[0], udd[4] = ta[1] + ra[1], udd[5] = ra[2];
    out.u_dot.row(k) = ud.transpose();
    out.u_ddot.row(k) = udd.transpose();
    out.force_scaled.row(k) = fk.transpose();
    out.tilt_target(k, 0) = tt[0], out.tilt_target(k, 1) = tt[1];
    out.tilt(k, 0) = tilt[0], out.tilt(k, 1) = tilt[1];
    out.tilt_rate(k, 0) = tilt_dot[0], out.tilt_rate(k, 1) = tilt_dot[1];
    if (k + 1 == samples) break;

    // Advance every double integrator over [t_k, t_k+1).
    for (int i = 0; i < 3; ++i) {
      z[i] += p[i] * h + 0.5 * v[i] * h * h + a[i] * h * h * h / 6.0;
      integrate(p[i], v[i], a[i], h);
      integrate(hb[i], hb_dot[i], ra[i], h);
    }
    for (int i = 0; i < 2; ++i) {
      integrate(lx[i], lxd[i], la[i], h);
      integrate(tilt[i], tilt_dot[i], ta[i], h);
    }
  }
}

Trajectory washout_trajectory(const WashoutSeries& s, double dt) {
  return Trajectory::sampled(dt, s.u, s.u_dot, s.u_ddot);
}

}  // namespace hexapilot
