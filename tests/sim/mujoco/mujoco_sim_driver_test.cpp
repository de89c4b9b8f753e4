// The `sim` driver plugin honours plant.engine (so `rmc launch` does): on the MuJoCo engine its states equal
// those of rmc::sim::makePlant under the same torques, bit for bit, and they are MuJoCo's, not the rmc
// engine's. No DDS: the plugin is loaded and stepped in process (the multi-process check is the ctest
// dds.lockstep.computed_torque.panda.mujoco).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstring>
#include <string>
#include <vector>

#include "rmc/bridge/driver.hpp"
#include "rmc/bridge/sim_driver_options.hpp"
#include "rmc/bridge/driver_loader.hpp"
#include "rmc/dynamics/gravity.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * 8) == 0;
}

TEST(MujocoSimDriver, StepsTheMujocoPlantOfMakePlantBitForBit) {
  const std::string path = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_adaptive_slotine_li.yaml";
  const std::vector<std::string> overrides = {"plant.engine=mujoco", "plant.friction.viscous=0.3",
                                              "plant.disturbance_torque=[1, -1, 0.5, 0, 0.2, 0, -0.1]",
                                              "plant.disturbance_start_s=0.05"};
  rmc::sim::ScenarioOptions options;
  options.overrides = overrides;
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path, options);
  rmc::sim::Plant reference = rmc::sim::makePlant(scenario);
  ASSERT_EQ(reference.engineKind(), rmc::sim::PlantEngineKind::kMujoco);
  rmc::sim::Scenario on_rmc = scenario;
  on_rmc.plant_engine = rmc::sim::PlantEngineKind::kRmc;
  rmc::sim::Plant rmc_plant = rmc::sim::makePlant(on_rmc);

  rmc::bridge::LoadedDriver driver = rmc::bridge::loadDriver("sim", {std::string(RMC_BINARY_DIR) + "/lib"});
  ASSERT_TRUE(driver);
  rmc::bridge::DriverConfig config;
  config.model = &scenario.controller_model;
  config.period_s = 1.0 / scenario.rate_hz;
  config.options_yaml = rmc::bridge::simDriverOptions(path, overrides);
  ASSERT_EQ(driver->configure(config), rmc::bridge::DriverStatus::kOk) << driver->lastError();
  ASSERT_EQ(driver->activate(), rmc::bridge::DriverStatus::kOk);
  const int n = scenario.controller_model.dof();
  rmc::bridge::DriverState state;
  state.q = state.qd = state.tau_measured = Eigen::VectorXd::Zero(n);
  rmc::dynamics::Data data(scenario.controller_model);
  bool differs_from_rmc = false;
  for (int k = 0; k < 300; ++k) {
    ASSERT_EQ(driver->read(state), rmc::bridge::DriverStatus::kOk) << driver->lastError();
    ASSERT_TRUE(sameBits(state.q, reference.q())) << "k " << k;
    ASSERT_TRUE(sameBits(state.qd, reference.qd())) << "k " << k;
    differs_from_rmc = differs_from_rmc || !sameBits(state.q, rmc_plant.q());
    // The controller's gravity (the payload is unknown to it) plus a ramp.
    Eigen::VectorXd tau = rmc::dynamics::computeGravity(scenario.controller_model, data, state.q);
    tau.array() += 0.01 * k;
    ASSERT_EQ(driver->write(tau), rmc::bridge::DriverStatus::kOk);
    reference.step(tau, config.period_s);
    rmc_plant.step(tau, config.period_s);
  }
  EXPECT_TRUE(differs_from_rmc) << "the driver must step MuJoCo, not the rmc engine";
  EXPECT_EQ(driver->deactivate(), rmc::bridge::DriverStatus::kOk);
}

TEST(MujocoSimDriver, BadEngineIsAConfigurationErrorNamingTheKey) {
  rmc::bridge::LoadedDriver driver = rmc::bridge::loadDriver("sim", {std::string(RMC_BINARY_DIR) + "/lib"});
  const std::string path = std::string(RMC_SOURCE_DIR) + "/config/scenarios/planar2_pd.yaml";
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path);
  rmc::bridge::DriverConfig config;
  config.model = &scenario.controller_model;
  config.period_s = 1e-3;
  config.options_yaml = rmc::bridge::simDriverOptions(path, {"plant.engine=physx"});
  EXPECT_EQ(driver->configure(config), rmc::bridge::DriverStatus::kInvalidConfig);
  EXPECT_NE(driver->lastError().find("plant.engine: expected one of: rmc, mujoco, got \"physx\""),
            std::string::npos)
      << driver->lastError();
}

}  // namespace
