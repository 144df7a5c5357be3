// The cueing pipeline's stages as the motion computer steps them (motion_core.hpp's
// TickPipeline): any washout of the pipeline (washout.hpp's Washout: the classical one, or another
// such as the MPC washout), the closed loop on the simulated mechanism (loop.hpp's ClosedLoop, the
// one implementation simulate() and CueingPipeline run; equal to simulate() on the same reference,
// tests/cpp/test_motion_pipeline.cpp), and the head motion with the otolith and canal models
// (pipeline.hpp's PerceptionStage, the one CueingPipeline runs). Nothing of the chain is written
// twice: this class only holds the stages and says what each step returned.
//
// The motion computer needs the stages apart because it puts its envelope between the
// reference and the loop, and its own engage and park profiles in place of the washout outside
// the engaged state. The washout's latency is the pipeline's: its reference for sample k comes
// with sample k + 1, one tick (washout.hpp).
#pragma once

#include <memory>

#include "hexapilot/control.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/motion_core.hpp"
#include "hexapilot/pipeline.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

class MotionPipeline final : public TickPipeline {
 public:
  // Copies the plant, the controller and the washout (validated by their own constructors); the
  // loop samples and holds its torque (hold = true), clips it at the plant's torque_max, at dt.
  // head: the pilot's head point in the platform's frame [m].
  MotionPipeline(const Platform& plant, const Controller& controller, const Washout& washout, double dt,
                 const Vec3& head = default_head());
  // The same taking the washout itself (no copy: a washout that cannot be copied cheaply, or that
  // runs a thread of its own).
  MotionPipeline(const Platform& plant, const Controller& controller, std::unique_ptr<Washout> washout,
                 double dt, const Vec3& head = default_head());

  void reset_cueing() override;
  // The washout's step: ok; refused (a non-finite input); failed (a status other than ok), or
  // the washout's own failure() after the step (failed, infeasible, late); nonfinite (a
  // reference with a NaN or an infinity).
  CueStatus cue(const Vec3& force, const Vec3& rate, Desired& reference) override;
  void reset_plant(const Vec6& u, const Vec6& u_dot) override;
  PlantStatus follow(const Desired& reference, AchievedState& state) override;
  void observe(const AchievedState& state, const Vec3& aircraft_force, const Vec3& aircraft_rate,
               CommandRecord& out) override;

  const ClosedLoop& loop() const { return loop_; }
  const Washout& washout() const { return *washout_; }
  Washout& washout() { return *washout_; }

 private:
  Vec3 neutral_force_;
  std::unique_ptr<Washout> washout_;
  ClosedLoop loop_;
  PerceptionStage perception_;
  double dt_;
};

// The loop settings MotionPipeline runs the plant with (dt, hold, torque clipped at the plant's
// torque_max): one place, for the replay and the tests.
LoopSettings motion_loop_settings(const Platform& plant, double dt);

// A test double: a washout that delegates to another and fails on cue, for the tests of the
// motion computer's fallback (tests/cpp/test_motion_core.cpp, tests/python/test_online.py through
// `_core.MotionComputer(..., washout_fault=...)`). Its steps number from its reset: step k (1-based,
// the k-th step since reset) fails when k is in [fail_from, fail_from + fail_count), after every
// reset (`every_reset`) or only until it has failed fail_count times. kind: failed
// (StageStatus::finished returned: the stage gives no reference), nonfinite (a NaN in the
// reference). No allocation.
class FailingWashout final : public Washout {
 public:
  enum class Kind { failed, nonfinite };
  FailingWashout(const Washout& inner, Kind kind, int fail_from, int fail_count = 1, bool every_reset = false)
      : inner_(inner.clone()), kind_(kind), from_(fail_from), count_(fail_count), every_(every_reset) {}
  StageStatus reset(const AircraftSample& first) override;
  StageStatus step(const AircraftSample& next, Desired& out) override;
  StageStatus finish(Desired& out) override { return inner_->finish(out); }
  const Vec6& next_pose() const override { return inner_->next_pose(); }
  int emitted() const override { return inner_->emitted(); }
  const WashoutTrace* trace() const override { return inner_->trace(); }
  std::unique_ptr<Washout> clone() const override;
  int failures() const { return failures_; }

 private:
  std::unique_ptr<Washout> inner_;
  Kind kind_;
  int from_, count_;
  bool every_;
  int steps_ = 0, failures_ = 0;
};

}  // namespace hexapilot
