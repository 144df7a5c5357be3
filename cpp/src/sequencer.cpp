#include "hexapilot/sequencer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hexapilot {

namespace {

// One axis of the quintic: p(t) = sum_i c[i] t^i.
struct Quintic {
  double c[6];
  double v(double t) const { return c[1] + t * (2 * c[2] + t * (3 * c[3] + t * (4 * c[4] + t * 5 * c[5]))); }
  double a(double t) const { return 2 * c[2] + t * (6 * c[3] + t * (12 * c[4] + t * 20 * c[5])); }
  double j(double t) const { return 6 * c[3] + t * (24 * c[4] + t * 60 * c[5]); }
};

Quintic quintic(double p0, double v0, double a0, double p1, double T) {
  const double D = p1 - p0, T2 = T * T, T3 = T2 * T;
  return Quintic{{p0, v0, 0.5 * a0, (20 * D - 12 * v0 * T - 3 * a0 * T2) / (2 * T3),
                  (-30 * D + 16 * v0 * T + 3 * a0 * T2) / (2 * T3 * T),
                  (12 * D - 6 * v0 * T - a0 * T2) / (2 * T3 * T2)}};
}

// Roots of the jerk (a quadratic) inside (0, T), sorted; returns how many.
int jerk_roots(const Quintic& q, double T, double r[2]) {
  const double A = 60 * q.c[5], B = 24 * q.c[4], C = 6 * q.c[3];
  int n = 0;
  double x[2];
  const double scale = std::fabs(A) * T * T + std::fabs(B) * T + std::fabs(C);
  if (std::fabs(A) * T * T <= 1e-14 * scale) {
    if (std::fabs(B) * T > 1e-14 * scale) x[n++] = -C / B;
  } else {
    const double disc = B * B - 4 * A * C;
    if (disc >= 0) {
      const double s = std::sqrt(disc);
      // The numerically stable pair of roots.
      const double qq = -0.5 * (B + (B >= 0 ? s : -s));
      x[n++] = qq / A;
      if (qq != 0.0) x[n++] = C / qq;
    }
  }
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (x[i] > 0.0 && x[i] < T) r[m++] = x[i];
  if (m == 2 && r[0] > r[1]) std::swap(r[0], r[1]);
  return m;
}

// Exact maxima over [0, T] of |v|, |a|, |j| of one axis.
void maxima(const Quintic& q, double T, double& vmax, double& amax, double& jmax) {
  double r[2];
  const int n = jerk_roots(q, T, r);
  // |j|: a quadratic, at the ends and its vertex.
  jmax = std::fmax(std::fabs(q.j(0.0)), std::fabs(q.j(T)));
  if (q.c[5] != 0.0) {
    const double tv = -24 * q.c[4] / (120 * q.c[5]);
    if (tv > 0.0 && tv < T) jmax = std::fmax(jmax, std::fabs(q.j(tv)));
  }
  // |a|: a cubic, at the ends and the roots of j; a is monotonic between them.
  double knots[4] = {0.0, 0.0, 0.0, 0.0};
  int nk = 0;
  knots[nk++] = 0.0;
  for (int i = 0; i < n; ++i) knots[nk++] = r[i];
  knots[nk++] = T;
  amax = 0.0;
  for (int i = 0; i < nk; ++i) amax = std::fmax(amax, std::fabs(q.a(knots[i])));
  // |v|: at the ends and the roots of a, one at most in each monotonic piece (bisection).
  vmax = std::fmax(std::fabs(q.v(0.0)), std::fabs(q.v(T)));
  for (int i = 0; i + 1 < nk; ++i) {
    double lo = knots[i], hi = knots[i + 1];
    double alo = q.a(lo);
    const double ahi = q.a(hi);
    if ((alo > 0) == (ahi > 0) || alo == 0.0 || ahi == 0.0) {
      if (alo == 0.0) vmax = std::fmax(vmax, std::fabs(q.v(lo)));
      continue;
    }
    for (int it = 0; it < 60 && hi - lo > 1e-12 * T; ++it) {
      const double mid = 0.5 * (lo + hi), am = q.a(mid);
      if ((am > 0) == (alo > 0)) {
        lo = mid;
        alo = am;
      } else {
        hi = mid;
      }
    }
    vmax = std::fmax(vmax, std::fabs(q.v(0.5 * (lo + hi))));
  }
}

}  // namespace

const char* fault_cause_name(FaultCause c) {
  switch (c) {
    case FaultCause::none:
      return "none";
    case FaultCause::envelope:
      return "envelope";
    case FaultCause::overrun:
      return "overrun";
    case FaultCause::adapter:
      return "adapter";
    case FaultCause::diverged:
      return "diverged";
    case FaultCause::count_:
      break;
  }
  return "unknown";
}

bool fault_parks(FaultCause c) { return c == FaultCause::envelope || c == FaultCause::overrun; }

void validate(const SequencerSettings& s) {
  auto positive = [](double x, const char* name) {
    if (!(std::isfinite(x) && x > 0.0))
      throw std::invalid_argument(std::string(name) + " must be > 0 and finite, got " + std::to_string(x));
  };
  positive(s.translation.velocity, "translation velocity bound");
  positive(s.translation.acceleration, "translation acceleration bound");
  positive(s.translation.jerk, "translation jerk bound");
  positive(s.rotation.velocity, "rotation velocity bound");
  positive(s.rotation.acceleration, "rotation acceleration bound");
  positive(s.rotation.jerk, "rotation jerk bound");
  positive(s.fade_time, "fade_time");
  positive(s.watchdog_time, "watchdog_time");
  if (s.engage_after < 0) throw std::invalid_argument("engage_after must be >= 0");
  if (s.overrun_streak < 1) throw std::invalid_argument("overrun_streak must be >= 1");
}

bool MotionProfile::plan(const Vec6& p0, const Vec6& v0, const Vec6& a0, const Vec6& p1,
                         const MotionBounds& translation, const MotionBounds& rotation) {
  p0_ = p0;
  v0_ = v0;
  a0_ = a0;
  p1_ = p1;
  // The rest-to-rest duration: the largest over the axes of the three closed-form bounds.
  double T0 = 1e-3;
  for (int i = 0; i < 6; ++i) {
    const MotionBounds& b = i < 3 ? translation : rotation;
    const double D = std::fabs(p1[i] - p0[i]);
    T0 = std::fmax(
        T0, std::fmax(1.875 * D / b.velocity, std::fmax(std::sqrt(5.7735026918962576 * D / b.acceleration),
                                                        std::cbrt(60.0 * D / b.jerk))));
  }
  double best_T = T0, best_ratio = INFINITY;
  bool found = false;
  double T = 0.25 * T0;
  for (int k = 0; k < 88 && !found; ++k, T *= 1.1) {  // 0.25 T0 .. about 1000 T0
    double ratio = 0.0;
    for (int i = 0; i < 6; ++i) {
      const MotionBounds& b = i < 3 ? translation : rotation;
      double vm, am, jm;
      maxima(quintic(p0[i], v0[i], a0[i], p1[i], T), T, vm, am, jm);
      ratio = std::fmax(ratio, std::fmax(vm / b.velocity, std::fmax(am / b.acceleration, jm / b.jerk)));
    }
    if (ratio < best_ratio) {
      best_ratio = ratio;
      best_T = T;
    }
    found = ratio <= 1.0;
  }
  T_ = best_T;
  ratio_ = best_ratio;
  for (int i = 0; i < 6; ++i) {
    const Quintic q = quintic(p0[i], v0[i], a0[i], p1[i], T_);
    c3_[i] = q.c[3];
    c4_[i] = q.c[4];
    c5_[i] = q.c[5];
  }
  return found;
}

void MotionProfile::evaluate(double t, Desired& out) const {
  if (!(t < T_)) {
    out.u = p1_;
    out.u_dot.setZero();
    out.u_ddot.setZero();
    return;
  }
  if (t < 0.0) t = 0.0;
  for (int i = 0; i < 6; ++i) {
    const Quintic q{{p0_[i], v0_[i], 0.5 * a0_[i], c3_[i], c4_[i], c5_[i]}};
    out.u[i] = q.c[0] + t * (q.c[1] + t * (q.c[2] + t * (q.c[3] + t * (q.c[4] + t * q.c[5]))));
    out.u_dot[i] = q.v(t);
    out.u_ddot[i] = q.a(t);
  }
}

Sequencer::Sequencer(const SequencerSettings& settings, double dt, const Vec6& park_pose,
                     const Vec6& neutral_pose)
    : s_(settings), dt_(dt), park_(park_pose), neutral_(neutral_pose) {
  validate(s_);
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("the tick dt must be > 0");
  fade_ticks_ = std::max(1, static_cast<int>(std::lround(s_.fade_time / dt_)));
  profile_.plan(park_, Vec6::Zero(), Vec6::Zero(), park_, s_.translation, s_.rotation);
  out_.state = MotionState::settled;
  out_.source = ReferenceSource::hold;
}

void Sequencer::enter(MotionState state, Phase phase) {
  if (state != state_) out_.transition = true;
  state_ = state;
  phase_ = phase;
  phase_tick_ = 0;
}

void Sequencer::plan_to(const Desired& from, const Vec6& to) {
  profile_ok_ = profile_.plan(from.u, from.u_dot, from.u_ddot, to, s_.translation, s_.rotation);
}

const SequencerOutput& Sequencer::step(const SequencerInput& in, const Desired& last) {
  out_.transition = false;
  out_.start_cueing = false;
  ++phase_tick_;
  const bool profile_done = phase_tick_ * dt_ >= profile_.duration() - 1e-9 * dt_;
  if (in.valid_run < s_.engage_after) armed_ = true;
  if (in.park) armed_ = false;

  // A fault first: park (a profile from where the reference is) or stop at once.
  if (in.fault != FaultCause::none && state_ != MotionState::fault && fault_ == FaultCause::none) {
    fault_ = in.fault;
    if (fault_parks(in.fault)) {
      plan_to(last, park_);
      enter(MotionState::parking, Phase::lowering);
    } else {
      enter(MotionState::fault, Phase::none);
      stopped_ = true;
    }
  } else {
    switch (state_) {
      case MotionState::settled: {
        const bool automatic = s_.engage_after > 0 && armed_ && in.valid_run >= s_.engage_after;
        if ((in.engage || automatic) && in.host_fresh) {
          if (automatic) armed_ = false;
          plan_to(last, neutral_);
          enter(MotionState::engaging, Phase::none);
        }
        break;
      }
      case MotionState::engaging:
        if (in.park || !in.host_fresh) {
          plan_to(last, park_);
          enter(MotionState::parking, Phase::lowering);
        } else if (profile_done) {
          enter(MotionState::engaged, Phase::fade_in);
          out_.start_cueing = true;
          fade_ = 0.0;
        }
        break;
      case MotionState::engaged:
        if (in.cueing_failed) {  // the washout's reference is gone: a profile from the last one
          const bool park = in.park || !in.host_fresh;
          plan_to(last, park ? park_ : neutral_);
          enter(park ? MotionState::parking : MotionState::engaging, park ? Phase::lowering : Phase::none);
        } else if (in.park || !in.host_fresh) {
          enter(MotionState::parking, Phase::fade_out);
          fade_start_ = fade_;
        } else if (phase_ == Phase::fade_in && fade_ >= 1.0) {
          phase_ = Phase::cueing;
        }
        break;
      case MotionState::parking:
        if (phase_ == Phase::fade_out && (fade_ <= 0.0 || in.cueing_failed)) {
          plan_to(last, park_);
          phase_ = Phase::lowering;
          phase_tick_ = 0;
        } else if (phase_ == Phase::lowering && profile_done) {
          enter(fault_ != FaultCause::none ? MotionState::fault : MotionState::settled, Phase::none);
        }
        break;
      case MotionState::fault:
        if (in.reset) {
          if (stopped_) {  // stopped where it was: park from there, then settled
            plan_to(last, park_);
            enter(MotionState::parking, Phase::lowering);
          } else {
            enter(MotionState::settled, Phase::none);
          }
          fault_ = FaultCause::none;
          stopped_ = false;
        }
        break;
    }
  }

  // The reference's source and the fade of this tick.
  switch (phase_) {
    case Phase::fade_in:
      fade_ = std::fmin(1.0, (phase_tick_ + 1.0) / fade_ticks_);
      break;
    case Phase::cueing:
      fade_ = 1.0;
      break;
    case Phase::fade_out:
      fade_ = std::fmax(0.0, fade_start_ - (phase_tick_ + 1.0) / fade_ticks_);
      break;
    case Phase::lowering:
    case Phase::none:
      fade_ = 0.0;
      break;
  }
  out_.state = state_;
  out_.fault = fault_;
  out_.fade = fade_;
  if (state_ == MotionState::engaging || phase_ == Phase::lowering)
    out_.source = ReferenceSource::profile;
  else if (phase_ == Phase::fade_in || phase_ == Phase::cueing || phase_ == Phase::fade_out)
    out_.source = ReferenceSource::cueing;
  else if (state_ == MotionState::fault && stopped_)
    out_.source = ReferenceSource::stopped;
  else
    out_.source = ReferenceSource::hold;
  return out_;
}

void Sequencer::profile_reference(Desired& out) const { profile_.evaluate((phase_tick_ + 1.0) * dt_, out); }

}  // namespace hexapilot
