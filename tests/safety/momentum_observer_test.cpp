// The momentum observer against known external torques: the plant's disturbance_torque (a step at a known
// time, unknown to the controller's model) in closed loop on the real panda URDF. Deterministic: the run
// record of an unsupervised closed loop feeds the observer exactly as the supervisor does (q_k, qd_k,
// tau_{k-1}).
#include "rmc/safety/momentum_observer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <string>

#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

using rmc::safety::MomentumObserver;

rmc::sim::Scenario loadScenario(const std::string& name, const std::vector<std::string>& sets = {}) {
  rmc::sim::ScenarioOptions options;
  options.overrides = sets;
  return rmc::sim::loadScenarioFile(std::string(RMC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml",
                                    options);
}

// Residuals r_k over a run record, observer on `model` (or with `phi` when given).
std::vector<Eigen::VectorXd> residuals(const rmc::sim::RunRecord& record,
                                       const rmc::dynamics::Model& model,
                                       double gain,
                                       const Eigen::VectorXd& phi = {}) {
  MomentumObserver observer(model, Eigen::VectorXd::Constant(model.dof(), gain));
  if (phi.size()) {
    EXPECT_TRUE(observer.setParameters(phi));
  }
  std::vector<Eigen::VectorXd> r;
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(model.dof());
  for (std::size_t k = 0; k < record.size(); ++k) {
    const double dt = k == 0 ? 0.0 : record.t[k] - record.t[k - 1];
    r.push_back(observer.update(record.q[k], record.qd[k], tau_previous, dt));
    tau_previous = record.tau[k];
  }
  return r;
}

double maxAbs(const std::vector<Eigen::VectorXd>& r, std::size_t from = 0, std::size_t to = SIZE_MAX) {
  double m = 0.0;
  for (std::size_t k = from; k < r.size() && k < to; ++k) m = std::max(m, r[k].cwiseAbs().maxCoeff());
  return m;
}

TEST(MomentumObserver, ExactModelWithoutExternalTorqueGivesAZeroResidual) {
  // Quintic motion at up to 0.3 rad/s; plant = controller's model.
  const rmc::sim::Scenario s = loadScenario("panda_computed_torque");
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  const std::vector<Eigen::VectorXd> r = residuals(record, s.controller_model, 100.0);
  const double worst = maxAbs(r);
  std::cout << "exact model, quintic: max |r| = " << worst << " N m\n";
  EXPECT_LT(worst, 1e-3);  // discretisation error of the trapezoid only
}

// A 30 N m step on panda_joint2 (index 1) at t = 1 s during a computed-torque motion.
TEST(MomentumObserver, StepDisturbanceIsEstimatedOnItsJointWithTheFilterTimeConstant) {
  const rmc::sim::Scenario s =
      loadScenario("panda_computed_torque",
                   {"plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]", "plant.disturbance_start_s=1"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  const double gain = 100.0;
  const std::vector<Eigen::VectorXd> r = residuals(record, s.controller_model, gain);
  // The plant applies d for t >= 1 s: over [t_1000, t_1001) in full, and already in the last RK4 evaluation
  // (t = 1 s) of [t_999, t_1000): a mean of 30 / 24 N m there. r_k filters the mean of [t_{k-1}, t_k).
  const std::size_t onset = 1000;
  EXPECT_LT(maxAbs(r, 0, onset), 1e-3) << "before the disturbance";
  const double a = std::exp(-gain * 1e-3);
  double expected = 0.0;
  for (std::size_t k = onset; k <= onset + 40; ++k) {
    expected = a * expected + (1.0 - a) * (k == onset ? 30.0 / 24.0 : 30.0);
    EXPECT_NEAR(r[k][1], expected, 1e-3) << "k " << k;
  }
  std::size_t detected = 0;
  for (std::size_t k = onset; k < r.size() && !detected; ++k)
    if (r[k][1] > 10.0) detected = k;
  ASSERT_GT(detected, onset);
  // First order: above 10 N m after ln(1.5) / K_O = 4.05 ms, i.e. in the 5th sample after the onset.
  const double detection_ms = static_cast<double>(detected - onset) * 1e3 / s.rate_hz;
  std::cout << "30 N m step, K_O = 100/s: |r| > 10 N m after " << detection_ms << " ms\n";
  EXPECT_EQ(detected - onset, 5u);
  // Settled: the estimate is the disturbance, on its joint only.
  for (std::size_t k = onset + 150; k < r.size(); ++k) {  // e^-15 of the step left
    EXPECT_NEAR(r[k][1], 30.0, 1e-3) << "k " << k;
    for (int i : {0, 2, 3, 4, 5, 6}) EXPECT_LT(std::abs(r[k][i]), 1e-3) << "k " << k << " joint " << i;
  }
}

// The observer's gain sets its bandwidth; a slower observer is proportionally slower.
TEST(MomentumObserver, DetectionTimeScalesWithOneOverTheGain) {
  const rmc::sim::Scenario s =
      loadScenario("panda_computed_torque",
                   {"plant.disturbance_torque=[0, 0, 0, 0, 0, 5, 0]", "plant.disturbance_start_s=0.5"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  for (const double gain : {25.0, 50.0, 200.0}) {
    const std::vector<Eigen::VectorXd> r = residuals(record, s.controller_model, gain);
    std::size_t k63 = 0;  // one time constant: 63.2 %
    for (std::size_t k = 500; k < r.size() && !k63; ++k) {
      if (r[k][5] >= 5.0 * (1.0 - std::exp(-1.0))) k63 = k;
    }
    ASSERT_GT(k63, 500u);
    EXPECT_NEAR(static_cast<double>(k63 - 500) * 1e-3, 1.0 / gain, 1.5e-3) << "K_O " << gain;
  }
}

// An unmodelled payload is an external torque to the observer; with the plant's true parameters (what an
// adaptive scheme's phi_hat tends to) the residual vanishes.
TEST(MomentumObserver, PayloadAppearsInTheResidualUnlessTheParametersIncludeIt) {
  const rmc::sim::Scenario s = loadScenario("panda_pick_and_place", {"duration_s=3"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  const double nominal = maxAbs(residuals(record, s.controller_model, 100.0), 50);
  const double exact =
      maxAbs(residuals(record, s.controller_model, 100.0, rmc::dynamics::modelParameters(s.plant_model)), 50);
  std::cout << "2 kg unknown payload, pick and place: max |r| nominal model " << nominal
            << " N m, with the true parameters " << exact << " N m\n";
  EXPECT_GT(nominal, 5.0);
  EXPECT_LT(exact, 1e-3);
}

// Where the scheme adapts, the observer uses the current estimate phi_hat (estimate_{k-1} at step k, as the
// control law): the residual of the unknown payload shrinks as phi_hat learns it.
TEST(MomentumObserver, AdaptiveEstimateShrinksThePayloadResidual) {
  for (const char* name : {"panda_pick_and_place", "panda_adaptive_slotine_li", "panda_adaptive_passivity"}) {
    const rmc::sim::Scenario s = loadScenario(name);
    const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
    ASSERT_EQ(record.phi_hat.front().size(), 70) << name;
    MomentumObserver observer(s.controller_model, Eigen::VectorXd::Constant(7, 100.0));
    Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(7);
    Eigen::VectorXd worst_nominal = Eigen::VectorXd::Zero(7), worst_adaptive = worst_nominal;
    const std::vector<Eigen::VectorXd> nominal = residuals(record, s.controller_model, 100.0);
    double late_nominal = 0.0, late_adaptive = 0.0;
    for (std::size_t k = 0; k < record.size(); ++k) {
      if (k > 0) {
        ASSERT_TRUE(observer.setParameters(record.phi_hat[k - 1]));
      }
      const Eigen::VectorXd& r = observer.update(record.q[k], record.qd[k], tau_previous, k ? 1e-3 : 0.0);
      tau_previous = record.tau[k];
      if (k < 50) continue;
      worst_adaptive = worst_adaptive.cwiseMax(r.cwiseAbs());
      worst_nominal = worst_nominal.cwiseMax(nominal[k].cwiseAbs());
      if (record.t[k] > record.t.back() - 1.0) {
        late_adaptive = std::max(late_adaptive, r.cwiseAbs().maxCoeff());
        late_nominal = std::max(late_nominal, nominal[k].cwiseAbs().maxCoeff());
      }
    }
    std::cout << name << ": max |r_i| per joint, nominal model [" << worst_nominal.transpose()
              << "] N m, phi_hat [" << worst_adaptive.transpose() << "] N m; last second " << late_nominal
              << " vs " << late_adaptive << " N m\n";
    EXPECT_LT(late_adaptive, late_nominal) << name;
  }
}

TEST(MomentumObserver, AParameterChangeIsNotAMomentumChange) {
  const rmc::sim::Scenario s = loadScenario("panda_pick_and_place", {"duration_s=2"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  const Eigen::VectorXd truth = rmc::dynamics::modelParameters(s.plant_model);
  MomentumObserver observer(s.controller_model, Eigen::VectorXd::Constant(7, 100.0));
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(7);
  for (std::size_t k = 0; k < record.size(); ++k) {
    if (k == 1000) {
      ASSERT_TRUE(observer.setParameters(truth));  // mid-motion, at full speed
    }
    const double dt = k == 0 ? 0.0 : 1e-3;
    const Eigen::VectorXd before = observer.residual();
    const Eigen::VectorXd& r = observer.update(record.q[k], record.qd[k], tau_previous, dt);
    if (k >= 1000) {
      // r moves from the payload's torque towards 0 by the filter alone: never beyond either.
      for (int i = 0; i < 7; ++i) {
        EXPECT_LE(std::abs(r[i]), std::abs(before[i]) + 1e-3) << "k " << k << " joint " << i;
      }
    }
    tau_previous = record.tau[k];
  }
  EXPECT_LT(observer.residual().cwiseAbs().maxCoeff(), 1e-3);
}

TEST(MomentumObserver, BadInputResetsAndBadGainsNameTheJoint) {
  const rmc::sim::Scenario s = loadScenario("panda_computed_torque");
  MomentumObserver observer(s.controller_model, Eigen::VectorXd::Constant(7, 100.0));
  Eigen::VectorXd q = s.initial_q, qd = Eigen::VectorXd::Zero(7), tau = Eigen::VectorXd::Constant(7, 1.0);
  observer.update(q, qd, tau, 1e-3);
  EXPECT_FALSE(observer.running());
  observer.update(q, qd, tau, 1e-3);
  EXPECT_TRUE(observer.running());
  EXPECT_GT(observer.residual().cwiseAbs().maxCoeff(), 0.0);  // the torque is not balancing gravity
  qd[3] = std::numeric_limits<double>::quiet_NaN();
  observer.update(q, qd, tau, 1e-3);
  EXPECT_FALSE(observer.running());
  EXPECT_EQ(observer.residual(), Eigen::VectorXd::Zero(7));
  EXPECT_FALSE(observer.setParameters(Eigen::VectorXd::Zero(3)));
  Eigen::VectorXd gain = Eigen::VectorXd::Constant(7, 100.0);
  gain[4] = 0.0;
  try {
    MomentumObserver bad(s.controller_model, gain);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gain[4] (joint panda_joint5)"), std::string::npos) << e.what();
  }
}

}  // namespace
