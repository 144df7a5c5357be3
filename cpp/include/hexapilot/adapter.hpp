// The hardware adapter: how the motion computer talks to real drives, without Python
// (docs/online.md, "Plugging in a hardware adapter"). Each tick the computer hands it the crank
// command (angles, rates and the feed-forward torques of the reference) and reads back the
// measured crank angles; forward kinematics turns them into the achieved pose. The adapter runs
// in the loop thread: command() and measure() must not allocate, lock or block beyond the bus's
// own time; an error is returned as a status (the computer then stops, see sequencer.hpp) with
// a message from static storage.
//
// SimulatedAdapter stands in for a drive: a pure delay and a first-order lag per crank, so
// that the latency and the transport delay have something real to measure.
#pragma once

#include <string>
#include <vector>

#include "hexapilot/types.hpp"

namespace hexapilot {

struct CrankCommand {
  double time = 0.0;           // the tick's time [s]
  Vec6 angle = Vec6::Zero();   // beta_n [rad]
  Vec6 rate = Vec6::Zero();    // beta_dot_n [rad/s]
  Vec6 torque = Vec6::Zero();  // feed-forward tau_n of the reference (inverse dynamics) [N m]
};

struct CrankMeasurement {
  Vec6 angle = Vec6::Zero();  // measured beta_n [rad]
};

enum class AdapterStatus { ok, error };

class HardwareAdapter {
 public:
  virtual ~HardwareAdapter() = default;
  virtual const char* name() const = 0;
  // Before the loop starts (may allocate, may throw): the tick [s] and the crank angles the
  // platform rests at (the park pose's).
  virtual void open(double dt, const Vec6& resting_angles) = 0;
  // One tick: send the command, then read the measurement (the computer calls them in that order).
  virtual AdapterStatus command(const CrankCommand& command) = 0;
  virtual AdapterStatus measure(CrankMeasurement& out) = 0;
  // A stopping fault: hold the cranks (brakes). Must not throw.
  virtual void stop() = 0;
  // After a reset from a stopping fault: release the brakes (the computer then parks).
  virtual void resume() {}
  // Why the last call failed; static storage, valid until the next call.
  virtual const char* error() const { return ""; }
};

struct SimulatedAdapterSettings {
  double delay = 0.0;      // pure delay of the command [s], rounded to whole ticks
  double bandwidth = 0.0;  // first-order lag's corner frequency [Hz]; 0: none (angles follow at once)
  int fail_after = -1;     // one error at this tick (a transient drive fault, for tests); -1 never
};
// Throws std::invalid_argument naming the setting that is negative or not finite.
void validate(const SimulatedAdapterSettings& s);

// beta_m[k+1] = beta_m[k] + (1 - exp(-2 pi f_b dt)) (beta_c[k - n_d] - beta_m[k]), the exact
// discretisation of tau beta_m' = beta_c - beta_m for a command held over each tick, with
// n_d = round(delay / dt) ticks of delay; measure() returns beta_m[k + 1] after command k.
class SimulatedAdapter : public HardwareAdapter {
 public:
  explicit SimulatedAdapter(const SimulatedAdapterSettings& settings = {});
  const char* name() const override { return "simulated"; }
  void open(double dt, const Vec6& resting_angles) override;
  AdapterStatus command(const CrankCommand& command) override;
  AdapterStatus measure(CrankMeasurement& out) override;
  void stop() override { stopped_ = true; }
  void resume() override { stopped_ = false; }
  const char* error() const override { return error_; }
  int delay_ticks() const { return static_cast<int>(line_.size()); }
  bool stopped() const { return stopped_; }

 private:
  SimulatedAdapterSettings s_;
  double gain_ = 1.0;       // 1 - exp(-2 pi f_b dt)
  std::vector<Vec6> line_;  // the delay line (allocated in open)
  std::size_t head_ = 0;
  Vec6 angle_ = Vec6::Zero();
  long ticks_ = 0;
  bool stopped_ = false;
  const char* error_ = "";
};

}  // namespace hexapilot
