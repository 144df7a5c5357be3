#include "hexapilot/preset.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace hexapilot {

namespace {

// docs/mechanism.md, "Presets": the full-scale rotary 6-RSU. The geometry is the prototype's
// scaled by kFullScale, so its workspace is the prototype's times kFullScale in translation and
// equal in rotation (inverse kinematics is invariant under a uniform scaling of every length):
// about +0.44 m of heave from home, the range a cockpit-carrying hexapod offers.
constexpr double kFullScale = 4.0;                   // geometric scale factor [-]
constexpr double kFullCrankMass = 12.0;              // steel box arm 100x50x5 mm, 0.72 m (7.9 kg) + hub [kg]
constexpr double kFullRodMass = 9.0;                 // steel tube 60x4 mm, 1.2 m (6.6 kg) + two rod ends [kg]
constexpr double kFullPlatformMass = 750.0;          // cockpit shell, seat, pilot, frame: mid of 500-1000 kg
constexpr double kCockpitSize[3] = {2.0, 1.6, 1.2};  // its inertia as a solid box (x, y, z) [m]
constexpr double kCockpitComHeight = 0.5;            // its centre of mass above the platform plane [m]

Params full_scale_params() {
  Params p;  // the prototype, then every length scaled
  for (int n = 0; n < kLegs; ++n) {
    p.base_joints[n] *= kFullScale;
    p.platform_joints[n] *= kFullScale;
  }
  p.crank_length *= kFullScale;  // 0.72 m
  p.crank_com *= kFullScale;     // l/2
  p.rod_length *= kFullScale;    // 1.20 m
  p.rod_com *= kFullScale;       // l'/2
  p.home_pose[2] *= kFullScale;  // 1.384 m
  p.crank_mass = kFullCrankMass;
  p.rod_mass = kFullRodMass;
  // Slender links, m l^2 / 12 about the transverse axes (as the prototype's).
  const double ic = p.crank_mass * p.crank_length * p.crank_length / 12.0;
  const double ir = p.rod_mass * p.rod_length * p.rod_length / 12.0;
  p.crank_inertia = Vec3(0.0, ic, ic);
  p.rod_inertia = Vec3(0.0, ir, ir);
  // The payload: a solid box m (b^2 + c^2) / 12 about each axis through its centre of mass.
  const double a = kCockpitSize[0], b = kCockpitSize[1], c = kCockpitSize[2];
  p.platform_mass = kFullPlatformMass;
  p.platform_com = Vec3(0.0, 0.0, kCockpitComHeight);
  p.platform_inertia =
      Vec3(p.platform_mass * (b * b + c * c) / 12.0, p.platform_mass * (a * a + c * c) / 12.0,
           p.platform_mass * (a * a + b * b) / 12.0)
          .asDiagonal();
  return p;
}

// docs/mechanism.md, "Limits": angles are scale-invariant (the prototype's stops, rod-end cone
// and park margin carry over); the rate and the torque are the full-scale manoeuvres' needs
// (0.53 rad/s, 3.3 kN m) times 1.5, rounded up.
Limits full_scale_limits() {
  Limits l;                // the prototype's angles
  l.crank_rate_max = 1.0;  // [rad/s]
  l.torque_max = 5000.0;   // [N m]
  return l;
}

// docs/cueing.md, "Defaults per platform": four times the travel, so the published full-size
// starting point w_n = 2.5 rad/s, lower break frequencies, more of the force, a 15 deg tilt.
WashoutParams full_scale_washout() {
  WashoutParams w;  // the prototype's, then
  w.force_scale = Vec3::Constant(0.7);
  w.force_limit = Vec3::Constant(4.0);   // [m/s^2]
  w.hp_frequency = Vec3(2.5, 2.5, 3.0);  // [rad/s]
  w.hp_break = Vec3(0.5, 0.5, 1.0);      // [rad/s]
  w.tilt_limit = 15.0 * kDeg;            // [rad]
  return w;
}

const std::vector<Preset>& registry() {
  // Gains(): CTC with kv = 60 1/s, kp = 900 1/s^2 on every axis, critically damped error
  // dynamics at 30 rad/s whatever the masses (the controller's model is the plant).
  static const std::vector<Preset> presets = {
      {"prototype", Params(), Limits(), WashoutParams(), Gains()},
      {"full_scale", full_scale_params(), full_scale_limits(), full_scale_washout(), Gains()},
  };
  return presets;
}

}  // namespace

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const Preset& p : registry()) v.push_back(p.name);
    return v;
  }();
  return names;
}

const Preset& preset(const std::string& name) {
  for (const Preset& p : registry())
    if (p.name == name) return p;
  std::string known;
  for (const std::string& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw InvalidParameter("unknown platform preset '" + name + "'; known: " + known, "preset");
}

Vec6 LegMargins::worst() const {
  return crank_angle.cwiseMax(crank_rate)
      .cwiseMax(rod_angle_crank)
      .cwiseMax(rod_angle_platform)
      .cwiseMax(torque);
}

namespace {

// The angle between two unit vectors, accurate near 0 [rad].
double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

}  // namespace

bool leg_margins(const Platform& platform, const Vec6& u, const Vec6& u_dot, const Vec6& tau, LegMargins& out,
                 WorkspaceFailure* failure) {
  Configuration c;
  if (!inverse_kinematics(platform, u, c, failure)) return false;
  const Limits& lim = platform.limits();
  const Vec6& home = platform.home_crank_angles();
  const double inv_rod = 1.0 / platform.params().rod_length;
  Mat36 A_un;
  Mat3 A_vn;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = c.legs[n];
    const double beta = std::atan2(leg.sb, leg.cb), d = beta - home[n];
    out.crank_angle[n] =
        d >= 0.0 ? d / (lim.crank_angle_max - home[n]) : -d / (home[n] - lim.crank_angle_min);
    // beta_dot from the leg's rows of Eq. 20: V_dot_n = -A_vn^-1 A_un u_dot.
    leg_jacobian(c, n, A_un, A_vn);
    const Vec3 v_dot = -A_vn.partialPivLu().solve(A_un * u_dot);
    out.crank_rate[n] = std::fabs(v_dot[0]) / lim.crank_rate_max;
    // The rod's direction in the crank's frame, Rz(gamma) Ry(lambda) e_x, and in the platform's.
    const Vec3 in_crank(leg.cg * leg.cl, leg.sg * leg.cl, -leg.sl);
    const Vec3 in_platform = c.R_p.transpose() * (leg.rod * inv_rod);
    // Lower end: the rod's angle out of the plane square to the pin; upper: from the socket's axis.
    const double along_pin = std::fabs(in_crank.dot(platform.crank_end_pin(n)));
    out.rod_angle_crank[n] = std::asin(std::min(along_pin, 1.0)) / lim.rod_angle_max;
    out.rod_angle_platform[n] = angle_between(in_platform, platform.platform_end_axis(n)) / lim.rod_angle_max;
    out.torque[n] = std::fabs(tau[n]) / lim.torque_max;
  }
  return true;
}

}  // namespace hexapilot
