#include "hexapilot/motion_pipeline.hpp"

#include "kernels.hpp"

namespace hexapilot {

MotionLoop::MotionLoop(const Platform& plant, const Controller& controller, const LoopSettings& settings)
    : plant_(plant),
      controller_(controller),
      s_(settings),
      w_(settings.use_weights ? settings.weights : cost_weights(plant)),
      same_(same_params(plant.params(), controller.model().params())),
      augmented_(controller.adaptation().kind != Augmentation::none) {
  validate_settings(s_);
  reset(plant_.params().home_pose, Vec6::Zero());
}

void MotionLoop::reset(const Vec6& u, const Vec6& u_dot) {
  u_ = u;
  v_ = u_dot;
  if (augmented_)
    adaptive_.reset(controller_.adaptation(), controller_.gains(), controller_.model().params());
  sample_ = AchievedState();
  sample_.u = u;
  sample_.u_dot = u_dot;
}

RunStatus MotionLoop::plant_model(const Vec6& u, const Vec6& u_dot) {
  if (!u.allFinite() || !u_dot.allFinite()) return RunStatus::diverged;
  if (!inverse_kinematics(plant_, u, cfg_)) return RunStatus::workspace;
  if (!reduced_dynamics(plant_, cfg_, u_dot, dyn_)) return RunStatus::singular;
  return RunStatus::ok;
}

Vec6 MotionLoop::plant_acceleration(const Vec6& tau) const {
  // Eq. 24 solved for u_ddot by L D L^T, as loop.cpp does (the lower triangle is read).
  const Vec6 b = dyn_.Bbar * tau - dyn_.hbar;
  double Ma[6][6], ba[6], xa[6];
  for (int i = 0; i < 6; ++i) {
    ba[i] = b[i];
    for (int j = 0; j <= i; ++j) Ma[i][j] = dyn_.Mbar(i, j);
  }
  ldlt_solve6(Ma, ba, xa);
  return Vec6(xa[0], xa[1], xa[2], xa[3], xa[4], xa[5]);
}

RunStatus MotionLoop::control(const Vec6& u, const Vec6& u_dot, const Vec6& e, const Vec6& e_dot,
                              const Vec6& u_ddot_d, Vec6& tau) {
  const ReducedDynamics* dyn = &dyn_;
  const Configuration* cfg = &cfg_;
  if (!same_) {
    if (!inverse_kinematics(controller_.model(), u, cfg_model_)) return RunStatus::workspace;
    if (!reduced_dynamics(controller_.model(), cfg_model_, u_dot, dyn_model_)) return RunStatus::singular;
    dyn = &dyn_model_;
    cfg = &cfg_model_;
  }
  ControlStatus cs;
  if (augmented_)
    cs = torque_for_force(controller_.model(), *dyn,
                          adaptive_.force(*dyn, *cfg, u_dot, e, e_dot, u_ddot_d, true), tau);
  else
    cs = computed_torque(controller_.model(), *dyn,
                         commanded_acceleration(controller_.gains(), e, e_dot, u_ddot_d), tau);
  if (cs != ControlStatus::ok) return RunStatus::singular;
  if (!tau.allFinite()) return RunStatus::diverged;
  if (s_.saturate) tau = tau.cwiseMax(-s_.torque_limit).cwiseMin(s_.torque_limit);
  return RunStatus::ok;
}

RunStatus MotionLoop::step(const Desired& des) {
  const double h = s_.dt;
  const Vec6 e = des.u - u_, e_dot = des.u_dot - v_;
  if (!u_.allFinite() || !v_.allFinite()) return RunStatus::diverged;
  if (!((w_.cwiseProduct(e)).cwiseAbs().maxCoeff() <= s_.error_bound)) return RunStatus::error_bound;
  RunStatus st = plant_model(u_, v_);
  if (st != RunStatus::ok) return st;
  Vec6 tau;
  if ((st = control(u_, v_, e, e_dot, des.u_ddot, tau)) != RunStatus::ok) return st;
  const Vec6 a1 = plant_acceleration(tau);
  if (!a1.allFinite()) return RunStatus::diverged;
  sample_.u = u_;
  sample_.u_dot = v_;
  sample_.u_ddot = a1;
  sample_.tau = tau;
  sample_.beta = coordinates(cfg_).segment<6>(6);
  // RK4 stages 2-4 under the held torque.
  const double c[3] = {0.5, 0.5, 1.0};
  Vec6 vs[3], as[3];
  const Vec6* prev_v = &v_;
  const Vec6* prev_a = &a1;
  for (int i = 0; i < 3; ++i) {
    const Vec6 us = u_ + c[i] * h * *prev_v;
    vs[i] = v_ + c[i] * h * *prev_a;
    if ((st = plant_model(us, vs[i])) != RunStatus::ok) return st;
    as[i] = plant_acceleration(tau);
    prev_v = &vs[i];
    prev_a = &as[i];
  }
  if (augmented_) adaptive_.advance(h);
  u_ += (h / 6.0) * (v_ + 2.0 * vs[0] + 2.0 * vs[1] + vs[2]);
  v_ += (h / 6.0) * (a1 + 2.0 * as[0] + 2.0 * as[1] + as[2]);
  return RunStatus::ok;
}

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
  const RunStatus st = loop_.step(reference);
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
  state = loop_.sample();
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
