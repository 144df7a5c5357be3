// The closed loop written once, on a scalar type T (kernels.hpp's convention: `double` for the
// scalar loop, a pack of W doubles, one run per lane, for the batch lanes): the platform's block
// and the assembly of the reduced model (Eq. 24), the plant's acceleration, the CTC and NCT laws
// (Eqs. 27, 30-32), the torque solve with its conditioning check, saturation, and one RK4 step
// of the loop with its statuses and metrics (loop.hpp has the contract). loop.cpp's ClosedLoop
// runs the step on double, lanes_impl.cpp on packs; dynamics.cpp and control.cpp build their
// public functions (reduced_dynamics, platform_block, commanded_acceleration, torque_for_force)
// on the same pieces. A failure is a mask: a lane's first failure is its status, and a scalar
// run returns as soon as it has failed.
//
// Internal header, in an unnamed namespace and without Eigen, for kernels.hpp's reason.
#pragma once

#include <cmath>
#include <utility>

#include "kernels.hpp"
#include "loop_data.hpp"

namespace hexapilot {
namespace {

using detail::kDiverged;
using detail::kErrorBound;
using detail::kOk;
using detail::kSingular;
using detail::kWorkspace;
using detail::Mechanism;
using detail::StepSettings;

// --- The platform's block (Eqs. A3, A5-A6) ---------------------------------------------------

// The platform's inertial angular velocity omega = E [theta_dot phi_dot psi_dot] and its
// velocity-product angular acceleration alpha0 = E_dot [theta_dot phi_dot psi_dot] (Eq. A5),
// with E's columns e_y, Ry e_x, Ry Rx e_z.
template <class T>
inline void angular_terms(const T (&E)[3][3], const T (&ud)[6], V3T<T>& omega, V3T<T>& alpha0) {
  const V3T<T> e0{E[0][0], E[1][0], E[2][0]}, e1{E[0][1], E[1][1], E[2][1]}, e2{E[0][2], E[1][2], E[2][2]};
  const T td = ud[3], fd = ud[4], pd = ud[5];
  omega = td * e0 + fd * e1 + pd * e2;
  alpha0 = fd * cross(td * e0, e1) + pd * cross(td * e0 + fd * e1, e2);
}

// M_p, h_p from omega and alpha0: COM c = R_p c_p, J_v = [I, -[c]x E], J_w = [0, E], and
//   M_p = m J_v^T J_v + J_w^T I J_w,  h_p = J_v^T m (a_0 + g e_z) + J_w^T (I alpha_0 + w x I w),
// the rotational terms in the body frame (I_b = platform_inertia, E_b = R_p^T E):
//   J_w^T I J_w = E_b^T I_b E_b,  J_w^T (I alpha_0 + w x I w) = E_b^T (I_b alpha_b + w_b x I_b w_b).
template <class T>
inline void platform_terms(const Mechanism& m, const T (&R)[3][3], const T (&E)[3][3], const V3T<T>& omega,
                           const V3T<T>& alpha0, T (&M_p)[6][6], T (&h_p)[6]) {
  using V = V3T<T>;
  const T zero = bcast<T>(0.0);
  const V bx{R[0][0], R[1][0], R[2][0]}, by{R[0][1], R[1][1], R[2][1]}, bz{R[0][2], R[1][2], R[2][2]};
  auto to_body = [&](const V& v) { return V{dot(bx, v), dot(by, v), dot(bz, v)}; };
  auto inertia = [&](const V& v) {
    const auto& I = m.I_b;
    return V{I[0][0] * v.x + I[0][1] * v.y + I[0][2] * v.z, I[1][0] * v.x + I[1][1] * v.y + I[1][2] * v.z,
             I[2][0] * v.x + I[2][1] * v.y + I[2][2] * v.z};
  };
  const V e[3] = {{E[0][0], E[1][0], E[2][0]}, {E[0][1], E[1][1], E[2][1]}, {E[0][2], E[1][2], E[2][2]}};
  V eb[3], ieb[3];  // columns of E_b and I_b E_b
  for (int j = 0; j < 3; ++j) {
    eb[j] = to_body(e[j]);
    ieb[j] = inertia(eb[j]);
  }
  const V w_b = to_body(omega), alpha_b = to_body(alpha0);
  const V t_b = inertia(alpha_b) + cross(w_b, inertia(w_b));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) M_p[i][j] = zero;
  for (int i = 0; i < 3; ++i) {
    M_p[i][i] = bcast<T>(m.m_p);
    for (int j = 0; j < 3; ++j) M_p[3 + i][3 + j] = dot(eb[i], ieb[j]);
  }
  h_p[0] = zero, h_p[1] = zero, h_p[2] = bcast<T>(m.m_p * m.g);
  h_p[3] = dot(eb[0], t_b), h_p[4] = dot(eb[1], t_b), h_p[5] = dot(eb[2], t_b);
  if (m.com_zero) return;  // the default: no translational coupling
  // COM off the body origin: J_v's angular columns E_j x c, and a_0 = alpha0 x c + w x (w x c).
  const V c = m.com[0] * bx + m.com[1] * by + m.com[2] * bz;
  V jv[3];
  for (int j = 0; j < 3; ++j) jv[j] = cross(e[j], c);
  const V a0 = cross(alpha0, c) + cross(omega, cross(omega, c));
  const V f{m.m_p * a0.x, m.m_p * a0.y, m.m_p * (a0.z + m.g)};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) M_p[3 + i][3 + j] += m.m_p * dot(jv[i], jv[j]);
    M_p[0][3 + i] = M_p[3 + i][0] = m.m_p * jv[i].x;
    M_p[1][3 + i] = M_p[3 + i][1] = m.m_p * jv[i].y;
    M_p[2][3 + i] = M_p[3 + i][2] = m.m_p * jv[i].z;
    h_p[3 + i] += dot(jv[i], f);
  }
  h_p[0] = f.x, h_p[1] = f.y, h_p[2] = f.z;
}

// --- The legs (kernels.hpp's leg_kernel) -----------------------------------------------------

inline LegConstants leg_constants(const Mechanism& m) {
  return {m.l, m.lr, m.rc, m.m_r, m.g, m.I0, m.I1, m.I2, m.Mc, m.hc};
}

// On double the six legs of one run are the SIMD lanes of the loop over the legs (vectorised by
// the compiler). With AVX-512 they are padded to eight (copies of legs 0 and 1 in the last two
// entries) and the loop runs at 512 bits: one pass for all the legs.
#if defined(__AVX512F__) && defined(__GNUC__) && !defined(__clang__)
constexpr int kLegLanes = 8;
#define HEXAPILOT_LEG_SIMD __attribute__((noinline, target("prefer-vector-width=512")))
#else
constexpr int kLegLanes = 6;
#define HEXAPILOT_LEG_SIMD
#endif
template <class T>
constexpr int leg_entries = 6;  // on packs, the legs one after another, each W runs wide
template <>
constexpr int leg_entries<double> = kLegLanes;

HEXAPILOT_LEG_SIMD inline void run_legs(const LegConstants& k, const V3T<double>& r_dot,
                                        const V3T<double>& omega, const V3T<double>& alpha0,
                                        LegArraysT<double, kLegLanes>& a) {
  for (int n = 0; n < kLegLanes; ++n) leg_kernel(k, r_dot, omega, alpha0, a, n);
}
#ifdef HEXAPILOT_LANE_WIDTH
inline void run_legs(const LegConstants& k, const V3T<Pack>& r_dot, const V3T<Pack>& omega,
                     const V3T<Pack>& alpha0, LegArraysT<Pack, 6>& a) {
#pragma GCC unroll 1
  for (int n = 0; n < 6; ++n) leg_kernel(k, r_dot, omega, alpha0, a, n);
}
#endif

// --- The reduced model (Eq. 24) --------------------------------------------------------------

// Legs act on the platform through their joints P_n. With R = C^-1 (C = -A_vn), J_n = R A_un
// and A_un = [I, -[P]x E], each leg adds A_un^T G A_un with G = R^T M_n R (its inertia seen at
// the joint) and A_un^T f with f = R^T (h_n + M_n c_n) (its force there). The parts are summed
// before multiplying by E once:
//   Mbar = M_p + [[S1, -S2 E], [., -E^T S3 E]],  S1 = sum G, S2 = sum G [P]x, S3 = sum [P]x G [P]x,
//   hbar = h_p + [sum f; E^T sum P x f],  Bbar column n = [g0; E^T (P x g0)], g0 = R's beta row.
template <class T, int N>
inline void assemble(const LegArraysT<T, N>& a, const T (&E)[3][3], const T (&M_p)[6][6], const T (&h_p)[6],
                     T (&Mbar)[6][6], T (&hbar)[6], T (&Bbar)[6][6]) {
  auto sum = [](const T(&x)[N]) {  // over the six legs (not the padding)
    T s = x[0];
    for (int n = 1; n < 6; ++n) s += x[n];
    return s;
  };
  T S1[3][3], S2[3][3], S3[3][3];
  const int idx[3][3] = {{0, 1, 2}, {1, 3, 4}, {2, 4, 5}};  // upper triangles xx xy xz yy yz zz
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      S1[i][j] = sum(a.G[idx[i][j]]);
      S3[i][j] = sum(a.ZGZ[idx[i][j]]);
      S2[i][j] = sum(a.GZ[3 * i + j]);
    }
  const T F[3] = {sum(a.f[0]), sum(a.f[1]), sum(a.f[2])};
  const T Tq[3] = {sum(a.Pf[0]), sum(a.Pf[1]), sum(a.Pf[2])};
  T S2E[3][3], S3E[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      S2E[i][j] = -(S2[i][0] * E[0][j] + S2[i][1] * E[1][j] + S2[i][2] * E[2][j]);
      S3E[i][j] = S3[i][0] * E[0][j] + S3[i][1] * E[1][j] + S3[i][2] * E[2][j];
    }
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) Mbar[i][j] = M_p[i][j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      Mbar[i][j] += S1[i][j];
      Mbar[i][3 + j] += S2E[i][j];
      Mbar[3 + j][i] += S2E[i][j];
    }
  for (int i = 0; i < 3; ++i)
    for (int j = i; j < 3; ++j) {
      Mbar[3 + i][3 + j] -= E[0][i] * S3E[0][j] + E[1][i] * S3E[1][j] + E[2][i] * S3E[2][j];
      Mbar[3 + j][3 + i] = Mbar[3 + i][3 + j];
    }
  for (int i = 0; i < 3; ++i) {
    hbar[i] = h_p[i] + F[i];
    hbar[3 + i] = h_p[3 + i] + (E[0][i] * Tq[0] + E[1][i] * Tq[1] + E[2][i] * Tq[2]);
  }
  for (int n = 0; n < 6; ++n)
    for (int i = 0; i < 3; ++i) {
      Bbar[i][n] = a.g0[i][n];
      Bbar[3 + i][n] = E[0][i] * a.Pg0[0][n] + E[1][i] * a.Pg0[1][n] + E[2][i] * a.Pg0[2][n];
    }
}

// A leg is regular where cond(A_vn) <= condition_limit, checked as cond^2 <= this (the limit's
// square, kept finite so that an infinite cond^2 still fails).
inline double condition_bound2(const Mechanism& m) {
  const double limit2 = m.condition_limit * m.condition_limit, max2 = 1.79769313486231570815e308;
  return limit2 > max2 ? max2 : limit2;
}

// The reduced model at a state (Eq. 24) and what the loop reads of its configuration.
template <class T>
struct ModelT {
  T Mbar[6][6], hbar[6], Bbar[6][6];
  T R[3][3], E[3][3];  // R_p (Eq. 1) and the angular-velocity map (the augmented laws' regressor)
  T cb[6], sb[6];      // cos and sin of the crank angles beta_n
};

// Why a state has no regular model: IK fails (workspace), some A_vn is ill-conditioned.
template <class T>
struct Regularity {
  MaskOf<T> workspace, singular;
};

// Closed-form IK (Eqs. 10-17) and the reduction at a state (u, u_dot), as inverse_kinematics
// then reduced_dynamics; the condition check compares cond(A_vn)^2 with the limit's square.
template <class T>
Regularity<T> evaluate(const Mechanism& m, const T (&u)[6], const T (&ud)[6], ModelT<T>& out) {
  constexpr int N = leg_entries<T>;
  T st, ct, sf, cf, sp, cp;
  sin_cos(u[3], st, ct);
  sin_cos(u[4], sf, cf);
  sin_cos(u[5], sp, cp);
  rotation_from_sin_cos(st, ct, sf, cf, sp, cp, out.R, out.E);
  const IkConstants ik{m.l, m.lr, 0.5 / m.l, 1.0 / m.lr, m.l * m.l - m.lr * m.lr};
  const T r[3] = {u[0], u[1], u[2]};
  LegArraysT<T, N> a;
  Regularity<T> reg{};
#pragma GCC unroll 1
  for (int n = 0; n < 6; ++n) {
    IkLeg<T> o;
    T rho2, d2;
    const MaskOf<T> reach = ik_leg(ik, m.ca[n], m.sa[n], m.p[n], m.b[n], r, out.R, o, rho2, d2);
    reg.workspace = reg.workspace | lnot(reach);
    a.ca[n] = bcast<T>(m.ca[n]), a.sa[n] = bcast<T>(m.sa[n]);
    a.cb[n] = o.cb, a.sb[n] = o.sb, a.cg[n] = o.cg, a.sg[n] = o.sg, a.cl[n] = o.cl, a.sl[n] = o.sl;
    a.Px[n] = o.P.x, a.Py[n] = o.P.y, a.Pz[n] = o.P.z;
    out.cb[n] = o.cb, out.sb[n] = o.sb;
  }
  for (int n = 6; n < N; ++n) {  // padding: copies of the first legs
    a.ca[n] = a.ca[n - 6], a.sa[n] = a.sa[n - 6], a.cb[n] = a.cb[n - 6], a.sb[n] = a.sb[n - 6];
    a.cg[n] = a.cg[n - 6], a.sg[n] = a.sg[n - 6], a.cl[n] = a.cl[n - 6], a.sl[n] = a.sl[n - 6];
    a.Px[n] = a.Px[n - 6], a.Py[n] = a.Py[n - 6], a.Pz[n] = a.Pz[n - 6];
  }
  V3T<T> omega, alpha0;
  angular_terms(out.E, ud, omega, alpha0);
  T M_p[6][6], h_p[6];
  platform_terms(m, out.R, out.E, omega, alpha0, M_p, h_p);
  run_legs(leg_constants(m), V3T<T>{ud[0], ud[1], ud[2]}, omega, alpha0, a);
  const double limit2 = condition_bound2(m);
  for (int n = 0; n < 6; ++n) reg.singular = reg.singular | lnot(a.cond2[n] <= limit2);  // NaN fails
  assemble(a, out.E, M_p, h_p, out.Mbar, out.hbar, out.Bbar);
  return reg;
}

// u_ddot = Mbar^-1 (Bbar tau - hbar) (Eq. 24), by L D L^T.
template <class T>
inline void acceleration(const ModelT<T>& d, const T (&tau)[6], T (&a)[6]) {
  T rhs[6];
  for (int i = 0; i < 6; ++i) {
    T x = d.Bbar[i][0] * tau[0];
    for (int j = 1; j < 6; ++j) x += d.Bbar[i][j] * tau[j];
    rhs[i] = x - d.hbar[i];
  }
  ldlt_solve6(d.Mbar, rhs, a);
}

// --- The laws (Eqs. 27, 30-32) ---------------------------------------------------------------

// y^p for y > 0: libm's pow on double.
inline double power(double y, double p) { return std::pow(y, p); }
#ifdef HEXAPILOT_LANE_WIDTH
// On packs exp(p log y), to about 1e-15 relative (libm's pow where y is not a positive normal
// number or |p log y| > 700). log: y = m 2^e, m in [1/sqrt2, sqrt2), log m = 2 atanh(s) with
// s = (m - 1)/(m + 1), |s| < 0.172, by its series to s^21; exp: z = k ln2 + r, |r| <= ln2/2,
// by Taylor's series to r^13, times 2^k.
inline Pack power(const Pack& y, const Pack& p) {
  const Mask bits = (Mask)y;
  Mask ex = ((bits >> 52) & 0x7ff) - 1023;
  const Mask mb = (bits & 0x000fffffffffffffL) | 0x3ff0000000000000L;
  Pack m = (Pack)mb;  // [1, 2)
  const Mask big = m > 1.4142135623730951;
  m = select(big, m * 0.5, m);
  ex -= big;  // big is -1 where true
  const Pack e = __builtin_convertvector(ex, Pack);
  const Pack sv = (m - 1.0) / (m + 1.0), s2 = sv * sv;
  const Pack series =
      1.0 +
      s2 * (1.0 / 3 +
            s2 * (1.0 / 5 +
                  s2 * (1.0 / 7 +
                        s2 * (1.0 / 9 +
                              s2 * (1.0 / 11 +
                                    s2 * (1.0 / 13 +
                                          s2 * (1.0 / 15 +
                                                s2 * (1.0 / 17 + s2 * (1.0 / 19 + s2 * (1.0 / 21))))))))));
  constexpr double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
  const Pack log_y = e * ln2_hi + (2.0 * sv * series + e * ln2_lo);
  const Mask ordinary =
      (y >= 2.2250738585072014e-308) & (y <= 1.79769313486231570815e308) & (fabs_(p * log_y) <= 700.0);
  const Pack z = select(ordinary, p * log_y, bcast<Pack>(0.0));  // (the others: libm below)
  constexpr double magic = 6755399441055744.0;                   // 1.5 2^52: adding it rounds to an integer
  const Pack kd = (z * 1.4426950408889634 + magic) - magic;
  const Pack r = (z - kd * ln2_hi) - kd * ln2_lo;
  const Pack er =
      1.0 +
      r * (1.0 + r * (1.0 / 2 +
                      r * (1.0 / 6 +
                           r * (1.0 / 24 +
                                r * (1.0 / 120 +
                                     r * (1.0 / 720 +
                                          r * (1.0 / 5040 +
                                               r * (1.0 / 40320 +
                                                    r * (1.0 / 362880 +
                                                         r * (1.0 / 3628800 +
                                                              r * (1.0 / 39916800 +
                                                                   r * (1.0 / 479001600 +
                                                                        r * (1.0 / 6227020800.0)))))))))))));
  const Mask scale_bits = (__builtin_convertvector(kd, Mask) + 1023) << 52;
  Pack out = er * (Pack)scale_bits;
  for (int i = 0; i < kW; ++i)
    if (!ordinary[i]) out[i] = std::pow(y[i], p[i]);
  return out;
}
#endif

// One NCT gain (Eqs. 30-31): k |x|^(alpha - 1) above the threshold, k delta^(alpha - 1) below,
// k itself where alpha = 1 (CTC).
template <class T>
inline T nonlinear_gain(const T& k, const T& x, const T& alpha, const T& delta) {
  const MaskOf<T> one = alpha == 1.0;
  if (all(one)) return k;
  const T ax = fabs_(x);
  return select(one, k, k * power(select(ax > delta, ax, delta), alpha - 1.0));
}

// The gains one T carries: detail::GainsData on double, one run's per lane on packs.
template <class T>
struct GainsT {
  T kv[6], kp[6], alpha1, alpha2, delta1, delta2;
};

// The PD part of the law, a = u_ddot_d + Kv(e_dot) e_dot + Kp(e) e (Eqs. 27, 32); G is
// GainsT<T> or (on double) detail::GainsData.
template <class T, class G>
inline void outer_loop(const G& g, const T (&e)[6], const T (&ed)[6], const T (&udd)[6], T (&a)[6]) {
  const T alpha1 = g.alpha1, alpha2 = g.alpha2, delta1 = g.delta1, delta2 = g.delta2;
  for (int i = 0; i < 6; ++i)
    a[i] = udd[i] + nonlinear_gain(T(g.kv[i]), ed[i], alpha2, delta2) * ed[i] +
           nonlinear_gain(T(g.kp[i]), e[i], alpha1, delta1) * e[i];
}

// The task force Mbar a + hbar that makes the model follow a (Eq. 24).
template <class T>
inline void model_force(const ModelT<T>& d, const T (&a)[6], T (&force)[6]) {
  for (int i = 0; i < 6; ++i) {
    T x = d.Mbar[i][0] * a[0];
    for (int j = 1; j < 6; ++j) x += d.Mbar[i][j] * a[j];
    force[i] = x + d.hbar[i];
  }
}

// --- The torque solve ------------------------------------------------------------------------

// Row k of P A = L U swapped with the pivot row p >= k, and the permutation with it.
inline void swap_rows(double (&lu)[6][6], double (&perm)[6], int k, double p) {
  const int i = static_cast<int>(p);
  std::swap(lu[k], lu[i]);
  std::swap(perm[k], perm[i]);
}
// Entry j of a row (j in 0..5, held as a double).
inline double entry(const double (&row)[6], double j) { return row[j > 0.0 ? static_cast<int>(j) : 0]; }
#ifdef HEXAPILOT_LANE_WIDTH
// On packs lane by lane, by selects (which row wins depends on the lane).
inline void swap_rows(Pack (&lu)[6][6], Pack (&perm)[6], int k, const Pack& p) {
  for (int i = k + 1; i < 6; ++i) {
    const Mask here = p == double(i);
    for (int j = 0; j < 6; ++j) {
      const Pack rk = lu[k][j];
      lu[k][j] = select(here, lu[i][j], rk);
      lu[i][j] = select(here, rk, lu[i][j]);
    }
    const Pack pk = perm[k];
    perm[k] = select(here, perm[i], pk);
    perm[i] = select(here, pk, perm[i]);
  }
}
inline Pack entry(const Pack (&row)[6], const Pack& j) {
  Pack x = row[0];
  for (int c = 1; c < 6; ++c) x = select(j == double(c), row[c], x);
  return x;
}
#endif

// The inverse of a 6x6 matrix from P A = L U with partial pivoting, as Eigen's PartialPivLU
// (same pivots, same order of eliminations), and Eigen's estimate of its reciprocal condition
// number in the 1-norm (Higham's Algorithms 4.1 and 5.1, the estimator of LAPACK and of Eigen's
// rcond()). The estimator's solves are products with the inverse: six independent triangular
// solves up front instead of up to ten dependent ones. Its early exits are per-lane masks.
template <class T>
struct Inverse6T {
  T inv[6][6], rcond;

  explicit Inverse6T(const T (&A)[6][6]) {
    const T zero = bcast<T>(0.0), one = bcast<T>(1.0);
    T l1 = zero;  // ||A||_1
    for (int j = 0; j < 6; ++j) {
      T c = fabs_(A[0][j]);
      for (int i = 1; i < 6; ++i) c += fabs_(A[i][j]);
      l1 = select(c > l1, c, l1);
    }
    T lu[6][6], inv_u[6], perm[6];  // row i of P A is row perm[i] of A
    for (int i = 0; i < 6; ++i) {
      perm[i] = bcast<T>(i);
      for (int j = 0; j < 6; ++j) lu[i][j] = A[i][j];
    }
#pragma GCC unroll 6
    for (int k = 0; k < 6; ++k) {
      // Pivot: the first entry of largest magnitude in column k, from row k down.
      T p = bcast<T>(k), biggest = fabs_(lu[k][k]);
      for (int i = k + 1; i < 6; ++i) {
        const T x = fabs_(lu[i][k]);
        const MaskOf<T> bigger = x > biggest;
        p = select(bigger, bcast<T>(i), p);
        biggest = select(bigger, x, biggest);
      }
      swap_rows(lu, perm, k, p);  // p = k if the column is zero
      inv_u[k] = 1.0 / lu[k][k];  // inf for an exactly singular matrix, as a division would give
      // The multipliers (a zero column is left as it is).
      const T scale = select(biggest != 0.0, inv_u[k], one);
      for (int i = k + 1; i < 6; ++i) lu[i][k] *= scale;
      for (int i = k + 1; i < 6; ++i)
        for (int j = k + 1; j < 6; ++j) lu[i][j] -= lu[i][k] * lu[k][j];
    }
    // A^-1 = U^-1 L^-1 P, all six columns at once: L Y = P (unit lower), then U X = Y in place.
    T Y[6][6];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) Y[i][j] = select(perm[i] == double(j), one, zero);
    for (int i = 1; i < 6; ++i)
      for (int k = 0; k < i; ++k)
        for (int j = 0; j < 6; ++j) Y[i][j] -= lu[i][k] * Y[k][j];
    for (int i = 5; i >= 0; --i) {
      for (int k = i + 1; k < 6; ++k)
        for (int j = 0; j < 6; ++j) Y[i][j] -= lu[i][k] * Y[k][j];
      for (int j = 0; j < 6; ++j) inv[i][j] = Y[i][j] *= inv_u[i];
    }
    rcond = estimate(l1);
  }

  void solve(const T (&b)[6], T (&x)[6]) const {  // A^-1 b
    for (int i = 0; i < 6; ++i) {
      T s = inv[i][0] * b[0];
      for (int j = 1; j < 6; ++j) s += inv[i][j] * b[j];
      x[i] = s;
    }
  }
  void solve_transposed(const T (&b)[6], T (&x)[6]) const {  // A^-T b
    for (int i = 0; i < 6; ++i) {
      T s = inv[0][i] * b[0];
      for (int j = 1; j < 6; ++j) s += inv[j][i] * b[j];
      x[i] = s;
    }
  }
  static T norm1(const T (&v)[6]) {
    T s = fabs_(v[0]);
    for (int i = 1; i < 6; ++i) s += fabs_(v[i]);
    return s;
  }

  // 1 / (||A||_1 ||A^-1||_1), ||A^-1||_1 estimated from below in at most 10 products (the steps
  // and stopping rules of Eigen's rcond_invmatrix_L1_norm_estimate).
  T estimate(const T& l1) const {
    const int n = 6;
    T v[6], w[6], sign[6], old_sign[6];
    for (int i = 0; i < 6; ++i) w[i] = bcast<T>(1.0 / double(n)), old_sign[i] = bcast<T>(0.0);
    solve(w, v);
    T lower = norm1(v), old_lower = lower;
    T idx = bcast<T>(-1.0), old_idx = bcast<T>(-1.0);
    MaskOf<T> live = lnot(MaskOf<T>{});
    for (int k = 0; k < 4; ++k) {
      MaskOf<T> same_sign = lnot(MaskOf<T>{});
      for (int i = 0; i < n; ++i) {
        sign[i] = select(v[i] < 0.0, bcast<T>(-1.0), bcast<T>(1.0));
        same_sign = same_sign & (sign[i] == old_sign[i]);
      }
      if (k > 0) live = live & lnot(same_sign);
      if (!any(live)) break;
      T vt[6];
      solve_transposed(sign, vt);
      T best = fabs_(vt[0]);
      idx = select(live, bcast<T>(0.0), idx);
      for (int i = 1; i < n; ++i) {
        const MaskOf<T> bigger = fabs_(vt[i]) > best;
        best = select(bigger, fabs_(vt[i]), best);
        idx = select(live & bigger, bcast<T>(i), idx);
      }
      live = live & lnot(idx == old_idx);
      if (!any(live)) break;
      for (int i = 0; i < n; ++i) v[i] = select(live, entry(inv[i], idx), v[i]);  // A^-1 e_idx
      lower = select(live, norm1(v), lower);
      live = live & lnot(lower <= old_lower);
      if (!any(live)) break;
      for (int i = 0; i < n; ++i) old_sign[i] = select(live, sign[i], old_sign[i]);
      old_idx = select(live, idx, old_idx);
      old_lower = select(live, lower, old_lower);
    }
    double alternating = 1.0;
    for (int i = 0; i < n; ++i) {
      w[i] = bcast<T>(alternating * (1.0 + double(i) / double(n - 1)));
      alternating = -alternating;
    }
    solve(w, v);
    const T alternate = (2.0 * norm1(v)) / (3.0 * double(n));
    const T inverse_norm = select(alternate > lower, alternate, lower);
    const T r = select(inverse_norm == 0.0, bcast<T>(0.0), (1.0 / inverse_norm) / l1);
    return select(l1 == 0.0, bcast<T>(0.0), r);
  }
};

// The crank torques with Bbar tau = force: (D Bbar) tau = D force, D = diag(1, 1, 1, 1/r, 1/r,
// 1/r) scaling the angle rows by the radius so that the conditioning estimate compares like with
// like. Returns where Bbar is too ill-conditioned (rcond * condition_limit < 1; tau is then
// computed all the same).
template <class T>
inline MaskOf<T> solve_torque(const Mechanism& model, const T (&Bbar)[6][6], const T (&force)[6], T (&tau)[6],
                              T* bbar_rcond = nullptr) {
  const double ir = 1.0 / model.radius;
  const double D[6] = {1.0, 1.0, 1.0, ir, ir, ir};
  T DB[6][6], rhs[6];
  for (int i = 0; i < 6; ++i) {
    rhs[i] = D[i] * force[i];
    for (int j = 0; j < 6; ++j) DB[i][j] = D[i] * Bbar[i][j];
  }
  const Inverse6T<T> lu(DB);
  if (bbar_rcond) *bbar_rcond = lu.rcond;
  lu.solve(rhs, tau);
  return lnot(lu.rcond * model.condition_limit >= 1.0);
}

// Each crank torque clipped to +-limit.
template <class T>
inline void saturate(const double (&limit)[6], T (&tau)[6]) {
  for (int i = 0; i < 6; ++i) {
    tau[i] = select(tau[i] < -limit[i], bcast<T>(-limit[i]), tau[i]);
    tau[i] = select(tau[i] > limit[i], bcast<T>(limit[i]), tau[i]);
  }
}

// --- One step of the closed loop (loop.hpp) --------------------------------------------------

// Why each run on T ended in this step, and where: stage 0 at t_k, 1 and 2 at t_k + h/2, 3 at
// t_k + h. `sampled`: the sample at t_k was taken (the metrics include it).
template <class T>
struct StatusT {
  int code[lanes_of<T>];
  int stage[lanes_of<T>];
  bool sampled[lanes_of<T>];
};
template <class T>
inline MaskOf<T> running(const StatusT<T>& s) {
  MaskOf<T> m{};
  for (int i = 0; i < lanes_of<T>; ++i) set_lane(m, i, s.code[i] == kOk);
  return m;
}
// A failure where a run is still going and `bad` holds (the first failure of a run wins).
template <class T>
inline void fail(StatusT<T>& s, const MaskOf<T>& bad, int code, int stage) {
  for (int i = 0; i < lanes_of<T>; ++i)
    if (s.code[i] == kOk && lane(bad, i)) s.code[i] = code, s.stage[i] = stage;
}

// A run's state at its sample t_k and its metrics so far.
template <class T>
struct LoopStateT {
  T u[6], v[6];  // u, u_dot
  T cost, torque_squared[6], max_error[6], e2_sum[6];
};

// The desired motion at t_k (at[0]), t_k + h/2 (at[1]) and t_k + h (at[2]).
template <class T>
struct DesiredT {
  T u[6], u_dot[6], u_ddot[6];
};
template <class T>
struct ReferenceT {
  DesiredT<T> at[3];
};

// What the step saw and applied at its sample: the plant's acceleration under tau (RK4's first
// stage), tau, the errors the controller saw, cos/sin of the crank angles, and the platform's
// rotation R_p and angular-velocity map E at the sample (the cueing batch's head motion reads them).
template <class T>
struct SampleT {
  T u_ddot[6], tau[6], e_seen[6], e_dot_seen[6], cb[6], sb[6];
  T R[3][3], E[3][3];
};

// The controller at one stage (0: the sample): its model (the plant's evaluation when they are
// the same), the law on what it sees (y, yd), the host's force (Mbar a + hbar, or an
// augmentation's), the torque solve with its conditioning check, finiteness and saturation.
template <class T, class G, class Host>
void control(const Mechanism& model, const StepSettings& s, const G& g, Host& host, int stage,
             const T (&u)[6], const T (&ud)[6], const ModelT<T>& plant_model, const T (&y)[6],
             const T (&yd)[6], const T (&udd_d)[6], StatusT<T>& st, T (&tau)[6]) {
  const ModelT<T>* d = &plant_model;
  ModelT<T> own;
  if (!s.same) {
    const Regularity<T> reg = evaluate(model, u, ud, own);
    fail(st, reg.workspace, kWorkspace, stage);
    fail(st, reg.singular, kSingular, stage);
    if (!any(running(st))) return;
    d = &own;
  }
  T a[6], force[6];
  outer_loop(g, y, yd, udd_d, a);
  host.force(*d, ud, y, yd, a, stage == 0, force);
  fail(st, solve_torque(model, d->Bbar, force, tau), kSingular, stage);
  MaskOf<T> bad{};
  for (int i = 0; i < 6; ++i) bad = bad | lnot(finite(tau[i]));
  fail(st, bad, kDiverged, stage);
  if (s.saturate) saturate(s.torque_limit, tau);
}

// One step of the runs on T from t_k: the sample (the real error, what the controller sees of
// it, the error bound, the plant's and the controller's models, the torque, the plant's
// acceleration, the metrics by the left rectangle rule), then, where the run goes on (`last`
// false), RK4's stages 2-4 (with hold = false the controller at each of them) and the state at
// t_k + h. The host provides the pilot and the force (see loop.cpp and lanes_impl.cpp).
template <class T, class G, class Host>
void closed_loop_step(const Mechanism& plant, const Mechanism& model, const StepSettings& s, const G& g,
                      const ReferenceT<T>& ref, const MaskOf<T>& last, Host& host, LoopStateT<T>& x,
                      StatusT<T>& st, SampleT<T>& out) {
  const double h = s.h;
  for (int i = 0; i < lanes_of<T>; ++i) st.sampled[i] = false;
  // Sample k: the real error, and what the controller sees of it.
  T e[6], ed[6];
  MaskOf<T> bad{};
  for (int i = 0; i < 6; ++i) {
    e[i] = ref.at[0].u[i] - x.u[i], ed[i] = ref.at[0].u_dot[i] - x.v[i];
    bad = bad | lnot(finite(x.u[i])) | lnot(finite(x.v[i]));
  }
  fail(st, bad, kDiverged, 0);
  if (!any(running(st))) return;
  T y[6], yd[6];
  if (s.use_pilot) {
    host.pilot_at_sample(e, ed, running(st), y, yd);
  } else {
    for (int i = 0; i < 6; ++i) y[i] = e[i], yd[i] = ed[i];
  }
  MaskOf<T> over{};  // divergence: max_n w_n |e_n| above the bound
  for (int i = 0; i < 6; ++i) over = over | lnot(fabs_(s.w[i] * e[i]) <= s.error_bound);
  fail(st, over, kErrorBound, 0);
  if (!any(running(st))) return;

  // RK4 stage 1 and the controller's sample.
  ModelT<T> d;
  {
    const Regularity<T> reg = evaluate(plant, x.u, x.v, d);
    fail(st, reg.workspace, kWorkspace, 0);
    fail(st, reg.singular, kSingular, 0);
    if (!any(running(st))) return;
  }
  T tau[6], a1[6];
  control(model, s, g, host, 0, x.u, x.v, d, y, yd, ref.at[0].u_ddot, st, tau);
  if (!any(running(st))) return;
  acceleration(d, tau, a1);
  bad = MaskOf<T>{};
  for (int i = 0; i < 6; ++i) bad = bad | lnot(finite(a1[i]));
  fail(st, bad, kDiverged, 0);
  const MaskOf<T> ok = running(st);
  if (!any(ok)) return;

  // The sample's metrics: the torque is applied from t_k, and the sampled acceleration is its
  // right limit there (left rectangle rule over the step; a trapezoid would under-count fast
  // transients). The last sample has no step after it: only its errors count.
  const MaskOf<T> more = ok & lnot(last);
  for (int i = 0; i < lanes_of<T>; ++i) st.sampled[i] = lane(ok, i);
  {
    T c = bcast<T>(0.0);
    for (int i = 0; i < 6; ++i) c += s.w[i] * fabs_(ref.at[0].u_ddot[i] - a1[i]);
    x.cost = select(more, x.cost + h * c, x.cost);
    for (int i = 0; i < 6; ++i) {
      x.torque_squared[i] = select(more, x.torque_squared[i] + h * (tau[i] * tau[i]), x.torque_squared[i]);
      const T ae = fabs_(e[i]);
      x.max_error[i] = select(ok, select(ae > x.max_error[i], ae, x.max_error[i]), x.max_error[i]);
      x.e2_sum[i] = select(ok, x.e2_sum[i] + e[i] * e[i], x.e2_sum[i]);
    }
  }
  for (int i = 0; i < 6; ++i) {
    out.u_ddot[i] = a1[i], out.tau[i] = tau[i], out.e_seen[i] = y[i], out.e_dot_seen[i] = yd[i];
    out.cb[i] = d.cb[i], out.sb[i] = d.sb[i];
  }
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.R[i][j] = d.R[i][j], out.E[i][j] = d.E[i][j];
  if (!any(more)) return;

  // RK4 stages 2-4; with hold = false the controller is evaluated at each of them.
  const double c[3] = {0.5, 0.5, 1.0};
  T us[3][6], vs[3][6], as[3][6];
  const T* prev_v = x.v;
  const T* prev_a = a1;
  for (int k = 0; k < 3; ++k) {
    bad = MaskOf<T>{};
    for (int i = 0; i < 6; ++i) {
      us[k][i] = x.u[i] + c[k] * h * prev_v[i];
      vs[k][i] = x.v[i] + c[k] * h * prev_a[i];
      bad = bad | lnot(finite(us[k][i])) | lnot(finite(vs[k][i]));
    }
    fail(st, bad, kDiverged, k + 1);
    if (!any(running(st))) return;
    {
      const Regularity<T> reg = evaluate(plant, us[k], vs[k], d);
      fail(st, reg.workspace, kWorkspace, k + 1);
      fail(st, reg.singular, kSingular, k + 1);
      if (!any(running(st))) return;
    }
    T tau_s[6];
    for (int i = 0; i < 6; ++i) tau_s[i] = tau[i];
    if (!s.hold) {
      const DesiredT<T>& ds = ref.at[k < 2 ? 1 : 2];
      T es[6], eds[6], ys[6], yds[6];
      for (int i = 0; i < 6; ++i) es[i] = ds.u[i] - us[k][i], eds[i] = ds.u_dot[i] - vs[k][i];
      if (s.use_pilot) {
        host.pilot_at_stage(c[k], es, eds, running(st), ys, yds);
      } else {
        for (int i = 0; i < 6; ++i) ys[i] = es[i], yds[i] = eds[i];
      }
      control(model, s, g, host, k + 1, us[k], vs[k], d, ys, yds, ds.u_ddot, st, tau_s);
      if (!any(running(st))) return;
    }
    acceleration(d, tau_s, as[k]);
    prev_v = vs[k];
    prev_a = as[k];
  }
  const MaskOf<T> go = running(st) & lnot(last);
  for (int i = 0; i < 6; ++i) {
    const T un = x.u[i] + (h / 6.0) * (x.v[i] + 2.0 * vs[0][i] + 2.0 * vs[1][i] + vs[2][i]);
    const T vn = x.v[i] + (h / 6.0) * (a1[i] + 2.0 * as[0][i] + 2.0 * as[1][i] + as[2][i]);
    x.u[i] = select(go, un, x.u[i]);
    x.v[i] = select(go, vn, x.v[i]);
  }
}

}  // namespace
}  // namespace hexapilot
