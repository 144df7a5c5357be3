// Plain data shared by the closed loop's translation units: the scalar loop (loop.cpp), the
// public dynamics and controller functions (dynamics.cpp, control.cpp), the lane driver
// (lanes.cpp, baseline flags) and the lane steps (lanes_impl.cpp, one per instruction set).
// No Eigen and no inline code: nothing compiled for AVX-512 can leak into a caller on another
// CPU through this header. The code that works on it is loop_kernel.hpp.
#pragma once

namespace hexapilot {

class Platform;
struct Gains;
struct LoopSettings;

namespace detail {

// One platform's constants, as the closed loop's kernel needs them (from Params and Platform).
struct Mechanism {
  double l, lr, rc, m_r, g, I0, I1, I2, Mc, hc;  // crank, rod (kernels.hpp's LegConstants)
  double ca[6], sa[6];                           // cos, sin alpha_n
  double p[6][3], b[6][3];                       // platform joints (body frame), base joints [m]
  double m_p, I_b[3][3], com[3];                 // platform mass, inertia, COM (body frame)
  bool com_zero;
  double condition_limit;
  double radius;  // platform radius r: Bbar's angle rows are scaled by 1/r (task_scaling)
};
Mechanism mechanism_of(const Platform& platform);  // dynamics.cpp

// A run's status codes: the values of RunStatus, and an idle lane (no run in it).
enum : int { kIdle = -1, kOk = 0, kDiverged = 1, kErrorBound = 2, kWorkspace = 3, kSingular = 4 };

// What every run of a loop (or of a batch in lanes) shares: LoopSettings, resolved.
struct StepSettings {
  double h;            // dt [s]
  double w[6];         // cost weights
  double error_bound;  // [m]
  bool hold;           // sample-and-hold controller
  bool same;           // the controller's model is the plant (its evaluation is RK4's first stage)
  bool use_pilot;      // the pilot block between the real and the seen error
  bool saturate;       // clip the torques to +-torque_limit
  double torque_limit[6];
};
StepSettings step_settings(const LoopSettings& settings, const Platform& plant,
                           const Platform& model);  // loop.cpp

// One controller's gains (Gains; CTC as NCT with alpha1 = alpha2 = 1).
struct GainsData {
  double kv[6], kp[6], alpha1, alpha2, delta1, delta2;
};
GainsData gains_data(const Gains& gains);  // control.cpp

}  // namespace detail
}  // namespace hexapilot
