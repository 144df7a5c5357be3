#include "hexapilot/motion_pipeline.hpp"

#include <cmath>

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
    : MotionPipeline(plant, controller, washout.clone(), dt, head) {}

MotionPipeline::MotionPipeline(const Platform& plant, const Controller& controller,
                               std::unique_ptr<Washout> washout, double dt, const Vec3& head)
    : neutral_force_(0.0, 0.0, plant.params().gravity),
      washout_(std::move(washout)),
      loop_(plant, controller, motion_loop_settings(plant, dt)),
      perception_(head, plant.params().gravity, dt),
      dt_(dt) {
  // The perceptions run through every state of the computer, from the neutral cue.
  perception_.reset_aircraft(neutral_force_, Vec3::Zero());
  perception_.reset_platform(neutral_force_, Vec3::Zero());
  reset_cueing();
}

void MotionPipeline::reset_cueing() {
  AircraftSample trim;
  trim.force = neutral_force_;
  washout_->reset(trim);
}

CueStatus MotionPipeline::cue(const Vec3& force, const Vec3& rate, Desired& reference) {
  AircraftSample s;
  s.force = force;
  s.rate = rate;
  const StageStatus st = washout_->step(s, reference);
  if (st == StageStatus::non_finite_input) return CueStatus::refused;
  if (st != StageStatus::ok) return CueStatus::failed;
  switch (washout_->failure()) {
    case WashoutFailure::none:
      break;
    case WashoutFailure::failed:
      return CueStatus::failed;
    case WashoutFailure::infeasible:
      return CueStatus::infeasible;
    case WashoutFailure::late:
      return CueStatus::late;
  }
  if (!(reference.u.allFinite() && reference.u_dot.allFinite() && reference.u_ddot.allFinite()))
    return CueStatus::nonfinite;
  return CueStatus::ok;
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
  perception_.step(state.u, state.u_dot, state.u_ddot, aircraft_force, aircraft_rate, out);
}

StageStatus FailingWashout::reset(const AircraftSample& first) {
  steps_ = 0;
  return inner_->reset(first);
}

StageStatus FailingWashout::step(const AircraftSample& next, Desired& out) {
  const StageStatus st = inner_->step(next, out);
  ++steps_;
  const bool armed = every_ || failures_ < count_;  // once in all, unless after every reset
  if (st != StageStatus::ok || !armed || steps_ < from_ || steps_ >= from_ + count_) return st;
  ++failures_;
  if (kind_ == Kind::failed) return StageStatus::finished;
  out.u[0] = std::nan("");
  return StageStatus::ok;
}

std::unique_ptr<Washout> FailingWashout::clone() const {
  auto c = std::make_unique<FailingWashout>(*inner_, kind_, from_, count_, every_);
  c->steps_ = steps_, c->failures_ = failures_;
  return c;
}

}  // namespace hexapilot
