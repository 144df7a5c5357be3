// The cueing pipeline's stages as the motion computer steps them (motion_core.hpp's
// TickPipeline): the washout (washout.hpp's Washout, the stage run_washout loops over offline:
// the classical one, or another such as the MPC washout), the closed loop on the simulated
// mechanism stepped one tick (MotionLoop below), the motion at the pilot's head (cueing.hpp's
// HeadMotion) and the otolith and canal models (vestibular.hpp's Perception, one for the
// aircraft and one for the platform).
//
// MotionLoop is loop.cpp's step with hold = true (the controller sampled at t_k, its torque held
// over the step, classical RK4 on (u, u_dot), the divergence bound, the torque clipped), written
// here one tick at a time because loop.hpp offers only whole runs; the same operations in the
// same order, so a session's plant equals simulate() on the same reference to round-off
// (tests/python/test_online.py). No pilot block (the motion computer has no pilot model).
//
// The motion computer needs the stages apart because it puts its envelope between the
// reference and the loop, and its own engage and park profiles in place of the washout outside
// the engaged state. The washout's latency is the pipeline's: its reference for sample k comes
// with sample k + 1, one tick (washout.hpp).
#pragma once

#include <memory>

#include "hexapilot/adaptive.hpp"
#include "hexapilot/control.hpp"
#include "hexapilot/cueing.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/motion_core.hpp"
#include "hexapilot/vestibular.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

// The closed loop one tick at a time (see above). reset() puts the plant at (u, u_dot) and the
// controller's state at its start; step() takes the tick's reference sample d_k and advances
// over [t_k, t_k+1): sample() is the state at t_k with the torque applied from it. No allocation.
class MotionLoop {
 public:
  MotionLoop(const Platform& plant, const Controller& controller, const LoopSettings& settings);
  MotionLoop(const MotionLoop&) = delete;
  MotionLoop& operator=(const MotionLoop&) = delete;
  void reset(const Vec6& u, const Vec6& u_dot);
  RunStatus step(const Desired& reference);
  // The state at the last step's t_k: pose, rate, the acceleration under tau, torque, cranks.
  const AchievedState& sample() const { return sample_; }

 private:
  RunStatus plant_model(const Vec6& u, const Vec6& u_dot);
  Vec6 plant_acceleration(const Vec6& tau) const;
  RunStatus control(const Vec6& u, const Vec6& u_dot, const Vec6& e, const Vec6& e_dot, const Vec6& u_ddot_d,
                    Vec6& tau);

  Platform plant_;
  Controller controller_;
  LoopSettings s_;
  Vec6 w_;
  bool same_, augmented_;
  AdaptiveState adaptive_;
  Configuration cfg_, cfg_model_;
  ReducedDynamics dyn_, dyn_model_;
  Vec6 u_ = Vec6::Zero(), v_ = Vec6::Zero();
  AchievedState sample_;
};

class MotionPipeline final : public TickPipeline {
 public:
  // Copies the plant, the controller and the washout (validated by their own constructors); the
  // loop samples and holds its torque (hold = true), clips it at the plant's torque_max, at the
  // washout's dt. head: the pilot's head point in the platform's frame [m].
  MotionPipeline(const Platform& plant, const Controller& controller, const Washout& washout, double dt,
                 const Vec3& head = default_head());

  void reset_cueing() override;
  bool cue(const Vec3& force, const Vec3& rate, Desired& reference) override;
  void reset_plant(const Vec6& u, const Vec6& u_dot) override;
  PlantStatus follow(const Desired& reference, AchievedState& state) override;
  void observe(const AchievedState& state, const Vec3& aircraft_force, const Vec3& aircraft_rate,
               CommandRecord& out) override;

  const Washout& washout() const { return *washout_; }

 private:
  Platform plant_;
  double dt_;
  Vec3 neutral_force_;
  std::unique_ptr<Washout> washout_;
  MotionLoop loop_;
  HeadMotion head_;
  vestibular::Perception aircraft_, platform_;
};

// The loop settings MotionPipeline runs the plant with (dt, hold, torque clipped at the plant's
// torque_max): one place, for the replay and the tests.
LoopSettings motion_loop_settings(const Platform& plant, double dt);

}  // namespace hexapilot
