// Shared fixtures of the C++ tests: random reachable states and finite differences.
#pragma once

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "hexapilot/dynamics.hpp"
#include "hexapilot/kinematics.hpp"

namespace hexapilot::test {

// Random poses within +-dx of home in translation and +-da in angle, kept if reachable.
inline std::vector<Vec6> random_poses(const Platform& p, int n, double dx = 0.04, double da = 0.15,
                                      unsigned seed = 1) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<Vec6> out;
  Configuration c;
  while (static_cast<int>(out.size()) < n) {
    Vec6 u = p.params().home_pose;
    for (int i = 0; i < 3; ++i) u[i] += dx * U(rng);
    for (int i = 3; i < 6; ++i) u[i] += da * U(rng);
    if (inverse_kinematics(p, u, c)) out.push_back(u);
  }
  return out;
}

inline Vec6 random_velocity(std::mt19937& rng, double scale = 0.3) {
  std::uniform_real_distribution<double> U(-scale, scale);
  Vec6 v;
  for (int i = 0; i < 6; ++i) v[i] = U(rng);
  return v;
}

inline Configuration ik(const Platform& p, const Vec6& u) {
  Configuration c;
  EXPECT_TRUE(inverse_kinematics(p, u, c));
  return c;
}

inline ReducedDynamics reduced(const Platform& p, const Vec6& u, const Vec6& u_dot) {
  ReducedDynamics d;
  EXPECT_TRUE(reduced_dynamics(p, ik(p, u), u_dot, d));
  return d;
}

inline Vec6 crank_angles(const Platform& p, const Vec6& u) { return coordinates(ik(p, u)).segment<6>(6); }

}  // namespace hexapilot::test
