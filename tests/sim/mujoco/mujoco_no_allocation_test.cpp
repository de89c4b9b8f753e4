// Plant::step on the MuJoCo engine touches no heap after the plant is built: MuJoCo's mj_step works in the
// preallocated mjData arena, and the friction/disturbance callback uses the engine's options only. Every
// malloc of the process is counted (allocation_counter.hpp), MuJoCo's own included.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "allocation_counter.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

TEST(MujocoNoAllocation, PlantStepWithFrictionDisturbanceAndPayload) {
  for (const std::string name : {"panda_adaptive_slotine_li", "planar2_pid"}) {
    SCOPED_TRACE(name);
    rmc::sim::ScenarioOptions options;
    options.overrides = {"plant.engine=mujoco", "plant.friction.viscous=0.1", "plant.friction.coulomb=0.05",
                         "plant.disturbance_torque=0.2", "plant.disturbance_start_s=0.002"};
    const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(
        std::string(RMC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml", options);
    rmc::sim::Plant plant = rmc::sim::makePlant(scenario);
    ASSERT_EQ(plant.engineKind(), rmc::sim::PlantEngineKind::kMujoco);
    const Eigen::VectorXd tau = Eigen::VectorXd::Constant(plant.model().dof(), 0.5);
    plant.step(tau, 1e-3);
    const long before = rmc::test::heapAllocations();
    for (int k = 0; k < 20; ++k) plant.step(tau, 1e-3);
    EXPECT_EQ(rmc::test::heapAllocations() - before, 0);
    EXPECT_TRUE(plant.q().allFinite());
  }
}

TEST(MujocoNoAllocation, CounterSeesMujocoAllocations) {
  rmc::sim::ScenarioOptions options;
  options.overrides = {"plant.engine=mujoco"};
  const long before = rmc::test::heapAllocations();
  const rmc::sim::Scenario scenario =
      rmc::sim::loadScenarioFile(std::string(RMC_SOURCE_DIR) + "/config/scenarios/planar2_pid.yaml", options);
  rmc::sim::Plant plant = rmc::sim::makePlant(scenario);  // mj_loadXML, mj_makeData: malloc
  EXPECT_GT(rmc::test::heapAllocations() - before, 0);
}

}  // namespace
