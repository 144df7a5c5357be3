// Unknown payloads: the platform's inertial parameters as a linear regression, and three
// augmentations of the computed-torque law that cope with a payload the model does not know
// (docs/adaptive.md has the derivations, defaults and citations).
//
// Regressor. The platform (with its payload) is one rigid body with the 10 standard inertial
// parameters in its body frame (Atkeson, An and Hollerbach 1986),
//     theta = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz],
// c = platform_com, I = platform_inertia + m (|c|^2 1 - c c^T) the inertia about the body origin
// (the parallel-axis theorem: platform_inertia is about the COM). Its share of Eq. 24 is the
// Newton-Euler wrench at the body origin mapped by J = [I 0; 0 E]:
//     M_p a + h_p = [F; E^T N] = Y(u, u_dot, a) theta,
//     F = m (a_lin + g e_z) + alpha x (m c) + omega x (omega x m c),
//     N = I alpha + omega x I omega + (m c) x (a_lin + g e_z),  alpha = E a_ang + E_dot ang_dot,
// so Mbar a + hbar = Y theta + (Mbar - M_p) a + (hbar - h_p), the legs' part known.
//
// Augmentations (each on the CTC or NCT outer loop a = u_ddot_d + Kv e_dot + Kp e):
// - integral: a += Ki z, z = int e dt (a PID outer loop; z is updated at the sample).
// - adaptive (adaptive computed torque, Slotine and Li 1987/1991 in this task-space form):
//     Bbar tau = Mbar_hat a + hbar_hat = Y(u, u_dot, a) theta_hat + (legs' part),
//     theta_hat_dot = P Y(u, u_dot, a)^T s,  s = e_dot + Lambda e,
//   with Kv = Lambda + Ks, Kp = Ks Lambda (per axis; Lambda the slower root of
//   x^2 - kv x + kp, which needs kv^2 >= 4 kp: the paper's Table III gains are critically
//   damped, Lambda = Ks = kv / 2). Lyapunov argument: the closed loop is
//     Mbar s_dot = -Mbar Ks s - Y(u, u_dot, a) theta_tilde,  theta_tilde = theta_hat - theta,
//   and V = 1/2 s^T Mbar s + 1/2 theta_tilde^T P^-1 theta_tilde has, under the law,
//     V_dot = -s^T Mbar Ks s + 1/2 s^T Mbar_dot s,
//   negative (so s -> 0 and e -> 0 by Barbalat; theta_hat bounded) wherever
//   sym(Mbar Ks) > 1/2 Mbar_dot: the law keeps hbar at the measured velocity (the computed-torque
//   form) instead of Slotine and Li's C(u, u_dot) v_r, which would cancel the Mbar_dot term
//   exactly but needs two more reduced-dynamics evaluations a step. The argument is therefore
//   semi-global: it holds while the platform's speed is small against Ks (docs/adaptive.md).
//   Projection: theta_hat is clipped to a box (mass in [mass_min, mass_max], |m c_i| <= m_max r,
//   I_ii in [0, m_max r^2], |I_ij| <= m_max r^2 / 2 for a payload within r of the body origin),
//   then the inertia block is moved to the nearest matrix with eigenvalues >= inertia_floor.
//   Both are projections in the metric P^-1 (P diagonal; the inertia rates' off-diagonal
//   entries are half the diagonal ones, so that the P^-1-norm of the inertia block is its
//   Frobenius norm), so each can only bring theta_hat closer to the true theta when the box
//   holds it: V does not grow by projecting.
// - neuro_fuzzy (adaptive Takagi-Sugeno fuzzy compensation, after Wang 1994): a += f, per axis
//     f_i = xi_i(e_i, e_dot_i)^T phi_i,  phi_i_dot = gamma_i s_i xi_i,  s_i = e_dot_i + lambda_i e_i,
//   xi_i the normalised firing strengths of n x n rules, Gaussian memberships (n centres spread
//   evenly over [-error_range_i, error_range_i] for e_i and [-rate_range_i, rate_range_i] for
//   e_dot_i, standard deviation `width` times the spacing), zero-order consequents phi_i clipped
//   to +-compensation_limit (Wang's projection). The model's Mbar, hbar stay nominal.
//
// The adaptive state (z, theta_hat, phi) is updated at the controller's sample t_k by one
// explicit Euler step of its law over dt, from the errors the controller saw at t_k, and held
// over the step (with hold = false the RK4 stages use the state of t_k). No heap allocation.
#pragma once

#include <array>
#include <string>
#include <utility>

#include "hexapilot/adaptation.hpp"
#include "hexapilot/control.hpp"

namespace hexapilot {

constexpr int kPayloadParameters = 10;
using Vec10 = Eigen::Matrix<double, kPayloadParameters, 1>;
using Mat6x10 = Eigen::Matrix<double, 6, kPayloadParameters>;

// Names of theta's entries, in order ("m", "mc_x", ..., "I_zz").
const char* payload_parameter_name(int i);

// theta of a platform's params (platform_mass, platform_com, platform_inertia).
Vec10 payload_parameters(const Params& p);
// The inverse: platform_mass, platform_com and platform_inertia (about the COM) from theta.
// Throws InvalidParameter if theta's mass is not > 0.
void set_payload_parameters(Params& p, const Vec10& theta);

// Y(u, u_dot, a): the platform's share of Mbar a + hbar is Y theta (see above). config from
// inverse_kinematics at u; a the task acceleration; gravity [m/s^2].
Mat6x10 payload_regressor(const Configuration& config, const Vec6& u_dot, const Vec6& a, double gravity);
// The same from the configuration's rotation R_p and angular-velocity map E alone.
Mat6x10 payload_regressor(const Mat3& R_p, const Mat3& E, const Vec6& u_dot, const Vec6& a, double gravity);

// The legs' known part (Mbar - M_p) a + (hbar - h_p) of a reduced model.
inline Vec6 legs_part(const ReducedDynamics& dyn, const Vec6& a) {
  return (dyn.Mbar - dyn.M_p) * a + (dyn.hbar - dyn.h_p);
}

// A controller's name ("ctc", "nct", "integral_ctc", "integral_nct", "adaptive_ctc",
// "neuro_fuzzy") <-> its outer loop and augmentation. Throws std::invalid_argument otherwise.
struct ControllerSpec {
  ControllerKind kind = ControllerKind::ctc;
  Augmentation augmentation = Augmentation::none;
};
ControllerSpec controller_spec(const std::string& name);
std::string controller_name(const ControllerSpec& spec);

// Genes of an augmentation, after the outer loop's (gene_count(kind)): integral ki1..ki6,
// adaptive rate_mass rate_first_moment rate_inertia, neuro_fuzzy gamma1..gamma6.
int adaptation_gene_count(Augmentation a);
std::string adaptation_gene_name(Augmentation a, int i);
std::pair<double, double> adaptation_gene_bounds(Augmentation a, int i);  // for tuning (docs/adaptive.md)
void adaptation_from_genes(Adaptation& ad, const double* genes);          // sets the genes' fields
void genes_from_adaptation(const Adaptation& ad, double* genes);

// The box of the adaptive law's theta_hat (see above).
void payload_box(const Adaptation& ad, Vec10& theta_min, Vec10& theta_max);

// Throws InvalidParameter naming the field (`where` prefixes it): negative rates, lambda <= 0,
// zero widths or ranges, a box that excludes the model's own theta, the outer loop it cannot
// run on (adaptive and neuro_fuzzy need CTC), kv^2 < 4 kp for the adaptive law, ki >= kv kp.
void validate_adaptation(const Adaptation& ad, const Gains& gains, const Params& model,
                         const std::string& where = "");

// Number of columns of the estimates time series: 0, 6 (z), 10 (theta_hat), 6 (f).
int estimate_count(Augmentation a);

// The augmentation's state in one run (fixed size: no heap allocation).
class AdaptiveState {
 public:
  // Validated ad (the Controller's), the controller's model and gains; the state starts at
  // z = 0, theta_hat = theta(model), phi = 0.
  void reset(const Adaptation& ad, const Gains& gains, const Params& model);
  // The task force Mbar_hat a + hbar_hat at the state the controller sees (e, e_dot), given
  // the outer loop's a = commanded_acceleration(gains, e, e_dot, u_ddot_d). Mbar, hbar, R_p and
  // E are the controller's model's at (u, u_dot). record: remember what the update at this
  // sample needs.
  Vec6 force(const Mat6& Mbar, const Vec6& hbar, const Mat3& R_p, const Mat3& E, const Vec6& u_dot,
             const Vec6& e, const Vec6& e_dot, const Vec6& a, bool record);
  // One Euler step of the law over dt from the recorded sample, then the projection.
  void advance(double dt);
  // The estimates at the current sample (estimate_count(kind) values).
  void estimates(double* out) const;
  const Vec10& theta_hat() const { return theta_hat_; }

 private:
  Vec6 fuzzy(const Vec6& e, const Vec6& e_dot, bool record);
  void project_theta();

  const Adaptation* ad_ = nullptr;
  const Gains* gains_ = nullptr;
  double gravity_ = 9.81;
  Vec6 lambda_ = Vec6::Zero();  // adaptive law's Lambda per axis
  Vec10 theta0_ = Vec10::Zero(), theta_hat_ = Vec10::Zero(), rates_ = Vec10::Zero();
  Vec10 theta_min_ = Vec10::Zero(), theta_max_ = Vec10::Zero();
  Vec10 theta_step_ = Vec10::Zero();  // P Y^T s at the recorded sample
  Vec6 z_ = Vec6::Zero(), e_rec_ = Vec6::Zero(), s_rec_ = Vec6::Zero(), f_ = Vec6::Zero();
  std::array<std::array<double, kMaxMemberships * kMaxMemberships>, 6> phi_{}, xi_rec_{};
};

}  // namespace hexapilot
