#include "rmc/sim/rmc_plant_engine.hpp"

#include <cmath>

#include "rmc/dynamics/aba.hpp"
#include "rmc/dynamics/data.hpp"

namespace rmc::sim {

namespace {

class RmcPlantEngine final : public PlantEngine {
 public:
  RmcPlantEngine(const rmc::dynamics::Model& model, const PlantOptions& options)
      : model_(model), data_(model_), options_(options) {
    const int n = model_.dof();
    for (Eigen::VectorXd* v : {&total_, &disturbance_, &k1q_, &k1v_, &k2q_, &k2v_, &k3q_, &k3v_, &k4q_, &k4v_,
                               &q_tmp_, &qd_tmp_}) {
      *v = Eigen::VectorXd::Zero(n);
    }
  }
  // Data is a workspace of its model: a copy gets a fresh one of its own.
  RmcPlantEngine(const RmcPlantEngine& other) : RmcPlantEngine(other.model_, other.options_) {}

  PlantEngineKind kind() const override { return PlantEngineKind::kRmc; }
  std::unique_ptr<PlantEngine> clone() const override { return std::make_unique<RmcPlantEngine>(*this); }

  void advance(double time,
               double dt,
               const Eigen::VectorXd& applied,
               Eigen::VectorXd& q,
               Eigen::VectorXd& qd) override {
    applied_ = &applied;
    const double h = dt / options_.substeps;
    for (int s = 0; s < options_.substeps; ++s) {
      const double t = time + s * h;
      k1q_ = qd;
      acceleration(t, q, qd, k1v_);
      q_tmp_ = q + 0.5 * h * k1q_;
      qd_tmp_ = qd + 0.5 * h * k1v_;
      k2q_ = qd_tmp_;
      acceleration(t + 0.5 * h, q_tmp_, qd_tmp_, k2v_);
      q_tmp_ = q + 0.5 * h * k2q_;
      qd_tmp_ = qd + 0.5 * h * k2v_;
      k3q_ = qd_tmp_;
      acceleration(t + 0.5 * h, q_tmp_, qd_tmp_, k3v_);
      q_tmp_ = q + h * k3q_;
      qd_tmp_ = qd + h * k3v_;
      k4q_ = qd_tmp_;
      acceleration(t + h, q_tmp_, qd_tmp_, k4v_);
      q += (h / 6.0) * (k1q_ + 2.0 * k2q_ + 2.0 * k3q_ + k4q_);
      qd += (h / 6.0) * (k1v_ + 2.0 * k2v_ + 2.0 * k3v_ + k4v_);
    }
    applied_ = nullptr;
  }

 private:
  const Eigen::VectorXd& disturbanceAt(double t) {
    if (t >= options_.disturbance_start_s) {
      disturbance_ = options_.disturbance_torque;
    } else {
      disturbance_.setZero();
    }
    return disturbance_;
  }

  void acceleration(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, Eigen::VectorXd& qdd) {
    total_ = *applied_ + disturbanceAt(t);
    for (Eigen::Index i = 0; i < qd.size(); ++i) {
      total_[i] -= options_.viscous_friction[i] * qd[i] +
                   options_.coulomb_friction[i] * std::tanh(qd[i] / options_.coulomb_velocity);
    }
    qdd = rmc::dynamics::aba(model_, data_, q, qd, total_);
  }

  rmc::dynamics::Model model_;
  rmc::dynamics::Data data_;
  PlantOptions options_;
  const Eigen::VectorXd* applied_ = nullptr;  // during advance()
  Eigen::VectorXd total_, disturbance_;
  Eigen::VectorXd k1q_, k1v_, k2q_, k2v_, k3q_, k3v_, k4q_, k4v_, q_tmp_, qd_tmp_;
};

}  // namespace

std::unique_ptr<PlantEngine> makeRmcPlantEngine(const rmc::dynamics::Model& model,
                                                const PlantOptions& options) {
  return std::make_unique<RmcPlantEngine>(model, options);
}

}  // namespace rmc::sim
