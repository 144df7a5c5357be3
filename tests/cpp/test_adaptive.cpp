// The payload regressor against the reduced dynamics, the augmentations' validation, and their
// closed-loop claims (docs/adaptive.md).
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "common.hpp"
#include "hexapilot/adaptive.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/loop.hpp"

namespace hexapilot::test {
namespace {

// A platform with a random payload: mass in [1, 10] kg, COM within 5 cm, a random inertia
// about the COM (R diag R^T with the principal moments of a solid box of random sides, so that
// it is a physical inertia: positive and within the triangle inequality).
Platform random_payload(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  Params p;
  p.platform_mass = 5.5 + 4.5 * U(rng);
  p.platform_com = 0.05 * Vec3(U(rng), U(rng), U(rng)) / std::sqrt(3.0);
  const Mat3 R =
      Eigen::AngleAxisd(3.0 * U(rng), Vec3(U(rng), U(rng), U(rng)).normalized()).toRotationMatrix();
  const Vec3 side(0.2 + 0.1 * U(rng), 0.3 + 0.1 * U(rng), 0.1 + 0.05 * U(rng));  // [m]
  const Vec3 sq = side.cwiseProduct(side);
  const Vec3 d = p.platform_mass / 12.0 * Vec3(sq.y() + sq.z(), sq.x() + sq.z(), sq.x() + sq.y());
  p.platform_inertia = R * d.asDiagonal() * R.transpose();
  return Platform(p);
}

Vec6 random_acceleration(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(-5.0, 5.0);
  Vec6 a;
  for (int i = 0; i < 6; ++i) a[i] = U(rng);
  return a;
}

double scale(const Vec6& v) { return std::max(1.0, v.cwiseAbs().maxCoeff()); }

TEST(PayloadRegressor, ReproducesTheReducedDynamics) {
  // Y theta + legs' part == Mbar a + hbar, for the fast reduction and the plain reference.
  std::mt19937 rng(11);
  for (int trial = 0; trial < 20; ++trial) {
    const Platform p = random_payload(rng);
    const Vec10 theta = payload_parameters(p.params());
    for (const Vec6& u : random_poses(p, 5, 0.04, 0.15, 100 + trial)) {
      const Vec6 v = random_velocity(rng, 0.5), a = random_acceleration(rng);
      const Configuration c = ik(p, u);
      ReducedDynamics d, r;
      ASSERT_TRUE(reduced_dynamics(p, c, v, d));
      ASSERT_TRUE(reduced_dynamics_reference(p, c, v, r));
      const Mat6x10 Y = payload_regressor(c, v, a, p.params().gravity);
      const Vec6 lhs = d.Mbar * a + d.hbar, lhs_ref = r.Mbar * a + r.hbar;
      EXPECT_LT((Y * theta + legs_part(d, a) - lhs).cwiseAbs().maxCoeff(), 1e-12 * scale(lhs));
      EXPECT_LT((Y * theta + legs_part(r, a) - lhs_ref).cwiseAbs().maxCoeff(), 1e-12 * scale(lhs));
      // The platform's own block is exactly Y theta.
      EXPECT_LT((Y * theta - (d.M_p * a + d.h_p)).cwiseAbs().maxCoeff(), 1e-12 * scale(lhs));
    }
  }
}

TEST(PayloadRegressor, DifferenceOfTwoPayloadsIsLinear) {
  // Mbar1 a + hbar1 - (Mbar2 a + hbar2) == Y (theta1 - theta2): the legs' part does not depend
  // on the payload, and theta enters linearly.
  std::mt19937 rng(12);
  for (int trial = 0; trial < 20; ++trial) {
    const Platform p1 = random_payload(rng), p2 = random_payload(rng);
    const Vec10 dtheta = payload_parameters(p1.params()) - payload_parameters(p2.params());
    for (const Vec6& u : random_poses(p1, 5, 0.04, 0.15, 200 + trial)) {
      const Vec6 v = random_velocity(rng, 0.5), a = random_acceleration(rng);
      const ReducedDynamics d1 = reduced(p1, u, v), d2 = reduced(p2, u, v);
      const Vec6 diff = (d1.Mbar * a + d1.hbar) - (d2.Mbar * a + d2.hbar);
      const Mat6x10 Y = payload_regressor(ik(p1, u), v, a, p1.params().gravity);
      EXPECT_LT((Y * dtheta - diff).cwiseAbs().maxCoeff(), 1e-12 * scale(d1.hbar));
      EXPECT_GT(diff.norm(), 1e-3);  // the check compares something
    }
  }
}

// The platform's own energies, written from its definition (not from the code's blocks):
// T = 1/2 m |r_dot + omega x R c|^2 + 1/2 omega^T R I_c R^T omega, omega = E ang_dot, and
// U = m g (z + (R c)_z).
double platform_kinetic(const Params& p, const Configuration& c, const Vec6& v) {
  const Vec3 w = c.E * v.tail<3>();
  const Vec3 vc = v.head<3>() + w.cross(c.R_p * p.platform_com);
  return 0.5 * p.platform_mass * vc.squaredNorm() +
         0.5 * w.dot(c.R_p * p.platform_inertia * c.R_p.transpose() * w);
}
double platform_potential(const Params& p, const Configuration& c) {
  return p.platform_mass * p.gravity * (c.u[2] + (c.R_p * p.platform_com).z());
}

TEST(PayloadRegressor, IsLagrangesEquationsOfTheRigidBody) {
  // Y theta = M_p a + h_p with M_p the Hessian of T in u_dot (exact polarisation: T is
  // quadratic) and h_p = M_p_dot u_dot - dT/du + dU/du by central differences in u: an
  // independent route through a random payload (COM off the origin, full inertia).
  std::mt19937 rng(15);
  const double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Platform p = random_payload(rng);
    const Params& P = p.params();
    for (const Vec6& u : random_poses(p, 4, 0.04, 0.15, 300 + trial)) {
      const Vec6 v = random_velocity(rng, 0.5), a = random_acceleration(rng);
      auto mass_matrix = [&](const Vec6& x) {
        const Configuration c = ik(p, x);
        Mat6 M;
        for (int i = 0; i < 6; ++i)
          for (int j = 0; j < 6; ++j) {
            const Vec6 ei = Vec6::Unit(i), ej = Vec6::Unit(j);
            M(i, j) =
                platform_kinetic(P, c, ei + ej) - platform_kinetic(P, c, ei) - platform_kinetic(P, c, ej);
          }
        return M;
      };
      const Mat6 M = mass_matrix(u);
      Vec6 lagrange = Vec6::Zero();
      for (int i = 0; i < 6; ++i) {
        const Vec6 e = h * Vec6::Unit(i);
        const Mat6 dM = (mass_matrix(u + e) - mass_matrix(u - e)) / (2 * h);
        const double dU =
            (platform_potential(P, ik(p, u + e)) - platform_potential(P, ik(p, u - e))) / (2 * h);
        lagrange += dM * v * v[i];
        lagrange[i] += dU - 0.5 * v.dot(dM * v);
      }
      const Vec6 expected = M * a + lagrange;
      const Vec6 got = payload_regressor(ik(p, u), v, a, P.gravity) * payload_parameters(P);
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-7 * scale(expected)) << got.transpose() << "\n"
                                                                                << expected.transpose();
    }
  }
}

TEST(PayloadRegressor, ParametersRoundTrip) {
  std::mt19937 rng(13);
  const Platform p = random_payload(rng);
  Params q;
  set_payload_parameters(q, payload_parameters(p.params()));
  EXPECT_NEAR(q.platform_mass, p.params().platform_mass, 1e-14);
  EXPECT_LT((q.platform_com - p.params().platform_com).norm(), 1e-15);
  EXPECT_LT((q.platform_inertia - p.params().platform_inertia).norm(), 1e-15);
  Vec10 bad = payload_parameters(p.params());
  bad[0] = 0.0;
  EXPECT_THROW(set_payload_parameters(q, bad), InvalidParameter);
}

// The message of the InvalidParameter that constructing this controller throws.
std::string error_of(const Gains& g, const Adaptation& ad, const Params& model = Params()) {
  try {
    Controller c(Platform(model), g, ad);
  } catch (const InvalidParameter& e) {
    return e.what();
  }
  return "";
}

TEST(Adaptation, BadInputNamesTheField) {
  Gains g;  // kv 60, kp 900: critically damped
  Adaptation ad;
  ad.kind = Augmentation::adaptive;
  EXPECT_EQ(error_of(g, ad), "");
  ad.rate_first_moment = -1.0;
  EXPECT_NE(error_of(g, ad).find("rate_first_moment must be >= 0"), std::string::npos);
  ad = Adaptation();
  ad.kind = Augmentation::adaptive;
  ad.mass_max = 1.0;  // below the model's 1.5 kg
  EXPECT_NE(error_of(g, ad).find("excludes the model's own m = 1.5"), std::string::npos);
  ad.mass_min = 2.0;
  EXPECT_NE(error_of(g, ad).find("mass_max must be > mass_min"), std::string::npos);
  ad = Adaptation();
  ad.kind = Augmentation::adaptive;
  ad.payload_radius = 0.01;  // the model's inertia needs r >= sqrt(I_zz / m_max)
  EXPECT_NE(error_of(g, ad).find("excludes the model's own I_xx"), std::string::npos);
  ad = Adaptation();
  ad.kind = Augmentation::adaptive;
  Gains under = g;
  under.kp[2] = 1000.0;  // kv^2 < 4 kp
  EXPECT_NE(error_of(under, ad).find("kv3^2 = 3600 must be >= 4 kp3"), std::string::npos);

  Adaptation nf;
  nf.kind = Augmentation::neuro_fuzzy;
  EXPECT_EQ(error_of(g, nf), "");
  nf.lambda[4] = 0.0;
  EXPECT_NE(error_of(g, nf).find("lambda5 must be > 0"), std::string::npos);
  nf.lambda[4] = -2.0;
  EXPECT_NE(error_of(g, nf).find("lambda5 must be > 0"), std::string::npos);
  nf = Adaptation();
  nf.kind = Augmentation::neuro_fuzzy;
  nf.width = 0.0;
  EXPECT_NE(error_of(g, nf).find("width"), std::string::npos);
  nf.width = 1.0;
  nf.error_range[1] = 0.0;
  EXPECT_NE(error_of(g, nf).find("error_range2 must be > 0"), std::string::npos);
  nf = Adaptation();
  nf.kind = Augmentation::neuro_fuzzy;
  nf.gamma[0] = -1.0;
  EXPECT_NE(error_of(g, nf).find("gamma1 must be >= 0"), std::string::npos);

  Adaptation in;
  in.kind = Augmentation::integral;
  in.ki[3] = -1.0;
  EXPECT_NE(error_of(g, in).find("ki4 must be >= 0"), std::string::npos);
  in.ki[3] = 60.0 * 900.0;  // the Hurwitz bound kv kp
  EXPECT_NE(error_of(g, in).find("ki4 = 54000 must be below kv kp"), std::string::npos);

  // The batch names the row.
  const Platform p;
  const Trajectory traj = Trajectory::named("path1", p.params().home_pose);
  LoopSettings s;
  s.t_span = 0.01;
  double genes[15];
  genes_from_gains(g, genes);
  genes[12] = 1.0, genes[13] = -0.5, genes[14] = 0.1;
  Adaptation proto;
  proto.kind = Augmentation::adaptive;
  try {
    simulate_batch(p, p, ControllerKind::ctc, proto, traj, genes, 1, s, 1);
    ADD_FAILURE() << "no error";
  } catch (const InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("genes[0]: rate_first_moment must be >= 0"), std::string::npos)
        << e.what();
  }
}

// The paper's Table III gains for path 1 (critically damped: kp = kv^2 / 4 to round-off).
Gains table3_path1() {
  Gains g;
  g.kv << 60.55, 74.33, 93.49, 38.34, 56.77, 65.62;
  g.kp << 916.57, 1381.22, 2185.08, 367.44, 805.65, 1076.48;
  return g;
}

Platform heavy(double mass, const Vec3& com = Vec3::Zero()) {
  Params p;
  const double r = 0.15;
  p.platform_mass = mass;
  p.platform_com = com;
  p.platform_inertia = Vec3(mass * r * r / 4, mass * r * r / 4, mass * r * r / 2).asDiagonal();
  return Platform(p);
}

double late_error(const Series& s, double t_from) {
  double e = 0.0;
  for (int k = 0; k < static_cast<int>(s.t.size()); ++k)
    if (s.t[k] >= t_from) e = std::max(e, (s.u_d.row(k).head<3>() - s.u.row(k).head<3>()).norm());
  return e;
}

TEST(Adaptation, ZeroRatesAreThePlainLaw) {
  // With nothing to adapt, every augmentation is its outer loop, to round-off: sampled and
  // held or evaluated at every RK4 stage, with and without the pilot block.
  const Platform model, plant = heavy(3.0);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  const Gains g = table3_path1();
  for (int setting = 0; setting < 3; ++setting) {
    LoopSettings s;
    s.t_span = 1.0;
    s.hold = setting != 1;
    s.use_pilot = setting == 2;
    s.pilot = Pilot{0.005, 0.01};
    Series ref;
    ASSERT_EQ(simulate(plant, Controller(model, g), traj, s, &ref).status, RunStatus::ok);
    for (Augmentation kind : {Augmentation::integral, Augmentation::adaptive, Augmentation::neuro_fuzzy}) {
      Adaptation ad;
      ad.kind = kind;
      ad.ki.setZero();
      ad.rate_mass = ad.rate_first_moment = ad.rate_inertia = 0.0;
      ad.gamma.setZero();
      Series out;
      const Metrics m = simulate(plant, Controller(model, g, ad), traj, s, &out);
      ASSERT_EQ(m.status, RunStatus::ok);
      EXPECT_LT((out.u - ref.u).cwiseAbs().maxCoeff(), 1e-12)
          << static_cast<int>(kind) << " setting " << setting;
      EXPECT_EQ(out.estimates.cols(), estimate_count(kind));
      // And with its rates the law does change the run (the comparison above can fail).
      Adaptation live;
      live.kind = kind;
      if (s.use_pilot) {
        // The default rates do not survive a pilot: the law adapts on the delayed error
        // (docs/adaptive.md, "The pilot block"); a twentieth of them does.
        live.rate_mass /= 20, live.rate_first_moment /= 20, live.rate_inertia /= 20;
      }
      Series moved;
      const Metrics mm = simulate(plant, Controller(model, g, live), traj, s, &moved);
      ASSERT_EQ(mm.status, RunStatus::ok) << static_cast<int>(kind) << " setting " << setting;
      EXPECT_GT((moved.u - ref.u).cwiseAbs().maxCoeff(), 1e-5) << static_cast<int>(kind);
    }
  }
}

TEST(Adaptation, AdaptiveCtcLearnsAFiveKilogramPayload) {
  // The measure: the 1.5 kg model on a 5 kg plant, path 1, Table III gains: late error
  // below 1 mm and the mass estimate within 5 % by the end (measured: see docs/adaptive.md).
  const Platform model, plant = heavy(5.0);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  LoopSettings s;
  Adaptation ad;
  ad.kind = Augmentation::adaptive;
  Series out;
  const Metrics m = simulate(plant, Controller(model, table3_path1(), ad), traj, s, &out);
  ASSERT_EQ(m.status, RunStatus::ok);
  EXPECT_LT(late_error(out, 3.0), 1e-3);
  const double m_hat = out.estimates(out.estimates.rows() - 1, 0);
  EXPECT_NEAR(m_hat, 5.0, 0.25);
  // CTC on the same plant sags by more than 1 cm (what the adaptation removes).
  Series ctc;
  simulate(plant, Controller(model, table3_path1()), traj, s, &ctc);
  EXPECT_GT(late_error(ctc, 3.0), 5e-3);
}

TEST(Adaptation, EstimatesStayInTheBox) {
  // A huge rate drives theta_hat against its box: the projection holds it there and keeps the
  // inertia positive definite.
  const Platform model, plant = heavy(8.0, Vec3(0.03, -0.02, 0.02));
  const Trajectory traj = Trajectory::named("path3", model.params().home_pose);
  LoopSettings s;
  s.t_span = 2.0;
  Adaptation ad;
  ad.kind = Augmentation::adaptive;
  ad.rate_mass = 200.0, ad.rate_first_moment = 20.0, ad.rate_inertia = 2.0;
  ad.mass_max = 9.0;
  Series out;
  simulate(plant, Controller(model, Gains(), ad), traj, s, &out);
  Vec10 lo, hi;
  payload_box(ad, lo, hi);
  ASSERT_GT(out.estimates.rows(), 10);
  int at_bound = 0;  // samples with some estimate on the box (the projection was exercised)
  for (int k = 0; k < out.estimates.rows(); ++k) {
    const Vec10 th = out.estimates.row(k).transpose();
    for (int i = 0; i < 10; ++i) {
      if (i == 4 || i == 7 || i == 9) continue;  // diagonal inertia: clipping may move it
      EXPECT_GE(th[i], lo[i] - 1e-15);
      EXPECT_LE(th[i], hi[i] + 1e-15);
    }
    at_bound += (th.array() == lo.array() || th.array() == hi.array()).any();
    Mat3 I;
    I << th[4], th[5], th[6], th[5], th[7], th[8], th[6], th[8], th[9];
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Mat3>(I).eigenvalues().minCoeff(), ad.inertia_floor * (1 - 1e-9));
  }
  EXPECT_GT(at_bound, 10);
}

TEST(Adaptation, IntegralActionRemovesTheStepSag) {
  // CTC with a 5 kg plant on the 1.5 kg model settles off the step by g dm / (M kp); the PID
  // outer loop drives it to zero.
  const Platform model, plant = heavy(5.0);
  const Trajectory traj = Trajectory::named("step", model.params().home_pose);
  LoopSettings s;  // 4 s
  Adaptation ad;
  ad.kind = Augmentation::integral;
  ad.ki = Vec6::Constant(4000.0);
  Series ctc, pid;
  simulate(plant, Controller(model, Gains()), traj, s, &ctc);
  simulate(plant, Controller(model, Gains(), ad), traj, s, &pid);
  EXPECT_GT(late_error(ctc, 3.0), 1e-3);
  EXPECT_LT(late_error(pid, 3.0), 1e-4);
  // At rest on the target the integral holds the payload alone: Mbar_model (Ki z) + hbar_model
  // = hbar_plant at u_d with u_dot = 0 (Bbar tau is the plant's gravity load there).
  const int last = static_cast<int>(pid.t.size()) - 1;
  const Vec6 u_d = pid.u_d.row(last).transpose();
  const ReducedDynamics dm = reduced(model, u_d, Vec6::Zero()), dp = reduced(plant, u_d, Vec6::Zero());
  const Vec6 expected = dm.Mbar.ldlt().solve(dp.hbar - dm.hbar);
  const Vec6 held = ad.ki.cwiseProduct(pid.estimates.row(last).transpose());
  EXPECT_LT((held - expected).cwiseAbs().maxCoeff(), 1e-3 * expected.norm())
      << held.transpose() << " vs " << expected.transpose();
}

TEST(Adaptation, NeuroFuzzyLearnsTheStepsLoad) {
  // On the step (at rest after the jump) the compensation must settle where the nominal CTC
  // needs it: Mbar_model f = hbar_plant - hbar_model at u_d (the payload's weight), and the
  // error must vanish with it.
  const Platform model, plant = heavy(5.0);
  const Trajectory traj = Trajectory::named("step", model.params().home_pose);
  LoopSettings s;  // 4 s
  Adaptation ad;
  ad.kind = Augmentation::neuro_fuzzy;
  Series out;
  ASSERT_EQ(simulate(plant, Controller(model, Gains(), ad), traj, s, &out).status, RunStatus::ok);
  const int last = static_cast<int>(out.t.size()) - 1;
  const Vec6 u_d = out.u_d.row(last).transpose();
  const ReducedDynamics dm = reduced(model, u_d, Vec6::Zero()), dp = reduced(plant, u_d, Vec6::Zero());
  const Vec6 expected = dm.Mbar.ldlt().solve(dp.hbar - dm.hbar);
  const Vec6 f = out.estimates.row(last).transpose();
  EXPECT_LT((f - expected).cwiseAbs().maxCoeff(), 0.01 * expected.norm())
      << f.transpose() << " vs " << expected.transpose();
  EXPECT_LT(late_error(out, 3.0), 1e-4);
}

TEST(Adaptation, NarrowMembershipsStayFinite) {
  // Sets far narrower than their spacing (width 0.02 and below: at e = 0 every membership but
  // the nearest is below the smallest double) still give normalised strengths. In the limit one
  // rule, the nearest centres', has strength 1 (closed form): while the errors stay in one cell,
  // f = phi of that cell and phi_dot = gamma s, so f_{k+1} = f_k + dt gamma s_k exactly.
  const Platform model, plant = heavy(3.0);
  const Trajectory traj = Trajectory::named("path1", model.params().home_pose);
  LoopSettings s;
  s.t_span = 1.0;
  for (double width : {0.02, 0.005, 1e-4}) {
    Adaptation ad;
    ad.kind = Augmentation::neuro_fuzzy;
    ad.width = width;
    Series out;
    const Metrics m = simulate(plant, Controller(model, Gains(), ad), traj, s, &out);
    ASSERT_EQ(m.status, RunStatus::ok) << "width " << width;
    ASSERT_TRUE(out.estimates.allFinite());
    if (width > 1e-3) continue;
    // The nearest centre of x among n = memberships centres spread over [-R, R], and how far x
    // is from a cell boundary (in spacings).
    const int n = ad.memberships;
    auto cell = [n](double x, double R, double& margin) {
      const double pos = (x + R) / (2.0 * R / (n - 1));
      const double j = std::min(std::max(std::round(pos), 0.0), n - 1.0);
      margin = (pos < 0.0 || pos > n - 1) ? 1.0 : 0.5 - std::fabs(pos - j);
      return static_cast<int>(j);
    };
    int checked = 0;
    for (int i = 0; i < 6; ++i)
      for (int k = 0; k + 1 < static_cast<int>(out.t.size()); ++k) {
        double m0, m1, m2, m3;
        const int c0 = cell(out.e_pilot(k, i), ad.error_range[i], m0) * n +
                       cell(out.e_pilot_dot(k, i), ad.rate_range[i], m1);
        const int c1 = cell(out.e_pilot(k + 1, i), ad.error_range[i], m2) * n +
                       cell(out.e_pilot_dot(k + 1, i), ad.rate_range[i], m3);
        if (c0 != c1 || std::min(std::min(m0, m1), std::min(m2, m3)) < 1e-3) continue;
        const double s_k = out.e_pilot_dot(k, i) + ad.lambda[i] * out.e_pilot(k, i);
        const double expected = out.estimates(k, i) + s.dt * ad.gamma[i] * s_k;
        if (std::fabs(expected) >= ad.compensation_limit) continue;
        EXPECT_NEAR(out.estimates(k + 1, i), expected, 1e-12 * (1.0 + std::fabs(expected)))
            << "axis " << i << ", sample " << k;
        ++checked;
      }
    EXPECT_GT(checked, 3000) << "the closed form applied to too few samples";
  }
}

}  // namespace
}  // namespace hexapilot::test
