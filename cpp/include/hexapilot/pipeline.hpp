// The cueing pipeline, one sample at a time (docs/cueing.md, "The pipeline"):
//
//   aircraft sample (specific force, angular velocity at the head, pilot's frame)
//     -> washout (washout.hpp: ClassicalWashout, or any Washout)  -> reference sample u_d(t_k)
//     -> the reference over the step (loop.hpp's ReferenceSegment::held)
//     -> the platform: the closed loop (loop.hpp's ClosedLoop: controller, plant, RK4), or the
//        state measured on a real platform (a pose, or crank angles through forward kinematics)
//     -> head motion (cueing.hpp) -> otolith and canal filters (vestibular.hpp), aircraft and platform
//     -> the metrics' accumulators (cueing.hpp's CueingScore) and, when the platform cannot follow,
//        the status and the pose axis that ran out.
//
// One code path for three uses: cue() over a recorded run (run_cueing below), the tuning's batch
// (cueing_batch, threads and SIMD lanes), and a real-time motion computer (push a sample, pop the
// output). Streaming equals batch: pushing samples one at a time gives exactly what run_cueing gives.
//
// Latency: the washout returns sample k's reference when it receives sample k + 1 (the classical
// washout's rotational channel takes the rate's derivative over [t_k, t_k+1) from the next sample),
// so a sample's output comes out one push after the sample, one step dt in real time (1 ms at
// 1 kHz). With hold = false the simulated loop also reads the next reference at the end of the step
// (RK4's last stage), which adds one more sample. finish() (no next sample) flushes what waits.
//
// Allocation: construction allocates (the loop, the washout's copy, the workspace ranges); reset,
// push, finish and pop do not. Refusals and failures are statuses, never exceptions.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "hexapilot/control.hpp"
#include "hexapilot/cueing.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/vestibular.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

// Where the platform's motion comes from.
enum class PlantSource {
  simulated,  // the closed loop of loop.hpp on the plant, from rest at u_d(0)
  measured,   // given at every push (a real platform): the pipeline commands and scores it
};

struct PipelineSettings {
  // The closed loop's settings: dt (also the washout's and the filters' step), hold, torque
  // saturation, error bound, cost weights, pilot. t_span, the start state and max_series_bytes are
  // not read (the loop starts at rest at the washout's first pose; the run lasts as long as its
  // samples).
  LoopSettings loop;
  Vec3 head = default_head();  // the head point in the platform's frame [m]
  bool use_ranges = false;     // otherwise workspace_ranges(plant) at construction
  AxisRanges ranges = AxisRanges::Zero();
  PlantSource source = PlantSource::simulated;
};

// The platform's state at a sample, as measured (PlantSource::measured).
struct PlantState {
  Vec6 u = Vec6::Zero(), u_dot = Vec6::Zero(), u_ddot = Vec6::Zero();  // pose, rate, acceleration
};

// One sample of the pipeline's output.
struct CueingSample {
  long k = 0;               // sample index
  double t = 0.0;           // k dt [s]
  AircraftSample aircraft;  // the input at the head
  Desired reference;        // u_d(t_k), u_d_dot, u_d_ddot (held over the step)
  WashoutTrace trace;       // the classical washout's (zeros for a washout that keeps none)
  Vec6 u = Vec6::Zero(), u_dot = Vec6::Zero(), u_ddot = Vec6::Zero();  // the platform at t_k
  Vec6 tau = Vec6::Zero();  // crank torques from t_k [N m] (measured source: the controller's command)
  Vec3 platform_force = Vec3::Zero(), platform_rate = Vec3::Zero();  // at the head, pilot's frame
  Vec3 perceived_aircraft_force = Vec3::Zero(), perceived_aircraft_rate = Vec3::Zero();
  Vec3 perceived_platform_force = Vec3::Zero(), perceived_platform_rate = Vec3::Zero();
};

// The back of the chain, one sample: the platform's motion at the pilot's head (cueing.hpp's
// HeadMotion) and the otolith and canal models (vestibular.hpp's Perception) of the aircraft's and of
// the platform's motion. One implementation for CueingPipeline and the motion computer's pipeline
// (motion_pipeline.hpp); `Out` is any record with the fields platform_force, platform_rate,
// perceived_aircraft_force, perceived_aircraft_rate, perceived_platform_force and
// perceived_platform_rate (CueingSample, the motion computer's CommandRecord). No allocation.
class PerceptionStage {
 public:
  PerceptionStage(const Vec3& head, double gravity, double dt)
      : head_(head, gravity), aircraft_(dt), platform_(dt) {}
  // Both models in steady state for the given inputs (the aircraft's; the platform's motion at the
  // head).
  void reset_aircraft(const Vec3& force, const Vec3& rate) { aircraft_.reset(force, rate); }
  void reset_platform(const Vec3& force, const Vec3& rate) { platform_.reset(force, rate); }
  // The platform's motion at the head for the pose u with its rate and acceleration.
  void head_motion(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, Vec3& force, Vec3& rate) const {
    head_.evaluate(u, u_dot, u_ddot, force, rate);
  }
  // One sample: the head motion of the platform's state into o.platform_*, then both models.
  // reset_platform_first: the platform's model starts in steady state at this sample's head motion.
  template <class Out>
  void step(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, const Vec3& aircraft_force,
            const Vec3& aircraft_rate, Out& o, bool reset_platform_first = false) {
    head_.evaluate(u, u_dot, u_ddot, o.platform_force, o.platform_rate);
    if (reset_platform_first) platform_.reset(o.platform_force, o.platform_rate);
    aircraft_.step(aircraft_force, aircraft_rate, o.perceived_aircraft_force, o.perceived_aircraft_rate);
    platform_.step(o.platform_force, o.platform_rate, o.perceived_platform_force, o.perceived_platform_rate);
  }
  const Vec3& head() const { return head_.head(); }

 private:
  HeadMotion head_;
  vestibular::Perception aircraft_, platform_;
};

enum class PipelineStatus {
  ok = 0,
  non_finite_input,         // refused: a NaN or an infinity in the aircraft sample or the measured state
  not_reset,                // push or finish before reset
  ended,                    // push or finish after the run ended (finished, or failed before)
  failed,                   // this push's sample: the platform cannot follow (status(), failed() say how)
  start_outside_workspace,  // reset: the washout's first pose is outside the workspace
  wrong_source,             // a push for the other PlantSource
  forward_kinematics,       // push_cranks: the crank angles give no pose (forward kinematics failed)
};
const char* pipeline_status_name(PipelineStatus s);

class CueingPipeline {
 public:
  // Validates (std::invalid_argument naming the field: the washout's own, the loop settings, the
  // head, the ranges; InvalidParameter for the controller), copies the platform, the controller and
  // the washout, and computes the workspace ranges unless given.
  CueingPipeline(const Platform& plant, const Controller& controller, const Washout& washout,
                 const PipelineSettings& settings);
  CueingPipeline(const Platform& plant, const Controller& controller, const WashoutParams& washout,
                 const PipelineSettings& settings);
  ~CueingPipeline();
  CueingPipeline(CueingPipeline&&) noexcept;
  CueingPipeline& operator=(CueingPipeline&&) noexcept;

  // Trim: the washout and both perceptions in steady state for the first sample (sample 0); the
  // simulated platform at rest at the washout's first pose. Forgets the previous run.
  PipelineStatus reset(const AircraftSample& first);
  // The next aircraft sample (simulated source). Completes the sample `latency()` before it.
  PipelineStatus push(const AircraftSample& sample);
  // The next aircraft sample with the measured platform state at the sample this push completes
  // (measured source; latency 1): its pose, rate and acceleration.
  PipelineStatus push(const AircraftSample& sample, const PlantState& measured);
  // The same from the measured crank angles beta and their rates [rad, rad/s]: the pose by forward
  // kinematics warm-started at the last one, the rate through the crank Jacobian (beta_dot = J u_dot),
  // the acceleration as the backward difference of the rates (zero at the first sample).
  PipelineStatus push_cranks(const AircraftSample& sample, const Vec6& beta, const Vec6& beta_dot);
  // No more samples: completes what waits (simulated source).
  PipelineStatus finish();
  // ... with the measured state at the last sample (measured source).
  PipelineStatus finish(const PlantState& measured);
  PipelineStatus finish_cranks(const Vec6& beta, const Vec6& beta_dot);
  // The completed samples, oldest first (at most two wait; a third drops the oldest).
  bool pop(CueingSample& out);
  // The same without a copy: the sample stays valid until the next push or finish; null if none.
  const CueingSample* pop();

  int latency() const;       // pushes between a sample and its output: 1, or 2 (simulated, hold = false)
  long pushed() const;       // samples accepted since reset (the next one would be sample pushed())
  long samples() const;      // samples output since reset
  bool ended() const;        // finished or failed
  RunStatus status() const;  // ok, or the loop's failure (measured: workspace/singular/diverged)
  double failure_time() const;
  const FailedAxis& failed() const;  // valid when status() != ok
  std::string message() const;       // "" while ok; else failure_message(...) (formats a string)
  CueingMetrics metrics() const;     // of the samples output so far (cost inf after a failure)
  const AxisRanges& ranges() const;
  const PipelineSettings& settings() const;
  const Washout& washout() const;
  Washout& washout();  // the pipeline's own copy (e.g. to hand an MpcWashout its recording)
  const Platform& plant() const;
  const Controller& controller() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Every series of a run, one row per sample output (cut at a failure).
using RowsX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowsX2 = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
struct CueingSeries {
  std::vector<double> t;
  RowsX6 u, u_dot, u_ddot, u_d, u_d_dot, u_d_ddot, tau;
  RowsX3 aircraft_force, aircraft_rate, platform_force, platform_rate;
  RowsX3 perceived_aircraft_force, perceived_aircraft_rate, perceived_platform_force, perceived_platform_rate;
  RowsX2 tilt, tilt_rate, tilt_target;
};

struct CueingRun {
  bool started = true;  // false: the washout's first pose is outside the workspace (message says where)
  RunStatus status = RunStatus::ok;
  double failure_time = 0.0;
  FailedAxis failed;
  std::string message;  // "" when ok
  CueingMetrics metrics;
};

// The pipeline (simulated source) over a recorded motion: `samples` rows of force and rate
// (row-major (samples, 3) [m/s^2, rad/s]) at the settings' dt, reset to the first, pushed and
// finished; the series allocated once when asked for. A run of fewer than two samples has no
// perception (its perceived rows are zero). Throws std::invalid_argument for fewer than two
// samples and for a non-finite entry (naming the sample) before anything runs; a first pose outside
// the workspace returns started = false with the legs that cannot close in `message`.
CueingRun run_cueing(CueingPipeline& pipeline, const double* force, const double* rate, int samples,
                     CueingSeries* series = nullptr);

// --- The tuning's batch ------------------------------------------------------------------------

// A recorded motion at the batch's dt: `samples` rows of force and rate, row-major (samples, 3).
struct CueingMotion {
  const double* force = nullptr;
  const double* rate = nullptr;
  int samples = 0;
};

// The cost of every washout row on every motion (rows x motions, row-major): the pipeline on the
// plant, with rows of kWashoutParameters washout parameters (washout_from_vector's order) and, when
// controller_rows is not null, gene_count(kind) controller genes per row (else every row takes
// `controller`'s gains). The controller's model is `model` (the plant for the common case). A row
// whose washout or controller is refused, or a run that fails, costs inf (and its status says
// which); costs equal run_cueing's metrics.cost to round-off. On `threads` threads (<= 0: all
// hardware threads) with the loop in SIMD lanes of width `lanes` (batch.hpp's kLanesBest, kScalar,
// or 2, 4, 8; lanes run CTC and NCT only and fall back to the scalar loop for an augmented
// controller). GIL-free C++; in lanes each thread allocates only at its start, on the scalar loop
// it builds one pipeline per job.
struct CueingBatchResult {
  std::vector<double> cost;       // rows x motions
  std::vector<RunStatus> status;  // rows x motions (ok for refused rows, see refused)
  std::vector<char> refused;      // rows: the row's washout or controller was refused
};
CueingBatchResult cueing_batch(const Platform& plant, const Platform& model, const Controller& controller,
                               const double* washout_rows, const double* controller_rows, int n_rows,
                               const std::vector<CueingMotion>& motions, const PipelineSettings& settings,
                               int threads = 0, int lanes = -1);

}  // namespace hexapilot
