// No heap allocation on the bridge's hot path: SafetySupervisor::cycle / checkCommand / reject / the triggers and
// events, and the sim driver's read / write. The counter replaces malloc for the whole rmc_test_bridge binary
// (this is its only includer); the tests compare counts before and after calls on one thread.
#include <gtest/gtest.h>

#include <limits>
#include <string>

#include "rmc/bridge/driver_loader.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/sim/scenario.hpp"

// Last: it declares the malloc family, which must come after the system headers that declare them too.
#include "allocation_counter.hpp"

namespace {

using rmc::safety::SafetySupervisor;
using rmc::safety::SupervisorConfig;
using rmc::safety::SupervisorEvent;

TEST(BridgeAllocation, SupervisorHotPathDoesNotAllocate) {
  const rmc::dynamics::Model model =
      rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/panda.urdf");
  SupervisorConfig config;
  config.max_torque_rate = 1000.0;
  SafetySupervisor supervisor(model, config);
  Eigen::VectorXd q(7), qd = Eigen::VectorXd::Zero(7), tau(7), command = Eigen::VectorXd::Constant(7, 1.0);
  q << 0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5708, 0.785398;
  Eigen::VectorXd bad_command = command;
  bad_command[3] = std::numeric_limits<double>::quiet_NaN();
  SupervisorEvent event;

  const long before = rmc::test::heapAllocations();
  supervisor.start(q, 0);
  long k = 0;
  auto cycle = [&](const Eigen::VectorXd* c) {
    supervisor.cycle(static_cast<double>(k) * 1e-3, k, q, qd, c, tau);
    ++k;
  };
  for (int i = 0; i < 50; ++i) cycle(nullptr);            // HOLD
  for (int i = 0; i < 50; ++i) cycle(&command);           // ACTIVE
  for (int i = 0; i < 3; ++i) cycle(nullptr);             // timeout -> STOPPING -> HOLD
  cycle(&command);
  supervisor.reject(supervisor.checkCommand(bad_command.data(), 7), k);   // ACTIVE -> STOPPING
  cycle(&bad_command);                                    // refused inside cycle()
  qd[2] = 0.5;
  for (int i = 0; i < 50; ++i) cycle(&command);           // STOPPING (qd held above tolerance)
  qd[2] = 0.0;
  cycle(&command);                                        // -> HOLD
  cycle(&command);                                        // -> ACTIVE
  qd[5] = 3.0;                                            // velocity limit
  cycle(&command);
  qd[5] = 0.0;
  supervisor.livelinessLost(k);
  supervisor.commandDeadlineMissed(k);
  supervisor.requestStop(k);
  supervisor.requestEstop(k);
  cycle(&command);                                        // FAULT
  supervisor.driverError(k, "x");
  supervisor.requestReset(k);
  supervisor.requestEnable(k);
  cycle(&command);
  q[0] = std::numeric_limits<double>::infinity();         // measurement fault
  cycle(&command);
  while (supervisor.popEvent(event)) {
  }
  for (int i = 0; i < 100; ++i) supervisor.reject(supervisor.checkCommand(bad_command.data(), 7), k);   // ring full
  const long after = rmc::test::heapAllocations();
  EXPECT_EQ(after - before, 0) << "heap allocations in the supervisor's hot path";
  EXPECT_GT(supervisor.droppedEvents(), 0);
}

TEST(BridgeAllocation, SimDriverReadWriteDoNotAllocate) {
  const std::string path = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pd.yaml";
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path);
  rmc::bridge::LoadedDriver driver = rmc::bridge::loadDriver("sim", {std::string(RMC_BINARY_DIR) + "/lib"});
  rmc::bridge::DriverConfig config;
  config.model = &scenario.controller_model;
  config.period_s = 1.0 / scenario.rate_hz;
  config.scenario_path = path;
  const long before_configure = rmc::test::heapAllocations();
  ASSERT_EQ(driver->configure(config), rmc::bridge::DriverStatus::kOk) << driver->lastError();
  // The plugin's own mallocs are counted too (it resolves malloc to this executable's replacement).
  EXPECT_GT(rmc::test::heapAllocations() - before_configure, 100);
  ASSERT_EQ(driver->activate(), rmc::bridge::DriverStatus::kOk);
  rmc::bridge::DriverState state;
  state.q = state.qd = state.tau_measured = Eigen::VectorXd::Zero(7);
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(7, 0.5);
  const long before = rmc::test::heapAllocations();
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(driver->read(state), rmc::bridge::DriverStatus::kOk);
    ASSERT_EQ(driver->write(tau), rmc::bridge::DriverStatus::kOk);
  }
  EXPECT_EQ(rmc::test::heapAllocations() - before, 0) << "heap allocations in the sim driver's read / write";
  driver->deactivate();
}

}  // namespace
