#include "hexapilot/envelope.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

#include "hexapilot/preset.hpp"

namespace hexapilot {

const char* envelope_limit_name(EnvelopeLimit l) {
  switch (l) {
    case EnvelopeLimit::none:
      return "none";
    case EnvelopeLimit::workspace:
      return "workspace";
    case EnvelopeLimit::crank_angle:
      return "crank_angle";
    case EnvelopeLimit::crank_rate:
      return "crank_rate";
    case EnvelopeLimit::rod_angle:
      return "rod_angle";
    case EnvelopeLimit::torque:
      return "torque";
    case EnvelopeLimit::count_:
      break;
  }
  return "unknown";
}

void validate(const EnvelopeSettings& s) {
  if (!(s.margin >= 0.0 && s.margin < 1.0))
    throw std::invalid_argument("envelope margin must be in [0, 1), got " + std::to_string(s.margin));
  if (!(s.breach_tolerance >= 0.0 && std::isfinite(s.breach_tolerance)))
    throw std::invalid_argument("envelope breach_tolerance must be >= 0, got " +
                                std::to_string(s.breach_tolerance));
  if (s.bisection_steps < 1 || s.bisection_steps > 40)
    throw std::invalid_argument("envelope bisection_steps must be in 1..40, got " +
                                std::to_string(s.bisection_steps));
}

Envelope::Envelope(const Platform& platform, const EnvelopeSettings& settings)
    : platform_(platform), s_(settings), neutral_(platform.params().home_pose) {
  validate(s_);
}

void Envelope::crank_state(const Vec6& u, const Vec6& u_dot) {
  // The command's crank angles, and their rates from the leg's rows of Eq. 20,
  // V_dot_n = -A_vn^-1 A_un u_dot (the pose is reachable: leg_margins has just closed it).
  inverse_kinematics(platform_, u, config_);
  Mat36 A_un;
  Mat3 A_vn;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config_.legs[n];
    beta_[n] = std::atan2(leg.sb, leg.cb);
    leg_jacobian(config_, n, A_un, A_vn);
    beta_dot_[n] = -A_vn.partialPivLu().solve(A_un * u_dot)[0];
  }
}

bool Envelope::margins(const Vec6& u, const Vec6& u_dot, const Vec6& tau, double& worst, EnvelopeLimit& which,
                       int& leg, bool keep) {
  LegMargins m;
  if (!leg_margins(platform_, u, u_dot, tau, m)) {
    worst = INFINITY;
    which = EnvelopeLimit::workspace;
    leg = -1;
    return false;
  }
  worst = 0.0;
  which = EnvelopeLimit::none;
  leg = -1;
  for (int n = 0; n < kLegs; ++n) {
    const double v[4] = {m.crank_angle[n], m.crank_rate[n],
                         std::fmax(m.rod_angle_crank[n], m.rod_angle_platform[n]), m.torque[n]};
    const EnvelopeLimit kinds[4] = {EnvelopeLimit::crank_angle, EnvelopeLimit::crank_rate,
                                    EnvelopeLimit::rod_angle, EnvelopeLimit::torque};
    for (int i = 0; i < 4; ++i)
      if (v[i] > worst) {
        worst = v[i];
        which = kinds[i];
        leg = n;
      }
  }
  if (keep) crank_state(u, u_dot);
  return true;
}

EnvelopeVerdict Envelope::limit(Desired& ref) {
  EnvelopeVerdict v;
  const double allowed = 1.0 - s_.margin;
  const Vec6 zero = Vec6::Zero();
  double worst;
  EnvelopeLimit which;
  int leg;
  const bool reachable = margins(ref.u, ref.u_dot, zero, worst, which, leg, true);
  v.worst = worst;
  if (reachable && worst <= allowed) return v;
  v.limit = which;
  v.leg = leg;
  // Bisection on lambda: lo is inside (neutral at rest always is), hi outside.
  const Vec6 d = ref.u - neutral_;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < s_.bisection_steps; ++i) {
    const double mid = 0.5 * (lo + hi);
    double w;
    EnvelopeLimit k;
    int l;
    if (margins(neutral_ + mid * d, mid * ref.u_dot, zero, w, k, l, false) && w <= allowed)
      lo = mid;
    else
      hi = mid;
  }
  v.scale = lo;
  ref.u = neutral_ + lo * d;
  ref.u_dot *= lo;
  ref.u_ddot *= lo;
  margins(ref.u, ref.u_dot, zero, worst, which, leg, true);
  return v;
}

EnvelopeVerdict Envelope::check_achieved(const Vec6& u, const Vec6& u_dot, const Vec6& tau) {
  EnvelopeVerdict v;
  double worst;
  EnvelopeLimit which;
  int leg;
  const bool reachable = margins(u, u_dot, tau, worst, which, leg, false);
  v.worst = worst;
  if (reachable && worst <= 1.0 + s_.breach_tolerance) return v;
  v.limit = which;
  v.leg = leg;
  return v;
}

}  // namespace hexapilot
