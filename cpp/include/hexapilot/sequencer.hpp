// The motion computer's states and their sequencing (docs/online.md, "States"):
//
//   settled  --engage-->  engaging  --at neutral-->  engaged  --park, watchdog-->  parking
//   parking  --at the park pose-->  settled   (or fault, when a fault made it park)
//   any state --fault (park)--> parking --> fault;   any state --fault (stop)--> fault
//   fault    --reset-->  settled
//   engaged  --washout failure-->  engaging (from the last reference to neutral, then engaged)
//
// engaging and the lowering phase of parking follow a MotionProfile (a quintic in time, below)
// whose velocity, acceleration and jerk stay within SequencerSettings' bounds on every axis.
// engaged cues: the washout's input (or the DOF pose) fades in over fade_time after engaging,
// and fades out over fade_time before parking lowers the platform (so the cues return to
// neutral through the washout's own dynamics before the profile takes over from wherever the
// reference then is, continuous in pose, velocity and acceleration).
//
// The sequencer is plain logic on the loop's tick count: no clock, no I/O, no allocation.
#pragma once

#include <cstdint>

#include "hexapilot/packets.hpp"
#include "hexapilot/trajectory.hpp"

namespace hexapilot {

// Per-axis bounds of a profile.
struct MotionBounds {
  double velocity, acceleration, jerk;  // [m/s, m/s^2, m/s^3] or [rad/s, rad/s^2, rad/s^3]
};

// Why the computer faulted (recorded with the fault; fault_cause_name gives the session's names).
enum class FaultCause : uint8_t {
  none = 0,
  envelope,  // the achieved state breached the envelope's hard limits
  overrun,   // a streak of deadline misses
  adapter,   // the hardware adapter reported an error
  diverged,  // the plant (simulated mechanism) diverged or left its workspace
  count_
};
const char* fault_cause_name(FaultCause c);
// What a fault does: park (a profile to the park pose, then the latched fault) or stop at once
// (the command holds where it is and the adapter is told to stop; the drive's brakes hold it).
bool fault_parks(FaultCause c);  // envelope, overrun: park; adapter, diverged: stop

struct SequencerSettings {
  // Engaging and parking (the values of the full-scale motion bases' start-up: a rise of a
  // few seconds, well below the cueing's own motions).
  MotionBounds translation{0.1, 0.25, 1.0};
  MotionBounds rotation{0.2, 0.5, 2.0};
  double fade_time = 1.0;      // fade-in after engaging, fade-out before lowering [s]
  double watchdog_time = 0.2;  // host data older than this fades the cues out and parks [s]
  // Engage by itself after this many consecutive valid host samples, for hosts that cannot send
  // an engage command (FlightGear's packet); 0: only on an engage command.
  int engage_after = 30;
  int overrun_streak = 20;  // consecutive deadline misses that fault (park)
};
// Throws std::invalid_argument naming the setting that is not positive and finite.
void validate(const SequencerSettings& s);

// A quintic per axis from (p0, v0, a0) at t = 0 to (p1, 0, 0) at t = T, one T for all axes:
//   p(t) = p0 + v0 t + a0 t^2 / 2 + c3 t^3 + c4 t^4 + c5 t^5,
//   c3 = (20 D - 12 v0 T - 3 a0 T^2) / (2 T^3), c4 = (-30 D + 16 v0 T + 3 a0 T^2) / (2 T^4),
//   c5 = (12 D - 6 v0 T - a0 T^2) / (2 T^5), D = p1 - p0.
// plan() picks the shortest T on a geometric grid (ratio 1.1, from the rest-to-rest bound down
// by 4 and up by 1000) whose exact maxima of |v|, |a|, |j| over [0, T] (at the ends and at the
// roots of the next derivative: closed form for j's, bisection for a's) are within the bounds.
// From rest (v0 = a0 = 0) the rest-to-rest bound itself is feasible: max |v| = 1.875 D / T,
// max |a| = 5.7735 D / T^2, max |j| = 60 D / T^3. When no T is feasible (a start already
// beyond the bounds) it takes the T with the smallest largest ratio to them and says so.
class MotionProfile {
 public:
  // Returns true when the bounds hold; bounds: [0..2] translation, [3..5] rotation.
  bool plan(const Vec6& p0, const Vec6& v0, const Vec6& a0, const Vec6& p1, const MotionBounds& translation,
            const MotionBounds& rotation);
  void evaluate(double t, Desired& out) const;  // held at p1 after T
  double duration() const { return T_; }
  // The largest ratio of max |v|, |a|, |j| to the bounds over the axes at the chosen T (<= 1
  // when plan() returned true).
  double worst_ratio() const { return ratio_; }

 private:
  double T_ = 0.0, ratio_ = 0.0;
  Vec6 p0_ = Vec6::Zero(), v0_ = Vec6::Zero(), a0_ = Vec6::Zero(), c3_ = Vec6::Zero(), c4_ = Vec6::Zero(),
       c5_ = Vec6::Zero(), p1_ = Vec6::Zero();
};

// Where the reference of a tick comes from.
enum class ReferenceSource : uint8_t {
  hold,     // the park pose at rest (settled, fault)
  profile,  // the MotionProfile (engaging, parking's lowering)
  cueing,   // the washout (MDA) or the DOF filter, with the fade gain
  stopped,  // held where it was when a stopping fault came (fault)
};

// What the sequencer hears each tick.
struct SequencerInput {
  bool engage = false, park = false, reset = false;  // host or operator requests
  bool host_fresh = false;                           // the newest host sample is younger than watchdog_time
  int valid_run = 0;                    // consecutive valid host samples so far (reset by the watchdog)
  FaultCause fault = FaultCause::none;  // a fault detected this tick
  // The washout failed at the last tick (its reference was not used): engaged, a profile from the
  // last reference to neutral, then engaged again (the washout reset, the cues faded in); parking
  // in its fade-out, the profile to the park pose at once.
  bool cueing_failed = false;
};

// What the sequencer says each tick.
struct SequencerOutput {
  MotionState state = MotionState::settled;
  ReferenceSource source = ReferenceSource::hold;
  double fade = 0.0;                    // cueing: the share of the host's cue, 0 (neutral) .. 1
  bool start_cueing = false;            // cueing starts this tick: reset the washout in trim at neutral
  bool transition = false;              // the state changed this tick
  FaultCause fault = FaultCause::none;  // the latched fault
};

class Sequencer {
 public:
  // dt: the loop's tick [s]; park and neutral poses [m, rad].
  Sequencer(const SequencerSettings& settings, double dt, const Vec6& park_pose, const Vec6& neutral_pose);
  // One tick: the requests and faults of this tick, and the reference of the previous tick (the
  // start of any profile planned now). No allocation.
  const SequencerOutput& step(const SequencerInput& in, const Desired& last_reference);
  // The profile's reference at this tick (valid when source() == profile).
  void profile_reference(Desired& out) const;
  const SequencerOutput& output() const { return out_; }
  const MotionProfile& profile() const { return profile_; }
  const SequencerSettings& settings() const { return s_; }
  // Did the last profile planned keep its bounds (false: a start beyond them, see MotionProfile).
  bool profile_within_bounds() const { return profile_ok_; }

 private:
  enum class Phase : uint8_t { none, fade_in, cueing, fade_out, lowering };
  void enter(MotionState state, Phase phase);
  void plan_to(const Desired& from, const Vec6& to);

  SequencerSettings s_;
  double dt_;
  Vec6 park_, neutral_;
  int fade_ticks_;
  MotionState state_ = MotionState::settled;
  Phase phase_ = Phase::none;
  int phase_tick_ = 0;  // ticks since the phase began
  FaultCause fault_ = FaultCause::none;
  bool stopped_ = false;  // the latched fault stopped (rather than parked) the platform
  bool armed_ = false;    // the automatic engage may fire (a new run of valid samples began)
  double fade_ = 0.0, fade_start_ = 0.0;
  MotionProfile profile_;
  bool profile_ok_ = true;
  SequencerOutput out_;
};

}  // namespace hexapilot
