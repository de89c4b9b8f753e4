// The plugin loader and the `sim` driver plugin: loading by name and by path, the errors, the lifecycle, and
// bit-exactness against the plant of `rmc sim` (the same torques give the same states, and a lockstep loop of
// control law -> supervisor -> driver reproduces rmc::sim::runScenario).
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/bridge/driver.hpp"
#include "rmc/bridge/sim_driver_options.hpp"
#include "rmc/bridge/driver_loader.hpp"
#include "rmc/bridge/safety_supervisor.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/sim/trajectory.hpp"
#include "rmc/transport/messages.hpp"

namespace {

using rmc::bridge::DriverConfig;
using rmc::bridge::DriverState;
using rmc::bridge::DriverStatus;
using rmc::bridge::LoadedDriver;
using rmc::bridge::loadDriver;

const std::string kPluginDirectory = std::string(RMC_BINARY_DIR) + "/lib";
const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios/";

bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * 8) == 0;
}

std::string messageOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "(no exception)";
}

LoadedDriver loadSim() { return loadDriver("sim", {kPluginDirectory}); }

void sizeState(DriverState& state, int n) {
  state.q = state.qd = state.tau_measured = Eigen::VectorXd::Zero(n);
}

TEST(DriverLoader, LoadsTheSimDriverByName) {
  LoadedDriver driver = loadSim();
  ASSERT_TRUE(driver);
  EXPECT_STREQ(driver->name(), "sim");
  EXPECT_EQ(driver.path(), kPluginDirectory + "/librmc_driver_sim.so");
  // Movable: the driver and the library go along.
  LoadedDriver moved = std::move(driver);
  EXPECT_FALSE(driver);
  EXPECT_STREQ((*moved).name(), "sim");
  moved = loadDriver(kPluginDirectory + "/librmc_driver_sim.so");   // by path; the old one is released first
  EXPECT_STREQ(moved->name(), "sim");
}

TEST(DriverLoader, FindsTheDriverWithoutSearchDirectories) {
  // The test binary is build/bin/rmc_test_bridge: ../lib is where the plugin is built.
  LoadedDriver driver = loadDriver("sim");
  EXPECT_STREQ(driver->name(), "sim");
}

TEST(DriverLoader, UnknownNameNamesEveryPathTried) {
  const std::string message = messageOf([] { loadDriver("nonexistent", {"/tmp/rmc-no-such-dir"}); });
  EXPECT_NE(message.find("librmc_driver_nonexistent.so not found"), std::string::npos) << message;
  EXPECT_NE(message.find("/tmp/rmc-no-such-dir/librmc_driver_nonexistent.so"), std::string::npos) << message;
  EXPECT_NE(message.find(kPluginDirectory + "/librmc_driver_nonexistent.so"), std::string::npos) << message;
  const std::vector<std::string> tried = rmc::bridge::driverSearchPaths("x", {"/a", "/b/"});
  ASSERT_GE(tried.size(), 3u);
  EXPECT_EQ(tried[0], "/a/librmc_driver_x.so");
  EXPECT_EQ(tried[1], "/b/librmc_driver_x.so");
}

TEST(DriverLoader, BadPathsAndNonPluginsAreReported) {
  std::string message = messageOf([] { loadDriver("/tmp/rmc-no-such-dir/libfoo.so"); });
  EXPECT_NE(message.find("/tmp/rmc-no-such-dir/libfoo.so: no such file"), std::string::npos) << message;
  message = messageOf([] { loadDriver("../sim"); });
  EXPECT_NE(message.find("../sim"), std::string::npos) << message;
  message = messageOf([] { loadDriver("sim driver"); });
  EXPECT_NE(message.find("expected letters, digits"), std::string::npos) << message;

  // A real shared library that is not a driver: the missing symbol is named.
  const std::vector<std::string> candidates = {"/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6",
                                         "/lib64/libm.so.6"};
  for (const std::string& library : candidates) {
    if (!std::ifstream(library)) continue;
    message = messageOf([&] { loadDriver(library); });
    EXPECT_NE(message.find(library), std::string::npos) << message;
    EXPECT_NE(message.find("missing symbol rmc_driver_api_version"), std::string::npos) << message;
    break;
  }
  // Not an ELF file: dlopen's own text is passed on.
  const std::string garbage = ::testing::TempDir() + "rmc_not_elf.so";
  std::ofstream(garbage) << "not a shared object";
  message = messageOf([&] { loadDriver(garbage); });
  EXPECT_NE(message.find(garbage + ": cannot load:"), std::string::npos) << message;
}

TEST(SimDriver, BadScenarioIsInvalidConfigNamingTheFile) {
  LoadedDriver driver = loadSim();
  const rmc::dynamics::Model model =
      rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/planar2.urdf");
  DriverConfig config;
  config.model = &model;
  config.options_yaml = rmc::bridge::simDriverOptions("/tmp/rmc-no-such-dir/missing_scenario.yaml");
  EXPECT_EQ(driver->configure(config), DriverStatus::kInvalidConfig);
  EXPECT_NE(driver->lastError().find("missing_scenario.yaml"), std::string::npos) << driver->lastError();
  EXPECT_EQ(driver->activate(), DriverStatus::kNotReady);
  EXPECT_EQ(driver->deactivate(), DriverStatus::kOk);   // safe in any state

  // A bad override: the scenario's own message (key path) comes through.
  config.options_yaml = rmc::bridge::simDriverOptions(kScenarios + "planar2_pd.yaml", {"rate_hz=-5"});
  EXPECT_EQ(driver->configure(config), DriverStatus::kInvalidConfig);
  EXPECT_NE(driver->lastError().find("rate_hz"), std::string::npos) << driver->lastError();

  config.model = nullptr;
  EXPECT_EQ(driver->configure(config), DriverStatus::kInvalidConfig);
  EXPECT_EQ(std::string(rmc::bridge::toString(DriverStatus::kInvalidConfig)), "invalid configuration");
}

TEST(SimDriver, ModelMismatchIsInvalidConfigNamingTheJoint) {
  LoadedDriver driver = loadSim();
  const rmc::dynamics::Model panda =
      rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/panda.urdf");
  DriverConfig config;
  config.model = &panda;
  config.options_yaml = rmc::bridge::simDriverOptions(kScenarios + "planar2_pd.yaml");
  EXPECT_EQ(driver->configure(config), DriverStatus::kInvalidConfig);
  EXPECT_NE(driver->lastError().find("has 2 joints"), std::string::npos) << driver->lastError();

  rmc::dynamics::Model renamed =
      rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/planar2.urdf");
  renamed.joint_names[1] = "elbow";
  config.model = &renamed;
  EXPECT_EQ(driver->configure(config), DriverStatus::kInvalidConfig);
  EXPECT_NE(driver->lastError().find("\"joint2\""), std::string::npos) << driver->lastError();
  EXPECT_NE(driver->lastError().find("\"elbow\""), std::string::npos) << driver->lastError();
}

TEST(SimDriver, LifecycleAndWriteSizeCheck) {
  LoadedDriver driver = loadSim();
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(kScenarios + "planar2_pd.yaml");
  DriverConfig config;
  config.model = &scenario.controller_model;
  config.options_yaml = rmc::bridge::simDriverOptions(kScenarios + "planar2_pd.yaml");
  DriverState state;
  sizeState(state, 2);
  EXPECT_EQ(driver->read(state), DriverStatus::kNotReady);
  ASSERT_EQ(driver->configure(config), DriverStatus::kOk) << driver->lastError();
  EXPECT_EQ(driver->read(state), DriverStatus::kNotReady);
  EXPECT_EQ(driver->write(Eigen::Vector2d::Zero()), DriverStatus::kNotReady);
  ASSERT_EQ(driver->activate(), DriverStatus::kOk);
  ASSERT_EQ(driver->read(state), DriverStatus::kOk);
  EXPECT_EQ(state.t, 0.0);
  EXPECT_EQ(state.q, scenario.initial_q);
  EXPECT_EQ(state.tau_measured, Eigen::Vector2d::Zero());
  EXPECT_EQ(driver->write(Eigen::VectorXd::Zero(3)), DriverStatus::kError);
  EXPECT_NE(driver->lastError().find("expected 2"), std::string::npos) << driver->lastError();
  EXPECT_EQ(driver->deactivate(), DriverStatus::kOk);
  EXPECT_EQ(driver->deactivate(), DriverStatus::kOk);
  EXPECT_EQ(driver->read(state), DriverStatus::kNotReady);
}

// Same scenario, same torques: the plugin's states equal those of an in-test plant from makePlant, bit for bit.
TEST(SimDriver, BitIdenticalToMakePlantUnderTheSameTorques) {
  const std::string path = kScenarios + "panda_pd.yaml";
  // Friction and a disturbance so that every part of the plant is exercised.
  const std::vector<std::string> overrides = {"plant.friction.viscous=0.3", "plant.friction.coulomb=0.2",
                                              "plant.disturbance_torque=[1, -1, 0.5, 0, 0.2, 0, -0.1]",
                                              "plant.disturbance_start_s=0.05"};
  rmc::sim::ScenarioOptions options;
  options.overrides = overrides;
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path, options);
  rmc::sim::Plant reference = rmc::sim::makePlant(scenario);
  const int n = scenario.controller_model.dof();
  const double dt = 1.0 / scenario.rate_hz;

  LoadedDriver driver = loadSim();
  DriverConfig config;
  config.model = &scenario.controller_model;
  config.period_s = 1.0 / scenario.rate_hz;
  config.options_yaml = rmc::bridge::simDriverOptions(path, overrides);
  ASSERT_EQ(driver->configure(config), DriverStatus::kOk) << driver->lastError();
  ASSERT_EQ(driver->activate(), DriverStatus::kOk);
  DriverState state;
  sizeState(state, n);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  rmc::dynamics::Data data(scenario.controller_model);
  Eigen::VectorXd tau(n), applied(n);
  bool any_clamp = false;
  for (int k = 0; k < 500; ++k) {
    ASSERT_EQ(driver->read(state), DriverStatus::kOk) << driver->lastError();   // k > 0: steps with tau_{k-1}
    ASSERT_TRUE(sameBits(state.q, reference.q())) << "k " << k;
    ASSERT_TRUE(sameBits(state.qd, reference.qd())) << "k " << k;
    ASSERT_EQ(state.t, reference.time()) << "k " << k;
    if (k > 0) {
      ASSERT_TRUE(sameBits(state.tau_measured, applied)) << "k " << k;
      ASSERT_EQ(state.tau_clamped, reference.lastStepClamped()) << "k " << k;
      any_clamp = any_clamp || state.tau_clamped;
    } else {
      ASSERT_EQ(state.tau_measured, Eigen::VectorXd::Zero(n));
    }
    // Gravity plus noise, sometimes beyond the effort limits (the plant clamps).
    tau = rmc::dynamics::computeGravity(scenario.controller_model, data, state.q);
    for (int i = 0; i < n; ++i) tau[i] += (k % 50 == 7 ? 200.0 : 2.0) * unit(random);
    ASSERT_EQ(driver->write(tau), DriverStatus::kOk);
    applied = reference.step(tau, dt);
  }
  EXPECT_TRUE(any_clamp);
  EXPECT_EQ(driver->deactivate(), DriverStatus::kOk);
}

// The bridge loop in lockstep: read -> control law (+ estimator) -> supervisor (lockstep) -> write, which must
// reproduce `rmc sim` (rmc::sim::runScenario) bit for bit.
void expectReproducesRunScenario(const std::string& scenario_name) {
  const std::string path = kScenarios + scenario_name + ".yaml";
  rmc::sim::ScenarioOptions options;
  options.overrides = {"duration_s=0.5"};
  const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(path, options);
  const rmc::sim::RunRecord expected = rmc::sim::runScenario(scenario);
  const rmc::dynamics::Model& model = scenario.controller_model;
  const int n = model.dof();
  const double dt = 1.0 / scenario.rate_hz;

  LoadedDriver driver = loadSim();
  DriverConfig config;
  config.model = &model;
  config.period_s = 1.0 / scenario.rate_hz;
  config.options_yaml = rmc::bridge::simDriverOptions(path, options.overrides);
  ASSERT_EQ(driver->configure(config), DriverStatus::kOk) << driver->lastError();
  ASSERT_EQ(driver->activate(), DriverStatus::kOk);

  rmc::bridge::SupervisorConfig supervisor_config;
  supervisor_config.lockstep = true;
  supervisor_config.check_velocity_limits = false;   // a regulation transient may be fast; not the point here
  rmc::bridge::SafetySupervisor supervisor(model, supervisor_config);

  std::unique_ptr<rmc::control::ControlLaw> law = scenario.scheme->make_control_law(model, scenario.gains);
  std::unique_ptr<rmc::control::EstimationLaw> estimator;
  if (scenario.scheme->make_estimation_law) estimator = scenario.scheme->make_estimation_law(model, scenario.gains);
  const rmc::sim::Trajectory trajectory = rmc::sim::makeTrajectory(scenario);
  const rmc::sim::SetpointFunction setpoint = trajectory.setpointFunction();
  rmc::control::Estimate estimate;
  if (estimator) estimator->initialize(scenario.initial_estimate, estimate);
  rmc::control::ControlOutput output;
  output.tau = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q_d = Eigen::VectorXd::Zero(n), qd_d = q_d, qdd_d = q_d, tau_out(n);
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(n);
  DriverState state;
  sizeState(state, n);

  const long steps = scenario.steps();
  ASSERT_EQ(static_cast<long>(expected.size()), steps);
  ASSERT_EQ(driver->read(state), DriverStatus::kOk);
  law->reset(state.q);
  supervisor.start(state.q, 0);
  for (long k = 0; k < steps; ++k) {
    if (k > 0) {
      ASSERT_EQ(driver->read(state), DriverStatus::kOk) << driver->lastError();
      ASSERT_TRUE(sameBits(state.tau_measured, expected.tau[static_cast<std::size_t>(k - 1)])) << "k " << k;
      tau_previous = state.tau_measured;
    }
    ASSERT_TRUE(sameBits(state.q, expected.q[static_cast<std::size_t>(k)])) << scenario_name << " k " << k;
    ASSERT_TRUE(sameBits(state.qd, expected.qd[static_cast<std::size_t>(k)])) << scenario_name << " k " << k;
    const double t = static_cast<double>(k) * dt;
    setpoint(t, q_d, qd_d, qdd_d);
    const rmc::control::ControlInput input{k, t, dt, state.q, state.qd, q_d, qd_d, qdd_d, estimate};
    law->compute(input, output);
    if (estimator) {
      const rmc::control::EstimationInput estimation{k, t, dt, state.q, state.qd, q_d, qd_d, qdd_d, tau_previous};
      estimator->update(estimation, estimate);
    }
    supervisor.cycle(t, k, state.q, state.qd, &output.tau, tau_out);
    ASSERT_EQ(supervisor.state(), rmc::transport::supervisor::kActive) << "k " << k;
    ASSERT_EQ(driver->write(tau_out), DriverStatus::kOk);
  }
}

TEST(SimDriver, LockstepLoopReproducesRunScenarioPlanar2Pd) { expectReproducesRunScenario("planar2_pd"); }
TEST(SimDriver, LockstepLoopReproducesRunScenarioPandaComputedTorque) {
  expectReproducesRunScenario("panda_computed_torque");
}
TEST(SimDriver, LockstepLoopReproducesRunScenarioPandaAdaptive) {
  expectReproducesRunScenario("panda_adaptive_slotine_li");
}

}  // namespace

// Issue 10, item 18: the error for a driver that is not found names a way that exists (a path to --driver),
// not a `--driver-path` flag that no program has.
TEST(DriverLoader, NotFoundMessageSuggestsAPathToDriver) {
  try {
    rmc::bridge::loadDriver("no_such_driver", {kPluginDirectory});
    FAIL() << "loaded a driver that does not exist";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("librmc_driver_no_such_driver.so not found"), std::string::npos) << what;
    EXPECT_NE(what.find("--driver /path/to/"), std::string::npos) << what;
    EXPECT_EQ(what.find("--driver-path"), std::string::npos) << what;
  }
}
