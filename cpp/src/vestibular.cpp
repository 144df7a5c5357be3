// The vestibular models as pipeline stages (vestibular.hpp). This file is compiled with
// -ffp-contract=off (CMakeLists.txt): no fused multiply-adds, so every section rounds as
// scipy.signal.lfilter does and the perceived series equal that reference's to round-off in their
// inputs only (the sections' slow poles would otherwise accumulate the difference).
#include "hexapilot/vestibular.hpp"

#include <cmath>
#include <stdexcept>

namespace hexapilot::vestibular {

TustinSection::TustinSection(double b1, double b0, double a1, double a0, double dt) {
  const double c = 2.0 / dt;
  const double nb0 = b1 * c + b0, nb1 = -b1 * c + b0, na0 = a1 * c + a0, na1 = -a1 * c + a0;
  n0_ = nb0 / na0, n1_ = nb1 / na0, d1_ = na1 / na0;
  unit_ = (n1_ - d1_ * n0_) / (1.0 + d1_);
}

double TustinSection::reset(double x) {
  w_ = unit_ * x;
  return n0_ * x + w_;
}

double TustinSection::step(double x) {
  const double y = w_ + n0_ * x;
  w_ = x * n1_ - y * d1_;
  return y;
}

Perception::Perception(double dt) : dt_(dt) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument("perception dt must be finite and > 0, got " + std::to_string(dt));
  const OtolithConstants& o = kOtolith;
  const CanalConstants& c = kCanal;
  for (int i = 0; i < 3; ++i) {
    otolith_[i][0] = TustinSection(o.K * o.tau_a, o.K, o.tau_L, 1.0, dt);
    otolith_[i][1] = TustinSection(0.0, 1.0, o.tau_S, 1.0, dt);
    canal_[i][0] = TustinSection(c.T_L[i], 0.0, c.T_L[i], 1.0, dt);
    canal_[i][1] = TustinSection(c.T_a, 0.0, c.T_a, 1.0, dt);
    canal_[i][2] = TustinSection(0.0, 1.0, c.T_S, 1.0, dt);
  }
}

void Perception::reset(const Vec3& force, const Vec3& rate) {
  for (int i = 0; i < 3; ++i) {
    double x = force[i];
    for (TustinSection& s : otolith_[i]) x = s.reset(x);
    x = rate[i];
    for (TustinSection& s : canal_[i]) x = s.reset(x);
  }
}

void Perception::step(const Vec3& force, const Vec3& rate, Vec3& perceived_force, Vec3& perceived_rate) {
  for (int i = 0; i < 3; ++i) {
    double x = force[i];
    for (TustinSection& s : otolith_[i]) x = s.step(x);
    perceived_force[i] = x;
    x = rate[i];
    for (TustinSection& s : canal_[i]) x = s.step(x);
    perceived_rate[i] = x;
  }
}

}  // namespace hexapilot::vestibular
