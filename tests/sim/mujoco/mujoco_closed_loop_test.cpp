// The closed-loop claims of the chapter on the MuJoCo plant engine, each compared with the rmc engine on the
// same scenario (issue 12, part 2): computed torque with the exact model tracks on both and the runs agree;
// PD without gravity compensation settles at the same equilibrium K_p (q_d - q*) = g(q*); the adaptive
// schemes still learn an unknown payload; and the energy balance d(T + U) = qd^T tau dt holds on MuJoCo, with
// its own energies.
//
// Why the engines agree so closely: both integrate with classical RK4 at the same sub-step (period / 4) and
// the same stage times, so what differs is only how each library evaluates the rigid-body dynamics, and those
// agree to round-off (1e-15 relative, mujoco_model_test). In these contracting closed loops round-off does
// not grow: the measured differences of the joint angles are a few ulps (<= 1.4e-12 rad, printed by each
// test). The bounds are 1e-12 rad (1e-9 rad for the adaptive schemes, whose estimates integrate the
// differences), far below the tracking errors they accompany and loose enough for another compiler's
// rounding.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rmc/dynamics/regressor.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/sim/mujoco_plant_engine.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

using rmc::sim::PlantEngineKind;
using rmc::sim::RunRecord;
using rmc::sim::Scenario;

std::string scenarioPath(const std::string& name) {
  return std::string(RMC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml";
}

Scenario load(const std::string& name, PlantEngineKind engine, std::vector<std::string> overrides = {}) {
  rmc::sim::ScenarioOptions options;
  options.overrides = std::move(overrides);
  options.overrides.push_back(std::string("plant.engine=") + rmc::sim::plantEngineName(engine));
  return rmc::sim::loadScenarioFile(scenarioPath(name), options);
}

RunRecord run(const std::string& name,
              PlantEngineKind engine,
              const std::vector<std::string>& overrides = {}) {
  return rmc::sim::runScenario(load(name, engine, overrides));
}

double maxStateDifference(const RunRecord& a, const RunRecord& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    worst = std::max(worst, (a.q[k] - b.q[k]).cwiseAbs().maxCoeff());
  }
  return worst;
}

double maxTrackingError(const RunRecord& r) {
  double worst = 0.0;
  for (std::size_t k = 0; k < r.size(); ++k) worst = std::max(worst, (r.q_d[k] - r.q[k]).norm());
  return worst;
}

double rmsTrackingError(const RunRecord& r, double from_s, double to_s) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r.t[k] < from_s || r.t[k] >= to_s) continue;
    sum += (r.q_d[k] - r.q[k]).squaredNorm();
    ++count;
  }
  return std::sqrt(sum / std::max(count, 1));
}

TEST(MujocoClosedLoop, ComputedTorqueWithTheExactModelTracksOnBothEnginesAndTheRunsAgree) {
  struct Case {
    std::string scenario;
    double max_error;       // [rad] on either engine: the sample-and-hold error of the 1 kHz loop
    double max_difference;  // [rad] between the engines' joint angles over the run
  };
  // Measured: panda max |e| 1.08e-4 rad on both, |q_rmc - q_mujoco| <= 4.4e-16 rad; planar2 1.09e-3 rad and
  // 3.3e-16 rad.
  for (const Case& c :
       {Case{"panda_computed_torque", 2e-4, 1e-12}, Case{"planar2_computed_torque", 2e-3, 1e-12}}) {
    SCOPED_TRACE(c.scenario);
    const RunRecord on_rmc = run(c.scenario, PlantEngineKind::kRmc);
    const RunRecord on_mujoco = run(c.scenario, PlantEngineKind::kMujoco);
    const double difference = maxStateDifference(on_rmc, on_mujoco);
    std::printf("[%s] max |e|: rmc %.3e, mujoco %.3e rad; max |q_rmc - q_mujoco| %.3e rad\n",
                c.scenario.c_str(), maxTrackingError(on_rmc), maxTrackingError(on_mujoco), difference);
    EXPECT_LT(maxTrackingError(on_rmc), c.max_error);
    EXPECT_LT(maxTrackingError(on_mujoco), c.max_error);
    EXPECT_LT((on_mujoco.q_d.back() - on_mujoco.q.back()).norm(), 1e-6)
        << "converged at the end (after 1 s hold)";
    EXPECT_LT(difference, c.max_difference);
  }
}

// PD without gravity compensation (9)-(11) does not reach q_d: it settles where the spring balances gravity,
// K_p (q_d - q*) = g(q*). Both engines settle at the same q*, and q* satisfies the equilibrium with MuJoCo's
// gravity torque.
TEST(MujocoClosedLoop, PdWithoutGravityCompensationSettlesAtTheSameEquilibriumOnBothEngines) {
  for (const std::string scenario : {"panda_pd", "planar2_pd"}) {
    SCOPED_TRACE(scenario);
    const std::vector<std::string> longer = {"duration_s=6"};
    // The plants alone: without the supervisor, whose tracking-error limit stops this law's offset (a
    // protective stop holds q_d with gravity compensated, tests/sim/safety).
    rmc::sim::RunOptions unsupervised;
    unsupervised.supervised = false;
    const RunRecord on_rmc = rmc::sim::runScenario(load(scenario, PlantEngineKind::kRmc, longer), unsupervised);
    const Scenario mujoco_scenario = load(scenario, PlantEngineKind::kMujoco, longer);
    const RunRecord on_mujoco = rmc::sim::runScenario(mujoco_scenario, unsupervised);
    const Eigen::VectorXd& q_star = on_mujoco.q.back();
    const Eigen::VectorXd& q_d = on_mujoco.q_d.back();
    const Eigen::VectorXd kp = mujoco_scenario.gains.vector("kp");
    rmc::sim::Plant plant = rmc::sim::makePlant(mujoco_scenario);
    auto& engine = dynamic_cast<rmc::sim::MujocoPlantEngine&>(plant.engine());
    const Eigen::VectorXd g = engine.bias(q_star, Eigen::VectorXd::Zero(q_star.size()));
    const Eigen::VectorXd residual = kp.cwiseProduct(q_d - q_star) - g;
    const double difference = (on_rmc.q.back() - q_star).cwiseAbs().maxCoeff();
    std::printf(
        "[%s] offset |q_d - q*| %.3e rad, |qd| %.2e rad/s, |K_p (q_d - q*) - g(q*)| %.2e N m, "
        "|q*_rmc - q*_mujoco| %.2e rad\n",
        scenario.c_str(), (q_d - q_star).norm(), on_mujoco.qd.back().norm(), residual.norm(), difference);
    EXPECT_GT((q_d - q_star).norm(), 1e-3) << "gravity must leave an offset";
    EXPECT_LT(on_mujoco.qd.back().norm(), 1e-6) << "settled";
    EXPECT_LT(residual.norm(), 1e-6 * std::max(1.0, g.norm()));
    EXPECT_LT(difference, 1e-12);
  }
}

// |Y(q, qd, qd, qdd) phi_hat - tau_mujoco(q, qd, qdd)| / |tau_mujoco| over [from, to): how well the estimate
// predicts the torque MuJoCo's model of the plant (with the payload) needs along the run.
double predictionError(const Scenario& scenario,
                       rmc::sim::MujocoPlantEngine& engine,
                       const RunRecord& r,
                       double from_s,
                       double to_s) {
  const rmc::dynamics::Model& model = scenario.controller_model;
  rmc::dynamics::Data data(model);
  double error = 0.0, norm = 0.0;
  for (std::size_t k = 0; k < r.size(); k += 20) {
    if (r.t[k] < from_s || r.t[k] >= to_s) continue;
    const Eigen::MatrixXd& Y =
        rmc::dynamics::computeRegressor(model, data, r.q[k], r.qd[k], r.qd[k], r.qdd_d[k]);
    const Eigen::VectorXd tau = engine.inverseDynamics(r.q[k], r.qd[k], r.qdd_d[k]);
    error += (Y * r.phi_hat[k] - tau).squaredNorm();
    norm += tau.squaredNorm();
  }
  return std::sqrt(error / norm);
}

// The 2 kg payload at the panda's TCP is unknown to every controller. On MuJoCo, the adaptive schemes drive
// the tracking error far below that of the (non-adaptive) computed torque on the same nominal model, the
// error keeps falling, and Y phi_hat approaches the torque of MuJoCo's plant. Same cases and bounds as the
// rmc-engine test AdaptiveSchemes.PandaLearnsAnUnknownPayloadWhereComputedTorqueKeepsAnError.
TEST(MujocoClosedLoop, AdaptiveSchemesLearnAnUnknownPayloadOnMujoco) {
  constexpr double kDuration = 8.0;
  const std::string scenario = "panda_adaptive_slotine_li";
  const std::vector<std::string> longer = {"duration_s=8"};
  const RunRecord computed_torque =
      run(scenario, PlantEngineKind::kMujoco, {"duration_s=8", "controller={scheme: computed_torque}"});
  const double ct_error = rmsTrackingError(computed_torque, kDuration - 2.0, kDuration);
  EXPECT_GT(ct_error, 0.01) << "the payload must matter for the non-adaptive law";
  struct Case {
    std::string controller;
    double max_ratio_to_computed_torque;
  };
  const std::vector<Case> cases{
      {"{scheme: adaptive_slotine_li}", 0.1},
      {"{scheme: adaptive_passivity, k_integral: 5}", 0.1},
      {"{scheme: adaptive_computed_torque, phi_box_fraction: 2}", 0.25},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.controller);
    const Scenario s =
        load(scenario, PlantEngineKind::kMujoco, {"duration_s=8", "controller=" + c.controller});
    const RunRecord on_mujoco = rmc::sim::runScenario(s);
    rmc::sim::Plant plant = rmc::sim::makePlant(s);
    auto& engine = dynamic_cast<rmc::sim::MujocoPlantEngine&>(plant.engine());
    const double first_error = rmsTrackingError(on_mujoco, 0.0, 2.0);
    const double final_error = rmsTrackingError(on_mujoco, kDuration - 2.0, kDuration);
    const double first_prediction = predictionError(s, engine, on_mujoco, 0.2, 1.2);
    const double final_prediction = predictionError(s, engine, on_mujoco, kDuration - 1.0, kDuration);
    const RunRecord on_rmc = rmc::sim::runScenario(
        load(scenario, PlantEngineKind::kRmc, {"duration_s=8", "controller=" + c.controller}));
    const double difference = maxStateDifference(on_rmc, on_mujoco);
    std::printf(
        "[%s] mujoco: rms |e| first 2 s %.3g, last 2 s %.3g (computed torque %.3g); "
        "|Y phi_hat - tau_mujoco|/|tau_mujoco| %.3g -> %.3g; rmc: last 2 s %.3g; max |q_rmc - q_mujoco| "
        "%.2e rad\n",
        c.controller.c_str(), first_error, final_error, ct_error, first_prediction, final_prediction,
        rmsTrackingError(on_rmc, kDuration - 2.0, kDuration), difference);
    EXPECT_LT(final_error, c.max_ratio_to_computed_torque * ct_error);
    EXPECT_LT(final_error, 0.6 * first_error) << "the tracking error must keep falling";
    EXPECT_LT(final_prediction, 0.5 * first_prediction) << "Y phi_hat must approach MuJoCo's torque";
    EXPECT_LT(difference, 1e-9);
  }
}

struct EnergyCheck {
  double work = 0.0;            // max_k |W_k|
  double worst_residual = 0.0;  // max_k |E_k - E_0 - W_k + D_k|
};

// E_k = T + U from MuJoCo (mj_energyVel, mj_energyPos) at every recorded state; W_k = sum_j tau_j^T (q_j+1 -
// q_j) is the exact work of the held torque; D_k = int qd^T B qd dt (trapezoid) the energy the viscous
// friction B takes out.
EnergyCheck energyBalance(const Scenario& s, const RunRecord& r) {
  rmc::sim::Plant plant = rmc::sim::makePlant(s);
  auto& engine = dynamic_cast<rmc::sim::MujocoPlantEngine&>(plant.engine());
  const double dt = 1.0 / s.rate_hz;
  const auto energy = [&](std::size_t k) {
    return engine.kineticEnergy(r.q[k], r.qd[k]) + engine.potentialEnergy(r.q[k]);
  };
  const auto dissipation = [&](std::size_t k) {
    return r.qd[k].dot(s.viscous_friction.cwiseProduct(r.qd[k]));
  };
  EnergyCheck check;
  const double e0 = energy(0);
  double work = 0.0, dissipated = 0.0;
  for (std::size_t k = 1; k < r.size(); ++k) {
    work += r.tau[k - 1].dot(r.q[k] - r.q[k - 1]);
    dissipated += 0.5 * dt * (dissipation(k - 1) + dissipation(k));
    check.work = std::max(check.work, std::abs(work));
    check.worst_residual = std::max(check.worst_residual, std::abs(energy(k) - e0 - work + dissipated));
  }
  return check;
}

TEST(MujocoClosedLoop, EnergyBalanceOnMujoco) {
  // Frictionless: only the RK4 error remains (O(h^4)).
  {
    const Scenario s = load("panda_computed_torque", PlantEngineKind::kMujoco);
    const EnergyCheck check = energyBalance(s, rmc::sim::runScenario(s));
    std::printf("[frictionless] max |W| %.4g J, max |dE - W| %.3e J\n", check.work, check.worst_residual);
    EXPECT_GT(check.work, 1.0);
    EXPECT_LT(check.worst_residual, 1e-10 * check.work);
  }
  // With viscous friction mapped onto MuJoCo, the missing energy is what the friction dissipated (the
  // trapezoid's O(dt^2) error bounds the residual).
  {
    const Scenario s =
        load("panda_computed_torque", PlantEngineKind::kMujoco, {"plant.friction.viscous=0.5"});
    const EnergyCheck check = energyBalance(s, rmc::sim::runScenario(s));
    std::printf("[viscous 0.5] max |W| %.4g J, max |dE - W + D| %.3e J\n", check.work, check.worst_residual);
    EXPECT_LT(check.worst_residual, 1e-6 * check.work);
  }
}

// Everything rmc's plant adds to the rigid-body dynamics (viscous and smoothed Coulomb friction, the
// disturbance step) goes through MuJoCo's passive-force callback at every RK4 stage: the runs agree as
// closely as the frictionless ones. The Coulomb levels keep the smoothed friction non-stiff for RK4 at
// h = 0.25 ms: its slope coulomb / coulomb_velocity over the joint's inertia, times h, stays within RK4's
// stability limit (2.8). With 1 N m on the panda the stick phases are stiff, RK4 chatters there on both
// engines and round-off decides: the runs then differ by 5e-4 rad (docs/sim.md "Plant engines").
TEST(MujocoClosedLoop, FrictionAndDisturbanceStepMatchTheRmcEngine) {
  struct Case {
    std::string scenario;
    std::vector<std::string> overrides;
    double max_difference;
  };
  const std::vector<Case> cases{
      {"planar2_pid",
       {"plant.friction.viscous=0.05", "plant.friction.coulomb=0.02", "plant.disturbance_torque=[0.1,-0.05]",
        "plant.disturbance_start_s=0.5"},
       1e-12},
      {"panda_dob",
       {"plant.friction.viscous=[0.5,0.5,0.5,0.5,0.2,0.2,0.2]",
        "plant.friction.coulomb=[0.1,0.1,0.1,0.1,0.02,0.02,0.02]"},
       1e-12},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.scenario);
    const RunRecord on_rmc = run(c.scenario, PlantEngineKind::kRmc, c.overrides);
    const RunRecord on_mujoco = run(c.scenario, PlantEngineKind::kMujoco, c.overrides);
    const RunRecord frictionless = run(c.scenario, PlantEngineKind::kMujoco);
    const double difference = maxStateDifference(on_rmc, on_mujoco);
    const double effect = maxStateDifference(frictionless, on_mujoco);
    std::printf("[%s] max |q_rmc - q_mujoco| %.3e rad; the friction and disturbance change q by %.3e rad\n",
                c.scenario.c_str(), difference, effect);
    EXPECT_GT(effect, 1e3 * c.max_difference) << "the friction and disturbance must matter";
    EXPECT_LT(difference, c.max_difference);
  }
}

}  // namespace
