// Robot files (rmc/robot/robot_config.hpp, docs/robot.md): a robot without a plant, what the services read; a
// scenario is a robot (inline or `robot: FILE.yaml`) plus the plant. Deterministic, no DDS.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "rmc/core/trajectory_core.hpp"
#include "rmc/robot/robot_config.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

namespace {

namespace tr = rmc::transport;
const std::string kConfig = std::string(RMC_SOURCE_DIR) + "/config/";

std::vector<std::string> robotErrors(const std::string& yaml) {
  try {
    rmc::robot::loadRobotString(yaml, kConfig + "robots");
  } catch (const rmc::config::ConfigError& e) {
    return e.errors();
  }
  return {};
}

bool hasError(const std::vector<std::string>& errors, const std::string& text) {
  return std::any_of(errors.begin(), errors.end(), [&](const std::string& e) { return e.find(text) != std::string::npos; });
}

Eigen::VectorXd eigen(const tr::DofVector& v) {
  Eigen::VectorXd out;
  v.copyTo(out);
  return out;
}

TEST(RobotFile, TheExampleLoadsWithoutAPlant) {
  const rmc::robot::RobotConfig r = rmc::robot::loadRobotFile(kConfig + "robots/panda.yaml");
  EXPECT_EQ(r.controller_model.dof(), 7);
  EXPECT_EQ(r.controller_model.robot_name, "panda");
  ASSERT_NE(r.scheme, nullptr);
  EXPECT_EQ(r.scheme->id, "computed_torque");
  EXPECT_EQ(r.rate_hz, 1000.0);
  EXPECT_EQ(r.duration_s, 0.0);    // a robot runs until stopped
  EXPECT_EQ(r.steps(), 0);
  EXPECT_FALSE(r.has_trajectory);  // limits only: goals bring the motions
  ASSERT_EQ(r.trajectory.limits.acceleration.size(), 7);
  EXPECT_EQ(r.trajectory.limits.acceleration[0], 6.0);
  EXPECT_EQ(r.trajectory.limits.acceleration[6], 7.0);
  EXPECT_EQ(r.trajectory.limits.velocity[0], r.controller_model.limits[0].velocity);
  ASSERT_TRUE(r.driver.given);
  EXPECT_EQ(r.driver.name, "sim");
  EXPECT_NE(r.driver.options_yaml.find("panda_computed_torque.yaml"), std::string::npos) << r.driver.options_yaml;
  EXPECT_EQ(r.directory, kConfig + "robots");
}

TEST(RobotFile, EveryProblemAtOnceNamingTheKey) {
  const std::vector<std::string> errors = robotErrors(
      "robot: panda.urdf\n"
      "rate_hz: -1\n"
      "plnat: {}\n"
      "controller: {scheme: no_such_scheme}\n"
      "trajectory: {max_acceleration: [1, 2]}\n"
      "driver: {options: 3}\n");
  EXPECT_TRUE(hasError(errors, "rate_hz: expected a number >= 1 and <= 1e+06, got \"-1\"")) << ::testing::PrintToString(errors);
  EXPECT_TRUE(hasError(errors, "plnat: unknown key")) << ::testing::PrintToString(errors);
  EXPECT_TRUE(hasError(errors, "controller.scheme: unknown scheme \"no_such_scheme\"")) << ::testing::PrintToString(errors);
  EXPECT_TRUE(hasError(errors, "trajectory.max_acceleration: expected a number >= 0 or a list of 7 numbers"))
      << ::testing::PrintToString(errors);
  EXPECT_TRUE(hasError(errors, "driver.name: required")) << ::testing::PrintToString(errors);
  EXPECT_TRUE(hasError(errors, "driver.options: expected a map")) << ::testing::PrintToString(errors);
  EXPECT_EQ(errors.size(), 6u) << ::testing::PrintToString(errors);
}

TEST(RobotFile, BaseAndTipSelectAChain) {
  const rmc::robot::RobotConfig r = rmc::robot::loadRobotString(
      "robot: {urdf: panda.urdf, base: panda_link0, tip: panda_link4}\ncontroller: {scheme: pd_gravity}\n",
      kConfig + "robots");
  EXPECT_EQ(r.controller_model.dof(), 4);
  EXPECT_EQ(r.tip_link, "panda_link4");
  EXPECT_TRUE(hasError(robotErrors("robot: {urdf: panda.urdf, tip: no_link}\ncontroller: {scheme: pd_gravity}\n"),
                       "no_link"));
  EXPECT_TRUE(hasError(robotErrors("robot: {file: panda.urdf}\ncontroller: {scheme: pd_gravity}\n"), "robot.file: unknown key"));
}

// What a service reads from a scenario: its robot sections. The plant is the sim driver's: a plant problem is no
// problem of the controller's (the bridge's sim driver reports it), a robot problem is everybody's.
TEST(RobotFile, AServiceReadsOnlyTheRobotSectionsOfAScenario) {
  const std::string scenario = kConfig + "scenarios/panda_pick_and_place.yaml";
  const rmc::robot::RobotConfig r = rmc::robot::loadRobotFile(scenario, {{"plant.payload.mass=heavy"}, {}});
  EXPECT_EQ(r.controller_model.dof(), 7);
  EXPECT_TRUE(r.has_trajectory);
  EXPECT_GT(r.duration_s, 0.0);
  EXPECT_THROW(rmc::sim::loadScenarioFile(scenario, {{"plant.payload.mass=heavy"}, {}}), rmc::sim::ScenarioError);
  EXPECT_THROW(rmc::robot::loadRobotFile(scenario, {{"controller.kp=-1"}, {}}), rmc::config::ConfigError);
}

rmc::sim::RunRecord run(const std::string& yaml) {
  return rmc::sim::runScenario(rmc::sim::loadScenarioString(yaml, kConfig + "scenarios"));
}

const char* kPlant =
    "duration_s: 0.5\n"
    "plant:\n"
    "  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]\n"
    "  payload: {link: panda_hand_tcp, mass: 1.5}\n"
    "trajectory:\n"
    "  quintic: {target: [0.3, -0.5, 0, -2.0, 0, 1.7, 0.7], duration_s: 0.4}\n";

// A scenario is a robot plus the plant: including the robot file gives the same run as writing its sections inline,
// and the scenario's own keys win over the file's.
TEST(RobotFile, AScenarioIncludingTheRobotFileRunsAsTheInlineScenario) {
  const rmc::sim::RunRecord included = run(std::string("robot: ../robots/panda.yaml\n") + kPlant);
  const rmc::sim::RunRecord inline_sections = run(std::string(
      "robot: ../robots/panda.urdf\n"
      "rate_hz: 1000\n"
      "controller: {scheme: computed_torque}\n"
      "safety: {collision: {enabled: true}}\n") + kPlant + "  max_acceleration: [6, 6, 6, 6, 7, 7, 7]\n");
  ASSERT_EQ(included.size(), 500u);
  ASSERT_EQ(included.size(), inline_sections.size());
  for (std::size_t k = 0; k < included.size(); ++k) {
    ASSERT_EQ(included.q[k], inline_sections.q[k]) << "step " << k;
    ASSERT_EQ(included.tau[k], inline_sections.tau[k]) << "step " << k;
  }
  const rmc::sim::Scenario overridden = rmc::sim::loadScenarioString(
      std::string("robot: ../robots/panda.yaml\ncontroller: {scheme: pd_gravity}\n") + kPlant, kConfig + "scenarios");
  EXPECT_EQ(overridden.scheme->id, "pd_gravity");
  EXPECT_EQ(overridden.trajectory.limits.acceleration[0], 6.0);  // from the robot file
  std::vector<std::string> errors;
  try {
    rmc::sim::loadScenarioString(std::string("robot: ../robots/no_such_robot.yaml\n") + kPlant, kConfig + "scenarios");
  } catch (const rmc::sim::ScenarioError& e) {
    errors = e.errors();
  }
  EXPECT_TRUE(hasError(errors, "robot: robot file not found: \"../robots/no_such_robot.yaml\"")) << ::testing::PrintToString(errors);
}

tr::JointState state(std::uint32_t session, std::int64_t step, const Eigen::VectorXd& q, std::uint8_t supervisor) {
  tr::JointState m{};
  m.robot.assign("panda");
  m.session = session;
  m.step = step;
  m.t = static_cast<double>(step) * 1e-3;
  m.period = 1e-3;
  m.q.assign(q);
  m.qd.assign(Eigen::VectorXd::Zero(q.size()));
  m.tau_measured.assign(Eigen::VectorXd::Zero(q.size()));
  m.supervisor_state = supervisor;
  m.lockstep = true;  // the cores below run lockstep
  return m;
}

// A robot has no configured initial state: the trajectory generator starts the configured trajectory at the
// bridge's first measured position (without one it holds there), and equals a trajectory started there.
TEST(RobotFile, TheTrajectoryStartsAtTheFirstMeasuredPosition) {
  const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(kConfig + "scenarios/panda_pick_and_place.yaml");
  Eigen::VectorXd measured = s.initial_q;
  measured[0] += 0.05;  // not where the scenario's plant starts
  rmc::core::TrajectoryCoreConfig c;
  c.model = &s.controller_model;
  c.initial = s.trajectory;  // no initial_start: the measured position
  c.limits = s.trajectory.limits;
  c.lockstep = true;
  c.robot = "panda";
  rmc::core::TrajectoryCore core(c);
  std::array<tr::Setpoint, 2> out{};
  tr::Goal goal{};
  EXPECT_FALSE(core.onGoal(goal, 0).accepted());  // nothing known yet
  ASSERT_TRUE(core.onJointState(state(1, 0, measured, tr::supervisor::kHold), 1, 0).accepted());
  ASSERT_EQ(core.takeSetpoints(out), 2u);
  const rmc::trajectory::Trajectory reference(s.trajectory, measured);
  Eigen::VectorXd q(7), qd(7), qdd(7);
  reference.evaluate(0.0, q, qd, qdd);
  EXPECT_EQ(eigen(out[0].q_d), q);
  reference.evaluate(1e-3, q, qd, qdd);
  EXPECT_EQ(eigen(out[1].q_d), q);

  rmc::core::TrajectoryCoreConfig hold = c;
  hold.has_initial = false;
  rmc::core::TrajectoryCore holding(hold);
  ASSERT_TRUE(holding.onJointState(state(1, 0, measured, tr::supervisor::kHold), 1, 0).accepted());
  ASSERT_EQ(holding.takeSetpoints(out), 2u);
  EXPECT_EQ(eigen(out[1].q_d), measured);
  EXPECT_EQ(eigen(out[1].qd_d), Eigen::VectorXd::Zero(7));
}

}  // namespace
