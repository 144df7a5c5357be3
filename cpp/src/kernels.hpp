// The formulas of the hot path written once, on a scalar type T: `double` for the scalar loop
// (dynamics.cpp, kinematics.cpp, loop.cpp) and a SIMD pack of W doubles, one closed loop per
// lane, for the batch lanes (lanes_impl.cpp, compiled once per instruction set). Branches are
// selects, so the same text runs on both. This header holds the per-leg physics; the closed
// loop built on it (platform block, assembly, laws, solves, RK4) is loop_kernel.hpp.
//
// Internal header (not installed). Everything is in an unnamed namespace: each translation unit
// gets its own copy, compiled for its own instruction set, so that no out-of-line copy of an
// AVX-512 build can be picked by the linker for a scalar caller. No Eigen here for the same reason.
#pragma once

#include <cmath>

namespace hexapilot {
namespace {

// --- Scalar-type helpers ---------------------------------------------------------------------
// A mask is what a comparison of two T gives: bool for double, a vector of longs (-1 true, 0
// false) for a pack. `lanes_of<T>` runs share one T: 1 for double, W for a pack.

// x broadcast to T (T{} is 0 or the zero pack).
template <class T>
inline T bcast(double x) {
  return T{} + x;
}
// m ? a : b, lane by lane for packs (GCC's vector conditional).
template <class M, class T>
inline T select(const M& m, const T& a, const T& b) {
  return m ? a : b;
}
inline double root(double x) { return std::sqrt(x); }
inline double fabs_(double x) { return std::fabs(x); }

template <class T>
constexpr int lanes_of = 1;
template <class T>
using MaskOf = decltype(T{} < T{});

// The masks' logic (`~` would be wrong on bool) and one lane of a value or a mask.
inline bool lnot(bool m) { return !m; }
inline bool any(bool m) { return m; }
inline bool all(bool m) { return m; }
inline double lane(double x, int) { return x; }
inline bool lane(bool m, int) { return m; }
inline void set_lane(double& x, int, double v) { x = v; }
inline void set_lane(bool& m, int, bool v) { m = v; }

#ifdef HEXAPILOT_LANE_WIDTH
// The lane pack: W doubles in one vector register (GCC/Clang vector extension).
constexpr int kW = HEXAPILOT_LANE_WIDTH;
typedef double Pack __attribute__((vector_size(8 * HEXAPILOT_LANE_WIDTH)));
typedef long Mask __attribute__((vector_size(8 * HEXAPILOT_LANE_WIDTH)));  // -1 true, 0 false
template <>
constexpr int lanes_of<Pack> = kW;
// Square root lane by lane (vectorised; the TU is built with -fno-math-errno).
inline Pack root(Pack x) {
  Pack r;
#pragma GCC unroll 8
  for (int i = 0; i < kW; ++i) r[i] = __builtin_sqrt(x[i]);
  return r;
}
inline Pack fabs_(const Pack& x) { return select(x < 0.0, -x, x); }
inline Mask lnot(const Mask& m) { return ~m; }
inline bool any(const Mask& m) {
  bool r = false;
  for (int i = 0; i < kW; ++i) r |= m[i] != 0;
  return r;
}
inline bool all(const Mask& m) {
  bool r = true;
  for (int i = 0; i < kW; ++i) r &= m[i] != 0;
  return r;
}
inline double lane(const Pack& x, int i) { return x[i]; }
inline bool lane(const Mask& m, int i) { return m[i] != 0; }
inline void set_lane(Pack& x, int i, double v) { x[i] = v; }
inline void set_lane(Mask& m, int i, bool v) { m[i] = v ? -1 : 0; }
#endif

// False for inf and NaN, lane by lane.
template <class T>
inline MaskOf<T> finite(const T& x) {
  return fabs_(x) <= 1.79769313486231570815e308;
}

// --- 3-vectors -------------------------------------------------------------------------------

template <class T>
struct V3T {
  T x, y, z;
};
template <class T>
inline V3T<T> operator+(const V3T<T>& a, const V3T<T>& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
inline V3T<T> operator-(const V3T<T>& a, const V3T<T>& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class S, class T>
inline V3T<T> operator*(const S& s, const V3T<T>& a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
inline T dot(const V3T<T>& a, const V3T<T>& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
inline V3T<T> cross(const V3T<T>& a, const V3T<T>& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

// R_n v = Rz(alpha_n) Ry(beta_n) v: from the leg frame F_n to the inertial frame.
template <class A, class T>
inline V3T<T> to_inertial(const A& ca, const A& sa, const T& cb, const T& sb, const V3T<T>& v) {
  const T w = cb * v.x + sb * v.z;
  return {ca * w - sa * v.y, sa * w + ca * v.y, cb * v.z - sb * v.x};
}

// --- Platform rotation -----------------------------------------------------------------------

// sin(x), cos(x) for |x| <= pi/4 by their Taylor series, truncated where the next term is below
// 1e-19 relative (within an ulp or so of libm's). Callers use libm outside that range.
constexpr double kSeriesRange = 0.78539816339744831;
template <class T>
inline void sin_cos_series(const T& x, T& s, T& c) {
  const T x2 = x * x;
  s = x + x * x2 *
              (-1.0 / 6 +
               x2 * (1.0 / 120 +
                     x2 * (-1.0 / 5040 +
                           x2 * (1.0 / 362880 +
                                 x2 * (-1.0 / 39916800 +
                                       x2 * (1.0 / 6227020800 +
                                             x2 * (-1.0 / 1307674368000 + x2 * (1.0 / 355687428096000))))))));
  c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24 +
                               x2 * (-1.0 / 720 +
                                     x2 * (1.0 / 40320 + x2 * (-1.0 / 3628800 +
                                                               x2 * (1.0 / 479001600 +
                                                                     x2 * (-1.0 / 87178291200 +
                                                                           x2 * (1.0 / 20922789888000))))))));
}

// sin(x), cos(x): the series where |x| <= pi/4 (platform angles in practice), libm elsewhere.
template <class T>
inline void sin_cos(const T& x, T& s, T& c) {
  sin_cos_series(x, s, c);
  const MaskOf<T> far = fabs_(x) > kSeriesRange;
  if (!any(far)) return;
  for (int i = 0; i < lanes_of<T>; ++i)
    if (lane(far, i)) set_lane(s, i, std::sin(lane(x, i))), set_lane(c, i, std::cos(lane(x, i)));
}

// R_p = Ry(theta) Rx(phi) Rz(psi) (Eq. 1), row-major, and the columns of E (omega = E angle rates)
// from the angles' sines and cosines.
template <class T>
inline void rotation_from_sin_cos(const T& st, const T& ct, const T& sf, const T& cf, const T& sp,
                                  const T& cp, T (&R)[3][3], T (&E)[3][3]) {
  // Ry(theta) Rx(phi) = [a0 a1 a2] by columns, then times Rz(psi).
  const T a0x = ct, a0z = -st;  // a0y = 0
  const T a1x = st * sf, a1y = cf, a1z = ct * sf;
  const T a2x = st * cf, a2y = -sf, a2z = ct * cf;
  R[0][0] = cp * a0x + sp * a1x, R[0][1] = cp * a1x - sp * a0x, R[0][2] = a2x;
  R[1][0] = sp * a1y, R[1][1] = cp * a1y, R[1][2] = a2y;
  R[2][0] = cp * a0z + sp * a1z, R[2][1] = cp * a1z - sp * a0z, R[2][2] = a2z;
  // omega = theta_dot e_y + phi_dot Ry e_x + psi_dot Ry Rx e_z.
  E[0][0] = bcast<T>(0.0), E[0][1] = ct, E[0][2] = a2x;
  E[1][0] = bcast<T>(1.0), E[1][1] = bcast<T>(0.0), E[1][2] = a2y;
  E[2][0] = bcast<T>(0.0), E[2][1] = -st, E[2][2] = a2z;
}

// --- Inverse kinematics of one leg (Eqs. 10-17) ----------------------------------------------

// What the closed form needs of the mechanism.
struct IkConstants {
  double l, lr, inv_2l, inv_lr, l2_minus_lr2;  // crank l, rod l'
};

// One leg's solution: cos/sin of beta_n, gamma_n, lambda_n, R_p p_n and d = b_n -> P_n.
template <class T>
struct IkLeg {
  T cb, sb, cg, sg, cl, sl;
  V3T<T> P, d;
};

// Leg n at the pose with position r and rotation R (row-major): ca, sa = cos/sin alpha_n,
// p = p_n (body frame), b = b_n. Returns reach, true where the leg closes: the discriminant
// disc = rho^2 - K^2 >= 0 and rho^2 > 0 (elsewhere the outputs are meaningless); rho2 and d2
// are kept for the scalar path's failure report.
template <class T>
inline auto ik_leg(const IkConstants& k, double ca, double sa, const double (&p)[3], const double (&b)[3],
                   const T (&r)[3], const T (&R)[3][3], IkLeg<T>& o, T& rho2, T& d2) {
  // d = r_p + R_p p_n - b_n: base joint to platform joint (Eq. 10).
  o.P.x = R[0][0] * p[0] + R[0][1] * p[1] + R[0][2] * p[2];
  o.P.y = R[1][0] * p[0] + R[1][1] * p[1] + R[1][2] * p[2];
  o.P.z = R[2][0] * p[0] + R[2][1] * p[1] + R[2][2] * p[2];
  o.d = {r[0] + o.P.x - b[0], r[1] + o.P.y - b[1], r[2] + o.P.z - b[2]};
  // a cos(beta) + b sin(beta) = K: the rod's length condition |d - l x_n| = l', with
  // a = d.e_r, b = -d_z; e = d.y_n is the component out of the crank's plane.
  const T a = ca * o.d.x + sa * o.d.y, bb = -o.d.z, e = ca * o.d.y - sa * o.d.x;
  rho2 = a * a + bb * bb;
  d2 = rho2 + e * e;
  const T K = (d2 + k.l2_minus_lr2) * k.inv_2l;
  const T disc = rho2 - K * K;
  const auto reach = (disc >= 0.0) & (rho2 > 0.0);
  // beta = atan2(b, a) + acos(K / rho), its cos and sin without trig calls.
  const T s = root(select(reach, disc, bcast<T>(0.0)));
  const T inv_rho2 = 1.0 / rho2;
  o.cb = (a * K - bb * s) * inv_rho2;
  o.sb = (bb * K + a * s) * inv_rho2;
  // w = R_n^T rod / l' = [cg cl, sg cl, -sl] (Eqs. 13-14). With x_n = R_n e_x, z_n = R_n e_z:
  // x_n.d = a cb + b sb = K and z_n.d = a sb - b cb = s, so l' w = [K - l, e, s].
  const T wx = K - k.l, wy = e;
  const T q = root(wx * wx + wy * wy);  // l' cos(lambda)
  o.cl = q * k.inv_lr;
  o.sl = -s * k.inv_lr;
  const auto turned = q > 0.0;
  const T inv_q = 1.0 / select(turned, q, bcast<T>(1.0));
  o.cg = select(turned, wx * inv_q, bcast<T>(1.0));
  o.sg = select(turned, wy * inv_q, bcast<T>(0.0));
  return reach;
}

// --- The per-leg kernel of the reduction (Eqs. 18-24) ----------------------------------------

// What the kernel needs of the mechanism.
struct LegConstants {
  double l, lr, rc;   // crank length l, rod length l', rod COM from the crank tip
  double m_r, g;      // rod mass, gravity
  double I0, I1, I2;  // rod principal inertia about its COM (rod frame)
  double Mc, hc;      // crank inertia about its axis, crank_mass * g * crank_com
};

// The legs' configuration (from inverse kinematics) and results, one array entry per leg
// (structure of arrays; N >= 6 entries, the scalar path pads to its SIMD width).
template <class T, int N>
struct LegArraysT {
  // In: cos/sin of alpha_n, beta_n, gamma_n, lambda_n; R_p p_n (inertial).
  T ca[N], sa[N], cb[N], sb[N], cg[N], sg[N], cl[N], sl[N];
  T Px[N], Py[N], Pz[N];
  // Out, in V_n: rates V_n_dot, bias c_n, M_n (upper triangle xx xy xz yy yz zz), h_n, cond(A_vn)^2.
  T rates[3][N], bias[3][N], M[6][N], h[3][N], cond2[N];
  // Out, inertial: the leg at its platform joint P (see reduced_dynamics): G (upper triangle),
  // G [P]x (by rows), [P]x G [P]x (upper triangle), f, P x f, R's beta row g0, P x g0.
  T G[6][N], GZ[9][N], ZGZ[6][N], f[3][N], Pf[3][N], g0[3][N], Pg0[3][N];
};

// One leg n of the reduction given the platform's joint-point motion: r_dot, the angular velocity
// omega and its velocity-product acceleration alpha0 (inertial). Vectors are in the leg's frame
// F_n = R_n = [x_n y_n z_n] (Eq. 2), where y_n = e_y, z_n = e_z and the crank is l e_x, unless
// they are marked inertial.
template <class T, int N>
inline void leg_kernel(const LegConstants& k, const V3T<T>& r_dot, const V3T<T>& omega, const V3T<T>& alpha0,
                       LegArraysT<T, N>& a, int n) {
  const T ca = a.ca[n], sa = a.sa[n], cb = a.cb[n], sb = a.sb[n];
  const T cg = a.cg[n], sg = a.sg[n], cl = a.cl[n], sl = a.sl[n];
  const V3T<T> P{a.Px[n], a.Py[n], a.Pz[n]};  // inertial
  const T zero = bcast<T>(0.0);
  // Rod axes, R_n' = R_n Rz(gamma) Ry(lambda) (Eqs. 3-4).
  const V3T<T> x_r{cg * cl, sg * cl, -sl}, y_r{-sg, cg, zero}, z_r{cg * sl, sg * sl, cl};

  // C = -A_vn = [y_n x chain, z_n x rod, y_r x rod] (Eq. 18), chain = l e_x + l' x_r:
  // k0 = [k0x, 0, k0z], k1 = [k1x, k1y, 0], k2 = -l' z_r (y_r x x_r = -z_r).
  const T k0x = k.lr * x_r.z, k0z = -(k.l + k.lr * x_r.x);
  const T k1x = -k.lr * x_r.y, k1y = k.lr * x_r.x;
  const V3T<T> k2 = -k.lr * z_r;
  // R = C^-1, so that J_n = -A_vn^-1 A_un = R A_un (Eq. 20): rows r_i / det with
  // r0 = k1 x k2, r1 = k2 x k0, r2 = k0 x k1.
  const V3T<T> r0{k1y * k2.z, -k1x * k2.z, k1x * k2.y - k1y * k2.x};
  const V3T<T> r1{k2.y * k0z, k2.z * k0x - k2.x * k0z, -k2.y * k0x};
  const V3T<T> r2{-k0z * k1y, k0z * k1x, k0x * k1y};
  const T inv_det = 1.0 / (k0x * r0.x + k0z * r0.z);
  // Squared Frobenius condition number of A_vn (its root is taken by the caller).
  const T C2 = k0x * k0x + k0z * k0z + k1x * k1x + k1y * k1y + dot(k2, k2);
  const T R2 = (dot(r0, r0) + dot(r1, r1) + dot(r2, r2)) * (inv_det * inv_det);
  a.cond2[n] = C2 * R2;
  // R's rows in the inertial frame (C is R_n times its F_n components, so R = R_F R_n^T).
  const V3T<T> R0 = to_inertial(ca, sa, cb, sb, inv_det * r0);
  const V3T<T> R1 = to_inertial(ca, sa, cb, sb, inv_det * r1);
  const V3T<T> R2_ = to_inertial(ca, sa, cb, sb, inv_det * r2);

  // Eq. 20: V_n_dot = R P_dot with P_dot = r_dot + omega x P.
  const V3T<T> P_dot = r_dot + cross(omega, P);
  const T bd = dot(R0, P_dot), gd = dot(R1, P_dot), ld = dot(R2_, P_dot);
  // The rod's angular velocity beta_dot y_n + gamma_dot z_n + lambda_dot y_r, and its
  // velocity-product angular acceleration gamma_dot (w_c x z_n) + lambda_dot (w_c + gamma_dot z_n) x y_r.
  const V3T<T> w_r{-ld * sg, bd + ld * cg, gd};
  const V3T<T> alpha_r{bd * gd - ld * gd * cg, -ld * gd * sg, ld * bd * sg};
  // Velocity-product acceleration of the rod's points per unit length along it:
  // alpha_r x x_r + w_r x (w_r x x_r); the crank tip's is w_c x (w_c x l e_x) = -l beta_dot^2 e_x.
  const V3T<T> A = cross(alpha_r, x_r) + dot(w_r, x_r) * w_r - dot(w_r, w_r) * x_r;
  const T tip = -k.l * bd * bd;
  // c_n = R (A_dot q_dot)_n = R (P_0 - S_0): P_0 the platform joint's velocity-product
  // acceleration alpha0 x P + omega x (omega x P), S_0 = tip e_x + l' A the chain's.
  const V3T<T> P0 = cross(alpha0, P) + cross(omega, cross(omega, P));
  const V3T<T> S0{tip + k.lr * A.x, k.lr * A.y, k.lr * A.z};
  const T c0 = dot(R0, P0) - inv_det * dot(r0, S0);
  const T c1 = dot(R1, P0) - inv_det * dot(r1, S0);
  const T c2 = dot(R2_, P0) - inv_det * dot(r2, S0);

  // M_n = (crank) Mc e0 e0^T + m' J_v^T J_v + J_w^T I J_w (from Eq. A3), J_v the rod COM's velocity
  // per joint rate, lever = rc x_r: [e_y x (l e_x + lever), e_z x lever, y_r x lever], i.e.
  // j0 = [j0x, 0, j0z], j1 = [j1x, j1y, 0], j2 = -rc z_r.
  const T j0x = k.rc * x_r.z, j0z = -(k.l + k.rc * x_r.x);
  const T j1x = -k.rc * x_r.y, j1y = k.rc * x_r.x;
  const V3T<T> j2 = -k.rc * z_r;
  // J_w in the rod's principal axes a = x_r, y_r, z_r: rows s_a = (a.y_n, a.z_n, a.y_r) =
  // (x_r.y, x_r.z, 0), (cg, 0, 1), (z_r.y, z_r.z, 0).
  const T s0x = x_r.y, s0y = x_r.z, s2x = z_r.y, s2y = z_r.z;
  const T M00 = k.Mc + k.m_r * (j0x * j0x + j0z * j0z) + k.I0 * s0x * s0x + k.I1 * cg * cg + k.I2 * s2x * s2x;
  const T M01 = k.m_r * (j0x * j1x) + k.I0 * s0x * s0y + k.I2 * s2x * s2y;
  const T M02 = k.m_r * (j0x * j2.x + j0z * j2.z) + k.I1 * cg;
  const T M11 = k.m_r * (j1x * j1x + j1y * j1y) + k.I0 * s0y * s0y + k.I2 * s2y * s2y;
  const T M12 = k.m_r * (j1x * j2.x + j1y * j2.y);
  const T M22 = k.m_r * dot(j2, j2) + k.I1;
  // h_n = (crank gravity) + J_v^T m' (a_0 + g e_z) + J_w^T (I alpha_0 + w x I w), with the rod
  // COM's a_0 = tip e_x + rc A and e_z = [-sb, 0, cb] in F_n; the rod's rotational terms by
  // Euler's equations in its principal axes.
  const V3T<T> acc{tip + k.rc * A.x - k.g * sb, k.rc * A.y, k.rc * A.z + k.g * cb};
  const T w0 = s0x * bd + s0y * gd, w1 = cg * bd + ld, w2 = s2x * bd + s2y * gd;
  const T al0 = dot(x_r, alpha_r), al1 = y_r.x * alpha_r.x + y_r.y * alpha_r.y, al2 = dot(z_r, alpha_r);
  const T t0 = k.I0 * al0 + (k.I2 - k.I1) * w1 * w2;
  const T t1 = k.I1 * al1 + (k.I0 - k.I2) * w2 * w0;
  const T t2 = k.I2 * al2 + (k.I1 - k.I0) * w0 * w1;
  const T h0 = -k.hc * cb + k.m_r * (j0x * acc.x + j0z * acc.z) + s0x * t0 + cg * t1 + s2x * t2;
  const T h1 = k.m_r * (j1x * acc.x + j1y * acc.y) + s0y * t0 + s2y * t2;
  const T h2 = k.m_r * dot(j2, acc) + t1;

  // The leg seen at its platform joint: G = R^T M_n R and f = R^T (h_n + M_n c_n) (inertial).
  const V3T<T> T0 = M00 * R0 + M01 * R1 + M02 * R2_;  // rows of M_n R
  const V3T<T> T1 = M01 * R0 + M11 * R1 + M12 * R2_;
  const V3T<T> T2 = M02 * R0 + M12 * R1 + M22 * R2_;
  const T q0 = h0 + M00 * c0 + M01 * c1 + M02 * c2;
  const T q1 = h1 + M01 * c0 + M11 * c1 + M12 * c2;
  const T q2 = h2 + M02 * c0 + M12 * c1 + M22 * c2;
  const V3T<T> f = q0 * R0 + q1 * R1 + q2 * R2_;
  const V3T<T> Gx{R0.x * T0.x + R1.x * T1.x + R2_.x * T2.x, R0.x * T0.y + R1.x * T1.y + R2_.x * T2.y,
                  R0.x * T0.z + R1.x * T1.z + R2_.x * T2.z};
  const T Gyy = R0.y * T0.y + R1.y * T1.y + R2_.y * T2.y;
  const T Gyz = R0.y * T0.z + R1.y * T1.z + R2_.y * T2.z;
  const T Gzz = R0.z * T0.z + R1.z * T1.z + R2_.z * T2.z;
  const V3T<T> Gy{Gx.y, Gyy, Gyz}, Gz{Gx.z, Gyz, Gzz};
  // G [P]x by rows (row_i(G) x P), and [P]x G [P]x = P x (columns of G [P]x), upper triangle.
  const V3T<T> Z0 = cross(Gx, P), Z1 = cross(Gy, P), Z2 = cross(Gz, P);
  const V3T<T> Pf = cross(P, f), Pg0 = cross(P, R0);

  a.rates[0][n] = bd, a.rates[1][n] = gd, a.rates[2][n] = ld;
  a.bias[0][n] = c0, a.bias[1][n] = c1, a.bias[2][n] = c2;
  a.M[0][n] = M00, a.M[1][n] = M01, a.M[2][n] = M02, a.M[3][n] = M11, a.M[4][n] = M12, a.M[5][n] = M22;
  a.h[0][n] = h0, a.h[1][n] = h1, a.h[2][n] = h2;
  a.G[0][n] = Gx.x, a.G[1][n] = Gx.y, a.G[2][n] = Gx.z, a.G[3][n] = Gyy, a.G[4][n] = Gyz, a.G[5][n] = Gzz;
  a.GZ[0][n] = Z0.x, a.GZ[1][n] = Z0.y, a.GZ[2][n] = Z0.z, a.GZ[3][n] = Z1.x, a.GZ[4][n] = Z1.y;
  a.GZ[5][n] = Z1.z, a.GZ[6][n] = Z2.x, a.GZ[7][n] = Z2.y, a.GZ[8][n] = Z2.z;
  a.ZGZ[0][n] = P.y * Z2.x - P.z * Z1.x, a.ZGZ[1][n] = P.y * Z2.y - P.z * Z1.y,
  a.ZGZ[2][n] = P.y * Z2.z - P.z * Z1.z;
  a.ZGZ[3][n] = P.z * Z0.y - P.x * Z2.y, a.ZGZ[4][n] = P.z * Z0.z - P.x * Z2.z,
  a.ZGZ[5][n] = P.x * Z1.z - P.y * Z0.z;
  a.f[0][n] = f.x, a.f[1][n] = f.y, a.f[2][n] = f.z;
  a.Pf[0][n] = Pf.x, a.Pf[1][n] = Pf.y, a.Pf[2][n] = Pf.z;
  a.g0[0][n] = R0.x, a.g0[1][n] = R0.y, a.g0[2][n] = R0.z;
  a.Pg0[0][n] = Pg0.x, a.Pg0[1][n] = Pg0.y, a.Pg0[2][n] = Pg0.z;
}

// --- Solve with the task-space inertia -------------------------------------------------------

// x = M^-1 b for the symmetric positive definite 6x6 Mbar (Eq. 24 solved for u_ddot), by
// M = L D L^T from M's lower triangle (M row-major), unrolled for the fixed size. No square roots.
template <class T>
inline void ldlt_solve6(const T (&M)[6][6], const T (&b)[6], T (&out)[6]) {
  T L[6][6], W[6][6], inv_d[6];  // L unit lower triangular, W = L D
#pragma GCC unroll 6
  for (int j = 0; j < 6; ++j) {
    T d = M[j][j];
#pragma GCC unroll 6
    for (int k = 0; k < j; ++k) d -= W[j][k] * L[j][k];
    inv_d[j] = 1.0 / d;  // not positive definite: inf or negative, and the run diverges
#pragma GCC unroll 6
    for (int i = j + 1; i < 6; ++i) {
      T x = M[i][j];
#pragma GCC unroll 6
      for (int k = 0; k < j; ++k) x -= W[i][k] * L[j][k];
      W[i][j] = x;
      L[i][j] = x * inv_d[j];
    }
  }
  // L y = b, then L^T x = D^-1 y.
  T y[6];
#pragma GCC unroll 6
  for (int i = 0; i < 6; ++i) {
    T x = b[i];
#pragma GCC unroll 6
    for (int k = 0; k < i; ++k) x -= L[i][k] * y[k];
    y[i] = x;
  }
#pragma GCC unroll 6
  for (int i = 5; i >= 0; --i) {
    T x = y[i] * inv_d[i];
#pragma GCC unroll 6
    for (int k = i + 1; k < 6; ++k) x -= L[k][i] * out[k];
    out[i] = x;
  }
}

}  // namespace
}  // namespace hexapilot
