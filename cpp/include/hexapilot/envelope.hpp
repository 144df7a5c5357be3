// The envelope (docs/online.md, "The envelope"): every reference passes it before the command
// goes out, whatever the host sent. Two checks, in order:
//
// 1. The pose. Inside when inverse kinematics closes every leg and each leg's position margins
//    (preset.hpp, leg_margins: the crank angle's share of its travel from home to its stop, both
//    rod-end angles, as fractions of the platform's Limits) are at most 1 - margin. Outside, the
//    target is the pose's deviation from neutral scaled by the largest factor lambda in [0, 1]
//    that brings it inside (bisection, `bisection_steps` halvings: lambda is at most 2^-steps
//    below the boundary's).
// 2. The crank rates. The reference's own (Eq. 20 on its u_dot) and the step from the last
//    command, (beta(target) - beta_last) / dt, are at most (1 - margin) crank_rate_max. Otherwise
//    the command moves from the last one toward the target by the largest share mu that keeps
//    every crank's step within that rate (bisection again).
// A reference that passes both goes out untouched. A limited one goes out with the rate of its
// own step, (u - u_last) / dt, and no acceleration (a limited command is a safety action, not
// a motion to feed forward), and the verdict names the limit and the leg that bound it. With
// park_on_command the computer parks instead (an envelope fault).
//
// The torque limit is the plant's: the simulated mechanism's controller clips each torque at
// torque_max (the tick is flagged "saturated"); a hardware adapter's drive enforces its own.
//
// The achieved state (simulated, or measured through the adapter and forward kinematics) is
// checked against the limits themselves (margin 0, plus breach_tolerance), crank rates and
// torques included: beyond is a breach, a fault that parks the platform.
#pragma once

#include <cstdint>

#include "hexapilot/kinematics.hpp"
#include "hexapilot/trajectory.hpp"

namespace hexapilot {

enum class EnvelopeLimit : uint8_t {
  none = 0,
  workspace,    // inverse kinematics does not close (a leg cannot reach)
  crank_angle,  // a crank near its stop
  crank_rate,   // a crank too fast
  rod_angle,    // a rod end near its cone's edge
  torque,       // a crank torque at torque_max
  count_
};
constexpr int kEnvelopeLimits = static_cast<int>(EnvelopeLimit::count_);
const char* envelope_limit_name(EnvelopeLimit l);

struct EnvelopeSettings {
  double margin = 0.05;            // commands keep this share of every limit free [-]
  double breach_tolerance = 0.02;  // the achieved state may exceed a limit by this share [-]
  int bisection_steps = 14;        // halvings of lambda when limiting (resolution 2^-14)
  bool park_on_command = false;    // a reference outside parks (fault) instead of being limited
};
// Throws std::invalid_argument naming a margin outside [0, 1), a negative tolerance or
// bisection_steps outside 1..40.
void validate(const EnvelopeSettings& s);

struct EnvelopeVerdict {
  EnvelopeLimit limit = EnvelopeLimit::none;  // what bound (none: inside)
  int leg = -1;                               // 0-based, -1 when none
  double worst = 0.0;                         // the largest margin before limiting [-]
  double scale = 1.0;                         // lambda kept (1: untouched)
};

class Envelope {
 public:
  // dt: the tick [s]; the last command starts at `start` (the park pose) at rest.
  Envelope(const Platform& platform, const EnvelopeSettings& settings, double dt, const Vec6& start);
  // Limits `reference` in place (see above), makes it the last command, and keeps its crank
  // angles and rates for the command (crank_angle(), crank_rate()). No allocation.
  EnvelopeVerdict limit(Desired& reference);
  const Vec6& crank_angle() const { return beta_; }
  const Vec6& crank_rate() const { return beta_dot_; }
  // The achieved state against the hard limits (torques included). No allocation.
  EnvelopeVerdict check_achieved(const Vec6& u, const Vec6& u_dot, const Vec6& tau);
  const EnvelopeSettings& settings() const { return s_; }
  const Vec6& neutral() const { return neutral_; }

 private:
  // The margins of (u, u_dot, tau): false outside the workspace; the largest, what and which leg.
  bool margins(const Vec6& u, const Vec6& u_dot, const Vec6& tau, double& worst, EnvelopeLimit& which,
               int& leg);
  // The crank angles of a reachable pose and their rates for u_dot (Eq. 20).
  void cranks(const Vec6& u, const Vec6& u_dot, Vec6& beta, Vec6& beta_dot);
  // The largest |beta(u) - beta_| / dt over the cranks, as a share of crank_rate_max, and its leg.
  double step_rate(const Vec6& u, int& leg);

  const Platform& platform_;
  EnvelopeSettings s_;
  double dt_;
  Vec6 neutral_;
  Vec6 beta_ = Vec6::Zero(), beta_dot_ = Vec6::Zero();  // the last command's
  Vec6 last_u_ = Vec6::Zero();                          // the last command's pose
  Configuration config_;
};

}  // namespace hexapilot
