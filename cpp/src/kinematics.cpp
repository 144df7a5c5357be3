#include "hexapilot/kinematics.hpp"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "kernels.hpp"

namespace hexapilot {

namespace {

const Vec3 kEz(0.0, 0.0, 1.0);

// Fill the leg's frame vectors from cos/sin of (beta, gamma, lambda) and the crank and rod
// vectors. x_n = R_n e_x = cb e_r - sb e_z, z_n = R_n e_z = sb e_r + cb e_z, y_n = a_y.
void leg_axes(const Vec3& e_r, const Vec3& a_y, double crank_length, LegState& leg) {
  const Vec3 x_n = leg.cb * e_r - leg.sb * kEz;
  leg.crank = crank_length * x_n;
  leg.y_n = a_y;
  leg.z_n = leg.sb * e_r + leg.cb * kEz;
  leg.y_r = -leg.sg * x_n + leg.cg * a_y;  // R_n Rz(gamma) e_y
}

}  // namespace

std::string WorkspaceFailure::message() const {
  std::string out;
  char buf[160];
  for (int i = 0; i < n_failed; ++i) {
    std::snprintf(buf, sizeof buf,
                  "%sleg %d: the platform joint is out of reach; the rod would need to be %.6g m %s",
                  i ? "; " : "", legs[i] + 1, std::fabs(gap[i]), gap[i] > 0 ? "longer" : "shorter");
    out += buf;
  }
  return out;
}

void platform_rotation(const Vec6& u, Mat3& R_p, Mat3& E) {
  double st, ct, sf, cf, sp, cp, R[3][3], Ec[3][3];
  sin_cos(u[3], st, ct);
  sin_cos(u[4], sf, cf);
  sin_cos(u[5], sp, cp);
  rotation_from_sin_cos(st, ct, sf, cf, sp, cp, R, Ec);  // Eq. 1 (kernels.hpp, as sin_cos)
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R_p(i, j) = R[i][j], E(i, j) = Ec[i][j];
}

bool inverse_kinematics(const Platform& platform, const Vec6& u, Configuration& config,
                        WorkspaceFailure* failure) {
  const Params& p = platform.params();
  const double l = p.crank_length, lr = p.rod_length;
  const IkConstants k{l, lr, 0.5 / l, 1.0 / lr, l * l - lr * lr};
  config.u = u;
  platform_rotation(u, config.R_p, config.E);
  double R[3][3];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R[i][j] = config.R_p(i, j);
  const double r[3] = {u[0], u[1], u[2]};
  bool ok = true;
  if (failure) failure->n_failed = 0;
  for (int n = 0; n < kLegs; ++n) {
    LegState& leg = config.legs[n];
    // e_r = [ca, sa, 0] and y_n = [-sa, ca, 0]: the crank's vertical plane (Eq. 11).
    const double ca = platform.radial(n).x(), sa = platform.radial(n).y();
    const double pn[3] = {p.platform_joints[n].x(), p.platform_joints[n].y(), p.platform_joints[n].z()};
    const double bn[3] = {p.base_joints[n].x(), p.base_joints[n].y(), p.base_joints[n].z()};
    IkLeg<double> o;
    double rho2, d2;
    const bool reach = ik_leg(k, ca, sa, pn, bn, r, R, o, rho2, d2);  // Eqs. 10-17 (kernels.hpp)
    leg.P_rel = Vec3(o.P.x, o.P.y, o.P.z);
    if (!reach) {
      ok = false;
      if (failure) {
        // Reach of the crank tip circle from the platform joint: [d_min, d_max].
        const double rho = std::sqrt(rho2), dd = d2 + l * l;
        const double d_min = std::sqrt(std::fmax(dd - 2.0 * l * rho, 0.0));
        const double d_max = std::sqrt(dd + 2.0 * l * rho);
        const int i = failure->n_failed++;
        failure->legs[i] = n;
        failure->gap[i] = (lr < d_min) ? d_min - lr : d_max - lr;
        if (!std::isfinite(failure->gap[i])) failure->gap[i] = NAN;
      }
      continue;
    }
    const double cb = o.cb, sb = o.sb;
    leg.cb = cb;
    leg.sb = sb;
    leg.cl = o.cl;
    leg.sl = o.sl;
    leg.cg = o.cg;
    leg.sg = o.sg;
    // x_n = cb e_r - sb e_z, z_n = sb e_r + cb e_z, y_r = R_n Rz(gamma) e_y = -sg x_n + cg y_n.
    const double xnx = cb * ca, xny = cb * sa, xnz = -sb;
    leg.crank = Vec3(l * xnx, l * xny, l * xnz);
    leg.y_n = platform.crank_axis(n);
    leg.z_n = Vec3(sb * ca, sb * sa, cb);
    leg.y_r = Vec3(-leg.sg * xnx - leg.cg * sa, -leg.sg * xny + leg.cg * ca, -leg.sg * xnz);
    leg.chain = Vec3(o.d.x, o.d.y, o.d.z);
    leg.rod = leg.chain - leg.crank;
  }
  return ok;
}

Vec24 coordinates(const Configuration& config) {
  Vec24 q;
  q.head<6>() = config.u;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config.legs[n];
    q[6 + n] = std::atan2(leg.sb, leg.cb);
    q[12 + n] = std::atan2(leg.sg, leg.cg);
    q[18 + n] = std::atan2(leg.sl, leg.cl);
  }
  return q;
}

void configuration_from_coordinates(const Platform& platform, const Vec24& q, Configuration& config) {
  const Params& p = platform.params();
  config.u = q.head<6>();
  platform_rotation(config.u, config.R_p, config.E);
  for (int n = 0; n < kLegs; ++n) {
    LegState& leg = config.legs[n];
    leg.cb = std::cos(q[6 + n]);
    leg.sb = std::sin(q[6 + n]);
    leg.cg = std::cos(q[12 + n]);
    leg.sg = std::sin(q[12 + n]);
    leg.cl = std::cos(q[18 + n]);
    leg.sl = std::sin(q[18 + n]);
    leg.P_rel = config.R_p * p.platform_joints[n];
    const Vec3& e_r = platform.radial(n);
    const Vec3& a_y = platform.crank_axis(n);
    leg_axes(e_r, a_y, p.crank_length, leg);
    // rod = l' R_n Rz(gamma) Ry(lambda) e_x = l' (cg cl x_n + sg cl a_y - sl z_n).
    const Vec3 x_n = leg.crank / p.crank_length;
    leg.rod = p.rod_length * (leg.cg * leg.cl * x_n + leg.sg * leg.cl * a_y - leg.sl * leg.z_n);
    leg.chain = leg.crank + leg.rod;
  }
}

Vec18 loop_closure(const Platform& platform, const Configuration& config) {
  const Params& p = platform.params();
  Vec18 f;
  const Vec3 r_p = config.u.head<3>();
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = config.legs[n];
    f.segment<3>(3 * n) = r_p + leg.P_rel - p.base_joints[n] - leg.chain;
  }
  return f;
}

void leg_jacobian(const Configuration& config, int n, Mat36& A_un, Mat3& A_vn) {
  const LegState& leg = config.legs[n];
  // df_n/du = [I, -[R_p p_n]x E]: the platform joint moves with the platform (Eq. 18).
  A_un.leftCols<3>().setIdentity();
  A_un.rightCols<3>() = -skew(leg.P_rel) * config.E;
  // df_n/dV_n: each joint rate turns the rest of the chain about its axis.
  A_vn.col(0) = -leg.y_n.cross(leg.chain);
  A_vn.col(1) = -leg.z_n.cross(leg.rod);
  A_vn.col(2) = -leg.y_r.cross(leg.rod);
}

Mat18x24 constraint_jacobian(const Configuration& config) {
  Mat18x24 A = Mat18x24::Zero();
  Mat36 A_un;
  Mat3 A_vn;
  for (int n = 0; n < kLegs; ++n) {
    leg_jacobian(config, n, A_un, A_vn);
    A.block<3, 6>(3 * n, 0) = A_un;
    A.block<3, 1>(3 * n, 6 + n) = A_vn.col(0);
    A.block<3, 1>(3 * n, 12 + n) = A_vn.col(1);
    A.block<3, 1>(3 * n, 18 + n) = A_vn.col(2);
  }
  return A;
}

ForwardKinematicsResult forward_kinematics(const Platform& platform, const Vec6& beta, const Vec6& guess,
                                           int max_iterations, double tolerance) {
  if (max_iterations < 1) throw std::invalid_argument("max_iterations must be >= 1");
  if (!(tolerance > 0.0)) throw std::invalid_argument("tolerance must be > 0");
  using Mat18 = Eigen::Matrix<double, 18, 18>;
  ForwardKinematicsResult res;
  // Start from the guess (or the home pose if the guess is not reachable): x = (u, gamma, lambda).
  Configuration config;
  Vec6 start = guess;
  if (!inverse_kinematics(platform, start, config)) {
    start = platform.params().home_pose;
    inverse_kinematics(platform, start, config);
  }
  Vec24 q = coordinates(config);
  q.segment<6>(6) = beta;
  Mat18 J;
  Mat36 A_un;
  Mat3 A_vn;
  configuration_from_coordinates(platform, q, config);
  Vec18 f = loop_closure(platform, config);
  for (res.iterations = 0;; ++res.iterations) {
    res.residual = f.cwiseAbs().maxCoeff();
    if (!std::isfinite(res.residual)) break;
    if (res.residual < tolerance) {
      res.converged = true;
      break;
    }
    if (res.iterations == max_iterations) break;
    // Newton step with the Jacobian [A_u A_v2] of Eq. 19 (beta held fixed).
    J.setZero();
    for (int n = 0; n < kLegs; ++n) {
      leg_jacobian(config, n, A_un, A_vn);
      J.block<3, 6>(3 * n, 0) = A_un;
      J.block<3, 1>(3 * n, 6 + n) = A_vn.col(1);
      J.block<3, 1>(3 * n, 12 + n) = A_vn.col(2);
    }
    Eigen::PartialPivLU<Mat18> lu(J);
    const Vec18 dx = lu.solve(f);
    // Backtracking: halve the step until the closure error decreases (keeps far guesses on
    // the branch they start on).
    const double f0 = f.squaredNorm();
    double step = 1.0;
    Vec24 q_try;
    for (int halvings = 0; halvings < 30; ++halvings, step *= 0.5) {
      q_try = q;
      q_try.head<6>() -= step * dx.head<6>();
      q_try.segment<12>(12) -= step * dx.tail<12>();
      configuration_from_coordinates(platform, q_try, config);
      const Vec18 f_try = loop_closure(platform, config);
      if (f_try.squaredNorm() < f0 || halvings == 29) {
        f = f_try;
        break;
      }
    }
    q = q_try;
  }
  res.u = q.head<6>();
  if (!res.converged) {
    char buf[200];
    std::snprintf(
        buf, sizeof buf,
        "forward kinematics did not converge in %d Newton iterations (loop-closure residual %.3g m); "
        "the crank angles may be outside the workspace, or give a better guess",
        max_iterations, res.residual);
    res.message = buf;
    return res;
  }
  // The Newton solution must be the one the closed-form IK branch gives back.
  WorkspaceFailure wf;
  if (!inverse_kinematics(platform, res.u, config, &wf)) {
    res.converged = false;
    res.message = "forward kinematics converged to a pose outside the IK branch: " + wf.message();
    return res;
  }
  const Vec6 beta_back = coordinates(config).segment<6>(6);
  const double mismatch = (beta_back - beta).cwiseAbs().maxCoeff();
  if (!(mismatch < 1e-8)) {
    res.converged = false;
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "forward kinematics converged to another assembly mode (crank angles differ by %.3g rad); "
                  "give a guess closer to the expected pose",
                  mismatch);
    res.message = buf;
  }
  return res;
}

}  // namespace hexapilot
