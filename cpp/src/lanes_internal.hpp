// Between the lane driver (lanes.cpp, built for the baseline instruction set) and the lane step
// (lanes_impl.cpp, built once per instruction set: SSE2 with W = 2, AVX2+FMA with W = 4,
// AVX-512 with W = 8). Plain data only, no Eigen and no inline code that both sides would
// instantiate: nothing compiled for AVX-512 can leak into a caller on another CPU.
#pragma once

#include "loop_data.hpp"

namespace hexapilot {
namespace detail {

constexpr int kMaxWidth = 8;

// What the lane step needs of the driver, lane by lane: the pilot (each lane's PilotFilter, the
// object simulate uses), at the sample and between samples.
class LaneHost {
 public:
  // What lane `lane`'s controller sees at its sample given the real error there: the pilot
  // restarted (the run's first sample) or advanced (PilotFilter::reset / advance).
  virtual void pilot_sample(int lane, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                            double (&y_dot)[6]) = 0;
  // What it sees at t + c h given the real error there (PilotFilter::at_stage).
  virtual void pilot_stage(int lane, double c, const double (&e)[6], const double (&e_dot)[6], double (&y)[6],
                           double (&y_dot)[6]) = 0;

 protected:
  ~LaneHost() = default;
};

// The state of W closed loops, one per lane, structure of arrays [component][lane].
struct LaneBlock {
  // Set by the driver before each step.
  bool active[kMaxWidth];                   // a run occupies the lane
  bool last[kMaxWidth];                     // this sample is the run's last (k == N)
  double u[6][kMaxWidth], v[6][kMaxWidth];  // pose and rates at the sample
  // Desired motion at the sample (0), t + h/2 (1) and t + h (2): u_d, u_d_dot, u_d_ddot.
  double des[3][3][6][kMaxWidth];
  // Each lane's gains (GainsData).
  double kv[6][kMaxWidth], kp[6][kMaxWidth], alpha1[kMaxWidth], alpha2[kMaxWidth], delta1[kMaxWidth],
      delta2[kMaxWidth];
  // Accumulated metrics of each lane's run (zeroed by the driver when a run starts).
  double cost[kMaxWidth], torque_squared[6][kMaxWidth], max_error[6][kMaxWidth], e2_sum[6][kMaxWidth];
  // Set by the step.
  int status[kMaxWidth];      // kOk, or why the run ended in this step
  int fail_stage[kMaxWidth];  // 0: at t, 1, 2: t + h/2, 3: t + h
  bool sampled[kMaxWidth];    // the sample was recorded (the metrics include it)
  // Where sampled: the plant's acceleration, the crank torques, the platform's rotation R_p and
  // angular-velocity map E (row-major) at the sample (the cueing batch's head motion and score
  // read them; simulate_lanes does not).
  double u_ddot[6][kMaxWidth], tau[6][kMaxWidth], R[9][kMaxWidth], E[9][kMaxWidth];
};

// One step of every active lane (lanes_impl.cpp, one per width): loop_kernel.hpp's step.
using StepFunction = void (*)(const Mechanism& plant, const Mechanism& model, const StepSettings& s,
                              LaneBlock& b, LaneHost& host);
void step_w2(const Mechanism&, const Mechanism&, const StepSettings&, LaneBlock&, LaneHost&);
void step_w4(const Mechanism&, const Mechanism&, const StepSettings&, LaneBlock&, LaneHost&);
void step_w8(const Mechanism&, const Mechanism&, const StepSettings&, LaneBlock&, LaneHost&);
// The step of lane width w (2, 4 or 8) on this build (lanes.cpp); the caller checks the CPU.
StepFunction lane_step(int w);

}  // namespace detail
}  // namespace hexapilot
