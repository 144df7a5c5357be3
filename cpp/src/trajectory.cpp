#include "hexapilot/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hexapilot/params.hpp"

namespace hexapilot {

Trajectory Trajectory::named(const std::string& name, const Vec6& home, std::optional<double> amplitude,
                             std::optional<double> frequency) {
  Trajectory t;
  t.name_ = name;
  t.home_ = home;
  double a_default;
  if (name == "path1") {
    t.kind_ = TrajectoryKind::path1, a_default = 0.1;
  } else if (name == "path2") {
    t.kind_ = TrajectoryKind::path2, a_default = 0.01;
  } else if (name == "path3") {
    t.kind_ = TrajectoryKind::path3, a_default = kPi / 36.0;
  } else if (name == "step") {
    t.kind_ = TrajectoryKind::step, a_default = 0.05;
  } else if (name == "twist") {
    t.kind_ = TrajectoryKind::twist, a_default = 0.2;
  } else {
    throw std::invalid_argument("unknown trajectory '" + name +
                                "': expected path1, path2, path3, step or twist");
  }
  if (amplitude && !(std::isfinite(*amplitude) && *amplitude >= 0.0))
    throw std::invalid_argument("amplitude must be finite and >= 0, got " + std::to_string(*amplitude));
  if (frequency && !(std::isfinite(*frequency) && *frequency >= 0.0))
    throw std::invalid_argument("frequency must be finite and >= 0, got " + std::to_string(*frequency) +
                                " rad/s");
  t.amplitude_ = amplitude.value_or(a_default);
  t.frequency_ = frequency.value_or(kPi);
  return t;
}

Trajectory Trajectory::piecewise_cubic(std::vector<double> breaks, std::vector<double> coefficients) {
  const size_t m = breaks.size();
  if (m < 2) throw std::invalid_argument("a tabulated trajectory needs at least two samples");
  if (coefficients.size() != (m - 1) * 4 * 6)
    throw std::invalid_argument("piecewise-cubic coefficients must have (len(breaks) - 1) * 4 * 6 entries");
  for (size_t k = 0; k + 1 < m; ++k)
    if (!(breaks[k + 1] > breaks[k]))
      throw std::invalid_argument("tabulated times must be strictly increasing");
  for (double c : coefficients)
    if (!std::isfinite(c)) throw std::invalid_argument("tabulated trajectory has non-finite coefficients");
  Trajectory t;
  t.kind_ = TrajectoryKind::tabulated;
  t.name_ = "tabulated";
  t.breaks_ = std::move(breaks);
  t.coefficients_ = std::move(coefficients);
  t.amplitude_ = t.frequency_ = 0.0;
  Desired d;
  t.evaluate(t.breaks_.front(), d);
  t.home_ = d.u;
  return t;
}

Trajectory Trajectory::sampled(double dt, RowsX6 u, RowsX6 u_dot, RowsX6 u_ddot) {
  if (!(std::isfinite(dt) && dt > 0.0))
    throw std::invalid_argument("a sampled trajectory needs a finite dt > 0");
  if (u.rows() < 2) throw std::invalid_argument("a sampled trajectory needs at least two samples");
  if (u_dot.rows() != u.rows() || u_ddot.rows() != u.rows())
    throw std::invalid_argument("a sampled trajectory needs as many rates and accelerations as poses");
  if (!u.allFinite() || !u_dot.allFinite() || !u_ddot.allFinite())
    throw std::invalid_argument("sampled trajectory has non-finite samples");
  Trajectory t;
  t.kind_ = TrajectoryKind::sampled;
  t.name_ = "sampled";
  t.dt_ = dt;
  t.home_ = u.row(0).transpose();
  t.su_ = std::move(u), t.su_dot_ = std::move(u_dot), t.su_ddot_ = std::move(u_ddot);
  t.amplitude_ = t.frequency_ = 0.0;
  return t;
}

double Trajectory::default_t_span() const {
  if (kind_ == TrajectoryKind::step) return 2.0;
  if (kind_ == TrajectoryKind::tabulated) return breaks_.back();
  if (kind_ == TrajectoryKind::sampled) return dt_ * static_cast<double>(su_.rows() - 1);
  return 4.0;
}

void Trajectory::evaluate(double t, Desired& d) const {
  d.u = home_;
  d.u_dot.setZero();
  d.u_ddot.setZero();
  const double a = amplitude_, w = frequency_;
  // sin(w t), cos(w t): only the sinusoidal paths read them (the batch lanes evaluate the
  // reference of every lane at every step).
  const bool sinusoidal = kind_ == TrajectoryKind::path1 || kind_ == TrajectoryKind::path2 ||
                          kind_ == TrajectoryKind::path3 || kind_ == TrajectoryKind::twist;
  const double s = sinusoidal ? std::sin(w * t) : 0.0, c = sinusoidal ? std::cos(w * t) : 0.0;
  switch (kind_) {
    case TrajectoryKind::path1:  // z = z0 + a sin(w t)   (Eq. 41)
      d.u[2] += a * s, d.u_dot[2] = a * w * c, d.u_ddot[2] = -a * w * w * s;
      break;
    case TrajectoryKind::path2:  // x = a - a cos(w t), y = a sin(w t)   (Eq. 42)
      d.u[0] += a - a * c, d.u_dot[0] = a * w * s, d.u_ddot[0] = a * w * w * c;
      d.u[1] += a * s, d.u_dot[1] = a * w * c, d.u_ddot[1] = -a * w * w * s;
      break;
    case TrajectoryKind::path3: {  // theta = a sin(w t), phi = a sin(2 w t)   (Eq. 43)
      const double s2 = std::sin(2.0 * w * t), c2 = std::cos(2.0 * w * t);
      d.u[3] += a * s, d.u_dot[3] = a * w * c, d.u_ddot[3] = -a * w * w * s;
      d.u[4] += a * s2, d.u_dot[4] = 2.0 * a * w * c2, d.u_ddot[4] = -4.0 * a * w * w * s2;
      break;
    }
    case TrajectoryKind::step:  // z jumps by a at t = 0
      if (t >= 0.0) d.u[2] += a;
      break;
    case TrajectoryKind::twist:  // psi = a sin(w t)
      d.u[5] += a * s, d.u_dot[5] = a * w * c, d.u_ddot[5] = -a * w * w * s;
      break;
    case TrajectoryKind::tabulated: {
      // Hold the end poses outside the table; otherwise evaluate the segment's cubic.
      const size_t m = breaks_.size();
      double tau;
      size_t k;
      bool hold = false;
      if (t <= breaks_.front()) {
        k = 0, tau = 0.0, hold = t < breaks_.front();
      } else if (t >= breaks_.back()) {
        k = m - 2, tau = breaks_[m - 1] - breaks_[m - 2], hold = t > breaks_.back();
      } else {
        k = static_cast<size_t>(std::upper_bound(breaks_.begin(), breaks_.end(), t) - breaks_.begin()) - 1;
        tau = t - breaks_[k];
      }
      const double* c4 = &coefficients_[k * 24];
      for (int i = 0; i < 6; ++i) {
        const double c3 = c4[i], c2v = c4[6 + i], c1 = c4[12 + i], c0 = c4[18 + i];
        d.u[i] = ((c3 * tau + c2v) * tau + c1) * tau + c0;
        d.u_dot[i] = hold ? 0.0 : (3.0 * c3 * tau + 2.0 * c2v) * tau + c1;
        d.u_ddot[i] = hold ? 0.0 : 6.0 * c3 * tau + 2.0 * c2v;
      }
      break;
    }
    case TrajectoryKind::sampled: {
      // Held acceleration on [t_k, t_k+1); snap to a sample within 1e-9 dt (the loop's stage
      // times are sums of dt and dt / 2, with round-off).
      const Eigen::Index n = su_.rows() - 1;
      const double x = t / dt_;
      if (x < -1e-9 || x > static_cast<double>(n) + 1e-9) {
        d.u = x < 0.0 ? su_.row(0).transpose() : su_.row(n).transpose();
        break;
      }
      Eigen::Index k = static_cast<Eigen::Index>(std::floor(x + 1e-9));
      k = std::min<Eigen::Index>(std::max<Eigen::Index>(k, 0), n);
      const double tau = std::max(0.0, t - static_cast<double>(k) * dt_);
      d.u_ddot = su_ddot_.row(k).transpose();
      d.u_dot = su_dot_.row(k).transpose() + d.u_ddot * tau;
      d.u = su_.row(k).transpose() + su_dot_.row(k).transpose() * tau + 0.5 * tau * tau * d.u_ddot;
      break;
    }
  }
}

}  // namespace hexapilot
