#include "hexapilot/adaptive.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "loop_kernel.hpp"

namespace hexapilot {

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

const char* kThetaNames[kPayloadParameters] = {"m",    "mc_x", "mc_y", "mc_z", "I_xx",
                                               "I_xy", "I_xz", "I_yy", "I_yz", "I_zz"};

// Symmetric 3x3 from theta's inertia entries (xx xy xz yy yz zz) and back.
Mat3 inertia_of(const Vec10& th) {
  Mat3 I;
  I << th[4], th[5], th[6], th[5], th[7], th[8], th[6], th[8], th[9];
  return I;
}
void set_inertia(Vec10& th, const Mat3& I) {
  th[4] = I(0, 0), th[5] = I(0, 1), th[6] = I(0, 2), th[7] = I(1, 1), th[8] = I(1, 2), th[9] = I(2, 2);
}

// L(v) with I v = L(v) [I_xx I_xy I_xz I_yy I_yz I_zz]^T.
Eigen::Matrix<double, 3, 6> inertia_map(const Vec3& v) {
  Eigen::Matrix<double, 3, 6> L;
  L << v.x(), v.y(), v.z(), 0.0, 0.0, 0.0,  //
      0.0, v.x(), 0.0, v.y(), v.z(), 0.0,   //
      0.0, 0.0, v.x(), 0.0, v.y(), v.z();
  return L;
}

// The slower root Lambda of x^2 - kv x + kp (Kv = Lambda + Ks, Kp = Ks Lambda); NaN if complex
// beyond round-off.
double slow_root(double kv, double kp) {
  double disc = 0.25 * kv * kv - kp;
  if (disc < -1e-6 * kp) return NAN;
  disc = std::max(disc, 0.0);
  return 0.5 * kv - std::sqrt(disc);
}

}  // namespace

const char* payload_parameter_name(int i) {
  return (i >= 0 && i < kPayloadParameters) ? kThetaNames[i] : "?";
}

Vec10 payload_parameters(const Params& p) {
  const double m = p.platform_mass;
  const Vec3& c = p.platform_com;
  Vec10 th;
  th[0] = m;
  th.segment<3>(1) = m * c;
  // Parallel axes: the inertia about the body origin.
  set_inertia(th, p.platform_inertia + m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose()));
  return th;
}

void set_payload_parameters(Params& p, const Vec10& th) {
  if (!(th[0] > 0.0)) throw InvalidParameter("theta's mass must be > 0, got " + num(th[0]) + " kg");
  const double m = th[0];
  const Vec3 c = th.segment<3>(1) / m;
  p.platform_mass = m;
  p.platform_com = c;
  p.platform_inertia = inertia_of(th) - m * (c.squaredNorm() * Mat3::Identity() - c * c.transpose());
}

Mat6x10 payload_regressor(const Configuration& config, const Vec6& u_dot, const Vec6& a, double gravity) {
  return payload_regressor(config.R_p, config.E, u_dot, a, gravity);
}

Mat6x10 payload_regressor(const Mat3& R, const Mat3& E, const Vec6& u_dot, const Vec6& a, double gravity) {
  double Ea[3][3], ud[6];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Ea[i][j] = E(i, j);
  for (int i = 0; i < 6; ++i) ud[i] = u_dot[i];
  V3T<double> w, al;
  angular_terms(Ea, ud, w, al);  // Eq. A5 (loop_kernel.hpp)
  const Vec3 omega(w.x, w.y, w.z), alpha0(al.x, al.y, al.z);
  // Inertial: the body origin's acceleration with gravity, and the angular acceleration.
  const Vec3 a_o(a[0], a[1], a[2] + gravity);
  const Vec3 alpha = E * a.tail<3>() + alpha0;
  // Body frame.
  const Vec3 w_b = R.transpose() * omega, al_b = R.transpose() * alpha, a_b = R.transpose() * a_o;
  const Mat3 E_bT = (R.transpose() * E).transpose();
  const Mat3 W = skew(w_b);
  Mat6x10 Y;
  Y.setZero();
  // m: F = m a_o.
  Y.block<3, 1>(0, 0) = a_o;
  // m c: F = R (alpha_b x + w_b x w_b x) (m c), N = (m c) x a_b = -[a_b]x (m c).
  Y.block<3, 3>(0, 1) = R * (skew(al_b) + W * W);
  Y.block<3, 3>(3, 1) = -E_bT * skew(a_b);
  // I: N = I alpha_b + w_b x I w_b.
  Y.block<3, 6>(3, 4) = E_bT * (inertia_map(al_b) + W * inertia_map(w_b));
  return Y;
}

ControllerSpec controller_spec(const std::string& name) {
  if (name == "ctc" || name == "CTC") return {ControllerKind::ctc, Augmentation::none};
  if (name == "nct" || name == "NCT") return {ControllerKind::nct, Augmentation::none};
  if (name == "integral_ctc") return {ControllerKind::ctc, Augmentation::integral};
  if (name == "integral_nct") return {ControllerKind::nct, Augmentation::integral};
  if (name == "adaptive_ctc") return {ControllerKind::ctc, Augmentation::adaptive};
  if (name == "neuro_fuzzy") return {ControllerKind::ctc, Augmentation::neuro_fuzzy};
  throw std::invalid_argument("unknown controller '" + name +
                              "': expected 'ctc', 'nct', 'integral_ctc', 'integral_nct', 'adaptive_ctc' or "
                              "'neuro_fuzzy'");
}

std::string controller_name(const ControllerSpec& spec) {
  const std::string base = spec.kind == ControllerKind::ctc ? "ctc" : "nct";
  switch (spec.augmentation) {
    case Augmentation::none:
      return base;
    case Augmentation::integral:
      return "integral_" + base;
    case Augmentation::adaptive:
      return spec.kind == ControllerKind::ctc ? "adaptive_ctc" : "adaptive_nct";
    case Augmentation::neuro_fuzzy:
      return spec.kind == ControllerKind::ctc ? "neuro_fuzzy" : "neuro_fuzzy_nct";
  }
  return base;
}

int adaptation_gene_count(Augmentation a) {
  switch (a) {
    case Augmentation::none:
      return 0;
    case Augmentation::integral:
      return 6;
    case Augmentation::adaptive:
      return 3;
    case Augmentation::neuro_fuzzy:
      return 6;
  }
  return 0;
}

std::string adaptation_gene_name(Augmentation a, int i) {
  static const char* adaptive[3] = {"rate_mass", "rate_first_moment", "rate_inertia"};
  if (a == Augmentation::integral && i >= 0 && i < 6) return "ki" + std::to_string(i + 1);
  if (a == Augmentation::adaptive && i >= 0 && i < 3) return adaptive[i];
  if (a == Augmentation::neuro_fuzzy && i >= 0 && i < 6) return "gamma" + std::to_string(i + 1);
  return "gene" + std::to_string(i);
}

std::pair<double, double> adaptation_gene_bounds(Augmentation a, int i) {
  switch (a) {
    case Augmentation::integral:
      return {0.0, 2.0e4};  // [1/s^3]; each row also needs ki < kv kp
    case Augmentation::adaptive: {
      static const std::pair<double, double> b[3] = {{0.0, 200.0}, {0.0, 20.0}, {0.0, 2.0}};
      return b[i];
    }
    case Augmentation::neuro_fuzzy:
      return {0.0, 2.0e4};  // [1/s^2]
    case Augmentation::none:
      break;
  }
  return {0.0, 0.0};
}

void adaptation_from_genes(Adaptation& ad, const double* g) {
  switch (ad.kind) {
    case Augmentation::integral:
      for (int i = 0; i < 6; ++i) ad.ki[i] = g[i];
      break;
    case Augmentation::adaptive:
      ad.rate_mass = g[0], ad.rate_first_moment = g[1], ad.rate_inertia = g[2];
      break;
    case Augmentation::neuro_fuzzy:
      for (int i = 0; i < 6; ++i) ad.gamma[i] = g[i];
      break;
    case Augmentation::none:
      break;
  }
}

void genes_from_adaptation(const Adaptation& ad, double* g) {
  switch (ad.kind) {
    case Augmentation::integral:
      for (int i = 0; i < 6; ++i) g[i] = ad.ki[i];
      break;
    case Augmentation::adaptive:
      g[0] = ad.rate_mass, g[1] = ad.rate_first_moment, g[2] = ad.rate_inertia;
      break;
    case Augmentation::neuro_fuzzy:
      for (int i = 0; i < 6; ++i) g[i] = ad.gamma[i];
      break;
    case Augmentation::none:
      break;
  }
}

void payload_box(const Adaptation& ad, Vec10& lo, Vec10& hi) {
  const double M = ad.mass_max, r = ad.payload_radius;
  lo[0] = ad.mass_min, hi[0] = M;
  for (int i = 1; i <= 3; ++i) lo[i] = -M * r, hi[i] = M * r;  // |m c_i| <= m |c| <= M r
  for (int i : {4, 7, 9}) lo[i] = 0.0, hi[i] = M * r * r;      // I_ii = sum m (r_j^2 + r_k^2) <= M r^2
  for (int i : {5, 6, 8}) lo[i] = -0.5 * M * r * r, hi[i] = 0.5 * M * r * r;  // |I_ij| <= M r^2 / 2
}

int estimate_count(Augmentation a) {
  switch (a) {
    case Augmentation::none:
      return 0;
    case Augmentation::integral:
      return 6;
    case Augmentation::adaptive:
      return kPayloadParameters;
    case Augmentation::neuro_fuzzy:
      return 6;
  }
  return 0;
}

void validate_adaptation(const Adaptation& ad, const Gains& g, const Params& model,
                         const std::string& where) {
  auto fail = [&](const std::string& what) { throw InvalidParameter(where + what); };
  auto axis = [](const char* name, int i) { return std::string(name) + std::to_string(i + 1); };
  switch (ad.kind) {
    case Augmentation::none:
      return;
    case Augmentation::integral:
      for (int i = 0; i < 6; ++i) {
        // Hurwitz of s^3 + kv s^2 + kp s + ki with the small-error gains (NCT: below delta).
        const double kv =
            g.kind == ControllerKind::nct ? g.kv[i] * std::pow(g.delta2, g.alpha2 - 1.0) : g.kv[i];
        const double kp =
            g.kind == ControllerKind::nct ? g.kp[i] * std::pow(g.delta1, g.alpha1 - 1.0) : g.kp[i];
        if (!(std::isfinite(ad.ki[i]) && ad.ki[i] >= 0.0))
          fail(axis("ki", i) + " must be >= 0, got " + num(ad.ki[i]));
        if (!(ad.ki[i] < kv * kp))
          fail(axis("ki", i) + " = " + num(ad.ki[i]) + " must be below kv kp = " + num(kv * kp) +
               " (else the PID error dynamics are unstable)");
      }
      return;
    case Augmentation::adaptive: {
      if (g.kind != ControllerKind::ctc) fail("the adaptive law runs on the CTC outer loop, not NCT");
      for (int i = 0; i < 6; ++i)
        if (!(slow_root(g.kv[i], g.kp[i]) > 0.0))
          fail(axis("kv", i) + "^2 = " + num(g.kv[i] * g.kv[i]) + " must be >= 4 " + axis("kp", i) + " = " +
               num(4.0 * g.kp[i]) + ": the adaptive law needs s = e_dot + Lambda e with a real Lambda");
      const std::pair<const char*, double> rates[3] = {{"rate_mass", ad.rate_mass},
                                                       {"rate_first_moment", ad.rate_first_moment},
                                                       {"rate_inertia", ad.rate_inertia}};
      for (const auto& r : rates)
        if (!(std::isfinite(r.second) && r.second >= 0.0))
          fail(std::string(r.first) + " must be >= 0, got " + num(r.second));
      if (!(std::isfinite(ad.mass_min) && ad.mass_min > 0.0))
        fail("mass_min must be > 0 kg, got " + num(ad.mass_min));
      if (!(std::isfinite(ad.mass_max) && ad.mass_max > ad.mass_min))
        fail("mass_max must be > mass_min = " + num(ad.mass_min) + " kg, got " + num(ad.mass_max));
      if (!(std::isfinite(ad.payload_radius) && ad.payload_radius > 0.0))
        fail("payload_radius must be > 0 m, got " + num(ad.payload_radius));
      if (!(std::isfinite(ad.inertia_floor) && ad.inertia_floor > 0.0))
        fail("inertia_floor must be > 0 kg m^2, got " + num(ad.inertia_floor));
      Vec10 lo, hi;
      payload_box(ad, lo, hi);
      const Vec10 th = payload_parameters(model);
      for (int i = 0; i < kPayloadParameters; ++i)
        if (!(th[i] >= lo[i] && th[i] <= hi[i]))
          fail(std::string("the parameter box excludes the model's own ") + kThetaNames[i] + " = " +
               num(th[i]) + " (box [" + num(lo[i]) + ", " + num(hi[i]) + "] from " +
               (i == 0 ? "mass_min, mass_max" : "mass_max, payload_radius") + ")");
      Eigen::SelfAdjointEigenSolver<Mat3> eig;
      eig.computeDirect(inertia_of(th));
      if (!(eig.eigenvalues().minCoeff() >= ad.inertia_floor))
        fail("inertia_floor = " + num(ad.inertia_floor) + " kg m^2 is above the smallest eigenvalue " +
             num(eig.eigenvalues().minCoeff()) + " of the model's inertia");
      return;
    }
    case Augmentation::neuro_fuzzy:
      if (g.kind != ControllerKind::ctc)
        fail("the neuro-fuzzy compensator runs on the CTC outer loop, not NCT");
      for (int i = 0; i < 6; ++i) {
        if (!(std::isfinite(ad.gamma[i]) && ad.gamma[i] >= 0.0))
          fail(axis("gamma", i) + " must be >= 0, got " + num(ad.gamma[i]));
        if (!(std::isfinite(ad.lambda[i]) && ad.lambda[i] > 0.0))
          fail(axis("lambda", i) + " must be > 0, got " + num(ad.lambda[i]));
        if (!(std::isfinite(ad.error_range[i]) && ad.error_range[i] > 0.0))
          fail(axis("error_range", i) + " must be > 0 (the memberships' spread), got " +
               num(ad.error_range[i]));
        if (!(std::isfinite(ad.rate_range[i]) && ad.rate_range[i] > 0.0))
          fail(axis("rate_range", i) + " must be > 0 (the memberships' spread), got " +
               num(ad.rate_range[i]));
      }
      if (!(ad.memberships >= 2 && ad.memberships <= kMaxMemberships))
        fail("memberships must be in [2, " + std::to_string(kMaxMemberships) + "], got " +
             std::to_string(ad.memberships));
      if (!(std::isfinite(ad.width) && ad.width > 0.0))
        fail("width (of the Gaussian memberships) must be > 0, got " + num(ad.width));
      if (!(std::isfinite(ad.compensation_limit) && ad.compensation_limit > 0.0))
        fail("compensation_limit must be > 0, got " + num(ad.compensation_limit));
      return;
  }
}

void AdaptiveState::reset(const Adaptation& ad, const Gains& gains, const Params& model) {
  ad_ = &ad;
  gains_ = &gains;
  gravity_ = model.gravity;
  z_.setZero();
  f_.setZero();
  e_rec_.setZero();
  s_rec_.setZero();
  for (auto& row : phi_) row.fill(0.0);
  for (auto& row : xi_rec_) row.fill(0.0);
  theta0_ = theta_hat_ = payload_parameters(model);
  theta_step_.setZero();
  if (ad.kind == Augmentation::adaptive) {
    for (int i = 0; i < 6; ++i) lambda_[i] = slow_root(gains.kv[i], gains.kp[i]);
    payload_box(ad, theta_min_, theta_max_);
    // P: the inertia's off-diagonal rates are half, so that P^-1 weighs the inertia block by its
    // Frobenius norm (the metric in which eigenvalue clipping is the nearest-point projection).
    rates_ << ad.rate_mass, ad.rate_first_moment, ad.rate_first_moment, ad.rate_first_moment, ad.rate_inertia,
        0.5 * ad.rate_inertia, 0.5 * ad.rate_inertia, ad.rate_inertia, 0.5 * ad.rate_inertia, ad.rate_inertia;
  }
}

namespace {

// Unnormalised Gaussian memberships of x in n sets with centres -R + j spacing and standard
// deviation sigma = width * spacing, relative to the nearest centre's, which is the largest and
// gets 1 (log-sum-exp's shift: the firing strengths are normalised afterwards, so the common
// factor drops out, and no membership can overflow or turn the normalisation into 0/0, however
// narrow the sets). Evenly spaced centres make neighbouring ratios geometric: with
// d = (x - c_j*) / sigma and delta = spacing / sigma = 1 / width,
//   mu_{j*+1} / mu_j* = exp(delta d - delta^2 / 2),  mu_{j*-1} / mu_j* = exp(-delta d - delta^2 / 2),
// each further ratio q = exp(-delta^2) times the one before. Both exponents are <= 0 in the
// direction that has centres (|d| <= delta / 2 between the end centres, and beyond an end only
// the inward side exists), so the ratios lie in [0, 1] and underflow only to 0. Two exps per
// input instead of n. Returns the sum (>= 1).
double gaussian_memberships(double x, double R, int n, double width, double q, double* mu) {
  const double spacing = 2.0 * R / (n - 1), delta = 1.0 / width;
  const double position = (x + R) / spacing;  // the nearest centre, clamped to the ends
  const int j0 = !(position > 0.0) ? 0 : position >= n - 1 ? n - 1 : static_cast<int>(std::lround(position));
  const double d = (x - (-R + j0 * spacing)) / (width * spacing);
  double sum = mu[j0] = 1.0;
  if (j0 + 1 < n) {
    double v = 1.0, ratio = std::exp(d * delta - 0.5 * delta * delta);
    for (int j = j0 + 1; j < n; ++j, ratio *= q) sum += (mu[j] = v *= ratio);
  }
  if (j0 > 0) {
    double v = 1.0, ratio = std::exp(-d * delta - 0.5 * delta * delta);
    for (int j = j0 - 1; j >= 0; --j, ratio *= q) sum += (mu[j] = v *= ratio);
  }
  return sum;
}

}  // namespace

Vec6 AdaptiveState::fuzzy(const Vec6& e, const Vec6& e_dot, bool record) {
  const int n = ad_->memberships;
  const double q = std::exp(-1.0 / (ad_->width * ad_->width));
  Vec6 f;
  for (int i = 0; i < 6; ++i) {
    // Normalised memberships of each input; the rule strengths are their products (the
    // normalisation of the product grid factorises).
    double mu[kMaxMemberships], nu[kMaxMemberships];
    const double smu = gaussian_memberships(e[i], ad_->error_range[i], n, ad_->width, q, mu);
    const double snu = gaussian_memberships(e_dot[i], ad_->rate_range[i], n, ad_->width, q, nu);
    const double norm = 1.0 / (smu * snu);
    double out = 0.0;
    for (int j = 0; j < n; ++j) {
      const double mj = mu[j] * norm;
      for (int k = 0; k < n; ++k) {
        const double xi = mj * nu[k];
        out += xi * phi_[i][j * n + k];
        if (record) xi_rec_[i][j * n + k] = xi;
      }
    }
    f[i] = out;
  }
  return f;
}

Vec6 AdaptiveState::force(const Mat6& Mbar, const Vec6& hbar, const Mat3& R_p, const Mat3& E,
                          const Vec6& u_dot, const Vec6& e, const Vec6& e_dot, const Vec6& a_outer,
                          bool record) {
  Vec6 a = a_outer;
  switch (ad_->kind) {
    case Augmentation::none:
      break;
    case Augmentation::integral:
      a += ad_->ki.cwiseProduct(z_);
      if (record) e_rec_ = e;
      break;
    case Augmentation::neuro_fuzzy: {
      const Vec6 f = fuzzy(e, e_dot, record);
      a += f;
      if (record) {
        f_ = f;
        s_rec_ = e_dot + ad_->lambda.cwiseProduct(e);
      }
      break;
    }
    case Augmentation::adaptive: {
      // Bbar tau = Y theta_hat + legs' part = Mbar a + hbar + Y (theta_hat - theta_model).
      const Mat6x10 Y = payload_regressor(R_p, E, u_dot, a, gravity_);
      if (record) theta_step_ = rates_.cwiseProduct(Y.transpose() * (e_dot + lambda_.cwiseProduct(e)));
      return Mbar * a + hbar + Y * (theta_hat_ - theta0_);
    }
  }
  return Mbar * a + hbar;
}

void AdaptiveState::project_theta() {
  theta_hat_ = theta_hat_.cwiseMax(theta_min_).cwiseMin(theta_max_);
  // Inertia positive definite: the nearest matrix (Frobenius) with eigenvalues >= the floor.
  const Mat3 I = inertia_of(theta_hat_);
  const double f = ad_->inertia_floor;
  Eigen::SelfAdjointEigenSolver<Mat3> eig;
  eig.computeDirect(I);
  if (eig.eigenvalues().minCoeff() >= f) return;
  const Vec3 lam = eig.eigenvalues().cwiseMax(f);
  set_inertia(theta_hat_, eig.eigenvectors() * lam.asDiagonal() * eig.eigenvectors().transpose());
}

void AdaptiveState::advance(double dt) {
  switch (ad_->kind) {
    case Augmentation::none:
      break;
    case Augmentation::integral:
      z_ += dt * e_rec_;
      break;
    case Augmentation::adaptive:
      theta_hat_ += dt * theta_step_;
      project_theta();
      break;
    case Augmentation::neuro_fuzzy: {
      const int r = ad_->memberships * ad_->memberships;
      const double L = ad_->compensation_limit;
      for (int i = 0; i < 6; ++i) {
        const double k = dt * ad_->gamma[i] * s_rec_[i];
        for (int j = 0; j < r; ++j) {
          const double x = phi_[i][j] + k * xi_rec_[i][j];
          phi_[i][j] = x > L ? L : (x < -L ? -L : x);  // (std::fmin/fmax would be library calls)
        }
      }
      break;
    }
  }
}

void AdaptiveState::estimates(double* out) const {
  switch (ad_->kind) {
    case Augmentation::none:
      break;
    case Augmentation::integral:
      for (int i = 0; i < 6; ++i) out[i] = z_[i];
      break;
    case Augmentation::adaptive:
      for (int i = 0; i < kPayloadParameters; ++i) out[i] = theta_hat_[i];
      break;
    case Augmentation::neuro_fuzzy:
      for (int i = 0; i < 6; ++i) out[i] = f_[i];
      break;
  }
}

}  // namespace hexapilot
