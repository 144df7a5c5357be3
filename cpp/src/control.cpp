#include "hexapilot/control.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>

namespace hexapilot {

namespace {

// One NCT gain: k |x|^(alpha - 1) above the threshold, k delta^(alpha - 1) below (Eqs. 30-31).
inline double nonlinear_gain(double k, double x, double alpha, double delta) {
  if (alpha == 1.0) return k;
  const double ax = std::fabs(x);
  return k * std::pow(ax > delta ? ax : delta, alpha - 1.0);
}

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
    if (!(std::isfinite(g.kv[i]) && g.kv[i] > 0.0)) fail("kv" + std::to_string(i + 1) + " must be > 0, got " + num(g.kv[i]));
    if (!(std::isfinite(g.kp[i]) && g.kp[i] > 0.0)) fail("kp" + std::to_string(i + 1) + " must be > 0, got " + num(g.kp[i]));
  }
  if (g.kind == ControllerKind::ctc) return;
  if (!(g.alpha1 >= 0.5 && g.alpha1 <= 1.0)) fail("alpha1 must be in [0.5, 1], got " + num(g.alpha1));
  if (!(g.alpha2 >= 1.0 && g.alpha2 <= 1.5)) fail("alpha2 must be in [1, 1.5], got " + num(g.alpha2));
  if (!(std::isfinite(g.delta1) && g.delta1 > 0.0)) fail("delta1 must be > 0, got " + num(g.delta1));
  if (!(std::isfinite(g.delta2) && g.delta2 > 0.0)) fail("delta2 must be > 0, got " + num(g.delta2));
}

Vec6 commanded_acceleration(const Gains& g, const Vec6& e, const Vec6& e_dot, const Vec6& u_ddot_d) {
  if (g.kind == ControllerKind::ctc) return u_ddot_d + g.kv.cwiseProduct(e_dot) + g.kp.cwiseProduct(e);
  Vec6 a;
  for (int i = 0; i < 6; ++i)
    a[i] = u_ddot_d[i] + nonlinear_gain(g.kv[i], e_dot[i], g.alpha2, g.delta2) * e_dot[i] +
           nonlinear_gain(g.kp[i], e[i], g.alpha1, g.delta1) * e[i];
  return a;
}

ControlStatus computed_torque(const Platform& model, const ReducedDynamics& dyn, const Vec6& a, Vec6& tau,
                              double* bbar_rcond) {
  // Solve (D Bbar) tau = D (Mbar a + hbar): D scales the angle rows by the radius so that the
  // conditioning estimate compares like with like.
  const Vec6 D = task_scaling(model);
  const Eigen::PartialPivLU<Mat6> lu(D.asDiagonal() * dyn.Bbar);
  const double rcond = lu.rcond();
  if (bbar_rcond) *bbar_rcond = rcond;
  if (!(rcond * model.params().condition_limit >= 1.0)) return ControlStatus::singular;
  tau = lu.solve(D.cwiseProduct(dyn.Mbar * a + dyn.hbar));
  return ControlStatus::ok;
}

Controller::Controller(const Platform& model, const Gains& gains) : model_(model), gains_(gains) {
  validate_gains(gains_);
}

ControlStatus Controller::torque(const Vec6& u, const Vec6& u_dot, const Vec6& e, const Vec6& e_dot,
                                 const Vec6& u_ddot_d, Vec6& tau) const {
  Configuration config;
  if (!inverse_kinematics(model_, u, config)) return ControlStatus::workspace;
  ReducedDynamics dyn;
  if (!reduced_dynamics(model_, config, u_dot, dyn)) return ControlStatus::singular;
  return computed_torque(model_, dyn, commanded_acceleration(gains_, e, e_dot, u_ddot_d), tau);
}

}  // namespace hexapilot
