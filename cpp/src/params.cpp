#include "hexapilot/params.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hexapilot/dynamics.hpp"
#include "hexapilot/kinematics.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot {

namespace {

// docs/mechanism.md, "Default geometry and inertia".
constexpr double kBaseRadius = 0.20;                                     // [m]
constexpr double kBaseAngles[kLegs] = {-10, 10, 110, 130, 230, 250};     // [deg]
constexpr double kPlatformRadius = 0.15;                                 // r [m]
constexpr double kPlatformAngles[kLegs] = {-50, 50, 70, 170, 190, 290};  // [deg]
constexpr double kHomeHeight = 0.346;                                    // z0 [m]

std::string fmt(const char* f, double a, double b = 0.0) {
  char buf[240];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

void require(bool ok, const char* field, const std::string& message) {
  if (!ok) throw InvalidParameter(message, field);
}

void require_finite(const double* v, int n, const char* name, double limit, const char* unit) {
  for (int i = 0; i < n; ++i) {
    require(std::isfinite(v[i]), name, std::string(name) + " has a non-finite entry");
    require(std::fabs(v[i]) <= limit, name,
            std::string(name) + " must not exceed " + fmt("%g ", limit) + unit + " in magnitude, got " +
                fmt("%g ", v[i]) + unit + " (limit that keeps the dynamics finite)");
  }
}

void require_at_most(double v, double limit, const std::string& name, const char* unit) {
  require(v <= limit, name.c_str(),
          name + " must be <= " + fmt("%g ", limit) + unit + ", got " + fmt("%g ", v) + unit +
              " (limit that keeps the dynamics finite)");
}

// Principal moments of a real body obey the triangle inequality.
bool triangle(const Vec3& I) {
  const double tol = 1e-12 * (I.cwiseAbs().sum() + 1e-30);
  return I[0] <= I[1] + I[2] + tol && I[1] <= I[0] + I[2] + tol && I[2] <= I[0] + I[1] + tol;
}

void check_link(const char* name, double length, double mass, double com, const Vec3& inertia) {
  const std::string s(name);
  const std::string fl = s + "_length", fm = s + "_mass", fc = s + "_com", fi = s + "_inertia";
  require(std::isfinite(length) && length > 0.0, fl.c_str(),
          fl + " must be positive, got " + fmt("%g m", length));
  require_at_most(length, kMaxLength, fl, "m");
  require(std::isfinite(mass) && mass >= 0.0, fm.c_str(), fm + " must be >= 0, got " + fmt("%g kg", mass));
  require_at_most(mass, kMaxMass, fm, "kg");
  require(std::isfinite(com) && com >= 0.0 && com <= length, fc.c_str(),
          fc + " must lie on the link, in [0, " + fmt("%g] m, got %g m", length, com));
  for (int i = 0; i < 3; ++i) {
    require(std::isfinite(inertia[i]) && inertia[i] >= 0.0, fi.c_str(),
            fi + " must be >= 0 on every axis, got " + fmt("%g kg m^2 on axis %.0f", inertia[i], i));
    require_at_most(inertia[i], kMaxInertia, fi, "kg m^2");
  }
  require(triangle(inertia), fi.c_str(), fi + " violates the triangle inequality of principal moments");
}

}  // namespace

Params::Params() {
  for (int n = 0; n < kLegs; ++n) {
    const double a = kBaseAngles[n] * kDeg, b = kPlatformAngles[n] * kDeg;
    base_joints[n] = Vec3(kBaseRadius * std::cos(a), kBaseRadius * std::sin(a), 0.0);
    crank_axis_angles[n] = a;
    platform_joints[n] = Vec3(kPlatformRadius * std::cos(b), kPlatformRadius * std::sin(b), 0.0);
  }
  // Slender links: no axial inertia, m l^2 / 12 about the two transverse axes.
  crank_inertia = Vec3(0.0, crank_mass * crank_length * crank_length / 12.0,
                       crank_mass * crank_length * crank_length / 12.0);
  rod_inertia =
      Vec3(0.0, rod_mass * rod_length * rod_length / 12.0, rod_mass * rod_length * rod_length / 12.0);
  // A disc of radius r: m r^2 / 4 about x and y, m r^2 / 2 about z.
  const double r2 = kPlatformRadius * kPlatformRadius;
  platform_inertia =
      Vec3(platform_mass * r2 / 4.0, platform_mass * r2 / 4.0, platform_mass * r2 / 2.0).asDiagonal();
  home_pose << 0.0, 0.0, kHomeHeight, 0.0, 0.0, 0.0;
}

const std::vector<std::string>& parameter_names() {
  static const std::vector<std::string> names = {
      "base_joints", "crank_axis_angles", "platform_joints", "crank_length",     "crank_mass",
      "crank_com",   "crank_inertia",     "rod_length",      "rod_mass",         "rod_com",
      "rod_inertia", "platform_mass",     "platform_com",    "platform_inertia", "gravity",
      "home_pose",   "condition_limit"};
  return names;
}

double platform_radius(const Params& p) {
  double r = 0.0;
  for (int n = 0; n < kLegs; ++n) r += p.platform_joints[n].norm();
  return r / kLegs;
}

const std::vector<std::string>& limit_names() {
  static const std::vector<std::string> names = {"crank_angle_min", "crank_angle_max", "crank_rate_max",
                                                 "torque_max",      "rod_angle_max",   "park_margin"};
  return names;
}

Platform::Platform() : Platform(hexapilot::preset("prototype")) {}
Platform::Platform(const Preset& preset) : Platform(preset, preset.params, preset.limits) {}
Platform::Platform(const Preset& preset, const Params& params) : Platform(preset, params, preset.limits) {}
Platform::Platform(const Preset& preset, const Params& params, const Limits& limits)
    : preset_(&preset), params_(params), limits_(limits) {
  validate_and_precompute();
  validate_limits();
}
Platform::Platform(const Params& params) : Platform(hexapilot::preset("prototype"), params) {}

const std::string& Platform::preset_name() const { return preset_->name; }

void Platform::set_params(const Params& params) {
  Platform candidate(*preset_, params, limits_);  // validates; throws before anything changes
  *this = candidate;
}

void Platform::set_limits(const Limits& limits) {
  Platform candidate(*preset_, params_, limits);
  *this = candidate;
}

namespace {

// Each field on its own (finite, in range, a real body); the geometric checks follow in Platform.
void check_fields(const Params& p) {
  for (int n = 0; n < kLegs; ++n) {
    require_finite(p.base_joints[n].data(), 3, "base_joints", kMaxLength, "m");
    require_finite(p.platform_joints[n].data(), 3, "platform_joints", kMaxLength, "m");
    require(std::isfinite(p.crank_axis_angles[n]), "crank_axis_angles",
            "crank_axis_angles has a non-finite entry");
  }
  check_link("crank", p.crank_length, p.crank_mass, p.crank_com, p.crank_inertia);
  check_link("rod", p.rod_length, p.rod_mass, p.rod_com, p.rod_inertia);
  require(std::isfinite(p.platform_mass) && p.platform_mass > 0.0, "platform_mass",
          "platform_mass must be positive, got " + fmt("%g kg", p.platform_mass));
  require_at_most(p.platform_mass, kMaxMass, "platform_mass", "kg");
  require_finite(p.platform_com.data(), 3, "platform_com", kMaxLength, "m");
  require_finite(p.platform_inertia.data(), 9, "platform_inertia", kMaxInertia, "kg m^2");
  require((p.platform_inertia - p.platform_inertia.transpose()).cwiseAbs().maxCoeff() <=
              1e-12 * p.platform_inertia.cwiseAbs().maxCoeff(),
          "platform_inertia", "platform_inertia must be symmetric");
  Eigen::SelfAdjointEigenSolver<Mat3> eig(p.platform_inertia);
  require(eig.eigenvalues().minCoeff() > 0.0, "platform_inertia",
          "platform_inertia must be positive definite, smallest eigenvalue " +
              fmt("%g kg m^2", eig.eigenvalues().minCoeff()));
  require(triangle(eig.eigenvalues()), "platform_inertia",
          "platform_inertia violates the triangle inequality of principal moments (eigenvalues " +
              fmt("%g, %g", eig.eigenvalues()[0], eig.eigenvalues()[1]) +
              fmt(", %g kg m^2)", eig.eigenvalues()[2]));
  require(std::isfinite(p.gravity) && p.gravity >= 0.0, "gravity",
          "gravity must be >= 0 (it acts along -Z), got " + fmt("%g m/s^2", p.gravity));
  require_at_most(p.gravity, kMaxGravity, "gravity", "m/s^2");
  require(p.home_pose.allFinite(), "home_pose", "home_pose has a non-finite entry");
  require_finite(p.home_pose.data(), 3, "home_pose", kMaxLength, "m");
  require(std::isfinite(p.condition_limit) && p.condition_limit > 1.0, "condition_limit",
          "condition_limit must be > 1, got " + fmt("%g", p.condition_limit));
}

}  // namespace

void validate(const Params& params) { Platform checked(params); }

void Platform::validate_and_precompute() {
  const Params& p = params_;
  check_fields(p);
  for (int n = 0; n < kLegs; ++n) {
    const double a = p.crank_axis_angles[n];
    radial_[n] = Vec3(std::cos(a), std::sin(a), 0.0);
    crank_axis_[n] = Vec3(-std::sin(a), std::cos(a), 0.0);
  }
  radius_ = platform_radius(p);
  require(radius_ > 0.0, "platform_joints", "platform_joints must not all sit at the platform centre");

  // The layout must reach the home pose, away from singularities.
  Configuration config;
  WorkspaceFailure failure;
  // (Each check runs before its message is formatted: argument order is unspecified.)
  const bool reachable = inverse_kinematics(*this, p.home_pose, config, &failure);
  require(reachable, "home_pose", "the layout cannot reach home_pose: " + failure.message());
  ReducedDynamics dyn;
  const bool regular = reduced_dynamics(*this, config, Vec6::Zero(), dyn);
  require(regular, "home_pose",
          "home_pose is a singular configuration: leg " +
              fmt("%.0f has A_vn condition number %.3g", dyn.worst_leg + 1, dyn.leg_condition));
  const double cb = bbar_condition(*this, dyn.Bbar);
  require(cb <= p.condition_limit, "home_pose",
          "home_pose is a singular configuration: Bbar condition number " + fmt("%.3g", cb));
}

namespace {

void require_positive(double v, const char* field, const char* unit) {
  require(std::isfinite(v) && v > 0.0, field,
          std::string(field) + " must be > 0 " + unit + ", got " + fmt("%g", v));
}

}  // namespace

// docs/mechanism.md, "Limits": each limit on its own, then against the mechanism at home_pose
// (the crank angles inside the stops) and at the park pose (forward kinematics must assemble
// it, inside the rod ends' cone).
void Platform::validate_limits() {
  const Limits& l = limits_;
  require(
      std::isfinite(l.crank_angle_min) && std::fabs(l.crank_angle_min) <= kPi, "limits.crank_angle_min",
      "limits.crank_angle_min must be a finite angle in [-pi, pi] rad, got " + fmt("%g", l.crank_angle_min));
  require(
      std::isfinite(l.crank_angle_max) && std::fabs(l.crank_angle_max) <= kPi, "limits.crank_angle_max",
      "limits.crank_angle_max must be a finite angle in [-pi, pi] rad, got " + fmt("%g", l.crank_angle_max));
  require(l.crank_angle_min < l.crank_angle_max, "limits.crank_angle_max",
          "limits.crank_angle_max must be above limits.crank_angle_min, got " +
              fmt("%g <= %g rad", l.crank_angle_max, l.crank_angle_min));
  require_positive(l.crank_rate_max, "limits.crank_rate_max", "rad/s");
  require_positive(l.torque_max, "limits.torque_max", "N m");
  require(std::isfinite(l.rod_angle_max) && l.rod_angle_max > 0.0 && l.rod_angle_max <= kPi,
          "limits.rod_angle_max",
          "limits.rod_angle_max must be in (0, pi] rad, got " + fmt("%g", l.rod_angle_max));
  require(std::isfinite(l.park_margin) && l.park_margin >= 0.0, "limits.park_margin",
          "limits.park_margin must be >= 0 rad, got " + fmt("%g", l.park_margin));

  // Home: every crank strictly inside the stops; the rod directions there set the rod ends' axes.
  Configuration home;
  inverse_kinematics(*this, params_.home_pose, home);  // reachable: validate_and_precompute
  const double inv_rod = 1.0 / params_.rod_length;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = home.legs[n];
    home_beta_[n] = std::atan2(leg.sb, leg.cb);
    // The rod in the crank's frame is Rz(gamma) Ry(lambda) e_x; the pin is the crank's axis e_y
    // made square to it.
    const Vec3 rod(leg.cg * leg.cl, leg.sg * leg.cl, -leg.sl), y(0.0, 1.0, 0.0);
    crank_end_pin_[n] = (y - y.dot(rod) * rod).normalized();
    platform_end_axis_[n] = home.R_p.transpose() * (leg.rod * inv_rod);
  }
  const double lo = home_beta_.minCoeff(), hi = home_beta_.maxCoeff();
  require(lo > l.crank_angle_min, "limits.crank_angle_min",
          "limits.crank_angle_min must be below every crank angle at home_pose (smallest " +
              fmt("%g rad), got %g rad", lo, l.crank_angle_min));
  require(hi < l.crank_angle_max, "limits.crank_angle_max",
          "limits.crank_angle_max must be above every crank angle at home_pose (largest " +
              fmt("%g rad), got %g rad", hi, l.crank_angle_max));
  const double beta_park = l.crank_angle_max - l.park_margin;
  require(beta_park > hi, "limits.park_margin",
          "limits.park_margin must leave the park pose below home: crank_angle_max - park_margin = " +
              fmt("%g rad is not above the largest crank angle at home, %g rad", beta_park, hi));

  // Park: forward kinematics from home to the cranks at beta_park, in steps (each warm-starts
  // the next, so Newton stays on the assembly mode of home).
  constexpr int kSteps = 8;
  Vec6 u = params_.home_pose;
  for (int k = 1; k <= kSteps; ++k) {
    const Vec6 beta = home_beta_ + (Vec6::Constant(beta_park) - home_beta_) * (double(k) / kSteps);
    const ForwardKinematicsResult fk = forward_kinematics(*this, beta, u);
    require(fk.converged, "limits.park_margin",
            "the park pose (every crank at crank_angle_max - park_margin = " +
                fmt("%g rad) cannot be assembled: ", beta_park) + fk.message);
    u = fk.u;
  }
  park_pose_ = u;
  LegMargins m;
  leg_margins(*this, park_pose_, Vec6::Zero(), Vec6::Zero(), m);
  const double rod = std::max(m.rod_angle_crank.maxCoeff(), m.rod_angle_platform.maxCoeff());
  require(rod <= 1.0, "limits.rod_angle_max",
          "limits.rod_angle_max must allow the park pose: its rod ends are misaligned by " +
              fmt("%g rad, limit %g rad", rod * l.rod_angle_max, l.rod_angle_max));
}

}  // namespace hexapilot
