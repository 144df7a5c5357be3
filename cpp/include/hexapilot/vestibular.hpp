// The pilot's vestibular system as motion cueing models it: the otolith and semicircular-canal
// transfer functions (constants and continuous-time state-space realisations) and the perception
// thresholds. The single owner of these numbers: Python (hexapilot.cueing.perception) reads them
// through the bindings, and the model-predictive washout (mpc.hpp) predicts with the same models.
//
// Transfer functions, s the Laplace variable, per axis of the pilot's frame (x forward, y left,
// z up), as used in motion-cueing work (e.g. Telban and Cardullo, NASA CR-2005-213747):
//   otoliths, perceived over actual specific force, every axis:
//     H_oto(s) = K (1 + tau_a s) / ((1 + tau_L s)(1 + tau_S s))
//     static gain K; a zero at 1/tau_a, poles at 1/tau_L and 1/tau_S [rad/s];
//   semicircular canals, perceived over actual angular velocity, per axis (roll, pitch, yaw):
//     H_scc(s) = T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s))
//     zero static gain, a pass band of gain about 1 between 1/T_L and 1/T_S [rad/s].
// Sources of the numbers: the otolith and canal constants are those used in motion-cueing work,
// the form of H_oto credited to Young and Meiry; the same values, every one of them, are in open
// code (ZiGaMi/StewardPlatformEvaluation, human_perception.py), which takes them from Murgovski's
// Chalmers thesis "Vehicle modelling and washout filter tuning for the Chalmers Vehicle
// Simulator" (docs/cueing.md, "Vestibular models"). The thresholds are measured means (below).
//
// State-space realisations: each model is the cascade of first-order sections that
// hexapilot.cueing.perception simulates (its states are the sections' low-pass states), so
// x' = A x + B v, y = C x (D = 0: both models are strictly proper).
#pragma once

#include <array>
#include <stdexcept>

#include "hexapilot/params.hpp"  // kDeg
#include "hexapilot/types.hpp"

namespace hexapilot::vestibular {

// Young and Meiry's otolith model.
struct OtolithConstants {
  double K;      // static gain, perceived over actual specific force [-]
  double tau_a;  // lead time constant (the zero) [s]
  double tau_L;  // long lag time constant [s]
  double tau_S;  // short lag time constant [s]
};
constexpr OtolithConstants kOtolith{0.4, 13.2, 5.33, 0.66};

// Semicircular canals.
struct CanalConstants {
  std::array<double, 3> T_L;  // long time constant per axis (roll, pitch, yaw) [s]
  double T_S;                 // short time constant [s]
  double T_a;                 // adaptation time constant [s]
};
constexpr CanalConstants kCanal{{6.1, 5.3, 10.2}, 0.1, 30.0};

// Channels of a perceived series: specific force x, y, z, then angular velocity roll, pitch, yaw.
constexpr int kChannels = 6;
constexpr std::array<const char*, kChannels> kChannelNames = {"x", "y", "z", "roll", "pitch", "yaw"};

// Perception thresholds per channel [m/s^2, rad/s]: the mean thresholds for detecting the
// direction of a whole-body motion with a cosine-bell velocity profile, measured in the dark.
// Translation: 0.063, 0.057, 0.154 m/s^2 along the body's x, y, z (3 s stimuli, 67 % correct;
// Benson, Spencer and Stott 1986, Aviat. Space Environ. Med. 57(11):1088-1096). Rotation: 2.04,
// 2.07, 1.5 deg/s about x, y, z (3.3 s stimuli, 75 % correct; Benson, Hutt and Brown 1989, Aviat.
// Space Environ. Med. 60(3):205-213). Thresholds rise with the stimulus' duration: these are for
// short cues (docs/cueing.md, "Thresholds"). They apply to the perceived series (after K for the
// otoliths).
constexpr std::array<double, kChannels> kThresholds = {0.063,       0.057,       0.154,
                                                       2.04 * kDeg, 2.07 * kDeg, 1.5 * kDeg};

// A single-input single-output continuous-time model x' = A x + B v, y = C x + D v.
template <int N>
struct StateSpace {
  Eigen::Matrix<double, N, N> A;
  Eigen::Matrix<double, N, 1> B;
  Eigen::Matrix<double, 1, N> C;
  double D = 0.0;
};
constexpr int kOtolithStates = 2;
constexpr int kCanalStates = 3;

// H_oto as K (1 + tau_a s) / (1 + tau_L s) then 1 / (1 + tau_S s). States: x1, the first section's
// low-pass of v (tau_L x1' = v - x1, its output K (tau_a/tau_L) v + K (1 - tau_a/tau_L) x1); x2, the
// perceived force (tau_S x2' = that output - x2). Steady state under a constant v: x1 = v, x2 = K v.
inline StateSpace<kOtolithStates> otolith_model() {
  const OtolithConstants& o = kOtolith;
  StateSpace<kOtolithStates> m;
  m.A << -1.0 / o.tau_L, 0.0, o.K * (1.0 - o.tau_a / o.tau_L) / o.tau_S, -1.0 / o.tau_S;
  m.B << 1.0 / o.tau_L, o.K * o.tau_a / (o.tau_L * o.tau_S);
  m.C << 0.0, 1.0;
  return m;
}

// H_scc of axis 0 (roll), 1 (pitch) or 2 (yaw; another axis throws std::out_of_range) as T_L s / (1 + T_L s),
// then T_a s / (1 + T_a s), then 1 / (1 + T_S s). States: x1, x2 the two high-passes' low-pass states (T_L
// x1' = v - x1, the output v - x1; T_a x2' = v - x1 - x2, the output v - x1 - x2); x3, the perceived rate
// (T_S x3' = v - x1 - x2 - x3). Steady state under a constant v: x1 = v, x2 = x3 = 0.
inline StateSpace<kCanalStates> canal_model(int axis) {
  const CanalConstants& c = kCanal;
  if (axis < 0 || axis > 2) throw std::out_of_range("canal axis must be 0 (roll), 1 (pitch) or 2 (yaw)");
  const double T_L = c.T_L[axis];
  StateSpace<kCanalStates> m;
  m.A << -1.0 / T_L, 0.0, 0.0, -1.0 / c.T_a, -1.0 / c.T_a, 0.0, -1.0 / c.T_S, -1.0 / c.T_S, -1.0 / c.T_S;
  m.B << 1.0 / T_L, 1.0 / c.T_a, 1.0 / c.T_S;
  m.C << 0.0, 0.0, 1.0;
  return m;
}

// --- The models as stages of the pipeline: each section bilinear at the loop's step --------------

// One first-order section (b1 s + b0) / (a1 s + a0), discretised by the bilinear (Tustin) transform
// at dt (s = (2 / dt) (z - 1) / (z + 1)) and run in direct form II transposed with its coefficients
// divided by the first denominator coefficient, as scipy.signal.lfilter runs it: y = n0 x + w, then
// w = n1 x - d1 y. Its steady state for a constant input x is w = x (n1 - d1 n0) / (1 + d1)
// (scipy.signal.lfilter_zi). Compiled without floating-point contraction (vestibular.cpp), so it
// rounds as that reference does.
class TustinSection {
 public:
  TustinSection() = default;
  TustinSection(double b1, double b0, double a1, double a0, double dt);
  // The state of steady state under a constant input x; returns the output there.
  double reset(double x);
  double step(double x);
  double state() const { return w_; }

 private:
  double n0_ = 0.0, n1_ = 0.0, d1_ = 0.0, unit_ = 0.0, w_ = 0.0;
};

// What the pilot perceives of one motion at the head: H_oto on each axis of the specific force and
// H_scc on each axis of the angular velocity, as cascades of TustinSections (otolith: K (1 + tau_a
// s) / (1 + tau_L s) then 1 / (1 + tau_S s); canal: T_L s / (1 + T_L s), T_a s / (1 + T_a s), then
// 1 / (1 + T_S s)). reset(first) starts every section in steady state for the first sample (the
// pilot has felt the trim for long), each section's steady input the previous one's output there;
// step then filters sample 0, 1, ... No allocation.
class Perception {
 public:
  explicit Perception(double dt);  // throws std::invalid_argument for a dt that is not finite and > 0
  void reset(const Vec3& force, const Vec3& rate);
  void step(const Vec3& force, const Vec3& rate, Vec3& perceived_force, Vec3& perceived_rate);
  double dt() const { return dt_; }

 private:
  double dt_;
  TustinSection otolith_[3][2], canal_[3][3];
};

}  // namespace hexapilot::vestibular
