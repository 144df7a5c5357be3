// Presets (docs/mechanism.md, "Presets"): a named platform as one record of the core, its
// mechanism (Params), its operating limits (Limits), the classical washout's defaults that suit
// it (WashoutParams) and the controller gains the cueing uses on it (Gains). Everything that
// needs a preset's defaults looks the record up by the name a Platform keeps (Platform::preset);
// nothing is matched by comparing parameters.
//
// And the limits read per leg (leg_margins): how close each leg's crank angle, crank rate, rod
// joints and torque are to their limits, as fractions (1 = at the limit), for the motion
// computer's envelope and the viewer's leg colours.
#pragma once

#include <string>
#include <vector>

#include "hexapilot/control.hpp"
#include "hexapilot/kinematics.hpp"
#include "hexapilot/params.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

struct Preset {
  std::string name;
  Params params;
  Limits limits;
  WashoutParams washout;
  Gains gains;  // the cueing's controller: CTC, with the plant as its model
};

// {"prototype", "full_scale"}: the paper's reduced-scale mechanism (Params()) and a rotary
// 6-RSU sized to carry a cockpit and a pilot.
const std::vector<std::string>& preset_names();
// The record of that name (static storage, never changes); throws InvalidParameter (field
// "preset") naming an unknown name and listing the known ones.
const Preset& preset(const std::string& name);

// Each leg's use of its limits at one state, as fractions of the limit (0 at home at rest,
// 1 at the limit, above 1 beyond it); Vec6 over the legs.
struct LegMargins {
  // Crank angle: the share of the travel from home to the stop on the side it has moved to,
  // (beta - beta_home) / (crank_angle_max - beta_home) or (beta_home - beta) / (beta_home -
  // crank_angle_min).
  Vec6 crank_angle = Vec6::Zero();
  Vec6 crank_rate = Vec6::Zero();          // |beta_dot| / crank_rate_max
  Vec6 rod_angle_crank = Vec6::Zero();     // lower rod end's misalignment / rod_angle_max
  Vec6 rod_angle_platform = Vec6::Zero();  // upper rod end's misalignment / rod_angle_max
  Vec6 torque = Vec6::Zero();              // |tau| / torque_max
  Vec6 worst() const;                      // per leg, the largest of the five
};

// The margins at pose u with velocity u_dot and crank torques tau [N m]: inverse kinematics,
// then per leg beta_dot = -(A_vn^-1 A_un u_dot)_beta (Eq. 20). Returns false outside the
// workspace (out untouched, `failure` filled if given). No heap allocation, no exceptions.
bool leg_margins(const Platform& platform, const Vec6& u, const Vec6& u_dot, const Vec6& tau, LegMargins& out,
                 WorkspaceFailure* failure = nullptr);

}  // namespace hexapilot
