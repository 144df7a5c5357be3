// One tick of the motion computer, with no clock, no socket and no thread (docs/online.md): the
// datagrams read this tick go through receive(), then tick() makes the command. The loop thread
// (motion_computer.hpp) calls it against the clock; a replay calls it with a recorded session's
// datagrams at their recorded ticks and gets the same commands (the logic runs on the tick count
// only: the watchdog, the rate limiter, the upsampling and the sequencing never read a clock).
//
// A tick:
//   1. the newest valid host sample of the tick, upsampled to the loop's rate (Upsampler);
//   2. the sequencer (sequencer.hpp): the state, and where the reference comes from;
//   3. the reference: the park pose, the engage or park profile, or the cueing: in MDA mode the
//      pipeline's washout on the faded sample, in DOF mode the host's pose (faded) through a
//      critically damped second-order filter (DofFilter);
//   4. the envelope (envelope.hpp) limits the reference and gives its crank angles and rates;
//   5. the plant: the pipeline's controller and simulated mechanism, or the hardware adapter
//      (the crank command out, the measured angles back, forward kinematics);
//   6. the achieved state against the envelope's hard limits (a breach faults), the head motion;
//   7. the command record.
// No allocation in receive() or tick() (tests/cpp/test_alloc_online.cpp).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

#include "hexapilot/adapter.hpp"
#include "hexapilot/envelope.hpp"
#include "hexapilot/packets.hpp"
#include "hexapilot/recorder.hpp"
#include "hexapilot/sequencer.hpp"

namespace hexapilot {

enum class HostFormat : uint8_t { fgnetfdm = 0, hexapilot = 1 };
enum class Upsampling : uint8_t { hold = 0, linear = 1 };
const char* host_format_name(HostFormat f);
const char* upsampling_name(Upsampling u);

// The plant's state after a tick.
struct AchievedState {
  Vec6 u = Vec6::Zero(), u_dot = Vec6::Zero(), u_ddot = Vec6::Zero();  // achieved pose and rates
  Vec6 tau = Vec6::Zero();                                             // crank torques [N m]
  Vec6 beta = Vec6::Zero();                                            // crank angles [rad]
};
enum class PlantStatus { ok = 0, diverged, workspace, singular };

// What a tick's cueing gave (TickPipeline::cue). refused: the input was not finite (the washout
// did not step; the tick holds the last reference). The others are washout failures: the
// washout's reference is not used, the tick falls back to a safe command (docs/online.md,
// "Washout failures"), counts it and records it.
enum class CueStatus : uint8_t {
  ok = 0,
  refused,     // a non-finite input, refused by the washout
  failed,      // the washout (its solver) failed
  infeasible,  // the washout's start was outside its constraints (the MPC's infeasible start)
  nonfinite,   // the washout returned a non-finite reference
  late,        // the washout's solve missed its time budget (its control period)
  count_
};
const char* cue_status_name(CueStatus s);  // "ok", "refused", "failed", "infeasible", "nonfinite", "late"
constexpr int kCueStatuses = static_cast<int>(CueStatus::count_);

// What the motion computer needs of the cueing pipeline: the washout stepped one sample at a
// time, the controller and the simulated mechanism stepped one tick, and the head motion of an
// achieved state. The pipeline's object implements it (its washout, its loop step: one
// implementation of each); tests implement it with simple stand-ins.
class TickPipeline {
 public:
  virtual ~TickPipeline() = default;
  // The washout in trim at the neutral input (f = g e_z, omega = 0), its reference the neutral
  // pose at rest.
  virtual void reset_cueing() = 0;
  // One sample of the aircraft's motion at the head, pilot's frame [m/s^2, rad/s] -> the
  // reference of this tick (valid only when ok).
  virtual CueStatus cue(const Vec3& force, const Vec3& rate, Desired& reference) = 0;
  // The simulated mechanism at (u, u_dot), the controller's state reset.
  virtual void reset_plant(const Vec6& u, const Vec6& u_dot) = 0;
  // The controller and the simulated mechanism over one tick toward the reference, torques
  // clipped at torque_limit (per crank) [N m].
  virtual PlantStatus follow(const Desired& reference, AchievedState& state) = 0;
  // The motion at the pilot's head of an achieved state and its perception, with the
  // aircraft's (zero in DOF mode): the platform_* and perceived_* fields of `out`.
  virtual void observe(const AchievedState& state, const Vec3& aircraft_force, const Vec3& aircraft_rate,
                       CommandRecord& out) = 0;
};

// The host's sample at the loop's rate. hold: the newest sample until the next (no delay to
// its first use; a zero-order hold's lag is half a host period on average). linear: from where
// the output is when a sample arrives, a ramp to it over the last measured host period (no
// steps; it reaches each sample one host period after it arrived: that much delay).
class Upsampler {
 public:
  explicit Upsampler(Upsampling kind = Upsampling::hold, int max_period_ticks = 100)
      : kind_(kind), max_period_(max_period_ticks) {}
  void reset(const Vec6& value);
  void accept(const Vec6& sample, long tick);
  const Vec6& value(long tick);  // the value at this tick (call once per tick, in order)

 private:
  Upsampling kind_;
  int max_period_;
  Vec6 value_ = Vec6::Zero(), from_ = Vec6::Zero(), to_ = Vec6::Zero();
  long accepted_tick_ = -1, previous_tick_ = -1;
  int period_ = 1;
};

// DOF mode's reference filter, per axis x'' = w^2 (r - x) - 2 w x' (critically damped, its
// delay 2 / w at low frequency), integrated exactly for the target r held over each tick:
// with e = x - r, e(t) = (e0 + (v0 + w e0) t) exp(-w t), x'(t) = (v0 - w (v0 + w e0) t) exp(-w t).
class DofFilter {
 public:
  DofFilter(double frequency, double dt);
  void reset(const Vec6& pose);  // at rest there
  void step(const Vec6& target, Desired& out);

 private:
  double w_, dt_, decay_;
  Vec6 x_ = Vec6::Zero(), v_ = Vec6::Zero();
};

struct MotionSettings {
  double rate_hz = 1000.0;  // the loop's rate
  HostFormat format = HostFormat::fgnetfdm;
  HostMode mode = HostMode::mda;  // FlightGear's packet is MDA; hexapilot packets must carry this mode
  Upsampling upsampling = Upsampling::hold;
  double dof_frequency = 50.0;  // DofFilter's w [rad/s]: 40 ms of delay
  SequencerSettings sequencer;
  EnvelopeSettings envelope;
  PacketLimits packet_limits;
  double packet_rate = 2000.0;  // accepted packets per second at most (RateLimiter), above: flood
  double packet_burst = 64.0;
  int max_reads_per_tick = 64;  // datagrams read per tick at most; the rest wait (or the kernel drops them)
};
// Throws std::invalid_argument naming the setting at fault.
void validate(const MotionSettings& s);

// Where tick() reports what happened (the recorder in the loop, a list in a replay; may be null).
class EventSink {
 public:
  virtual ~EventSink() = default;
  virtual void event(const EventRecord& e) = 0;
};

class MotionCore {
 public:
  // pipeline: may be null only for DOF mode with an adapter (then no head motion is computed).
  // adapter: null for the simulated mechanism (the pipeline's plant). Both must outlive the core.
  // Throws std::invalid_argument for settings or combinations that cannot run.
  MotionCore(const Platform& platform, TickPipeline* pipeline, HardwareAdapter* adapter,
             const MotionSettings& settings, MotionCounters& counters, EventSink* events = nullptr);

  // One datagram read in the current tick (before tick()); its verdict. No allocation.
  PacketReason receive(const uint8_t* data, std::size_t size);
  // An operator's request (engage, park, reset), taken at the next tick.
  void request(HostCommand c);
  // The tick: `missed` says whether the previous tick missed its deadline. No allocation.
  void tick(bool missed, CommandRecord& out);

  long ticks() const { return tick_; }
  double dt() const { return dt_; }
  MotionState state() const { return sequencer_.output().state; }
  // This tick's reference came from the host (cueing), so the command used the newest sample.
  bool used_host() const { return used_host_; }
  // A new sample was accepted for this tick (its arrival starts a latency).
  bool new_sample() const { return new_sample_; }
  const Sequencer& sequencer() const { return sequencer_; }
  const MotionSettings& settings() const { return s_; }
  const Vec6& park_pose() const { return park_; }
  // The age of the newest host sample at the last tick [s] (inf before any).
  double host_age() const { return host_age_; }

 private:
  void emit(EventKind kind, uint8_t code = 0, uint8_t code2 = 0, double a = 0, double b = 0, double c = 0);
  void reference(const SequencerOutput& so, Desired& ref, CommandRecord& out);
  PlantStatus plant(const Desired& ref, const Envelope& env, CommandRecord& out);
  void washout_failed(CueStatus why, Desired& ref);

  const Platform& platform_;
  TickPipeline* pipeline_;
  HardwareAdapter* adapter_;
  MotionSettings s_;
  MotionCounters& counters_;
  EventSink* events_;
  double dt_;
  Vec6 park_, neutral_;
  Sequencer sequencer_;
  Envelope envelope_;
  Upsampler upsampler_;
  DofFilter dof_;
  RateLimiter limiter_;
  SequenceCheck sequence_;
  std::array<uint8_t, kFgNetFdmSize> last_fg_{};  // the last accepted FlightGear packet (duplicates)
  bool have_fg_ = false;

  long tick_ = 0;
  HostSample newest_;
  Vec6 host_ = Vec6::Zero();  // the host's sample at this tick (upsampled)
  bool new_sample_ = false, any_sample_ = false, fresh_ = false, used_host_ = false;
  long accepted_tick_ = -1;
  long watchdog_ticks_ = 1;  // watchdog_time in ticks
  int valid_run_ = 0;
  double host_age_ = INFINITY;
  uint32_t accepted_ = 0;
  bool want_engage_ = false, want_park_ = false, want_reset_ = false;
  int miss_streak_ = 0;
  bool cueing_failed_ = false;  // the washout failed this tick: the sequencer falls back next tick
  FaultCause pending_fault_ = FaultCause::none;
  EnvelopeVerdict pending_breach_;
  Desired last_ref_;
  AchievedState state_;
  Vec6 last_pose_ = Vec6::Zero();
  bool stopped_ = false;  // a stopping fault holds the plant
  long limited_since_ = -1;
  ForwardKinematicsResult fk_;
};

}  // namespace hexapilot
