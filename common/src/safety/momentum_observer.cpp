#include "rmc/safety/momentum_observer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "rmc/dynamics/gravity.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/dynamics/model_edit.hpp"
#include "rmc/dynamics/momentum.hpp"

namespace rmc::safety {

namespace {
bool allFinite(const Eigen::Ref<const Eigen::VectorXd>& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}
}  // namespace

MomentumObserver::MomentumObserver(const rmc::dynamics::Model& model, const Eigen::VectorXd& gain)
    : model_(model), data_(model_) {
  const int n = model_.dof();
  if (gain.size() != n) {
    throw std::invalid_argument("momentum observer gain: expected " + std::to_string(n) + " values, got " +
                                std::to_string(gain.size()));
  }
  for (int i = 0; i < n; ++i) {
    if (!(std::isfinite(gain[i]) && gain[i] > 0.0)) {
      throw std::invalid_argument("momentum observer gain[" + std::to_string(i) + "] (joint " +
                                  model_.joint_names[static_cast<std::size_t>(i)] +
                                  "): expected a finite number > 0 [1/s], got " + std::to_string(gain[i]));
    }
  }
  gain_ = gain;
  nominal_parameters_ = rmc::dynamics::modelParameters(model_);
  for (Eigen::VectorXd* v :
       {&residual_, &p_previous_, &beta_previous_, &p_, &beta_, &q_previous_, &qd_previous_, &mean_}) {
    *v = Eigen::VectorXd::Zero(n);
  }
}

void MomentumObserver::reset() {
  have_previous_ = false;
  running_ = false;
  residual_.setZero();
}

bool MomentumObserver::setParameters(const Eigen::Ref<const Eigen::VectorXd>& phi) {
  if (phi.size() != 10 * model_.dof() || !allFinite(phi)) return false;
  rmc::dynamics::setModelParameters(model_, phi);
  parameters_changed_ = true;
  return true;
}

void MomentumObserver::useNominalParameters() {
  rmc::dynamics::setModelParameters(model_, nominal_parameters_);
  parameters_changed_ = true;
}

void MomentumObserver::momentumAndBeta(const Eigen::VectorXd& q,
                                       const Eigen::VectorXd& qd,
                                       Eigen::VectorXd& p,
                                       Eigen::VectorXd& beta) {
  rmc::dynamics::computeMomentumAndCoriolisTranspose(model_, data_, q, qd);
  const Eigen::VectorXd& gravity = rmc::dynamics::computeGravity(model_, data_, q);
  p = data_.momentum;
  beta = data_.coriolis_transpose_qd - gravity;
}

const Eigen::VectorXd& MomentumObserver::update(const Eigen::VectorXd& q,
                                                const Eigen::VectorXd& qd,
                                                const Eigen::VectorXd& tau_applied,
                                                double dt) {
  const int n = model_.dof();
  if (q.size() != n || qd.size() != n || tau_applied.size() != n || !allFinite(q) || !allFinite(qd) ||
      !allFinite(tau_applied)) {
    reset();
    return residual_;
  }
  momentumAndBeta(q, qd, p_, beta_);
  if (have_previous_ && std::isfinite(dt) && dt > 0.0) {
    // The previous step under the current parameters: an estimate that changed is not a momentum change.
    if (parameters_changed_) momentumAndBeta(q_previous_, qd_previous_, p_previous_, beta_previous_);
    for (int i = 0; i < n; ++i) {
      mean_[i] = (p_[i] - p_previous_[i]) / dt - tau_applied[i] - 0.5 * (beta_previous_[i] + beta_[i]);
      const double a = std::exp(-gain_[i] * dt);
      residual_[i] = a * residual_[i] + (1.0 - a) * mean_[i];
    }
    running_ = true;
  }
  parameters_changed_ = false;
  have_previous_ = true;
  p_previous_ = p_;
  beta_previous_ = beta_;
  q_previous_ = q;
  qd_previous_ = qd;
  return residual_;
}

}  // namespace rmc::safety
