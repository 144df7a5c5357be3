#include "hexapilot/dynamics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "loop_kernel.hpp"

namespace hexapilot {

namespace {

// Eigen's fixed-size types <-> the kernel's arrays.
using V3 = V3T<double>;
inline V3 v3(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
inline Vec3 vec3(const V3& v) { return Vec3(v.x, v.y, v.z); }
inline void to_array(const Mat3& M, double (&A)[3][3]) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) A[i][j] = M(i, j);
}

}  // namespace

void platform_angular(const Configuration& config, const Vec6& u_dot, Vec3& omega, Vec3& alpha0) {
  double E[3][3], ud[6];
  to_array(config.E, E);
  for (int i = 0; i < 6; ++i) ud[i] = u_dot[i];
  V3 w, al;
  angular_terms(E, ud, w, al);  // Eq. A5 (loop_kernel.hpp)
  omega = vec3(w), alpha0 = vec3(al);
}

namespace detail {

Mechanism mechanism_of(const Platform& platform) {
  const Params& p = platform.params();
  Mechanism m{};
  m.l = p.crank_length, m.lr = p.rod_length, m.rc = p.rod_com, m.m_r = p.rod_mass, m.g = p.gravity;
  m.I0 = p.rod_inertia[0], m.I1 = p.rod_inertia[1], m.I2 = p.rod_inertia[2];
  m.Mc = p.crank_inertia[1] + p.crank_mass * p.crank_com * p.crank_com;  // the crank about its axis
  m.hc = p.crank_mass * p.gravity * p.crank_com;
  for (int n = 0; n < kLegs; ++n) {
    m.ca[n] = platform.radial(n).x(), m.sa[n] = platform.radial(n).y();
    for (int i = 0; i < 3; ++i) m.p[n][i] = p.platform_joints[n][i], m.b[n][i] = p.base_joints[n][i];
  }
  m.m_p = p.platform_mass;
  for (int i = 0; i < 3; ++i) {
    m.com[i] = p.platform_com[i];
    for (int j = 0; j < 3; ++j) m.I_b[i][j] = p.platform_inertia(i, j);
  }
  m.com_zero = p.platform_com.isZero(0.0);
  m.condition_limit = p.condition_limit;
  m.radius = platform.radius();
  return m;
}

}  // namespace detail

namespace {

const Vec3 kEz(0.0, 0.0, 1.0);

// Leg angular velocities: the crank's w_c = beta_dot y_n and the rod's w_r, and the rod's
// velocity-product angular acceleration alpha_r0 (joint axes turning with the chain).
struct LegRates {
  Vec3 w_c, w_r, alpha_r0;
};
LegRates leg_rates(const LegState& leg, const Vec3& rates) {
  LegRates r;
  r.w_c = rates[0] * leg.y_n;
  r.w_r = r.w_c + rates[1] * leg.z_n + rates[2] * leg.y_r;
  r.alpha_r0 = rates[1] * r.w_c.cross(leg.z_n) + rates[2] * (r.w_c + rates[1] * leg.z_n).cross(leg.y_r);
  return r;
}

// (A_dot q_dot)_n = P_ddot - S_ddot at q_ddot = 0: the rotating lever arms of both sides.
Vec3 bias_acceleration(const LegState& leg, const Vec3& omega, const Vec3& alpha0, const LegRates& w) {
  const Vec3 P0 = alpha0.cross(leg.P_rel) + omega.cross(omega.cross(leg.P_rel));
  const Vec3 S0 =
      w.w_c.cross(w.w_c.cross(leg.crank)) + w.alpha_r0.cross(leg.rod) + w.w_r.cross(w.w_r.cross(leg.rod));
  return P0 - S0;
}

// Leg n's M_n and h_n from its rates (crank about a fixed principal axis, rod as a rigid body).
void leg_inertia(const Params& p, const LegState& leg, const LegRates& w, Mat3& M_n, Vec3& h_n) {
  const double g = p.gravity;
  // Crank: a fixed-axis rotation about y_n (a principal axis), COM at crank_com along x_n.
  const double kc = p.crank_com / p.crank_length;
  M_n.setZero();
  M_n(0, 0) = p.crank_inertia[1] + p.crank_mass * p.crank_com * p.crank_com;
  h_n.setZero();
  h_n[0] = p.crank_mass * g * (leg.y_n.cross(kc * leg.crank)).z();

  // Rod: COM at crank tip + k rod; J_v columns are joint axis x (lever to the COM), J_w the axes.
  const double mr = p.rod_mass;
  const Vec3 lever = (p.rod_com / p.rod_length) * leg.rod;
  Mat3 Jv, Jw;
  Jv.col(0) = leg.y_n.cross(leg.crank + lever);
  Jv.col(1) = leg.z_n.cross(lever);
  Jv.col(2) = leg.y_r.cross(lever);
  Jw.col(0) = leg.y_n;
  Jw.col(1) = leg.z_n;
  Jw.col(2) = leg.y_r;
  // Rotational inertia through the principal axes a_k: J_w^T I J_w = sum_k I_k s_k s_k^T with
  // s_k = J_w^T a_k, and I x = sum_k I_k a_k (a_k . x).
  const Vec3 x_r = leg.rod / p.rod_length;
  const Vec3 axes[3] = {x_r, leg.y_r, x_r.cross(leg.y_r)};
  M_n.noalias() += mr * Jv.transpose() * Jv;
  Vec3 I_alpha = Vec3::Zero(), I_w = Vec3::Zero();
  for (int k = 0; k < 3; ++k) {
    const double Ik = p.rod_inertia[k];
    if (Ik == 0.0) continue;
    const Vec3 s = Jw.transpose() * axes[k];
    M_n.noalias() += Ik * s * s.transpose();
    I_alpha += (Ik * axes[k].dot(w.alpha_r0)) * axes[k];
    I_w += (Ik * axes[k].dot(w.w_r)) * axes[k];
  }
  // h_n = J_v^T m (a_0 + g e_z) + J_w^T (I alpha_0 + w x I w).
  const Vec3 a0 =
      w.w_c.cross(w.w_c.cross(leg.crank)) + w.alpha_r0.cross(lever) + w.w_r.cross(w.w_r.cross(lever));
  h_n.noalias() += Jv.transpose() * (mr * (a0 + g * kEz)) + Jw.transpose() * (I_alpha + w.w_r.cross(I_w));
}

// The platform block written plainly with Eigen (reduced_dynamics_reference uses it).
void platform_block_reference(const Platform& platform, const Configuration& config, const Vec6& u_dot,
                              Mat6& M_p, Vec6& h_p) {
  const Params& p = platform.params();
  const double m = p.platform_mass, g = p.gravity;
  Vec3 omega, alpha0;
  platform_angular(config, u_dot, omega, alpha0);
  // COM c = R_p c_p: v = r_dot + w x c, so J_v = [I, -[c]x E], J_w = [0, E].
  const Vec3 c = config.R_p * p.platform_com;
  const Mat3 I_w = config.R_p * p.platform_inertia * config.R_p.transpose();
  const Mat3 Jv_ang = -skew(c) * config.E;
  const Vec3 a0 = alpha0.cross(c) + omega.cross(omega.cross(c));
  // M_p = m J_v^T J_v + J_w^T I J_w.
  M_p.topLeftCorner<3, 3>() = m * Mat3::Identity();
  M_p.topRightCorner<3, 3>() = m * Jv_ang;
  M_p.bottomLeftCorner<3, 3>() = m * Jv_ang.transpose();
  M_p.bottomRightCorner<3, 3>() = m * Jv_ang.transpose() * Jv_ang + config.E.transpose() * I_w * config.E;
  // h_p = J_v^T m (a_0 + g e_z) + J_w^T (I alpha_0 + w x I w).
  const Vec3 f = m * (a0 + g * kEz);
  const Vec3 t = I_w * alpha0 + omega.cross(I_w * omega);
  h_p.head<3>() = f;
  h_p.tail<3>() = Jv_ang.transpose() * f + config.E.transpose() * t;
}

}  // namespace

Vec6 task_scaling(const Platform& platform) {
  Vec6 D;
  const double r = platform.radius();
  D << 1.0, 1.0, 1.0, 1.0 / r, 1.0 / r, 1.0 / r;
  return D;
}

void leg_block(const Platform& platform, const Configuration& config, int n, const Vec3& rates, Mat3& M_n,
               Vec3& h_n) {
  const LegState& leg = config.legs[n];
  leg_inertia(platform.params(), leg, leg_rates(leg, rates), M_n, h_n);
}

Vec3 constraint_bias(const Configuration& config, int n, const Vec6& u_dot, const Vec3& rates) {
  const LegState& leg = config.legs[n];
  Vec3 omega, alpha0;
  platform_angular(config, u_dot, omega, alpha0);
  return bias_acceleration(leg, omega, alpha0, leg_rates(leg, rates));
}

namespace {

// The platform's block at a configuration (loop_kernel.hpp's platform_terms), as arrays.
void platform_arrays(const detail::Mechanism& m, const Configuration& config, const Vec6& u_dot,
                     double (&E)[3][3], V3& omega, V3& alpha0, double (&M_p)[6][6], double (&h_p)[6]) {
  double R[3][3], ud[6];
  to_array(config.R_p, R);
  to_array(config.E, E);
  for (int i = 0; i < 6; ++i) ud[i] = u_dot[i];
  angular_terms(E, ud, omega, alpha0);
  platform_terms(m, R, E, omega, alpha0, M_p, h_p);
}

void to_matrix(const double (&A)[6][6], Mat6& M) {
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) M(i, j) = A[i][j];
}

}  // namespace

void platform_block(const Platform& platform, const Configuration& config, const Vec6& u_dot, Mat6& M_p,
                    Vec6& h_p) {
  double E[3][3], M[6][6], h[6];
  V3 omega, alpha0;
  platform_arrays(detail::mechanism_of(platform), config, u_dot, E, omega, alpha0, M, h);
  to_matrix(M, M_p);
  for (int i = 0; i < 6; ++i) h_p[i] = h[i];
}

bool reduced_dynamics(const Platform& platform, const Configuration& config, const Vec6& u_dot,
                      ReducedDynamics& out) {
  // The loop's own route (loop_kernel.hpp: platform_terms, the legs, assemble) from the
  // configuration's legs, keeping each leg's results.
  const detail::Mechanism m = detail::mechanism_of(platform);
  double E[3][3], M_p[6][6], h_p[6];
  V3 omega, alpha0;
  platform_arrays(m, config, u_dot, E, omega, alpha0, M_p, h_p);
  LegArraysT<double, kLegLanes> a;
  for (int lane = 0; lane < kLegLanes; ++lane) {
    const int n = lane % kLegs;
    const LegState& leg = config.legs[n];
    a.ca[lane] = m.ca[n];
    a.sa[lane] = m.sa[n];
    a.cb[lane] = leg.cb;
    a.sb[lane] = leg.sb;
    a.cg[lane] = leg.cg;
    a.sg[lane] = leg.sg;
    a.cl[lane] = leg.cl;
    a.sl[lane] = leg.sl;
    a.Px[lane] = leg.P_rel.x();
    a.Py[lane] = leg.P_rel.y();
    a.Pz[lane] = leg.P_rel.z();
  }
  run_legs(leg_constants(m), V3{u_dot[0], u_dot[1], u_dot[2]}, omega, alpha0, a);

  // Per-leg results and the worst A_vn; the check is the loop's (cond^2 against limit^2).
  out.leg_condition = 0.0;
  out.worst_leg = 0;
  const double limit2 = condition_bound2(m);
  bool ok = true;
  for (int n = 0; n < kLegs; ++n) {
    LegDynamics& L = out.legs[n];
    L.rates = Vec3(a.rates[0][n], a.rates[1][n], a.rates[2][n]);
    L.bias = Vec3(a.bias[0][n], a.bias[1][n], a.bias[2][n]);
    L.M << a.M[0][n], a.M[1][n], a.M[2][n], a.M[1][n], a.M[3][n], a.M[4][n], a.M[2][n], a.M[4][n], a.M[5][n];
    L.h = Vec3(a.h[0][n], a.h[1][n], a.h[2][n]);
    L.condition = std::sqrt(a.cond2[n]);
    if (!std::isfinite(L.condition)) L.condition = INFINITY;
    if (L.condition > out.leg_condition) {
      out.leg_condition = L.condition;
      out.worst_leg = n;
    }
    if (!(a.cond2[n] <= limit2)) ok = false;
  }
  double Mbar[6][6], hbar[6], Bbar[6][6];
  assemble(a, E, M_p, h_p, Mbar, hbar, Bbar);
  to_matrix(M_p, out.M_p);
  to_matrix(Mbar, out.Mbar);
  to_matrix(Bbar, out.Bbar);
  for (int i = 0; i < 6; ++i) out.h_p[i] = h_p[i], out.hbar[i] = hbar[i];
  return ok;
}

bool reduced_dynamics_reference(const Platform& platform, const Configuration& config, const Vec6& u_dot,
                                ReducedDynamics& out) {
  const Params& p = platform.params();
  const double limit = p.condition_limit;
  platform_block_reference(platform, config, u_dot, out.M_p, out.h_p);
  Vec3 omega, alpha0;
  platform_angular(config, u_dot, omega, alpha0);
  const Vec3 r_dot = u_dot.head<3>();
  // The same sums as reduced_dynamics (see the comment there), leg by leg with Eigen's 3-vectors.
  Mat3 S1 = Mat3::Zero(), S2 = Mat3::Zero(), S3 = Mat3::Zero();
  Vec3 F = Vec3::Zero(), Tq = Vec3::Zero();
  Eigen::Matrix<double, 3, kLegs> bbar_t, bbar_r;
  out.leg_condition = 0.0;
  out.worst_leg = 0;
  bool ok = true;
  Mat3 R;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config.legs[n];
    LegDynamics& L = out.legs[n];
    // C = [y_n x chain, z_n x rod, y_r x rod]: joint rates -> joint-point velocity (Eq. 18).
    const Vec3 k0 = leg.y_n.cross(leg.chain), k1 = leg.z_n.cross(leg.rod), k2 = leg.y_r.cross(leg.rod);
    const Vec3 r0 = k1.cross(k2), r1 = k2.cross(k0), r2 = k0.cross(k1);
    const double det = k0.dot(r0);
    R.row(0) = r0.transpose() / det;
    R.row(1) = r1.transpose() / det;
    R.row(2) = r2.transpose() / det;
    L.condition = std::sqrt((k0.squaredNorm() + k1.squaredNorm() + k2.squaredNorm()) * R.squaredNorm());
    if (!std::isfinite(L.condition)) L.condition = INFINITY;
    if (L.condition > out.leg_condition) {
      out.leg_condition = L.condition;
      out.worst_leg = n;
    }
    if (!(L.condition <= limit)) ok = false;
    // Eq. 20: V_n_dot = R P_dot; V_n_ddot = R (P_ddot - S_ddot at V_ddot = 0).
    const Vec3 P_dot = r_dot + omega.cross(leg.P_rel);
    L.rates.noalias() = R * P_dot;
    const LegRates w = leg_rates(leg, L.rates);
    L.bias.noalias() = R * bias_acceleration(leg, omega, alpha0, w);
    leg_inertia(p, leg, w, L.M, L.h);
    // The leg seen at its joint: inertia G and force f.
    const Mat3 MR = L.M * R;
    const Mat3 G = R.transpose() * MR;
    const Vec3 f = R.transpose() * (L.h + L.M * L.bias);
    Mat3 ZG;  // [P]x G, column by column
    for (int j = 0; j < 3; ++j) ZG.col(j) = leg.P_rel.cross(G.col(j));
    const Mat3 GZ = -ZG.transpose();
    S1 += G;
    S2 += GZ;
    for (int j = 0; j < 3; ++j) S3.col(j) += leg.P_rel.cross(GZ.col(j));
    F += f;
    Tq += leg.P_rel.cross(f);
    const Vec3 g0 = R.row(0).transpose();
    bbar_t.col(n) = g0;
    bbar_r.col(n) = leg.P_rel.cross(g0);
  }
  const Mat3& E = config.E;
  const Mat3 S2E = -S2 * E;
  out.Mbar = out.M_p;
  out.Mbar.topLeftCorner<3, 3>() += S1;
  out.Mbar.topRightCorner<3, 3>() += S2E;
  out.Mbar.bottomLeftCorner<3, 3>() += S2E.transpose();
  out.Mbar.bottomRightCorner<3, 3>() -= E.transpose() * S3 * E;
  out.hbar = out.h_p;
  out.hbar.head<3>() += F;
  out.hbar.tail<3>() += E.transpose() * Tq;
  out.Bbar.topRows<3>() = bbar_t;
  out.Bbar.bottomRows<3>().noalias() = E.transpose() * bbar_r;
  return ok;
}

void full_dynamics(const Platform& platform, const Configuration& config, const Vec24& q_dot,
                   FullDynamics& out) {
  out.M.setZero();
  out.h.setZero();
  out.B.setZero();
  const Vec6 u_dot = q_dot.head<6>();
  Mat6 M_p;
  Vec6 h_p;
  platform_block(platform, config, u_dot, M_p, h_p);
  out.M.topLeftCorner<6, 6>() = M_p;
  out.h.head<6>() = h_p;
  Mat3 M_n;
  Vec3 h_n;
  for (int n = 0; n < kLegs; ++n) {
    const int idx[3] = {6 + n, 12 + n, 18 + n};
    const Vec3 rates(q_dot[idx[0]], q_dot[idx[1]], q_dot[idx[2]]);
    leg_block(platform, config, n, rates, M_n, h_n);
    for (int i = 0; i < 3; ++i) {
      out.h[idx[i]] = h_n[i];
      for (int j = 0; j < 3; ++j) out.M(idx[i], idx[j]) = M_n(i, j);
    }
    out.B(6 + n, n) = 1.0;  // Eq. A7: tau_n acts on beta_n
    out.A_dot_q_dot.segment<3>(3 * n) = constraint_bias(config, n, u_dot, rates);
  }
}

Energy energy(const Platform& platform, const Configuration& config, const Vec6& u_dot) {
  const Params& p = platform.params();
  Energy e;
  Mat6 M_p;
  Vec6 h_p;
  platform_block(platform, config, u_dot, M_p, h_p);
  e.kinetic = 0.5 * u_dot.dot(M_p * u_dot);
  e.potential = p.platform_mass * (config.u[2] + (config.R_p * p.platform_com).z());
  Mat36 A_un;
  Mat3 A_vn, M_n;
  Vec3 h_n;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config.legs[n];
    // Leg rates from Eq. 20, V_n_dot = -A_vn^-1 A_un u_dot, then each body's kinetic energy.
    leg_jacobian(config, n, A_un, A_vn);
    const Vec3 rates = -A_vn.partialPivLu().solve(A_un * u_dot);
    leg_block(platform, config, n, rates, M_n, h_n);
    e.kinetic += 0.5 * rates.dot(M_n * rates);
    const double zb = p.base_joints[n].z();
    e.potential += p.crank_mass * (zb + (p.crank_com / p.crank_length) * leg.crank.z());
    e.potential += p.rod_mass * (zb + leg.crank.z() + (p.rod_com / p.rod_length) * leg.rod.z());
  }
  e.potential *= p.gravity;
  return e;
}

double bbar_condition(const Platform& platform, const Mat6& Bbar) {
  const Mat6 scaled = task_scaling(platform).asDiagonal() * Bbar;
  Eigen::JacobiSVD<Mat6> svd(scaled);
  const Vec6 s = svd.singularValues();
  const double c = s[0] / s[5];
  return std::isfinite(c) ? c : INFINITY;
}

DynamicsStatus dynamics_at(const Platform& platform, const Vec6& u, const Vec6& u_dot, StateDynamics& out) {
  out.limit = platform.params().condition_limit;
  out.condition = 0.0;
  if (!inverse_kinematics(platform, u, out.config, &out.workspace))
    return out.status = DynamicsStatus::workspace;
  if (!reduced_dynamics(platform, out.config, u_dot, out.dyn)) {
    out.condition = out.dyn.leg_condition;
    return out.status = DynamicsStatus::singular_leg;
  }
  const double cb = bbar_condition(platform, out.dyn.Bbar);
  if (!(cb <= out.limit)) {
    out.condition = cb;
    return out.status = DynamicsStatus::singular_bbar;
  }
  return out.status = DynamicsStatus::ok;
}

std::string StateDynamics::message() const {
  char buf[200];
  switch (status) {
    case DynamicsStatus::ok:
      return "";
    case DynamicsStatus::workspace:
      return "outside the workspace: " + workspace.message();
    case DynamicsStatus::singular_leg:
      std::snprintf(buf, sizeof buf,
                    "singular configuration: leg %d's A_vn has condition number %.3g (limit %.3g)",
                    dyn.worst_leg + 1, condition, limit);
      return buf;
    case DynamicsStatus::singular_bbar:
      std::snprintf(buf, sizeof buf, "singular configuration: Bbar has condition number %.3g (limit %.3g)",
                    condition, limit);
      return buf;
  }
  return "";
}

Vec6 inverse_dynamics(const ReducedDynamics& dyn, const Vec6& u_ddot) {
  return dyn.Bbar.partialPivLu().solve(dyn.Mbar * u_ddot + dyn.hbar);
}

Vec6 forward_dynamics(const ReducedDynamics& dyn, const Vec6& tau) {
  return dyn.Mbar.llt().solve(dyn.Bbar * tau - dyn.hbar);
}

Mat6 crank_jacobian(const ReducedDynamics& dyn) { return dyn.Bbar.transpose(); }

Vec18 dependent_rates(const ReducedDynamics& dyn) {
  Vec18 v;
  for (int n = 0; n < kLegs; ++n)
    for (int i = 0; i < 3; ++i) v[6 * i + n] = dyn.legs[n].rates[i];
  return v;
}

Vec6 leg_conditions(const ReducedDynamics& dyn) {
  Vec6 c;
  for (int n = 0; n < kLegs; ++n) c[n] = dyn.legs[n].condition;
  return c;
}

}  // namespace hexapilot
