// The cueing pipeline's stages as the motion computer steps them (motion_core.hpp's
// TickPipeline): the washout (washout.hpp's Washout, the stage run_washout loops over offline:
// the classical one, or another such as the MPC washout), the closed loop on the simulated
// mechanism (loop.hpp's ClosedLoop, the one implementation simulate() runs over; equal to
// simulate() on the same reference, tests/cpp/test_motion_pipeline.cpp), the motion at the
// pilot's head (cueing.hpp's HeadMotion) and the otolith and canal models (vestibular.hpp's
// Perception, one for the aircraft and one for the platform).
//
// The motion computer needs the stages apart because it puts its envelope between the
// reference and the loop, and its own engage and park profiles in place of the washout outside
// the engaged state. The washout's latency is the pipeline's: its reference for sample k comes
// with sample k + 1, one tick (washout.hpp).
#pragma once

#include <memory>

#include "hexapilot/control.hpp"
#include "hexapilot/cueing.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/motion_core.hpp"
#include "hexapilot/vestibular.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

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

  const ClosedLoop& loop() const { return loop_; }
  const Washout& washout() const { return *washout_; }

 private:
  Platform plant_;
  double dt_;
  Vec3 neutral_force_;
  std::unique_ptr<Washout> washout_;
  ClosedLoop loop_;
  HeadMotion head_;
  vestibular::Perception aircraft_, platform_;
};

// The loop settings MotionPipeline runs the plant with (dt, hold, torque clipped at the plant's
// torque_max): one place, for the replay and the tests.
LoopSettings motion_loop_settings(const Platform& plant, double dt);

}  // namespace hexapilot
