#include "hexapilot/control.hpp"

#include <cmath>
#include <cstdio>

#include "hexapilot/adaptive.hpp"
#include "loop_kernel.hpp"

namespace hexapilot {

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

int gene_count(ControllerKind kind) { return kind == ControllerKind::ctc ? 12 : 16; }

ControllerKind controller_kind(const std::string& name) {
  if (name == "ctc" || name == "CTC") return ControllerKind::ctc;
  if (name == "nct" || name == "NCT") return ControllerKind::nct;
  throw std::invalid_argument("unknown controller '" + name + "': expected 'ctc' or 'nct'");
}

std::string gene_name(ControllerKind kind, int i) {
  if (i < 12) return std::string(i % 2 == 0 ? "kv" : "kp") + std::to_string(i / 2 + 1);
  static const char* extra[4] = {"alpha1", "alpha2", "delta1", "delta2"};
  return (kind == ControllerKind::nct && i < 16) ? extra[i - 12] : "gene" + std::to_string(i);
}

Gains gains_from_genes(ControllerKind kind, const double* genes) {
  Gains g;
  g.kind = kind;
  for (int i = 0; i < 6; ++i) {
    g.kv[i] = genes[2 * i];
    g.kp[i] = genes[2 * i + 1];
  }
  if (kind == ControllerKind::nct) {
    g.alpha1 = genes[12];
    g.alpha2 = genes[13];
    g.delta1 = genes[14];
    g.delta2 = genes[15];
  }
  return g;
}

void genes_from_gains(const Gains& g, double* genes) {
  for (int i = 0; i < 6; ++i) {
    genes[2 * i] = g.kv[i];
    genes[2 * i + 1] = g.kp[i];
  }
  if (g.kind == ControllerKind::nct) {
    genes[12] = g.alpha1;
    genes[13] = g.alpha2;
    genes[14] = g.delta1;
    genes[15] = g.delta2;
  }
}

void validate_gains(const Gains& g, const std::string& where) {
  auto fail = [&](const std::string& what) { throw InvalidParameter(where + what); };
  for (int i = 0; i < 6; ++i) {
    if (!(std::isfinite(g.kv[i]) && g.kv[i] > 0.0))
      fail("kv" + std::to_string(i + 1) + " must be > 0, got " + num(g.kv[i]));
    if (!(std::isfinite(g.kp[i]) && g.kp[i] > 0.0))
      fail("kp" + std::to_string(i + 1) + " must be > 0, got " + num(g.kp[i]));
  }
  if (g.kind == ControllerKind::ctc) return;
  if (!(g.alpha1 >= 0.5 && g.alpha1 <= 1.0)) fail("alpha1 must be in [0.5, 1], got " + num(g.alpha1));
  if (!(g.alpha2 >= 1.0 && g.alpha2 <= 1.5)) fail("alpha2 must be in [1, 1.5], got " + num(g.alpha2));
  if (!(std::isfinite(g.delta1) && g.delta1 > 0.0)) fail("delta1 must be > 0, got " + num(g.delta1));
  if (!(std::isfinite(g.delta2) && g.delta2 > 0.0)) fail("delta2 must be > 0, got " + num(g.delta2));
}

namespace detail {

GainsData gains_data(const Gains& g) {
  GainsData d;
  const bool nct = g.kind == ControllerKind::nct;  // CTC is NCT with unit exponents
  for (int i = 0; i < 6; ++i) d.kv[i] = g.kv[i], d.kp[i] = g.kp[i];
  d.alpha1 = nct ? g.alpha1 : 1.0, d.alpha2 = nct ? g.alpha2 : 1.0;
  d.delta1 = g.delta1, d.delta2 = g.delta2;
  return d;
}

}  // namespace detail

Vec6 commanded_acceleration(const Gains& g, const Vec6& e, const Vec6& e_dot, const Vec6& u_ddot_d) {
  double ea[6], eda[6], udda[6], a[6];
  for (int i = 0; i < 6; ++i) ea[i] = e[i], eda[i] = e_dot[i], udda[i] = u_ddot_d[i];
  outer_loop(detail::gains_data(g), ea, eda, udda, a);  // loop_kernel.hpp
  return Vec6(a[0], a[1], a[2], a[3], a[4], a[5]);
}

ControlStatus computed_torque(const Platform& model, const ReducedDynamics& dyn, const Vec6& a, Vec6& tau,
                              double* bbar_rcond) {
  return torque_for_force(model, dyn, dyn.Mbar * a + dyn.hbar, tau, bbar_rcond);
}

ControlStatus torque_for_force(const Platform& model, const ReducedDynamics& dyn, const Vec6& force,
                               Vec6& tau, double* bbar_rcond) {
  double B[6][6], f[6], t[6], rcond;
  for (int i = 0; i < 6; ++i) {
    f[i] = force[i];
    for (int j = 0; j < 6; ++j) B[i][j] = dyn.Bbar(i, j);
  }
  const bool singular = solve_torque(detail::mechanism_of(model), B, f, t, &rcond);  // loop_kernel.hpp
  if (bbar_rcond) *bbar_rcond = rcond;
  if (singular) return ControlStatus::singular;
  tau = Vec6(t[0], t[1], t[2], t[3], t[4], t[5]);
  return ControlStatus::ok;
}

Controller::Controller(const Platform& model, const Gains& gains) : model_(model), gains_(gains) {
  validate_gains(gains_);
}

Controller::Controller(const Platform& model, const Gains& gains, const Adaptation& adaptation)
    : model_(model), gains_(gains), adaptation_(adaptation) {
  validate_gains(gains_);
  validate_adaptation(adaptation_, gains_, model_.params());
}

ControlStatus Controller::torque(const Vec6& u, const Vec6& u_dot, const Vec6& e, const Vec6& e_dot,
                                 const Vec6& u_ddot_d, Vec6& tau) const {
  Configuration config;
  if (!inverse_kinematics(model_, u, config)) return ControlStatus::workspace;
  ReducedDynamics dyn;
  if (!reduced_dynamics(model_, config, u_dot, dyn)) return ControlStatus::singular;
  if (adaptation_.kind == Augmentation::none)
    return computed_torque(model_, dyn, commanded_acceleration(gains_, e, e_dot, u_ddot_d), tau);
  AdaptiveState state;
  state.reset(adaptation_, gains_, model_.params());
  const Vec6 a = commanded_acceleration(gains_, e, e_dot, u_ddot_d);
  return torque_for_force(
      model_, dyn, state.force(dyn.Mbar, dyn.hbar, config.R_p, config.E, u_dot, e, e_dot, a, false), tau);
}

ControlStatus Controller::torque(const Vec6& u, const Vec6& u_dot, const Desired& desired, Vec6& tau) const {
  return torque(u, u_dot, desired.u - u, desired.u_dot - u_dot, desired.u_ddot, tau);
}

}  // namespace hexapilot
