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

Envelope::Envelope(const Platform& platform, const EnvelopeSettings& settings, double dt, const Vec6& start)
    : platform_(platform), s_(settings), dt_(dt), neutral_(platform.params().home_pose), last_u_(start) {
  validate(s_);
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("the envelope's tick dt must be > 0");
  if (!inverse_kinematics(platform_, start, config_))
    throw std::invalid_argument("the envelope's start pose is outside the workspace");
  cranks(start, Vec6::Zero(), beta_, beta_dot_);
}

void Envelope::cranks(const Vec6& u, const Vec6& u_dot, Vec6& beta, Vec6& beta_dot) {
  // The leg's rows of Eq. 20: V_dot_n = -A_vn^-1 A_un u_dot (the pose is reachable).
  inverse_kinematics(platform_, u, config_);
  Mat36 A_un;
  Mat3 A_vn;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config_.legs[n];
    beta[n] = std::atan2(leg.sb, leg.cb);
    leg_jacobian(config_, n, A_un, A_vn);
    beta_dot[n] = -A_vn.partialPivLu().solve(A_un * u_dot)[0];
  }
}

double Envelope::step_rate(const Vec6& u, int& leg) {
  if (!inverse_kinematics(platform_, u, config_)) return INFINITY;
  double worst = 0.0;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& l = config_.legs[n];
    const double r = std::fabs(std::atan2(l.sb, l.cb) - beta_[n]) / (dt_ * platform_.limits().crank_rate_max);
    if (r > worst) {
      worst = r;
      leg = n;
    }
  }
  return worst;
}

bool Envelope::margins(const Vec6& u, const Vec6& u_dot, const Vec6& tau, double& worst, EnvelopeLimit& which,
                       int& leg) {
  LegMargins m;
  worst = 0.0;
  which = EnvelopeLimit::none;
  leg = -1;
  if (!leg_margins(platform_, u, u_dot, tau, m)) {
    worst = INFINITY;
    which = EnvelopeLimit::workspace;
    return false;
  }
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
  return true;
}

EnvelopeVerdict Envelope::limit(Desired& ref) {
  EnvelopeVerdict v;
  const double allowed = 1.0 - s_.margin;
  const Vec6 zero = Vec6::Zero();
  double worst;
  EnvelopeLimit which;
  int leg;
  // 1. The pose, on its position margins (no rate, no torque).
  Vec6 target = ref.u;
  const bool reachable = margins(ref.u, zero, zero, worst, which, leg);
  v.worst = worst;
  if (!reachable || worst > allowed) {
    v.limit = which;
    v.leg = leg;
    const Vec6 d = ref.u - neutral_;
    double lo = 0.0, hi = 1.0;  // neutral is inside, the reference outside
    for (int i = 0; i < s_.bisection_steps; ++i) {
      const double mid = 0.5 * (lo + hi);
      double w;
      EnvelopeLimit k;
      int l;
      (margins(neutral_ + mid * d, zero, zero, w, k, l) && w <= allowed ? lo : hi) = mid;
    }
    v.scale = lo;
    target = neutral_ + lo * d;
  }
  // 2. The crank rates: the reference's own and the step from the last command.
  if (v.limit == EnvelopeLimit::none) {
    Vec6 beta, beta_dot;
    cranks(target, ref.u_dot, beta, beta_dot);
    int step_leg = -1;
    const double own = beta_dot.cwiseAbs().maxCoeff() / platform_.limits().crank_rate_max;
    const double step = step_rate(target, step_leg);
    if (own <= allowed && step <= allowed) {  // untouched
      beta_ = beta;
      beta_dot_ = beta_dot;
      last_u_ = target;
      return v;
    }
    v.limit = EnvelopeLimit::crank_rate;
    v.worst = std::fmax(own, step);
    v.leg = step_leg;
    if (own > step) beta_dot.cwiseAbs().maxCoeff(&v.leg);
  }
  // A limited command: from the last one toward the target, each crank's step within the rate.
  double mu = 1.0;
  int l = -1;
  if (step_rate(target, l) > allowed) {
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < s_.bisection_steps; ++i) {
      const double mid = 0.5 * (lo + hi);
      (step_rate(last_u_ + mid * (target - last_u_), l) <= allowed ? lo : hi) = mid;
    }
    mu = lo;
  }
  const Vec6 u = last_u_ + mu * (target - last_u_);
  ref.u_dot = (u - last_u_) / dt_;
  ref.u_ddot.setZero();
  ref.u = u;
  Vec6 beta, beta_dot;
  cranks(u, ref.u_dot, beta, beta_dot);
  beta_dot_ = (beta - beta_) / dt_;  // the command's own step
  beta_ = beta;
  last_u_ = u;
  return v;
}

EnvelopeVerdict Envelope::check_achieved(const Vec6& u, const Vec6& u_dot, const Vec6& tau) {
  EnvelopeVerdict v;
  double worst;
  EnvelopeLimit which;
  int leg;
  const bool reachable = margins(u, u_dot, tau, worst, which, leg);
  v.worst = worst;
  if (reachable && worst <= 1.0 + s_.breach_tolerance) return v;
  v.limit = which;
  v.leg = leg;
  return v;
}

}  // namespace hexapilot
