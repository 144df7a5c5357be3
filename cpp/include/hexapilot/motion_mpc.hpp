// The MPC washout (mpc.hpp) in the motion computer (docs/online.md, "The MPC in the loop"): the
// 1 kHz tick steps the MPC's reference between solves, and the solves run on a thread of their
// own, handed their starts and their plans through lock-free slots, so that a solve (p99 well
// under its control period, far above a tick's 1 ms budget on a loaded machine) never holds up a
// tick.
//
// The protocol, per control period T_c (P = T_c / dt ticks): at a solve sample k the tick applies
// the plan solved for k (its first block's acceleration, held over the period), then hands the
// solver the start of the solve due at k + P: the MPC's state advanced P samples with that
// acceleration (exact: the reference is a double integrator), the perceived error's state with
// the aircraft's newest sample held, and that sample for the horizon. The solver has the whole
// period for it. A plan not back by k + P is late: the tick applies the MPC's own safe command,
// and the washout reports the failure (Washout::failure(): late), which the motion computer
// answers with its fallback (motion_core.hpp). After a reset (cueing starts in trim) the first
// period holds the trim (zero acceleration) while the first solve runs.
//
// What this costs against the MPC solving at each sample offline (cue()): the solve sees the
// aircraft's sample one control period older (10 ms at 100 Hz), and the perceived error's state
// predicted over that period with the sample held. Without a thread (threaded = false, a replay)
// the same protocol runs its solves at once, in the tick: the same plans, bit for bit, so long as
// no threaded solve was late.
//
// The tick side allocates nothing, takes no lock and never waits (a semaphore post wakes the
// solver). The solve statistics are atomics, readable from any thread (stats_json()).
#pragma once

#include <semaphore.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "hexapilot/mpc.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot {

// Solve statistics (written by the solver, read by anyone).
struct MpcSolveStats {
  static constexpr int kBins = 2000;              // 10 us bins to 20 ms, then an overflow bin
  std::atomic<uint64_t> solves{0};                // solves finished
  std::atomic<uint64_t> failures{0};              // solver_failed or infeasible_start
  std::atomic<uint64_t> late{0};                  // plans not back within their control period
  std::atomic<uint64_t> iterations{0};            // ProxQP iterations, summed
  std::atomic<int64_t> max_ns{0}, max_cpu_ns{0};  // the longest solve, wall and CPU [ns]
  std::atomic<uint64_t> bins[kBins + 1] = {};     // wall time
  std::atomic<uint64_t> cpu_bins[kBins + 1] = {};
  void add(double wall_s, double cpu_s, int iterations_, bool failed);
  double percentile_us(double p, bool cpu) const;
};

class ThreadedMpcWashout final : public Washout {
 public:
  // The MPC at the loop's dt (control_period a whole multiple of it). threaded: the solves on a
  // thread of their own, at SCHED_FIFO `priority` when > 0 and allowed (else the default policy);
  // false: in the caller's thread (a replay). Throws std::invalid_argument as MpcWashout.
  ThreadedMpcWashout(const Platform& platform, const MpcParams& params, double dt, const Vec3& head,
                     bool threaded, int priority = 0);
  ~ThreadedMpcWashout() override;
  ThreadedMpcWashout(const ThreadedMpcWashout&) = delete;
  ThreadedMpcWashout& operator=(const ThreadedMpcWashout&) = delete;

  StageStatus reset(const AircraftSample& first) override;
  StageStatus step(const AircraftSample& next, Desired& out) override;
  StageStatus finish(Desired& out) override { return tick_.finish(out); }
  const Vec6& next_pose() const override { return tick_.next_pose(); }
  int emitted() const override { return tick_.emitted(); }
  const WashoutTrace* trace() const override { return tick_.trace(); }
  WashoutFailure failure() const override { return tick_.failure(); }
  // An unthreaded copy in trim (the state of a threaded solve is not copied).
  std::unique_ptr<Washout> clone() const override;

  const MpcSolveStats& stats() const { return stats_; }
  // {"kind": "mpc", "threaded": .., "control_period_s": .., "solves": .., "late": ..,
  //  "failures": .., "solve_us": {p50, p99, max}, "solve_cpu_us": {...}, "iterations": ..}
  std::string stats_json() const;
  bool threaded() const { return threaded_; }
  // A plan is out that the next solve sample needs and is not back yet (tests wait on it).
  bool plan_pending() const { return awaiting_ && result_seq_.load(std::memory_order_acquire) != seq_; }
  bool realtime() const { return realtime_.load(); }  // the solver thread runs at SCHED_FIFO

 private:
  struct Request {
    uint64_t seq = 0, generation = 0;  // the solve's number; resets so far
    AircraftSample trim;               // the reset's sample (for a new generation)
    MpcWashout::Start start;
  };
  struct Result {
    uint64_t seq = 0;
    MpcWashout::Plan plan;
  };
  void post(const Request& r);
  void solve(const Request& r, Result& out);
  void run();

  Platform platform_;
  MpcParams params_;
  double dt_;
  Vec3 head_;
  bool threaded_;
  int priority_;
  MpcWashout tick_;    // the tick's: stepped with external plans
  MpcWashout solver_;  // the solver's: solves only
  int per_solve_;
  uint64_t seq_ = 0, generation_ = 0, solver_generation_ = 0;
  bool awaiting_ = false;  // a request is out whose plan the next solve sample needs
  AircraftSample trim_;    // the last reset's sample
  MpcSolveStats stats_;
  // The request slot (a sequence lock: odd while the tick writes) and the result slot.
  std::atomic<uint64_t> request_version_{0};
  Request request_;
  std::atomic<uint64_t> result_seq_{0};
  Result result_;
  uint64_t done_seq_ = 0;  // the solver's: the last request solved
  sem_t wake_;
  std::atomic<bool> stop_{false}, realtime_{false};
  std::thread thread_;
};

}  // namespace hexapilot
