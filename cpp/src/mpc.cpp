// Model-predictive cueing (mpc.hpp): the prediction model, its condensed QP and the per-sample step.
// proxsuite (ProxQP, dense) is used here only; the public header needs Eigen alone.
#include "hexapilot/mpc.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <proxsuite/proxqp/dense/dense.hpp>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "hexapilot/vestibular.hpp"

namespace hexapilot {

namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Vec = Eigen::VectorXd;
namespace pq = proxsuite::proxqp;

// State of the prediction model: du (0-5), u_dot (6-11), the otolith error (12-17: axis i at
// 12 + 2i), the canal error (18-26: axis i at 18 + 3i). Inputs: a (6). Exogenous inputs v (6): what
// drives the perceived error besides the linear head motion, v = (d_f - (f_air - g e_z),
// d_w - w_air), d the exact head motion's departure from the linear one.
constexpr int kX = 27, kMech = 12, kFilt = 15, kOto = 12, kCan = 18, kY = 18;
// The workspace rows are soft with an exact penalty (Kerrigan and Maciejowski 2000): per leg a
// slack s+ >= 0 and s- >= 0 widens the bound, at a cost kSlackL1 |s| / margin + kSlackL2 (s / margin)^2,
// so the QP is always feasible (the tilt-rate rows can conflict with the legs' rows after a violent
// input) and, the L1 weight being far above the cost's multipliers, the bound holds exactly whenever
// it can.
constexpr double kSlackL1 = 1e6, kSlackL2 = 1e2;
// A tilt rate outside its band at a solve's start (after the safe command) is brought back within
// it over this time: the band is widened by the excess, linearly less up to kRateRecovery [s].
constexpr double kRateRecovery = 0.5;
// The tilt-rate rows ask for this share less than the limit, so that the solver's tolerance (eps_abs
// on the scaled rows) cannot take the plan above the stated limit.
constexpr double kRateBackoff = 1e-3;
// ProxQP's inner iterations per outer iteration (its max_iter_in), bounding a solve's work with
// max_iterations outer iterations.
constexpr int kInnerIterations = 50;
constexpr double kUnbounded = 1e20;  // an open bound of a QP row
// ProxQP's factor storage this many bytes past a multiple of kSolverAlign (an AVX-512 packet, so
// AVX's and SSE's too), looked for in up to kSolverTries solvers (phased_solver below).
constexpr std::uintptr_t kSolverAlign = 64, kSolverPhase = 16;
constexpr std::size_t kSolverTries = 32;
// Pilot-frame rotation axis (roll, pitch, yaw) -> pose angle index (theta, phi, psi) - 3: roll is phi.
constexpr int kAngleOf[3] = {1, 0, 2};

const std::vector<std::string>& names() {
  static const std::vector<std::string> n = [] {
    std::vector<std::string> v = {"control_period", "prediction_step", "horizon_steps", "block_steps"};
    const char* ch[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
    const char* ax[6] = {"x", "y", "z", "theta", "phi", "psi"};
    for (int i = 0; i < 6; ++i) v.push_back(std::string("perceived_weight_") + ch[i]);
    for (const char* f : {"position_weight", "velocity_weight", "acceleration_weight", "jerk_weight"})
      for (int i = 0; i < 6; ++i) v.push_back(std::string(f) + "_" + ax[i]);
    for (int i = 0; i < 6; ++i) v.push_back(std::string("acceleration_limit_") + ax[i]);
    for (const char* f : {"workspace_constraints", "workspace_margin", "tilt_rate_limit", "lookahead",
                          "max_iterations", "tolerance", "fallback_frequency"})
      v.push_back(f);
    return v;
  }();
  return n;
}

[[noreturn]] void refuse(const std::string& field, const char* rule, double got) {
  char buf[240];
  std::snprintf(buf, sizeof buf, "mpc.%s must be %s, got %g", field.c_str(), rule, got);
  throw std::invalid_argument(buf);
}

// The exact discretisation over tau of x' = A x + B a + G v with a, v held.
struct Discrete {
  Eigen::Matrix<double, kX, kX> A;
  Eigen::Matrix<double, kX, 6> B, G;
};
Discrete discretise(const Eigen::Matrix<double, kX, kX>& A, const Eigen::Matrix<double, kX, 6>& B,
                    const Eigen::Matrix<double, kX, 6>& G, double tau) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(kX + 12, kX + 12);
  M.topLeftCorner(kX, kX) = A * tau;
  M.block(0, kX, kX, 6) = B * tau;
  M.block(0, kX + 6, kX, 6) = G * tau;
  const Eigen::MatrixXd E = M.exp();
  Discrete d;
  d.A = E.topLeftCorner(kX, kX);
  d.B = E.block(0, kX, kX, 6);
  d.G = E.block(0, kX + 6, kX, 6);
  return d;
}

// The linear head motion (pilot's frame) of the prediction model: f - g e_z and w.
inline void head_linear(const Vec6& du, const Vec6& u_dot, const Vec6& a, const Vec3& h, double g, Vec3& f,
                        Vec3& w) {
  const Vec3 alpha(a[4], a[3], a[5]);  // (phi'', theta'', psi'')
  f = a.head<3>() + alpha.cross(h);
  f.x() -= g * du[3];
  f.y() += g * du[4];
  w = Vec3(u_dot[4], u_dot[3], u_dot[5]);
}

// The calling thread's CPU time [s]: a solve's cost without the time the thread was preempted.
inline double thread_cpu_time() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// (a, b) as one 6-vector, element by element: GCC 12's -Warray-bounds misreads Eigen's packet copy
// of a Vec3 into a Vec6 on AVX2-only targets (-march=znver1).
inline Vec6 stack(const Vec3& a, const Vec3& b) {
  Vec6 v;
  for (int i = 0; i < 3; ++i) v[i] = a[i], v[3 + i] = b[i];
  return v;
}

}  // namespace

const std::vector<std::string>& mpc_parameter_names() {
  if (names().size() != static_cast<size_t>(kMpcParameters))
    throw std::logic_error("kMpcParameters is stale");
  return names();
}

void mpc_to_vector(const MpcParams& p, double* o) {
  int k = 0;
  o[k++] = p.control_period, o[k++] = p.prediction_step, o[k++] = p.horizon_steps, o[k++] = p.block_steps;
  for (const Vec6* v :
       {&p.perceived_weight, &p.position_weight, &p.velocity_weight, &p.acceleration_weight, &p.jerk_weight})
    for (int i = 0; i < 6; ++i) o[k++] = (*v)[i];
  for (int i = 0; i < 6; ++i) o[k++] = p.acceleration_limit[i];
  o[k++] = p.workspace_constraints ? 1.0 : 0.0, o[k++] = p.workspace_margin, o[k++] = p.tilt_rate_limit;
  o[k++] = p.lookahead ? 1.0 : 0.0, o[k++] = p.max_iterations, o[k++] = p.tolerance,
  o[k++] = p.fallback_frequency;
}

MpcParams mpc_from_vector(const double* o) {
  const auto& n = names();
  auto integer = [&](int k) {
    if (!(std::isfinite(o[k]) && o[k] == std::floor(o[k]) && std::fabs(o[k]) < 1e9))
      refuse(n[k], "a whole number", o[k]);
    return static_cast<int>(o[k]);
  };
  auto flag = [&](int k) {
    if (o[k] != 0.0 && o[k] != 1.0) refuse(n[k], "0 or 1", o[k]);
    return o[k] == 1.0;
  };
  MpcParams p;
  int k = 0;
  p.control_period = o[k++], p.prediction_step = o[k++];
  p.horizon_steps = integer(k++), p.block_steps = integer(k++);
  for (Vec6* v :
       {&p.perceived_weight, &p.position_weight, &p.velocity_weight, &p.acceleration_weight, &p.jerk_weight})
    for (int i = 0; i < 6; ++i) (*v)[i] = o[k++];
  for (int i = 0; i < 6; ++i) p.acceleration_limit[i] = o[k++];
  p.workspace_constraints = flag(k++), p.workspace_margin = o[k++], p.tilt_rate_limit = o[k++];
  p.lookahead = flag(k++), p.max_iterations = integer(k++), p.tolerance = o[k++],
  p.fallback_frequency = o[k++];
  return p;
}

const char* mpc_status_name(MpcStatus s) {
  switch (s) {
    case MpcStatus::ok:
      return "ok";
    case MpcStatus::solver_failed:
      return "solver_failed";
    case MpcStatus::infeasible_start:
      return "infeasible_start";
  }
  return "unknown";
}

MpcSize mpc_size(const MpcParams& p) {
  MpcSize s{};
  s.steps = 1 + std::max(p.horizon_steps, 0);
  const int b = std::max(p.block_steps, 1);
  s.blocks = 1 + (std::max(p.horizon_steps, 0) + b - 1) / b;
  s.variables = 6 * s.blocks + (p.workspace_constraints ? 12 : 0);
  s.constraints = (p.workspace_constraints ? 14 : 2) * s.steps;
  s.horizon = p.control_period + p.horizon_steps * p.prediction_step;
  return s;
}

void validate_mpc(const MpcParams& p) {
  auto positive = [](const char* f, double v, const char* unit) {
    if (!(std::isfinite(v) && v > 0.0)) refuse(f, (std::string("> 0 ") + unit).c_str(), v);
  };
  positive("control_period", p.control_period, "s");
  positive("prediction_step", p.prediction_step, "s");
  if (p.prediction_step < p.control_period * (1.0 - 1e-12))
    refuse("prediction_step", ">= control_period", p.prediction_step);
  if (p.horizon_steps < 1) refuse("horizon_steps", ">= 1", p.horizon_steps);
  if (p.block_steps < 1) refuse("block_steps", ">= 1", p.block_steps);
  const auto& n = names();
  auto weights = [&](const Vec6& w, int first) {
    for (int i = 0; i < 6; ++i)
      if (!(std::isfinite(w[i]) && w[i] >= 0.0)) refuse(n[first + i], ">= 0", w[i]);
  };
  weights(p.perceived_weight, 4);
  if (!(p.perceived_weight.maxCoeff() > 0.0))
    throw std::invalid_argument("mpc.perceived_weight must have an entry > 0 (nothing to cue otherwise)");
  weights(p.position_weight, 10);
  weights(p.velocity_weight, 16);
  weights(p.acceleration_weight, 22);
  weights(p.jerk_weight, 28);
  for (int i = 0; i < 6; ++i)
    if (!(p.acceleration_limit[i] > 0.0)) refuse(n[34 + i], "> 0 (inf for none)", p.acceleration_limit[i]);
  if (!(std::isfinite(p.workspace_margin) && p.workspace_margin > 0.0 && p.workspace_margin < 1.0))
    refuse("workspace_margin", "in (0, 1)", p.workspace_margin);
  positive("tilt_rate_limit", p.tilt_rate_limit, "rad/s");
  if (p.max_iterations < 1) refuse("max_iterations", ">= 1", p.max_iterations);
  positive("tolerance", p.tolerance, "");
  positive("fallback_frequency", p.fallback_frequency, "rad/s");
  const MpcSize s = mpc_size(p);
  if (s.variables > kMpcMaxVariables || s.constraints > kMpcMaxConstraints) {
    char buf[400];
    std::snprintf(
        buf, sizeof buf,
        "mpc.horizon_steps: %d steps held over %d make %d QP variables and %d constraints, more than "
        "the %d and %d that the 2 ms solve budget allows (raise block_steps or prediction_step, or "
        "shorten the horizon)",
        p.horizon_steps, p.block_steps, s.variables, s.constraints, kMpcMaxVariables, kMpcMaxConstraints);
    throw std::invalid_argument(buf);
  }
}

Vec6 leg_reach(const Platform& platform, const Vec6& u, Mat6* gradient) {
  const Params& p = platform.params();
  const double l = p.crank_length, lr = p.rod_length;
  Mat3 R, E;
  platform_rotation(u, R, E);
  Vec6 kappa;
  for (int n = 0; n < kLegs; ++n) {
    const Vec3 Pr = R * p.platform_joints[n];
    const Vec3 D = u.head<3>() + Pr - p.base_joints[n];
    const Vec3& er = platform.radial(n);
    const double a = er.dot(D), dz = D.z(), rho2 = a * a + dz * dz, rho = std::sqrt(rho2);
    kappa[n] = rho > 0.0 ? (D.squaredNorm() + l * l - lr * lr) / (2.0 * l * rho) : INFINITY;
    if (gradient) {
      const Vec3 dk =
          rho > 0.0 ? Vec3(D / (l * rho) - kappa[n] * (a * er + dz * Vec3::UnitZ()) / rho2) : Vec3::Zero();
      gradient->block<1, 3>(n, 0) = dk.transpose();
      // dD/d(angles) = -[R p_n]x E (the platform joint turns with the platform).
      gradient->block<1, 3>(n, 3) = -(dk.transpose() * skew(Pr) * E);
    }
  }
  return kappa;
}

bool crank_angles(const Platform& platform, const Vec6& u, Vec6& beta, Mat6* gradient) {
  Configuration c;
  if (!inverse_kinematics(platform, u, c)) return false;
  Mat36 A_un;
  Mat3 A_vn;
  for (int n = 0; n < kLegs; ++n) {
    const LegState& leg = c.legs[n];
    beta[n] = std::atan2(leg.sb, leg.cb);
    if (gradient) {
      leg_jacobian(c, n, A_un, A_vn);
      gradient->row(n) = -(A_vn.partialPivLu().solve(A_un)).row(0);
    }
  }
  return true;
}

void static_tilt(const Vec3& force, double gravity, double& theta, double& phi) {
  theta = -std::asin(std::clamp(force.x() / gravity, -1.0, 1.0));
  phi = std::asin(std::clamp(force.y() / (gravity * std::cos(theta)), -1.0, 1.0));
}

void head_motion(const Vec6& u, const Vec6& u_dot, const Vec6& u_ddot, const Vec3& head, double gravity,
                 Vec3& force, Vec3& rate) {
  Mat3 R, E;
  platform_rotation(u, R, E);
  const Vec3 bd = u_dot.tail<3>(), bdd = u_ddot.tail<3>();
  const Vec3 e1 = E.col(0), e2 = E.col(1), e3 = E.col(2);
  const Vec3 omega = E * bd;
  // E_dot beta_dot: e1 is fixed; e2 turns with theta_dot e1; e3 with theta_dot e1 + phi_dot e2.
  const Vec3 w01 = e1 * bd[0], w02 = w01 + e2 * bd[1];
  const Vec3 alpha = E * bdd + w01.cross(e2) * bd[1] + w02.cross(e3) * bd[2];
  const Vec3 r = R * head;
  Vec3 a = u_ddot.head<3>() + alpha.cross(r) + omega.cross(omega.cross(r));
  a.z() += gravity;
  force = R.transpose() * a;
  rate = R.transpose() * omega;
}

// ------------------------------------------------------------------------------------------------

struct MpcWashout::Impl {
  Platform platform;
  MpcParams p;
  MpcSize size{};
  double dt, g;
  Vec3 head;
  Vec6 home, ranges, alpha_scale;
  // The cranks' rows: beta_n at home, the scale 1 / (half the travel between the stops), the
  // travel from home to crank_angle_max (beta rising) and to crank_angle_min in that unit.
  Vec6 home_beta, crank_scale, crank_up, crank_down;
  int per_solve;                    // samples per control period
  int N, nb, n, n_in, n_a;          // steps, blocks, variables (n_a accelerations, then 12 slacks), rows
  std::vector<double> tau, t_node;  // step lengths; node times (N + 1, t_node[0] = 0)
  std::vector<int> block_of;        // step -> input block
  // Condensed prediction: per node j = 1..N (row block j - 1): pose and rate.
  RowMat Phi_u, Gam_u, Phi_ud, Gam_ud;  // (6N x kX), (6N x n)
  RowMat H, M_x, M_v;                   // (n x n), (n x kX), (n x 6N)
  double slack_linear = 0.0;            // the slacks' L1 weight in g
  Vec box_l, box_u;                     // the variables' boxes (for last_qp)
  Vec6 jerk0;                           // w_j / alpha^2 of the first block (a_prev's term)
  // The perceived error's filters over one sample dt (exact, input held).
  Eigen::Matrix<double, kFilt, kFilt> Fd;
  Eigen::Matrix<double, kFilt, 6> Fb;
  Eigen::Matrix<double, kFilt, 6> Fss;  // steady state per unit input: -A^-1 B
  // QP data and the solver.
  RowMat C;
  Vec gq, lq, uq, x0v, V;
  std::unique_ptr<pq::dense::QP<double>> qp;
  // State.
  Vec6 u, ud, a, a_prev;
  Eigen::Matrix<double, kFilt, 1> e;
  long k = 0;  // samples since reset
  bool plan_valid = false;
  RowMat plan_u, plan_ud, plan_a;                          // nodes (N + 1) x 6, steps N x 6 (absolute pose)
  std::vector<Vec6> lin_u, lin_ud, lin_a;                  // linearisation trajectory: nodes, steps
  Eigen::Matrix<double, Eigen::Dynamic, 3> aircraft_rate;  // per step, pilot frame (allocated in build)
  double rate_now[2] = {0.0, 0.0};                         // theta', phi' at the solve's start
  MpcCounters counters;
  // The Washout interface: the sample whose reference the next step returns, the recording the
  // look-ahead reads, the last status and trace.
  AircraftSample current;
  bool started = false, done = false;
  const double* rec_force = nullptr;
  const double* rec_rate = nullptr;
  int rec_samples = 0;
  MpcStatus last_status = MpcStatus::ok;
  // External plans (set_external_plans): the plan given for the next solve sample, and whether the
  // last solve sample had none.
  bool external = false, have_plan = false, late = false;
  Plan given;
  WashoutTrace trace;

  Impl(const Platform& pl, const MpcParams& params, double dt_, const Vec3& h)
      : platform(pl), p(params), dt(dt_), g(pl.params().gravity), head(h) {
    validate_mpc(p);
    if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("mpc: dt must be finite and > 0 s");
    const double ratio = p.control_period / dt;
    per_solve = static_cast<int>(std::lround(ratio));
    if (per_solve < 1 || std::fabs(ratio - per_solve) > 1e-9 * ratio) {
      char buf[200];
      std::snprintf(buf, sizeof buf, "mpc.control_period (%g s) must be a whole multiple of dt (%g s)",
                    p.control_period, dt);
      throw std::invalid_argument(buf);
    }
    if (!head.allFinite()) throw std::invalid_argument("mpc: head must be a finite point [m]");
    size = mpc_size(p);
    home = platform.params().home_pose;
    const AxisRanges wr = workspace_ranges(platform);
    for (int i = 0; i < 6; ++i) ranges[i] = std::min(-wr(i, 0), wr(i, 1));
    if (!(ranges.minCoeff() > 0.0))
      throw std::invalid_argument("mpc: the platform has no workspace about home");
    const auto& th = vestibular::kThresholds;
    alpha_scale << th[0], th[1], th[2], th[4], th[3], th[5];  // theta'' ~ pitch, phi'' ~ roll [/s]
    const Limits& lim = platform.limits();
    home_beta = platform.home_crank_angles();
    crank_scale.setConstant(2.0 / (lim.crank_angle_max - lim.crank_angle_min));
    crank_up = crank_scale.cwiseProduct(Vec6::Constant(lim.crank_angle_max) - home_beta);
    crank_down = crank_scale.cwiseProduct(home_beta - Vec6::Constant(lim.crank_angle_min));
    build();
    reset(Vec3(0.0, 0.0, g), Vec3::Zero());
  }

  void build() {
    N = size.steps, nb = size.blocks, n = size.variables, n_in = size.constraints, n_a = 6 * nb;
    tau.assign(N, p.prediction_step);
    tau[0] = p.control_period;
    t_node.assign(N + 1, 0.0);
    for (int j = 0; j < N; ++j) t_node[j + 1] = t_node[j] + tau[j];
    block_of.assign(N, 0);
    for (int j = 1; j < N; ++j) block_of[j] = 1 + (j - 1) / p.block_steps;

    // Continuous model.
    Eigen::Matrix<double, kX, kX> A = Eigen::Matrix<double, kX, kX>::Zero();
    Eigen::Matrix<double, kX, 6> B = Eigen::Matrix<double, kX, 6>::Zero(), G = B;
    A.block<6, 6>(0, 6).setIdentity();  // du' = u_dot
    B.block<6, 6>(6, 0).setIdentity();  // u_dot' = a
    const auto oto = vestibular::otolith_model();
    // f_lin - g e_z = a_xyz + alpha x h + g (-theta, phi, 0): its rows in the inputs and states.
    Eigen::Matrix<double, 3, 6> Df = Eigen::Matrix<double, 3, 6>::Zero();
    Df.leftCols<3>().setIdentity();
    for (int c = 0; c < 3; ++c) {  // alpha x h = -h x alpha, alpha = (phi'', theta'', psi'')
      Vec3 unit = Vec3::Zero();
      unit[kAngleOf[c]] = 1.0;  // input column 3 + c drives alpha component kAngleOf[c]
      Df.col(3 + c) = unit.cross(head);
    }
    for (int i = 0; i < 3; ++i) {
      const int r = kOto + 2 * i;
      A.block<2, 2>(r, r) = oto.A;
      if (i == 0) A.block<2, 1>(r, 3) += -g * oto.B;  // -g theta
      if (i == 1) A.block<2, 1>(r, 4) += g * oto.B;   // +g phi
      B.block<2, 6>(r, 0) = oto.B * Df.row(i);
      G.block<2, 1>(r, i) = oto.B;
      const auto can = vestibular::canal_model(i);
      const int q = kCan + 3 * i;
      A.block<3, 3>(q, q) = can.A;
      A.block<3, 1>(q, 9 + kAngleOf[i]) += can.B;  // w_i = the Euler rate of its axis
      G.block<3, 1>(q, 3 + i) = can.B;
    }
    const Discrete d0 = discretise(A, B, G, tau[0]), d1 = discretise(A, B, G, p.prediction_step);

    // The error filters alone over dt, and their steady state.
    Eigen::Matrix<double, kX, kX> Af = Eigen::Matrix<double, kX, kX>::Zero();
    Af.bottomRightCorner<kFilt, kFilt>() = A.bottomRightCorner<kFilt, kFilt>();
    Eigen::Matrix<double, kX, 6> Gf = Eigen::Matrix<double, kX, 6>::Zero();
    Gf.bottomRows<kFilt>() = G.bottomRows<kFilt>();
    const Discrete df = discretise(Af, Eigen::Matrix<double, kX, 6>::Zero(), Gf, dt);
    Fd = df.A.bottomRightCorner<kFilt, kFilt>();
    Fb = df.G.bottomRows<kFilt>();
    const Eigen::Matrix<double, kFilt, kFilt> Ac = A.bottomRightCorner<kFilt, kFilt>();
    Fss = -Ac.partialPivLu().solve(G.bottomRows<kFilt>());

    // Outputs per node: e / theta (6), du (6), u_dot (6), and their weights.
    Eigen::Matrix<double, kY, kX> Cy = Eigen::Matrix<double, kY, kX>::Zero();
    for (int i = 0; i < 3; ++i) {
      Cy.block<1, 2>(i, kOto + 2 * i) = oto.C / vestibular::kThresholds[i];
      Cy.block<1, 3>(3 + i, kCan + 3 * i) = vestibular::canal_model(i).C / vestibular::kThresholds[3 + i];
    }
    Cy.block<12, 12>(6, 0).setIdentity();
    Eigen::Matrix<double, kY, 1> Q;
    for (int i = 0; i < 6; ++i) {
      Q[i] = p.perceived_weight[i];
      Q[6 + i] = p.position_weight[i] / (ranges[i] * ranges[i]);
      Q[12 + i] = p.velocity_weight[i] / (ranges[i] * ranges[i]);
    }

    // Condense: S_x, S_z, S_v map x0, z, V to the state at each node.
    Eigen::MatrixXd Sx = Eigen::MatrixXd::Identity(kX, kX), Sz = Eigen::MatrixXd::Zero(kX, n),
                    Sv = Eigen::MatrixXd::Zero(kX, 6 * N);
    Phi_u.setZero(6 * N, kX), Gam_u.setZero(6 * N, n_a), Phi_ud.setZero(6 * N, kX),
        Gam_ud.setZero(6 * N, n_a);
    Eigen::MatrixXd Hd = Eigen::MatrixXd::Zero(n, n), Mx = Eigen::MatrixXd::Zero(n, kX),
                    Mv = Eigen::MatrixXd::Zero(n, 6 * N);
    for (int j = 0; j < N; ++j) {
      const Discrete& d = j == 0 ? d0 : d1;
      Sx = d.A * Sx;
      Sz = d.A * Sz;
      Sz.block(0, 6 * block_of[j], kX, 6) += d.B;
      Sv = d.A * Sv;
      Sv.block(0, 6 * j, kX, 6) += d.G;
      const Eigen::MatrixXd Yz = Cy * Sz, Yx = Cy * Sx, Yv = Cy * Sv;
      const Eigen::MatrixXd WYz = (tau[j] * Q).asDiagonal() * Yz;
      Hd.noalias() += WYz.transpose() * Yz;
      Mx.noalias() += WYz.transpose() * Yx;
      Mv.noalias() += WYz.transpose() * Yv;
      Phi_u.middleRows(6 * j, 6) = Sx.topRows(6);
      Gam_u.middleRows(6 * j, 6) = Sz.topRows(6).leftCols(n_a);
      Phi_ud.middleRows(6 * j, 6) = Sx.middleRows(6, 6);
      Gam_ud.middleRows(6 * j, 6) = Sz.middleRows(6, 6).leftCols(n_a);
    }
    // Acceleration and jerk penalties.
    std::vector<double> tau_b(nb, 0.0);
    for (int j = 0; j < N; ++j) tau_b[block_of[j]] += tau[j];
    for (int b = 0; b < nb; ++b)
      for (int i = 0; i < 6; ++i) {
        const double s2 = alpha_scale[i] * alpha_scale[i];
        Hd(6 * b + i, 6 * b + i) += tau_b[b] * p.acceleration_weight[i] / s2;
        const double wj = p.jerk_weight[i] / s2;
        Hd(6 * b + i, 6 * b + i) += wj;
        if (b > 0) {
          Hd(6 * (b - 1) + i, 6 * (b - 1) + i) += wj;
          Hd(6 * b + i, 6 * (b - 1) + i) -= wj;
          Hd(6 * (b - 1) + i, 6 * b + i) -= wj;
        }
        if (b == 0) jerk0[i] = wj;
      }
    // The slacks' quadratic penalty (their linear one is in g), in units of the margin.
    slack_linear = kSlackL1 / p.workspace_margin;
    for (int i = n_a; i < n; ++i) Hd(i, i) += 2.0 * kSlackL2 / (p.workspace_margin * p.workspace_margin);
    H = 0.5 * (Hd + Hd.transpose());
    M_x = Mx, M_v = Mv;

    // QP buffers and the solver, initialised on the problem at home (it scales the rows once).
    C.setZero(n_in, n), gq.setZero(n), lq.setZero(n_in), uq.setZero(n_in), x0v.setZero(kX), V.setZero(6 * N);
    plan_u.setZero(N + 1, 6), plan_ud.setZero(N + 1, 6), plan_a.setZero(N, 6);
    aircraft_rate.setZero(N, 3);
    lin_u.assign(N + 1, home), lin_ud.assign(N + 1, Vec6::Zero()), lin_a.assign(N, Vec6::Zero());
    for (int j = 0; j < N + 1; ++j) lin_u[j] = home;
    build_constraints();
    // Boxes: the accelerations within their limits, the slacks >= 0.
    Vec lb(n), ub(n);
    for (int b = 0; b < nb; ++b)
      for (int i = 0; i < 6; ++i) {
        const double L = std::min(p.acceleration_limit[i], kUnbounded);
        lb[6 * b + i] = -L, ub[6 * b + i] = L;
      }
    lb.tail(n - n_a).setZero(), ub.tail(n - n_a).setConstant(kUnbounded);
    qp = phased_solver(n, n_in);
    qp->settings.eps_abs = p.tolerance;
    qp->settings.eps_rel = 0.0;
    qp->settings.max_iter = p.max_iterations;
    qp->settings.max_iter_in = kInnerIterations;
    qp->settings.verbose = false;
    qp->settings.compute_timings = false;
    qp->settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    qp->init(H, gq, proxsuite::nullopt, proxsuite::nullopt, C, lq, uq, lb, ub);
    box_l = lb, box_u = ub;
  }

  // A ProxQP dense solver whose LDLT factor starts at the same phase of the SIMD packets in every
  // solver made. proxsuite 0.8 asks for only 16-byte alignment of that storage (its
  // SimdAlignedSystemAlloc's min_align is the smaller of alignof(max_align_t) and the SIMD width,
  // not the larger), so with 32-byte AVX packets the factor's columns started at either phase as
  // the heap gave, the vectorised loops over them peeled differently, and the same QP differed in
  // its last bits from one solver to the next; the closed loop amplified that (two runs of one
  // input 0.06 apart after 5 s). glibc gives a large block by mmap at 16 bytes past a page and a
  // small one from the heap at any multiple of 16, so the phase both can give, 16 bytes past a
  // 64-byte boundary, is the one asked for. The solver is made again (the earlier ones kept
  // meanwhile, so that the heap hands out another block) until its factor has that phase; every
  // column then has it (proxsuite rounds the columns' stride up to whole packets). With another
  // allocator that never gives it, the last solver is kept: as accurate, not bit-identical.
  static std::unique_ptr<pq::dense::QP<double>> make_solver(int n, int n_in) {
    return std::make_unique<pq::dense::QP<double>>(n, 0, n_in, true, pq::HessianType::Dense,
                                                   pq::DenseBackend::PrimalDualLDLT);
  }
  static bool factor_in_phase(const pq::dense::QP<double>& q) {
    return reinterpret_cast<std::uintptr_t>(q.work.ldl.ld_col().data()) % kSolverAlign == kSolverPhase;
  }
  static std::unique_ptr<pq::dense::QP<double>> phased_solver(int n, int n_in) {
    std::vector<std::unique_ptr<pq::dense::QP<double>>> tried;
    auto q = make_solver(n, n_in);
    while (!factor_in_phase(*q) && tried.size() < kSolverTries) {
      tried.push_back(std::move(q));
      const auto pad = std::make_unique<char[]>(16 * tried.size());  // moves the heap on
      q = make_solver(n, n_in);
    }
    return q;
  }

  // The constraint rows and bounds for the state x0v: the legs' reach linearised about lin_u, the
  // tilt rates against the aircraft's rates per step (aircraft_rate).

  void build_constraints() {
    const double km = 1.0 - p.workspace_margin, lim = p.tilt_rate_limit * (1.0 - kRateBackoff);
    int row = 0;
    Mat6 grad;
    Vec6 F;
    for (int j = 0; j < N; ++j) {  // node j + 1
      if (p.workspace_constraints) {
        const Vec6& ul = lin_u[j + 1];
        const Vec6 kappa = leg_reach(platform, ul, &grad);
        F.noalias() = Phi_u.middleRows(6 * j, 6) * x0v;
        C.block(row, 0, 6, n_a).noalias() = grad * Gam_u.middleRows(6 * j, 6);
        const Vec6 c0 = kappa + grad * (F + home - ul);
        for (int r = 0; r < 6; ++r) {
          C(row + r, n_a + r) = -1.0;     // s+ widens the upper bound
          C(row + r, n_a + 6 + r) = 1.0;  // s- the lower
          lq[row + r] = -km - c0[r];
          uq[row + r] = km - c0[r];
        }
        row += 6;
        crank_rows(row, j, F, ul);
        row += 6;
      }
      // theta' (index 3) against the aircraft's pitch rate, phi' (4) against its roll rate; a rate
      // outside the band at the start is given kRateRecovery to come back.
      const double widen = std::max(0.0, 1.0 - t_node[j + 1] / kRateRecovery);
      for (int c = 0; c < 2; ++c) {
        const int axis = 3 + c;
        const double wa = aircraft_rate(j, c == 0 ? 1 : 0);
        const double f = Phi_ud.row(6 * j + axis).dot(x0v);
        double lo = std::min(0.0, wa) - lim, hi = std::max(0.0, wa) + lim;
        lo = std::min(lo, lo + widen * (rate_now[c] - lo)),
        hi = std::max(hi, hi + widen * (rate_now[c] - hi));
        C.block(row, 0, 1, n_a) = Gam_ud.row(6 * j + axis);
        lq[row] = lo - f;
        uq[row] = hi - f;
        ++row;
      }
    }
  }

  // Node j + 1's crank rows from `row`: beta_n linearised about ul, in units of the crank's travel
  // (crank_scale), within km of it towards each stop; F the state's free response at the node. Where
  // ul is beyond the legs' reach the rows are open (the reach rows bring the plan back).
  void crank_rows(int row, int j, const Vec6& F, const Vec6& ul) {
    const double km = 1.0 - p.workspace_margin;
    Mat6 grad;
    Vec6 beta;
    if (!crank_angles(platform, ul, beta, &grad)) {
      C.block(row, 0, 6, n).setZero();
      lq.segment<6>(row).setConstant(-kUnbounded), uq.segment<6>(row).setConstant(kUnbounded);
      return;
    }
    grad = crank_scale.asDiagonal() * grad;
    C.block(row, 0, 6, n_a).noalias() = grad * Gam_u.middleRows(6 * j, 6);
    const Vec6 c0 = crank_scale.cwiseProduct(beta - home_beta) + grad * (F + home - ul);
    for (int r = 0; r < 6; ++r) {
      C(row + r, n_a + r) = -1.0, C(row + r, n_a + 6 + r) = 1.0;
      lq[row + r] = -km * crank_down[r] - c0[r];
      uq[row + r] = km * crank_up[r] - c0[r];
    }
  }

  void reset(const Vec3& force, const Vec3& rate) {
    if (!force.allFinite() || !rate.allFinite())
      throw std::invalid_argument("mpc.reset: the trim's force and rate must be finite");
    aircraft_rate.setZero();
    double theta, phi;
    static_tilt(force, g, theta, phi);
    u = home;
    u[3] += theta, u[4] += phi;
    ud.setZero(), a.setZero(), a_prev.setZero();
    Vec3 f, w;
    head_motion(u, ud, a, head, g, f, w);
    e = Fss * stack(f - force, w - rate);
    k = 0;
    plan_valid = false;
    counters = MpcCounters();
    qp->results.x.setZero();
    qp->results.y.setZero();
    qp->results.z.setZero();
  }

  // The mean of the aircraft's samples over each prediction step, into V (with the sign of v) and
  // aircraft_rate.
  void aircraft_over_horizon(const Vec3& force, const Vec3& rate, const AircraftFuture* future) {
    for (int j = 0; j < N; ++j) {
      Vec3 fm = force, wm = rate;
      if (future && future->samples > 0) {
        const long i0 = std::lround(t_node[j] / dt), i1 = std::max(i0 + 1, std::lround(t_node[j + 1] / dt));
        fm.setZero(), wm.setZero();
        for (long i = i0; i < i1; ++i) {
          const long s = std::min<long>(i, future->samples - 1);
          fm += Vec3(future->force[3 * s], future->force[3 * s + 1], future->force[3 * s + 2]);
          wm += Vec3(future->rate[3 * s], future->rate[3 * s + 1], future->rate[3 * s + 2]);
        }
        fm /= static_cast<double>(i1 - i0), wm /= static_cast<double>(i1 - i0);
      }
      fm.z() -= g;
      V.segment<3>(6 * j) = -fm;
      V.segment<3>(6 * j + 3) = -wm;
      aircraft_rate.row(j) = wm.transpose();
    }
  }

  // The previous plan at time s after its start.
  void plan_at(double s, Vec6& pu, Vec6& pud, Vec6& pa) const {
    int i = 0;
    while (i < N && t_node[i + 1] <= s) ++i;
    if (i >= N) {
      const double dl = s - t_node[N];
      pud = plan_ud.row(N).transpose();
      pu = plan_u.row(N).transpose() + pud * dl;
      pa.setZero();
      return;
    }
    const double dl = s - t_node[i];
    pa = plan_a.row(i).transpose();
    pud = plan_ud.row(i).transpose() + pa * dl;
    pu = plan_u.row(i).transpose() + plan_ud.row(i).transpose() * dl + 0.5 * pa * dl * dl;
  }

  void linearisation() {
    for (int j = 0; j <= N; ++j) {
      if (plan_valid) {
        Vec6 pa;
        plan_at(t_node[j] + p.control_period, lin_u[j], lin_ud[j], pa);
        if (j < N) lin_a[j] = pa;
      } else {
        lin_u[j] = u, lin_ud[j] = Vec6::Zero();
        if (j < N) lin_a[j] = Vec6::Zero();
      }
    }
    lin_u[0] = u, lin_ud[0] = ud;
  }

  // The exact head motion's departure from the linear model along the linearisation, into V.
  void corrections() {
    Vec3 fe, we, fl, wl;
    for (int j = 0; j < N; ++j) {
      head_motion(lin_u[j], lin_ud[j], lin_a[j], head, g, fe, we);
      head_linear(lin_u[j] - home, lin_ud[j], lin_a[j], head, g, fl, wl);
      fe.z() -= g;
      V.segment<3>(6 * j) += fe - fl;
      V.segment<3>(6 * j + 3) += we - wl;
    }
  }

  // Whether the solve can start: every leg within 1 - margin / 2 (the soft bound's penalty brings a
  // leg a little beyond 1 - margin back; further out, the start is outside the constraints) and
  // every crank within its stops.
  bool start_inside() {
    rate_now[0] = ud[3], rate_now[1] = ud[4];
    if (!p.workspace_constraints) return true;
    if (!(leg_reach(platform, u).cwiseAbs().maxCoeff() <= 1.0 - 0.5 * p.workspace_margin)) return false;
    Vec6 beta;
    const Limits& lim = platform.limits();
    return crank_angles(platform, u, beta) && beta.minCoeff() >= lim.crank_angle_min &&
           beta.maxCoeff() <= lim.crank_angle_max;
  }

  void fallback() {
    const double w = p.fallback_frequency;
    a = (-w * w * (u - home) - 2.0 * w * ud).cwiseMax(-p.acceleration_limit).cwiseMin(p.acceleration_limit);
    plan_valid = false;
  }

  MpcStatus solve(const Vec3& force, const Vec3& rate, const AircraftFuture* future) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_time();
    ++counters.solves;
    MpcStatus status = MpcStatus::ok;
    x0v.head<6>() = u - home;
    x0v.segment<6>(6) = ud;
    x0v.tail<kFilt>() = e;
    aircraft_over_horizon(force, rate, p.lookahead ? future : nullptr);
    if (!start_inside()) {
      counters.last_iterations = 0;
      counters.last_solver_status = -1;
      status = MpcStatus::infeasible_start;
      ++counters.infeasible_starts;
      fallback();
    } else {
      linearisation();
      corrections();
      gq.noalias() = M_x * x0v;
      gq.noalias() += M_v * V;
      gq.head<6>() -= jerk0.cwiseProduct(a_prev);
      gq.tail(n - n_a).setConstant(slack_linear);
      build_constraints();
      qp->model.g = gq;
      qp->model.l = lq;
      qp->model.u = uq;
      qp->update(proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt, C,
                 proxsuite::nullopt, proxsuite::nullopt, false);
      qp->solve();
      if (qp->results.info.status != pq::QPSolverOutput::PROXQP_SOLVED) {
        // ProxQP's infeasibility test can trip on a warm start whose proximal parameters have run
        // down: solve once more from a cold start before giving up.
        counters.iterations += static_cast<int>(qp->results.info.iter);
        ++counters.cold_restarts;
        qp->settings.initial_guess = pq::InitialGuessStatus::NO_INITIAL_GUESS;
        qp->solve();
        qp->settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      }
      counters.last_iterations = static_cast<int>(qp->results.info.iter);
      counters.last_solver_status = static_cast<int>(qp->results.info.status);
      counters.iterations += counters.last_iterations;
      const Vec& z = qp->results.x;
      if (qp->results.info.status != pq::QPSolverOutput::PROXQP_SOLVED || !z.allFinite()) {
        status = MpcStatus::solver_failed;
        ++counters.solver_failures;
        fallback();
      } else {
        a = z.head<6>();
        store_plan(z);
      }
    }
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    counters.last_solve_time = el;
    counters.max_solve_time = std::max(counters.max_solve_time, el);
    counters.last_solve_cpu_time = thread_cpu_time() - c0;
    return status;
  }

  void store_plan(const Vec& z) {
    plan_u.row(0) = u.transpose();
    plan_ud.row(0) = ud.transpose();
    for (int j = 0; j < N; ++j) {
      Vec6 pu, pud;
      pu.noalias() = Phi_u.middleRows(6 * j, 6) * x0v;
      pu.noalias() += Gam_u.middleRows(6 * j, 6) * z.head(n_a);
      pud.noalias() = Phi_ud.middleRows(6 * j, 6) * x0v;
      pud.noalias() += Gam_ud.middleRows(6 * j, 6) * z.head(n_a);
      plan_u.row(j + 1) = (pu + home).transpose();
      plan_ud.row(j + 1) = pud.transpose();
      plan_a.row(j) = z.segment<6>(6 * block_of[j]).transpose();
    }
    plan_valid = true;
  }

  // The state of `o` (built from the same parameters) into this one: no allocation.
  void copy_state(const Impl& o) {
    u = o.u, ud = o.ud, a = o.a, a_prev = o.a_prev, e = o.e, k = o.k, plan_valid = o.plan_valid;
    plan_u = o.plan_u, plan_ud = o.plan_ud, plan_a = o.plan_a;
    for (int j = 0; j <= N; ++j) lin_u[j] = o.lin_u[j], lin_ud[j] = o.lin_ud[j];
    for (int j = 0; j < N; ++j) lin_a[j] = o.lin_a[j];
    aircraft_rate = o.aircraft_rate, rate_now[0] = o.rate_now[0], rate_now[1] = o.rate_now[1];
    counters = o.counters, current = o.current, started = o.started, done = o.done;
    rec_force = o.rec_force, rec_rate = o.rec_rate, rec_samples = o.rec_samples;
    last_status = o.last_status, trace = o.trace;
    qp->results.x = o.qp->results.x, qp->results.y = o.qp->results.y, qp->results.z = o.qp->results.z;
    qp->results.info = o.qp->results.info;  // the proximal parameters the warm start goes on from
  }

  // The Washout interface's step: the reference of `current`, then `next` (null: finish).
  StageStatus stage_step(const AircraftSample* next, Desired& out) {
    if (!started) return StageStatus::not_reset;
    if (done) return StageStatus::finished;
    if (next && !(next->force.allFinite() && next->rate.allFinite())) return StageStatus::non_finite_input;
    AircraftFuture fut;
    const AircraftFuture* fp = nullptr;
    if (p.lookahead && rec_force && k < rec_samples) {
      fut.force = rec_force + 3 * k, fut.rate = rec_rate + 3 * k,
      fut.samples = static_cast<int>(rec_samples - k);
      fp = &fut;
    }
    MpcSample s;
    last_status = step(current.force, current.rate, fp, s);
    static_tilt(current.force, g, trace.tilt_target[0], trace.tilt_target[1]);
    trace.force_scaled = current.force;
    for (int c = 0; c < 2; ++c) trace.tilt[c] = s.u[3 + c] - home[3 + c], trace.tilt_rate[c] = s.u_dot[3 + c];
    out.u = s.u, out.u_dot = s.u_dot, out.u_ddot = s.u_ddot;
    if (next)
      current = *next;
    else
      done = true;
    return StageStatus::ok;
  }

  MpcStatus step(const Vec3& force, const Vec3& rate, const AircraftFuture* future, MpcSample& out) {
    MpcStatus status = MpcStatus::ok;
    const bool finite = force.allFinite() && rate.allFinite();
    late = false;  // a late plan is the solve sample's failure (the held command after it is not)
    if (k % per_solve == 0 && external) {
      if (have_plan && finite) {
        a = given.a;
        status = given.status;
      } else {
        late = have_plan ? false : true;
        status = have_plan ? MpcStatus::solver_failed : MpcStatus::ok;
        fallback();
      }
      have_plan = false;
      a_prev = a;
    } else if (k % per_solve == 0) {
      if (finite) {
        status = solve(force, rate, future);
      } else {
        ++counters.solves;
        ++counters.solver_failures;
        status = MpcStatus::solver_failed;
        fallback();
      }
      a_prev = a;
    }
    out.u = u, out.u_dot = ud, out.u_ddot = a;
    // The perceived error over [t_k, t_k + dt) with the exact head motion of this sample.
    if (finite) {
      Vec3 f, w;
      head_motion(u, ud, a, head, g, f, w);
      e = Fd * e + Fb * stack(f - force, w - rate);
    }
    u += ud * dt + 0.5 * a * dt * dt;
    ud += a * dt;
    ++k;
    return status;
  }
};

MpcWashout::MpcWashout(const Platform& platform, const MpcParams& params, double dt, const Vec3& head)
    : impl_(std::make_unique<Impl>(platform, params, dt, head)) {}
MpcWashout::~MpcWashout() = default;
MpcWashout::MpcWashout(MpcWashout&&) noexcept = default;
MpcWashout& MpcWashout::operator=(MpcWashout&&) noexcept = default;

void MpcWashout::reset(const Vec3& force, const Vec3& rate) {
  impl_->reset(force, rate);
  impl_->current.force = force, impl_->current.rate = rate;
  impl_->started = true, impl_->done = false;
  impl_->last_status = MpcStatus::ok;
  impl_->late = impl_->have_plan = false;
  impl_->trace = WashoutTrace();
}
StageStatus MpcWashout::reset(const AircraftSample& first) {
  if (!(first.force.allFinite() && first.rate.allFinite())) return StageStatus::non_finite_input;
  reset(first.force, first.rate);
  return StageStatus::ok;
}
StageStatus MpcWashout::step(const AircraftSample& next, Desired& out) {
  return impl_->stage_step(&next, out);
}
StageStatus MpcWashout::finish(Desired& out) { return impl_->stage_step(nullptr, out); }
const Vec6& MpcWashout::next_pose() const { return impl_->u; }
int MpcWashout::emitted() const { return static_cast<int>(impl_->k); }
const WashoutTrace* MpcWashout::trace() const { return &impl_->trace; }
std::unique_ptr<Washout> MpcWashout::clone() const {
  auto c = std::make_unique<MpcWashout>(impl_->platform, impl_->p, impl_->dt, impl_->head);
  c->impl_->copy_state(*impl_);
  return c;
}
MpcStatus MpcWashout::last_status() const { return impl_->last_status; }
WashoutFailure MpcWashout::failure() const {
  if (impl_->late) return WashoutFailure::late;
  if (impl_->last_status == MpcStatus::solver_failed) return WashoutFailure::failed;
  if (impl_->last_status == MpcStatus::infeasible_start) return WashoutFailure::infeasible;
  return WashoutFailure::none;
}
void MpcWashout::set_external_plans(bool on) { impl_->external = on, impl_->have_plan = false; }
void MpcWashout::give_plan(const Plan& plan) { impl_->given = plan, impl_->have_plan = true; }
int MpcWashout::samples_per_solve() const { return impl_->per_solve; }
void MpcWashout::predicted_start(int samples, const Vec3& force, const Vec3& rate, Start& out) const {
  const Impl& m = *impl_;
  Vec6 u = m.u, ud = m.ud;
  Eigen::Matrix<double, kFilt, 1> e = m.e;
  for (int i = 0; i < samples; ++i) {  // as step() between solves
    Vec3 f, w;
    head_motion(u, ud, m.a, m.head, m.g, f, w);
    e = m.Fd * e + m.Fb * stack(f - force, w - rate);
    u += ud * m.dt + 0.5 * m.a * m.dt * m.dt;
    ud += m.a * m.dt;
  }
  out.u = u, out.u_dot = ud, out.a_prev = m.a;
  for (int i = 0; i < kFilt; ++i) out.e[i] = e[i];
  out.force = force, out.rate = rate;
}
void MpcWashout::solve_from(const Start& st, Plan& out) {
  static_assert(kFilterStates == kFilt, "the filter's state size");
  Impl& m = *impl_;
  m.u = st.u, m.ud = st.u_dot, m.a_prev = st.a_prev;
  for (int i = 0; i < kFilt; ++i) m.e[i] = st.e[i];
  const long iterations = m.counters.iterations;
  out.status = m.solve(st.force, st.rate, nullptr);
  out.a = m.a;
  out.solve_time = m.counters.last_solve_time;
  out.solve_cpu_time = m.counters.last_solve_cpu_time;
  out.iterations = static_cast<int>(m.counters.iterations - iterations);
}
void MpcWashout::set_recording(const double* force, const double* rate, int samples) {
  impl_->rec_force = force, impl_->rec_rate = rate, impl_->rec_samples = force && rate ? samples : 0;
}
MpcStatus MpcWashout::step(const Vec3& force, const Vec3& rate, MpcSample& out) {
  return impl_->step(force, rate, nullptr, out);
}
MpcStatus MpcWashout::step(const Vec3& force, const Vec3& rate, const AircraftFuture& future,
                           MpcSample& out) {
  return impl_->step(force, rate, &future, out);
}
const MpcCounters& MpcWashout::counters() const { return impl_->counters; }
const MpcParams& MpcWashout::params() const { return impl_->p; }
MpcSize MpcWashout::size() const { return impl_->size; }
const Vec6& MpcWashout::ranges() const { return impl_->ranges; }

void MpcWashout::plan(std::vector<double>& t, RowsX6& u, RowsX6& u_dot) const {
  t = impl_->t_node;
  u = impl_->plan_u;
  u_dot = impl_->plan_ud;
}

MpcWashout::Qp MpcWashout::last_qp() const {
  Qp q;
  q.H = impl_->H;
  q.C = impl_->C;
  q.g = impl_->gq;
  q.l = impl_->lq;
  q.u = impl_->uq;
  q.z = impl_->qp->results.x;
  q.lb = impl_->box_l;
  q.ub = impl_->box_u;
  return q;
}

void run_mpc_washout(const Platform& platform, const MpcParams& params, double dt, const Vec3& head,
                     const double* force, const double* rate, int samples, MpcSeries& out) {
  if (samples < 2) throw std::invalid_argument("the MPC washout needs at least two samples");
  for (int k = 0; k < samples; ++k)
    for (int i = 0; i < 3; ++i)
      if (!std::isfinite(force[3 * k + i]) || !std::isfinite(rate[3 * k + i]))
        throw std::invalid_argument("aircraft motion has a non-finite entry at sample " + std::to_string(k));
  MpcWashout mpc(platform, params, dt, head);
  mpc.reset(Vec3(force[0], force[1], force[2]), Vec3(rate[0], rate[1], rate[2]));
  out.u.resize(samples, 6), out.u_dot.resize(samples, 6), out.u_ddot.resize(samples, 6);
  out.tilt_target.resize(samples, 2);
  const int per = static_cast<int>(std::lround(params.control_period / dt));
  const int solves = (samples + per - 1) / per;
  out.solve_times.assign(solves, 0.0), out.solve_cpu_times.assign(solves, 0.0);
  out.iterations.assign(solves, 0), out.statuses.assign(solves, 0);
  mpc.set_recording(force, rate, samples);
  auto sample = [&](int k) {
    AircraftSample a;
    a.force = Vec3(force[3 * k], force[3 * k + 1], force[3 * k + 2]);
    a.rate = Vec3(rate[3 * k], rate[3 * k + 1], rate[3 * k + 2]);
    return a;
  };
  Desired d;
  for (int k = 0; k < samples; ++k) {
    if (k + 1 < samples)
      mpc.step(sample(k + 1), d);
    else
      mpc.finish(d);
    if (k % per == 0) {
      const int i = k / per;
      out.solve_times[i] = mpc.counters().last_solve_time;
      out.solve_cpu_times[i] = mpc.counters().last_solve_cpu_time;
      out.iterations[i] = mpc.counters().last_iterations;
      out.statuses[i] = static_cast<int>(mpc.last_status());
    }
    const WashoutTrace* tr = mpc.trace();
    out.tilt_target(k, 0) = tr->tilt_target[0], out.tilt_target(k, 1) = tr->tilt_target[1];
    out.u.row(k) = d.u.transpose();
    out.u_dot.row(k) = d.u_dot.transpose();
    out.u_ddot.row(k) = d.u_ddot.transpose();
  }
  out.counters = mpc.counters();
}

}  // namespace hexapilot
