// No heap allocation on the bridge's hot path: SafetySupervisor::cycle / checkCommand / reject / the triggers and
// events, and the sim driver's read / write. The counter replaces malloc for the whole rmc_test_bridge binary
// (this is its only includer); the tests compare counts before and after calls on one thread.
#include <gtest/gtest.h>

#include <array>
#include <limits>
#include <string>

#include "rmc/bridge/driver_loader.hpp"
#include "rmc/bridge/sim_driver_options.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/dynamics/gravity.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/safety/black_box.hpp"
#include "rmc/safety/momentum_observer.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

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
  for (int i = 0; i < 3; ++i) cycle(nullptr);             // command deadline: no command for > command_timeout_s
                                                          // in cycle() (the bridge's path) -> STOPPING -> HOLD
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

// Every check of the `safety:` settings on (collision, braking distance, tracking error, setpoint clamp), the
// parameter estimate as input, and a black box attached: stops, events and dumps without a heap allocation.
TEST(BridgeAllocation, SupervisorWithEverySafetyCheckAndTheBlackBoxDoesNotAllocate) {
  const rmc::dynamics::Model model =
      rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/panda.urdf");
  SupervisorConfig config;
  config.max_torque_rate = 1000.0;
  config.collision_detection = true;
  config.collision_threshold = Eigen::VectorXd::Constant(7, 5.0);
  config.max_tracking_error = Eigen::VectorXd::Constant(7, 0.2);
  config.braking_distance_check = true;
  config.clamp_setpoints = true;
  config.limit_margin = Eigen::VectorXd::Constant(7, 0.01);
  SafetySupervisor supervisor(model, config);
  rmc::safety::BlackBoxConfig box_config;
  box_config.directory = ::testing::TempDir() + "rmc_allocation_black_box";
  box_config.pre_s = 0.05;
  rmc::safety::BlackBox box(7, box_config);
  supervisor.attachBlackBox(&box);
  const Eigen::VectorXd phi = rmc::dynamics::modelParameters(model);
  Eigen::VectorXd q(7), qd = Eigen::VectorXd::Zero(7), tau(7);
  q << 0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5708, 0.785398;
  // At rest the gravity torque is what the robot needs: the observer sees no external torque with it.
  rmc::dynamics::Data data(model);
  const Eigen::VectorXd gravity = rmc::dynamics::computeGravity(model, data, q);
  Eigen::VectorXd command = gravity, pushed = gravity;
  pushed[0] += 10.0;   // a torque the (measured) robot does not follow: 10 N m external on joint 0
  Eigen::VectorXd q_d = q, qd_d = qd, qdd_d = qd, applied = qd;
  rmc::safety::MomentumObserver observer(model, Eigen::VectorXd::Constant(7, 100.0));
  SupervisorEvent event;
  std::array<bool, 32> seen{};

  const long before = rmc::test::heapAllocations();
  supervisor.start(q, 0);
  long k = 0;
  auto cycle = [&](const Eigen::VectorXd* c) {
    rmc::safety::SupervisorInput in;
    in.t = static_cast<double>(k) * 1e-3;
    in.step = k;
    in.q = &q;
    in.qd = &qd;
    in.command = c;
    // The measured robot stays where it is: it "applies" gravity, or the push (an external torque).
    applied = c == &pushed ? pushed : gravity;
    in.tau_measured = &applied;
    in.q_d = &q_d;
    in.phi_hat = &phi;
    supervisor.cycle(in, tau);
    observer.setParameters(phi);
    observer.update(q, qd, applied, 1e-3);
    ++k;
    while (supervisor.popEvent(event)) seen[event.reason % 32] = true;
  };
  for (int i = 0; i < 100; ++i) cycle(&command);   // ACTIVE
  for (int i = 0; i < 20; ++i) cycle(&pushed);     // collision
  for (int i = 0; i < 300; ++i) cycle(nullptr);    // STOPPING, HOLD (the black box dump is handed over)
  supervisor.requestEnable(k);
  for (int i = 0; i < 200; ++i) cycle(&command);   // ACTIVE again after the reactivate delay
  qd[3] = 2.0;                                      // braking distance towards the upper limit of joint 4
  q[3] = -0.2;
  cycle(&command);
  qd[3] = 0.0;
  q[3] = -2.35619;
  for (int i = 0; i < 300; ++i) cycle(&command);   // STOPPING, HOLD
  q_d[0] = 5.0;                                     // setpoint beyond the limit: clamped
  supervisor.clampSetpoint(q_d, qd_d, qdd_d);
  q_d[1] = q[1] + 0.5;                              // tracking error
  supervisor.requestEnable(k);
  for (int i = 0; i < 200; ++i) cycle(&command);
  supervisor.requestEstop(k);
  cycle(&command);
  box.complete();
  const long after = rmc::test::heapAllocations();
  EXPECT_EQ(after - before, 0) << "heap allocations with every safety check and the black box";
  EXPECT_TRUE(box.writePending());   // a dump was made (written here, outside the counted part)
  namespace reason = rmc::transport::reason;
  for (const std::uint16_t why : {reason::kCollision, reason::kStopComplete, reason::kPositionLimit,
                                  reason::kTrackingError, reason::kEstop}) {
    EXPECT_TRUE(seen[why]) << "no event with reason " << why;
  }
}

TEST(BridgeAllocation, SimDriverReadWriteDoNotAllocate) {
  const std::string path = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pd.yaml";
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path);
  rmc::bridge::LoadedDriver driver = rmc::bridge::loadDriver("sim", {std::string(RMC_BINARY_DIR) + "/lib"});
  rmc::bridge::DriverConfig config;
  config.model = &scenario.controller_model;
  config.period_s = 1.0 / scenario.rate_hz;
  config.options_yaml = rmc::bridge::simDriverOptions(path);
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
