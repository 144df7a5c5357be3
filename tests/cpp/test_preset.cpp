// Presets and limits: the record looked up by name, the name kept by a Platform, every limit
// validated with its field named, the park pose against its definition, and the leg margins
// against finite differences and closed forms.
#include <cmath>
#include <string>

#include "common.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::test {
namespace {

std::string refused_field(const Platform& base, const Limits& l) {
  try {
    Platform(base.preset(), base.params(), l);
  } catch (const InvalidParameter& e) {
    return e.parameter();
  }
  return "";
}

TEST(Preset, RecordsAreLookedUpByName) {
  EXPECT_EQ(preset_names(), (std::vector<std::string>{"prototype", "full_scale"}));
  for (const std::string& name : preset_names()) EXPECT_EQ(preset(name).name, name);
  EXPECT_EQ(preset("prototype").params.platform_mass, Params().platform_mass);
  EXPECT_EQ(preset("full_scale").params.platform_mass, 750.0);
  // The full-scale washout differs from the prototype's where docs/cueing.md says.
  EXPECT_EQ(preset("full_scale").washout.hp_frequency, Vec3(2.5, 2.5, 3.0));
  EXPECT_EQ(preset("prototype").washout.hp_frequency, WashoutParams().hp_frequency);
  try {
    preset("huge");
    ADD_FAILURE() << "an unknown preset was accepted";
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "preset");
    EXPECT_NE(std::string(e.what()).find("full_scale"), std::string::npos) << e.what();
  }
}

TEST(Preset, APlatformKeepsItsPresetWhenAParameterChanges) {
  Platform full(preset("full_scale"));
  Params q = full.params();
  q.platform_mass = 751.0;  // another cockpit
  full.set_params(q);
  EXPECT_EQ(full.preset_name(), "full_scale");
  EXPECT_EQ(&full.preset(), &preset("full_scale"));
  const Platform copy = full;
  EXPECT_EQ(copy.preset_name(), "full_scale");
  EXPECT_EQ(copy.limits().torque_max, preset("full_scale").limits.torque_max);
  EXPECT_EQ(Platform().preset_name(), "prototype");
  EXPECT_EQ(Platform(Params()).preset_name(), "prototype");
}

TEST(Preset, EveryRefusedLimitNamesItsField) {
  const Platform p;
  const Limits ok = p.limits();
  const double home_hi = p.home_crank_angles().maxCoeff(), home_lo = p.home_crank_angles().minCoeff();
  auto with = [&](auto change) {
    Limits l = ok;
    change(l);
    return refused_field(p, l);
  };
  EXPECT_EQ(with([](Limits&) {}), "");
  EXPECT_EQ(with([](Limits& l) { l.crank_angle_min = std::nan(""); }), "limits.crank_angle_min");
  EXPECT_EQ(with([](Limits& l) { l.crank_angle_max = 4.0; }), "limits.crank_angle_max");
  EXPECT_EQ(with([&](Limits& l) { l.crank_angle_min = home_lo + 1e-3; }), "limits.crank_angle_min");
  EXPECT_EQ(with([&](Limits& l) { l.crank_angle_max = home_hi - 1e-3; }), "limits.crank_angle_max");
  EXPECT_EQ(with([](Limits& l) { l.crank_angle_max = l.crank_angle_min - 0.1; }), "limits.crank_angle_max");
  EXPECT_EQ(with([](Limits& l) { l.crank_rate_max = 0.0; }), "limits.crank_rate_max");
  EXPECT_EQ(with([](Limits& l) { l.torque_max = -1.0; }), "limits.torque_max");
  EXPECT_EQ(with([](Limits& l) { l.torque_max = INFINITY; }), "limits.torque_max");
  EXPECT_EQ(with([](Limits& l) { l.rod_angle_max = 0.0; }), "limits.rod_angle_max");
  EXPECT_EQ(with([](Limits& l) { l.rod_angle_max = 4.0; }), "limits.rod_angle_max");
  EXPECT_EQ(with([](Limits& l) { l.park_margin = -0.01; }), "limits.park_margin");
  // A park pose at or above home, and one whose rod ends the limit does not allow.
  EXPECT_EQ(with([&](Limits& l) { l.park_margin = l.crank_angle_max - home_hi; }), "limits.park_margin");
  EXPECT_EQ(with([](Limits& l) { l.rod_angle_max = 1e-4; }), "limits.rod_angle_max");
  // The same limits on the other preset's mechanism are checked against it.
  EXPECT_EQ(refused_field(Platform(preset("full_scale")), ok), "");
}

TEST(Preset, ParkPoseHasEveryCrankAtTheLowerStopLessTheMargin) {
  for (const std::string& name : preset_names()) {
    const Platform p(preset(name));
    const Limits& l = p.limits();
    const Vec24 q = coordinates(ik(p, p.park_pose()));
    for (int n = 0; n < kLegs; ++n) EXPECT_NEAR(q[6 + n], l.crank_angle_max - l.park_margin, 1e-9) << name;
    EXPECT_LT(p.park_pose()[2], p.params().home_pose[2]) << name;  // below home
    // On the stops' side of home: the crank-angle margin is the closed form.
    LegMargins m;
    ASSERT_TRUE(leg_margins(p, p.park_pose(), Vec6::Zero(), Vec6::Zero(), m));
    for (int n = 0; n < kLegs; ++n) {
      const double home = p.home_crank_angles()[n];
      EXPECT_NEAR(m.crank_angle[n], (l.crank_angle_max - l.park_margin - home) / (l.crank_angle_max - home),
                  1e-9);
    }
  }
}

TEST(Preset, LegMarginsAtHomeAtRestAreZeroButTheHoldingTorque) {
  const Platform p;
  const Vec6 home = p.params().home_pose;
  const Vec6 tau = inverse_dynamics(reduced(p, home, Vec6::Zero()), Vec6::Zero());
  LegMargins m;
  ASSERT_TRUE(leg_margins(p, home, Vec6::Zero(), tau, m));
  EXPECT_LT(m.crank_angle.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(m.crank_rate, Vec6::Zero());
  EXPECT_LT(m.rod_angle_crank.maxCoeff(), 1e-7);
  EXPECT_LT(m.rod_angle_platform.maxCoeff(), 1e-7);
  EXPECT_LT((m.torque - tau.cwiseAbs() / p.limits().torque_max).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(m.worst(), m.torque);
}

TEST(Preset, CrankRateIsTheDerivativeOfTheCrankAngle) {
  const Platform p;
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (const Vec6& u : random_poses(p, 20, 0.04, 0.15, 5)) {
    const Vec6 v = random_velocity(rng);
    const Vec24 qp = coordinates(ik(p, u + h * v)), qm = coordinates(ik(p, u - h * v));
    const Vec6 beta_dot = (qp.segment<6>(6) - qm.segment<6>(6)) / (2.0 * h);
    LegMargins m;
    ASSERT_TRUE(leg_margins(p, u, v, Vec6::Zero(), m));
    EXPECT_LT((m.crank_rate * p.limits().crank_rate_max - beta_dot.cwiseAbs()).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(Preset, LegMarginsRefuseAPoseOutsideTheWorkspace) {
  const Platform p;
  LegMargins m;
  m.torque.setConstant(7.0);
  WorkspaceFailure f;
  Vec6 u = p.params().home_pose;
  u[2] += 1.0;
  EXPECT_FALSE(leg_margins(p, u, Vec6::Zero(), Vec6::Zero(), m, &f));
  EXPECT_EQ(f.n_failed, kLegs);
  EXPECT_EQ(m.torque, Vec6::Constant(7.0));  // untouched
}

}  // namespace
}  // namespace hexapilot::test
