// The envelope (docs/online.md, "The envelope"): every reference passes it before the command
// goes out, whatever the host sent.
//
// A reference (u_d, u_d_dot, u_d_ddot) is inside when inverse kinematics closes every leg and
// each leg's margins (preset.hpp, leg_margins: crank angle from home to its stop, crank rate,
// both rod-end angles, as fractions of the platform's Limits) are at most 1 - margin. Outside,
// it is limited: the deviation from neutral and the rates are scaled by the largest factor
// lambda in [0, 1] that brings it inside (bisection, `bisection_steps` halvings, so lambda is at
// most 2^-steps below the boundary's), and the verdict names the limit and the leg that bound
// it. With on_command = park the computer parks instead (an envelope fault).
//
// The torque limit is the plant's: the simulated mechanism's controller clips each torque at
// torque_max (the tick is flagged "saturated"); a hardware adapter's drive enforces its own.
//
// The achieved state (simulated, or measured through the adapter and forward kinematics) is
// checked against the limits themselves (margin 0, plus breach_tolerance): beyond is a breach,
// a fault that parks the platform.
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
  Envelope(const Platform& platform, const EnvelopeSettings& settings);
  // Limits `reference` in place (see above) and keeps its crank angles and rates for the
  // command (crank_angle(), crank_rate()). No allocation.
  EnvelopeVerdict limit(Desired& reference);
  const Vec6& crank_angle() const { return beta_; }
  const Vec6& crank_rate() const { return beta_dot_; }
  // The achieved state against the hard limits (torques included). No allocation.
  EnvelopeVerdict check_achieved(const Vec6& u, const Vec6& u_dot, const Vec6& tau);
  const EnvelopeSettings& settings() const { return s_; }
  const Vec6& neutral() const { return neutral_; }

 private:
  // Margins of (u, u_dot) without torque: false outside the workspace. Fills beta_, beta_dot_.
  bool margins(const Vec6& u, const Vec6& u_dot, const Vec6& tau, double& worst, EnvelopeLimit& which,
               int& leg, bool keep);
  void crank_state(const Vec6& u, const Vec6& u_dot);  // beta_, beta_dot_ of a reachable pose

  const Platform& platform_;
  EnvelopeSettings s_;
  Vec6 neutral_;
  Vec6 beta_ = Vec6::Zero(), beta_dot_ = Vec6::Zero();
  Configuration config_;
};

}  // namespace hexapilot
