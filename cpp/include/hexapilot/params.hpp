// The mechanism's parameters (docs/mechanism.md) and the validated Platform that holds them.
//
// Params is plain data: its default member values ARE the prototype preset's mechanism
// (preset.hpp), the single source of truth that Python reads through the bindings. Platform validates a
// Params once, when it is made or changed, and precomputes what the hot path needs; the hot path never
// validates.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hexapilot/types.hpp"

namespace hexapilot {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

struct Params {
  // Base revolute joints b_n in the inertial frame [m] (radius 0.20 m, polar angles below, z = 0).
  std::array<Vec3, kLegs> base_joints;
  // alpha_n: polar angle of crank n's revolute joint (Eq. 11); the crank swings in the vertical
  // plane through the base centre, R_n = Rz(alpha_n) Ry(beta_n) (Eq. 2) [rad].
  std::array<double, kLegs> crank_axis_angles;
  // Platform joints p_n in the platform's body frame [m] (radius 0.15 m, z_p = 0).
  std::array<Vec3, kLegs> platform_joints;

  double crank_length = 0.18;  // l, bottom link (Table II) [m]
  double crank_mass = 0.039;   // m, bottom link (Table II) [kg]
  double crank_com = 0.09;     // centre of mass along the crank's x axis from its joint: l/2 [m]
  Vec3 crank_inertia;  // principal inertia about the COM, link frame: diag(0, ml^2/12, ml^2/12) [kg m^2]

  double rod_length = 0.30;  // l', upper link (Table II) [m]
  double rod_mass = 0.065;   // m', upper link (Table II) [kg]
  double rod_com = 0.15;     // centre of mass along the rod's x axis from the crank tip: l'/2 [m]
  Vec3 rod_inertia;  // principal inertia about the COM, link frame: diag(0, m'l'^2/12, m'l'^2/12) [kg m^2]

  double platform_mass = 1.5;        // m_p (Table II) [kg]
  Vec3 platform_com = Vec3::Zero();  // centre of mass in the body frame [m]
  Mat3 platform_inertia;  // inertia about the COM, body frame (Eq. A6): diag(m r^2/4, m r^2/4, m r^2/2), r =
                          // 0.15 m [kg m^2]

  double gravity = 9.81;  // g, along -Z [m/s^2]
  Vec6 home_pose;         // u0 = [0, 0, 0.346, 0, 0, 0] [m, rad]

  // Numerical setting, not physics: a configuration whose leg block A_vn or whose Bbar (angle
  // columns scaled by the platform radius) has a condition number above this is singular.
  double condition_limit = 1e6;

  Params();  // the prototype preset's mechanism (docs/mechanism.md)
};

// The operating limits of a mechanism (docs/mechanism.md, "Limits"): what its drives, stops and
// rod-end joints allow. They are not physics (the dynamics never read them): the motion
// computer's envelope and the viewer's leg colours read them through leg_margins (preset.hpp).
// Defaults are the prototype's (cpp/src/preset.cpp derives the full-scale ones).
struct Limits {
  // beta_n is the crank angle of Eq. 2; +beta turns the crank tip down (docs/mechanism.md).
  double crank_angle_min =
      -1.5707963267948966;       // the upper stop, the crank vertical: beta_n >= -90 deg [rad]
  double crank_angle_max = 0.0;  // the lower stop, the crank level: beta_n <= 0 [rad]
  double crank_rate_max = 2.5;   // |beta_dot_n| [rad/s]
  double torque_max = 5.0;       // |tau_n| [N m]
  // Misalignment of either rod end, 0 at home_pose (docs/mechanism.md, "Limits"). Lower end: a
  // rod-end bearing on a pin fixed to the crank, free to turn about the pin, the pin square to
  // the rod at home and as close to the crank's axis as that allows; its misalignment is the
  // rod's angle out of the plane square to the pin. Upper end: a ball joint in a socket fixed to
  // the platform, its axis along the rod at home; its misalignment is the rod's angle from that
  // axis [rad].
  double rod_angle_max = 0.6108652381980153;  // 35 deg
  // Park pose: forward kinematics with every crank this far above the lower stop,
  // beta_n = crank_angle_max - park_margin (settled just clear of the stops) [rad].
  double park_margin = 0.05;
};

// The names of Limits' fields, in declaration order (Python's limits attributes, TOML keys).
const std::vector<std::string>& limit_names();

struct Preset;  // preset.hpp: a named mechanism with its limits, washout and controller defaults

// The names of Params' fields, in declaration order (Python uses them for TOML and attributes).
const std::vector<std::string>& parameter_names();

// Raised for parameters that cannot describe a working mechanism; the message names the field,
// and parameter() is its name in parameter_names() (empty where no single one is at fault).
class InvalidParameter : public std::invalid_argument {
 public:
  explicit InvalidParameter(const std::string& message, std::string parameter = "")
      : std::invalid_argument(message), parameter_(std::move(parameter)) {}
  const std::string& parameter() const { return parameter_; }

 private:
  std::string parameter_;
};

// Magnitude limits of the parameters, so that every product in the dynamics stays finite (the
// largest, about mass * gravity * length and mass * length^2 * rate^2, stays below 1e30 for any
// rate below 1e3 rad/s). Far beyond any desk-sized platform; a parameter above its limit is
// refused with an InvalidParameter naming the field and the limit.
constexpr double kMaxMass = 1e9;    // crank_mass, rod_mass, platform_mass [kg]
constexpr double kMaxLength = 1e3;  // lengths, COMs, joints, home_pose [m]
constexpr double kMaxInertia = kMaxMass * kMaxLength * kMaxLength;  // [kg m^2]
constexpr double kMaxGravity = 1e3;                                 // about 100 g [m/s^2]

// Validates a whole parameter set at once, exactly as Platform's constructor does: every field,
// then the layout's reach and regularity at home_pose. Throws InvalidParameter naming the first
// field at fault. Change several coupled fields together in one Params, then validate once.
void validate(const Params& params);

// Platform joints' radius: the length scale that turns angles into metres (cost weights, Bbar
// conditioning). Mean distance of p_n from the platform centre [m].
double platform_radius(const Params& p);

// A validated mechanism: parameters, limits and the preset (preset.hpp) it was made from, whose
// name it keeps whatever parameter is changed (the preset's washout and controller defaults go
// with it). Every constructor validates the parameters, then the limits against them, and
// throws InvalidParameter naming the first field at fault.
class Platform {
 public:
  Platform();                               // the "prototype" preset
  explicit Platform(const Preset& preset);  // the preset's mechanism and limits
  // Another mechanism (and limits) in a preset's family: its name, washout and gains stay.
  Platform(const Preset& preset, const Params& params);
  Platform(const Preset& preset, const Params& params, const Limits& limits);
  // Platform(preset("prototype"), params): Params() is the prototype's mechanism.
  explicit Platform(const Params& params);

  const Params& params() const { return params_; }
  void set_params(const Params& params);  // validates first (with the limits); unchanged on error
  const Limits& limits() const { return limits_; }
  void set_limits(const Limits& limits);  // validates first; unchanged on error
  const Preset& preset() const { return *preset_; }
  const std::string& preset_name() const;

  // Derived from the limits when validated: the park pose (Limits::park_margin) [m, rad] and
  // the crank angles at home_pose [rad].
  const Vec6& park_pose() const { return park_pose_; }
  const Vec6& home_crank_angles() const { return home_beta_; }
  // The rod ends' axes (Limits::rod_angle_max), unit vectors: the lower end's pin in crank n's
  // frame R_n, the upper end's socket axis in the platform's body frame.
  const Vec3& crank_end_pin(int n) const { return crank_end_pin_[n]; }
  const Vec3& platform_end_axis(int n) const { return platform_end_axis_[n]; }

  // Precomputed per leg: e_r = [cos alpha, sin alpha, 0], the crank axis a_y = [-sin alpha, cos alpha, 0].
  const Vec3& radial(int n) const { return radial_[n]; }
  const Vec3& crank_axis(int n) const { return crank_axis_[n]; }
  double radius() const { return radius_; }

 private:
  void validate_and_precompute();  // the mechanism (params_)
  void validate_limits();          // limits_ against the mechanism; fills the derived poses
  const Preset* preset_;
  Params params_;
  Limits limits_;
  std::array<Vec3, kLegs> radial_, crank_axis_;
  double radius_ = 0.15;
  Vec6 park_pose_ = Vec6::Zero(), home_beta_ = Vec6::Zero();
  std::array<Vec3, kLegs> crank_end_pin_, platform_end_axis_;
};

}  // namespace hexapilot
