// Generalized-momentum observer of the external joint torques (De Luca & Mattone 2005; Haddadin, De Luca &
// Albu-Schaeffer 2017, "Robot collisions: a survey on detection, isolation, and identification", §4).
//
// With p = M(q) qd, Lagrange's equations M qdd + C qd + g = tau + tau_ext and Mdot = C + C^T give
//   dp/dt = tau + C^T(q, qd) qd - g(q) + tau_ext,
// so tau_ext is what the measured momentum change does not explain. The continuous observer
//   r(t) = K_O ( p(t) - p(0) - integral_0^t (tau + C^T qd - g + r) ds )
// has dr/dt = K_O (tau_ext - r): each r_i is tau_ext,i through a first-order low pass of bandwidth K_O,i,
// with no joint acceleration needed. Discrete form used here, exact for the zero-order-hold torque of a
// control period:
//   m_k = (p_k - p_{k-1}) / T - tau_{k-1} - (beta_{k-1} + beta_k) / 2,    beta = C^T qd - g   (trapezoid)
//   r_k = a r_{k-1} + (1 - a) m_k,                                       a_i = exp(-K_O,i T)
// m_k is the mean external torque over [t_{k-1}, t_k]; r_k is its first-order filter (the continuous
// observer's step response, and stable for every K_O T, unlike a forward-Euler integral). p and beta come
// from one O(n) pass (rmc::dynamics::computeMomentumAndCoriolisTranspose) plus the gravity pass.
//
// Everything the model does not know lands in r: a collision, but also an unmodelled payload, friction, or an
// error in the inertial parameters. Where the control scheme adapts, setParameters(phi_hat) makes the
// observer use the current estimate (p_{k-1}, beta_{k-1} are recomputed with the new parameters, so a
// parameter change is not mistaken for a momentum change). No allocation after construction.
#pragma once

#include <Eigen/Core>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::safety {

class MomentumObserver {
 public:
  // `gain`: K_O per joint [1/s], finite and > 0 (std::invalid_argument otherwise, naming the joint). The
  // model is copied: its inertial parameters may be replaced by setParameters().
  MomentumObserver(const rmc::dynamics::Model& model, const Eigen::VectorXd& gain);

  int dof() const { return model_.dof(); }
  // The next update() restarts the observer: it only records p and beta (r = 0).
  void reset();
  // The inertial parameters the observer uses (10 n, regressor column order, e.g. an adaptive scheme's
  // phi_hat). Returns false (parameters unchanged) for a wrong size or a non-finite element.
  bool setParameters(const Eigen::Ref<const Eigen::VectorXd>& phi);
  // Back to the parameters of the model given at construction.
  void useNominalParameters();

  // One step: q_k, qd_k measured at t_k, `tau_applied` the torque applied over [t_{k-1}, t_k), `dt` = t_k -
  // t_{k-1} > 0. Returns r_k [N m]. A non-finite or wrong-size input resets the observer (r = 0 until two
  // valid steps).
  const Eigen::VectorXd& update(const Eigen::VectorXd& q,
                                const Eigen::VectorXd& qd,
                                const Eigen::VectorXd& tau_applied,
                                double dt);
  const Eigen::VectorXd& residual() const { return residual_; }
  // True once r has been computed from two consecutive valid steps since the last reset.
  bool running() const { return running_; }

 private:
  void momentumAndBeta(const Eigen::VectorXd& q,
                       const Eigen::VectorXd& qd,
                       Eigen::VectorXd& p,
                       Eigen::VectorXd& beta);

  rmc::dynamics::Model model_;
  rmc::dynamics::Data data_;
  Eigen::VectorXd nominal_parameters_;
  Eigen::VectorXd gain_;
  Eigen::VectorXd residual_, p_previous_, beta_previous_, p_, beta_, q_previous_, qd_previous_, mean_;
  bool have_previous_ = false, running_ = false, parameters_changed_ = false;
};

}  // namespace rmc::safety
