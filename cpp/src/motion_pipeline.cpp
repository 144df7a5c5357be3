#include "hexapilot/motion_pipeline.hpp"

namespace hexapilot {

LoopSettings motion_loop_settings(const Platform& plant, double dt) {
  LoopSettings s;
  s.dt = dt;
  s.t_span = dt;  // not read by a step
  s.hold = true;
  s.saturate = true;
  s.torque_limit = Vec6::Constant(plant.limits().torque_max);
  return s;
}

MotionPipeline::MotionPipeline(const Platform& plant, const Controller& controller, const Washout& washout,
                               double dt, const Vec3& head)
    : plant_(plant),
      dt_(dt),
      neutral_force_(0.0, 0.0, plant.params().gravity),
      washout_(washout.clone()),
      loop_(plant, controller, motion_loop_settings(plant, dt)),
      head_(head, plant.params().gravity),
      aircraft_(dt),
      platform_(dt) {
  aircraft_.reset(neutral_force_, Vec3::Zero());
  platform_.reset(neutral_force_, Vec3::Zero());
  reset_cueing();
}

void MotionPipeline::reset_cueing() {
  AircraftSample trim;
  trim.force = neutral_force_;
  washout_->reset(trim);
}

bool MotionPipeline::cue(const Vec3& force, const Vec3& rate, Desired& reference) {
  AircraftSample s;
  s.force = force;
  s.rate = rate;
  return washout_->step(s, reference) == StageStatus::ok;
}

void MotionPipeline::reset_plant(const Vec6& u, const Vec6& u_dot) { loop_.reset(u, u_dot); }

PlantStatus MotionPipeline::follow(const Desired& reference, AchievedState& state) {
  const RunStatus st = loop_.step(ReferenceSegment::held(reference, dt_));
  switch (st) {
    case RunStatus::ok:
      break;
    case RunStatus::workspace:
      return PlantStatus::workspace;
    case RunStatus::singular:
      return PlantStatus::singular;
    case RunStatus::diverged:
    case RunStatus::error_bound:
      return PlantStatus::diverged;
  }
  // The state at the tick's sample t_k and the torque applied from it (a cue() run's row k).
  const LoopSample& s = loop_.sample();
  state.u = s.u;
  state.u_dot = s.u_dot;
  state.u_ddot = s.u_ddot;
  state.tau = s.tau;
  state.beta = s.crank_angles();
  return PlantStatus::ok;
}

void MotionPipeline::observe(const AchievedState& state, const Vec3& aircraft_force,
                             const Vec3& aircraft_rate, CommandRecord& out) {
  head_.evaluate(state.u, state.u_dot, state.u_ddot, out.platform_force, out.platform_rate);
  aircraft_.step(aircraft_force, aircraft_rate, out.perceived_aircraft_force, out.perceived_aircraft_rate);
  platform_.step(out.platform_force, out.platform_rate, out.perceived_platform_force,
                 out.perceived_platform_rate);
}

}  // namespace hexapilot
