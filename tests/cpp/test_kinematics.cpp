// Kinematics against closed forms and finite differences (Eqs. 8-20).
#include <cmath>

#include "common.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::test {
namespace {

TEST(Kinematics, HomePoseAnglesOfMechanismMd) {
  const Platform p;
  const Vec24 q = coordinates(ik(p, p.params().home_pose));
  for (int n = 0; n < kLegs; ++n) {
    EXPECT_NEAR(q[6 + n] / kDeg, -51.636, 1e-3) << "beta leg " << n + 1;
    EXPECT_NEAR(q[12 + n] / kDeg, n % 2 == 0 ? -68.243 : 68.243, 1e-3) << "gamma leg " << n + 1;
    EXPECT_NEAR(q[18 + n] / kDeg, -69.754, 1e-3) << "lambda leg " << n + 1;
  }
}

TEST(Kinematics, LoopClosesAtInverseKinematics) {
  const Platform p;
  for (const Vec6& u : random_poses(p, 500)) {
    Configuration c = ik(p, u);
    // Rebuild the chain from the angles alone, so the closure is not true by construction.
    Configuration from_q;
    configuration_from_coordinates(p, coordinates(c), from_q);
    EXPECT_LT(loop_closure(p, from_q).cwiseAbs().maxCoeff(), 1e-12);
  }
}

// Presets (docs/mechanism.md): "prototype" is Params(); "full_scale" is it scaled by 4, so a pose
// scaled by 4 in translation has the same crank angles (inverse kinematics is scale-invariant).
TEST(Kinematics, PresetsPrototypeIsDefaultAndFullScaleIsScaled) {
  const Params a = preset("prototype").params, d;
  EXPECT_EQ(a.crank_length, d.crank_length);
  EXPECT_EQ(a.platform_mass, d.platform_mass);
  EXPECT_EQ(a.home_pose, d.home_pose);
  EXPECT_EQ(a.platform_inertia, d.platform_inertia);
  const Platform proto, full(preset("full_scale"));
  for (const Vec6& u : random_poses(proto, 50, 0.04, 0.15, 7)) {
    Vec6 v = u;
    v.head<3>() *= 4.0;
    const Vec24 qp = coordinates(ik(proto, u)), qf = coordinates(ik(full, v));
    EXPECT_LT((qp.tail<18>() - qf.tail<18>()).cwiseAbs().maxCoeff(), 1e-12);
  }
  EXPECT_THROW(preset("huge"), InvalidParameter);
}

TEST(Kinematics, RodLengthIsExactAtInverseKinematics) {
  const Platform p;
  for (const Vec6& u : random_poses(p, 100, 0.04, 0.15, 2)) {
    const Configuration c = ik(p, u);
    for (int n = 0; n < kLegs; ++n) {
      const Vec3 P = u.head<3>() + c.legs[n].P_rel;
      const Vec3 tip = p.params().base_joints[n] + c.legs[n].crank;
      EXPECT_NEAR((P - tip).norm(), p.params().rod_length, 1e-14);
      EXPECT_NEAR(c.legs[n].crank.norm(), p.params().crank_length, 1e-14);
    }
  }
}

TEST(Kinematics, ConstraintJacobianMatchesCentralDifferences) {
  const Platform p;
  const double h = 1e-6;
  for (const Vec6& u : random_poses(p, 20, 0.04, 0.15, 3)) {
    const Vec24 q = coordinates(ik(p, u));
    Configuration c;
    configuration_from_coordinates(p, q, c);
    const Mat18x24 A = constraint_jacobian(c);
    for (int j = 0; j < 24; ++j) {
      Vec24 qp = q, qm = q;
      qp[j] += h;
      qm[j] -= h;
      Configuration cp, cm;
      configuration_from_coordinates(p, qp, cp);
      configuration_from_coordinates(p, qm, cm);
      const Vec18 fd = (loop_closure(p, cp) - loop_closure(p, cm)) / (2 * h);
      EXPECT_LT((A.col(j) - fd).cwiseAbs().maxCoeff(), 1e-8) << "column " << j;
    }
    // Leg n's rows involve only u and (beta_n, gamma_n, lambda_n): A_v is block-diagonal.
    for (int n = 0; n < kLegs; ++n)
      for (int j = 6; j < 24; ++j)
        if ((j - 6) % 6 != n) EXPECT_EQ((A.block<3, 1>(3 * n, j).cwiseAbs().maxCoeff()), 0.0);
  }
}

TEST(Kinematics, DependentVelocitiesMatchDifferencesOfInverseKinematics) {
  // Eq. 20: V_dot = -A_v^-1 A_u u_dot equals d/dt of the closed-form IK along u_dot.
  const Platform p;
  std::mt19937 rng(4);
  const double h = 1e-6;
  for (const Vec6& u : random_poses(p, 20, 0.04, 0.15, 4)) {
    const Vec6 v = random_velocity(rng);
    const ReducedDynamics d = reduced(p, u, v);
    const Vec24 dq = (coordinates(ik(p, u + h * v)) - coordinates(ik(p, u - h * v))) / (2 * h);
    for (int n = 0; n < kLegs; ++n)
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.legs[n].rates[i], dq[6 + 6 * i + n], 1e-7);
  }
}

TEST(Kinematics, ForwardKinematicsInvertsInverseKinematics) {
  const Platform p;
  for (const Vec6& u : random_poses(p, 100, 0.04, 0.15, 5)) {
    const Vec6 beta = crank_angles(p, u);
    const ForwardKinematicsResult r = forward_kinematics(p, beta, p.params().home_pose);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_LT((r.u - u).cwiseAbs().maxCoeff(), 1e-11);
    EXPECT_LT(r.iterations, 12);
  }
}

TEST(Kinematics, ForwardKinematicsReportsFailure) {
  const Platform p;
  Vec6 beta = Vec6::Constant(1.5);  // cranks straight down: the rods cannot reach the platform
  const ForwardKinematicsResult r = forward_kinematics(p, beta, p.params().home_pose, 30);
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.message.empty());
}

TEST(Kinematics, WorkspaceFailureNamesLegsAndGap) {
  const Platform p;
  Vec6 u = p.params().home_pose;
  u[2] = 0.6;  // far above the reach of every leg
  Configuration c;
  WorkspaceFailure f;
  EXPECT_FALSE(inverse_kinematics(p, u, c, &f));
  ASSERT_EQ(f.n_failed, 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(f.legs[i], i);
    // The platform joint is beyond the stretched leg: the rod would need to be longer by
    // |P - b| - (l + l') when the joint is radially aligned; at least positive.
    EXPECT_GT(f.gap[i], 0.0);
  }
  EXPECT_NE(f.message().find("leg 1"), std::string::npos);
  EXPECT_NE(f.message().find("longer"), std::string::npos);
  // A pose barely out of reach reports a small gap: just above the highest reachable z.
  Vec6 lo = p.params().home_pose, hi = lo;
  hi[2] = 0.6;
  for (int it = 0; it < 60; ++it) {
    Vec6 mid = 0.5 * (lo + hi);
    (inverse_kinematics(p, mid, c) ? lo : hi) = mid;
  }
  hi[2] += 1e-6;
  EXPECT_FALSE(inverse_kinematics(p, hi, c, &f));
  ASSERT_GE(f.n_failed, 1);
  EXPECT_LT(std::fabs(f.gap[0]), 1e-5);
}

}  // namespace
}  // namespace hexapilot::test
