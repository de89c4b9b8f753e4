// The safety supervisor's contract (safety_supervisor.hpp): bounded finite output whatever the input, the state
// machine and its reasons, the rate limit, lockstep transparency and the controlled stop on a simulated robot.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/dynamics.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

namespace {

using rmc::safety::CommandCheck;
using rmc::safety::SafetySupervisor;
using rmc::safety::SupervisorConfig;
using rmc::safety::SupervisorEvent;
namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

rmc::dynamics::Model loadRobot(const std::string& name) {
  return rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/" + name + ".urdf");
}

rmc::sim::Scenario loadScenario(const std::string& name) {
  return rmc::sim::loadScenarioFile(std::string(RMC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
}

std::vector<SupervisorEvent> drainEvents(SafetySupervisor& supervisor) {
  std::vector<SupervisorEvent> events;
  SupervisorEvent event;
  while (supervisor.popEvent(event)) events.push_back(event);
  return events;
}

bool hasEvent(const std::vector<SupervisorEvent>& events, std::uint16_t why, int joint = -2) {
  for (const SupervisorEvent& event : events) {
    if (event.reason == why && (joint == -2 || event.joint == joint)) return true;
  }
  return false;
}

// A point well inside the panda's limits.
Eigen::VectorXd pandaHome() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5708, 0.785398;
  return q;
}

void expectBounded(const Eigen::VectorXd& tau, const Eigen::VectorXd& effort, const std::string& where) {
  ASSERT_EQ(tau.size(), effort.size()) << where;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    ASSERT_TRUE(std::isfinite(tau[i])) << where << " joint " << i;
    ASSERT_LE(std::abs(tau[i]), effort[i]) << where << " joint " << i;
  }
}

TEST(SafetySupervisor, ConfigErrorsNameTheField) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.effort_limits = Eigen::VectorXd::Ones(3);
  try {
    SafetySupervisor supervisor(model, config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("bridge.supervisor.effort_limits: expected 7 values"), std::string::npos)
        << error.what();
  }
  SupervisorConfig negative_gain;
  negative_gain.stop_gain = -1.0;
  EXPECT_THROW(SafetySupervisor(model, negative_gain), std::invalid_argument);
  SupervisorConfig bad_deceleration;
  bad_deceleration.stop_deceleration = Eigen::VectorXd::Constant(7, 10.0);
  bad_deceleration.stop_deceleration[2] = 0.0;
  EXPECT_THROW(SafetySupervisor(model, bad_deceleration), std::invalid_argument);
}

TEST(SafetySupervisor, EffortLimitsFromTheModelWithFallback) {
  const rmc::dynamics::Model panda_model = loadRobot("panda");
  const SafetySupervisor panda(panda_model, {});
  EXPECT_DOUBLE_EQ(panda.effortLimits()[0], 87.0);
  EXPECT_DOUBLE_EQ(panda.effortLimits()[6], 12.0);
  SupervisorConfig config;
  config.fallback_effort = 3.5;   // planar2's URDF says effort="0" (unknown)
  const rmc::dynamics::Model planar_model = loadRobot("planar2");
  const SafetySupervisor planar(planar_model, config);
  EXPECT_DOUBLE_EQ(planar.effortLimits()[0], 3.5);
  EXPECT_DOUBLE_EQ(planar.effortLimits()[1], 3.5);
}

TEST(SafetySupervisor, InitOutputsZeroStartHoldsWithGravityCompensation) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SafetySupervisor supervisor(model, {});
  const Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau(7);
  supervisor.cycle(0.0, 0, q, qd, nullptr, tau);
  EXPECT_EQ(supervisor.state(), state::kInit);
  EXPECT_EQ(tau, Eigen::VectorXd::Zero(7));

  supervisor.start(q, 0);
  EXPECT_EQ(supervisor.state(), state::kHold);
  const std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].from_state, state::kInit);
  EXPECT_EQ(events[0].to_state, state::kHold);
  EXPECT_EQ(events[0].reason, reason::kStartup);

  supervisor.cycle(1e-3, 1, q, qd, nullptr, tau);
  rmc::dynamics::Data data(model);
  const Eigen::VectorXd gravity = rmc::dynamics::computeGravity(model, data, q);
  EXPECT_LT((tau - gravity).norm(), 1e-12);   // at q_hold and at rest: exactly g(q)
}

TEST(SafetySupervisor, CheckCommandReportsReasonJointValueLimit) {
  const rmc::dynamics::Model model = loadRobot("panda");
  const SafetySupervisor supervisor(model, {});
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(7);
  EXPECT_EQ(supervisor.checkCommand(tau.data(), 7).reason, reason::kNone);
  tau[6] = 12.0 * (1.0 + 1e-12);   // within the relative slack
  EXPECT_EQ(supervisor.checkCommand(tau.data(), 7).reason, reason::kNone);
  tau[6] = 12.01;
  CommandCheck check = supervisor.checkCommand(tau.data(), 7);
  EXPECT_EQ(check.reason, reason::kCommandOutOfRange);
  EXPECT_EQ(check.joint, 6);
  EXPECT_EQ(check.value, 12.01);
  EXPECT_EQ(check.limit, 12.0);
  tau[2] = kNan;   // non-finite wins over an out-of-range value
  check = supervisor.checkCommand(tau.data(), 7);
  EXPECT_EQ(check.reason, reason::kCommandNonFinite);
  EXPECT_EQ(check.joint, 2);
  check = supervisor.checkCommand(tau.data(), 6);
  EXPECT_EQ(check.reason, reason::kCommandOutOfRange);
  EXPECT_EQ(check.joint, -1);
  EXPECT_EQ(check.value, 6.0);
  EXPECT_EQ(check.limit, 7.0);
  EXPECT_EQ(supervisor.checkCommand(nullptr, 7).reason, reason::kCommandOutOfRange);
}

// 10^4 cycles of garbage: the output is always finite and within the effort limits, and every rejected command
// raises an event with its reason and joint.
void fuzz(bool lockstep, std::uint32_t seed, bool every_check = false) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.lockstep = lockstep;
  config.max_torque_rate = lockstep ? 0.0 : 2000.0;
  if (every_check) {   // the `safety:` checks too: collision, braking distance, tracking error
    config.collision_detection = true;
    config.collision_threshold = Eigen::VectorXd::Constant(7, 10.0);
    config.braking_distance_check = true;
    config.limit_margin = Eigen::VectorXd::Constant(7, 0.01);
    config.max_tracking_error = Eigen::VectorXd::Constant(7, 0.25);
  }
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd effort = supervisor.effortLimits();
  const int n = model.dof();
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_int_distribution<int> joint_of(0, n - 1);
  std::uniform_int_distribution<int> kind_of(0, 19);
  const double garbage[] = {kNan, kInf, -kInf, 1e300, -1e300, 1e20};

  Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(n), tau(n);
  supervisor.start(q, 0);
  drainEvents(supervisor);
  long rejected = 0, clamped = 0, measurement_faults = 0;
  for (int k = 1; k <= 10000; ++k) {
    const double t = k * 1e-3;
    // Mostly plausible measurements; sometimes beyond the limits; rarely non-finite.
    for (int i = 0; i < n; ++i) {
      q[i] = pandaHome()[i] + 0.3 * unit(random);
      qd[i] = 1.0 * unit(random);
    }
    if (kind_of(random) == 0) qd[joint_of(random)] = 2.5 * (unit(random) > 0 ? 1 : -1);   // velocity limit
    if (kind_of(random) == 0) q[3] = 0.2;                                                  // position limit
    const bool bad_measurement = k % 997 == 0;
    if (bad_measurement) (k % 2 ? q : qd)[joint_of(random)] = garbage[k % 3];

    Eigen::VectorXd command(n);
    for (int i = 0; i < n; ++i) command[i] = 0.9 * effort[i] * unit(random);
    const int kind = kind_of(random);
    const int bad_joint = joint_of(random);
    std::uint16_t expected_reason = reason::kNone;
    int expected_joint = -1;
    if (kind < 6) {   // one bad element
      command[bad_joint] = garbage[kind];
      expected_reason = std::isfinite(garbage[kind]) ? reason::kCommandOutOfRange : reason::kCommandNonFinite;
      expected_joint = bad_joint;
    } else if (kind == 6) {
      command.resize(n + 1 + bad_joint % 3);
      command.setConstant(1.0);
      expected_reason = reason::kCommandOutOfRange;
    } else if (kind == 7) {
      command.resize(bad_joint % n);   // 0 .. n-1 values
      command.setConstant(1.0);
      expected_reason = reason::kCommandOutOfRange;
    }

    const bool straight_into_cycle = kind_of(random) < 3;   // skip checkCommand: cycle() must cope on its own
    const Eigen::VectorXd* accepted = nullptr;
    if (straight_into_cycle) {
      accepted = &command;
    } else {
      const CommandCheck check = supervisor.checkCommand(command.data(), static_cast<std::size_t>(command.size()));
      ASSERT_EQ(check.reason, expected_reason) << "k " << k;
      ASSERT_EQ(check.joint, expected_joint) << "k " << k;
      if (check.reason != reason::kNone) {
        supervisor.reject(check, k);
        ++rejected;
        const std::vector<SupervisorEvent> events = drainEvents(supervisor);
        ASSERT_TRUE(hasEvent(events, expected_reason, expected_joint)) << "k " << k;
        for (const SupervisorEvent& event : events) ASSERT_EQ(event.step, k);
        ASSERT_NE(std::strlen(events.back().detail.data()), 0u);
      } else {
        accepted = &command;
      }
    }
    if (every_check) {
      Eigen::VectorXd q_d = pandaHome(), phi = Eigen::VectorXd::Constant(70, 0.1 * unit(random));
      if (kind_of(random) == 0) phi[joint_of(random)] = garbage[k % 3];   // a broken estimate is ignored
      rmc::safety::SupervisorInput in;
      in.t = t;
      in.step = k;
      in.q = &q;
      in.qd = &qd;
      in.command = accepted;
      in.q_d = &q_d;
      in.phi_hat = kind_of(random) < 10 ? &phi : nullptr;
      const Eigen::VectorXd previous = tau;
      in.tau_measured = &previous;
      supervisor.cycle(in, tau);
    } else {
      supervisor.cycle(t, k, q, qd, accepted, tau);
    }
    expectBounded(tau, effort, "cycle " + std::to_string(k));
    clamped += supervisor.lastCycleClamped();
    if (straight_into_cycle && !bad_measurement && (expected_reason == reason::kCommandNonFinite ||
                                (expected_reason != reason::kNone && expected_joint < 0))) {
      // cycle() refuses what it cannot clamp (non-finite, wrong size) with the same event as reject().
      ASSERT_TRUE(hasEvent(drainEvents(supervisor), expected_reason, expected_joint)) << "k " << k;
    }
    if (bad_measurement) {
      ASSERT_EQ(supervisor.state(), state::kFault);
      ASSERT_EQ(tau, Eigen::VectorXd::Zero(n));
      ++measurement_faults;
    }
    // Keep the state machine moving through every state.
    if (supervisor.state() == state::kFault && kind_of(random) < 5) supervisor.requestReset(k);
    if (kind_of(random) == 0) supervisor.requestEnable(k);
    if (k % 1500 == 0) supervisor.requestEstop(k);
    if (k % 1300 == 0) supervisor.requestStop(k);
    drainEvents(supervisor);
  }
  EXPECT_GT(rejected, 1000);
  EXPECT_GT(clamped, 0);
  EXPECT_GT(measurement_faults, 5);
  EXPECT_EQ(supervisor.droppedEvents(), 0);
}

TEST(SafetySupervisor, FuzzOutputAlwaysFiniteAndBoundedRateLimited) { fuzz(false, 12345u); }
TEST(SafetySupervisor, FuzzOutputAlwaysFiniteAndBoundedLockstep) { fuzz(true, 777u); }
TEST(SafetySupervisor, FuzzOutputAlwaysFiniteAndBoundedWithEverySafetyCheck) { fuzz(false, 4242u, true); }

// Puts a fresh supervisor into ACTIVE at t = 0 with a zero-velocity measurement at q.
void activate(SafetySupervisor& supervisor, const Eigen::VectorXd& q, const Eigen::VectorXd& command,
              Eigen::VectorXd& tau) {
  supervisor.start(q, 0);
  supervisor.cycle(0.0, 0, q, Eigen::VectorXd::Zero(q.size()), &command, tau);
  ASSERT_EQ(supervisor.state(), state::kActive);
}

TEST(SafetySupervisor, CommandTimeoutStopsAfterTimeoutNotBefore) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SupervisorConfig config;
  config.command_timeout_s = 2e-3;
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.4), qd = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd command = Eigen::Vector2d(0.1, -0.05);
  Eigen::VectorXd tau(2);
  activate(supervisor, q, command, tau);
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kCommandsArrived));
  EXPECT_EQ(tau, command);
  // Commands every 0.5 ms up to t = 10 ms, then none.
  for (int k = 1; k <= 20; ++k) supervisor.cycle(k * 0.5e-3, k, q, qd, &command, tau);
  supervisor.cycle(10.0e-3 + 0.5e-3, 21, q, qd, nullptr, tau);
  supervisor.cycle(10.0e-3 + 1.0e-3, 22, q, qd, nullptr, tau);
  supervisor.cycle(10.0e-3 + 1.5e-3, 23, q, qd, nullptr, tau);
  EXPECT_EQ(supervisor.state(), state::kActive) << "stopped before the timeout";
  EXPECT_EQ(tau, command) << "the last command is held until the timeout";
  EXPECT_TRUE(drainEvents(supervisor).empty());
  supervisor.cycle(10.0e-3 + 2.5e-3, 24, q, qd, nullptr, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);   // STOPPING, and at rest already: HOLD in the same cycle
  const std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 2u);   // ACTIVE -> STOPPING, then (at rest) STOPPING -> HOLD in the same cycle
  EXPECT_EQ(events[0].reason, reason::kCommandDeadlineMissed);
  EXPECT_EQ(events[0].from_state, state::kActive);
  EXPECT_EQ(events[0].to_state, state::kStopping);
  EXPECT_EQ(events[0].step, 24);
  EXPECT_NEAR(events[0].value, 2.5e-3, 1e-12);
  EXPECT_EQ(events[0].limit, 2e-3);
  // qd = 0 is already within the tolerance: the stop completes in the same cycle.
  EXPECT_EQ(events[1].reason, reason::kStopComplete);
}

// The controlled stop on the simulated robot: after the last command, ACTIVE -> STOPPING at the timeout, the
// joints decelerate at <= stop_deceleration to below the tolerance within stopTimeBound() plus the exponential
// tail of a = -stop_gain qd, then HOLD keeps the robot at q_hold.
struct StopResult {
  double bound = 0.0, measured = 0.0, slack = 0.0, hold_drift = 0.0;
};

StopResult controlledStop(const std::string& scenario_name, const Eigen::VectorXd& cruise_velocity,
                          double max_torque_rate, double max_deceleration_factor = 1.1) {
  const rmc::sim::Scenario scenario = loadScenario(scenario_name);
  rmc::sim::Plant plant = rmc::sim::makePlant(scenario);
  const rmc::dynamics::Model& model = scenario.controller_model;
  const int n = model.dof();
  SupervisorConfig config;
  config.max_torque_rate = max_torque_rate;
  SafetySupervisor supervisor(model, config);
  rmc::dynamics::Data data(model);
  const double dt = 1e-3;
  Eigen::VectorXd tau(n), command(n), acceleration(n);
  supervisor.start(plant.q(), 0);

  // A velocity controller (inverse dynamics) brings the joints to the cruise velocity; then it falls silent.
  const long last_command_step = 400;
  long k = 0;
  Eigen::VectorXd qd_at_last_command;
  for (; k <= last_command_step; ++k) {
    acceleration = 20.0 * (cruise_velocity - plant.qd());
    command = rmc::dynamics::rnea(model, data, plant.q(), plant.qd(), acceleration);
    supervisor.cycle(k * dt, k, plant.q(), plant.qd(), &command, tau);
    EXPECT_EQ(supervisor.state(), state::kActive) << "k " << k;
    qd_at_last_command = plant.qd();
    plant.step(tau, dt);
  }
  drainEvents(supervisor);
  StopResult result;
  result.bound = supervisor.stopTimeBound(qd_at_last_command);
  const double deceleration = 10.0;
  // a = -clamp(gain qd, decel): constant deceleration down to decel / gain, then exponential decay at rate gain
  // down to the tolerance, (ln(decel / (gain tol)) - 1) / gain = 86 ms with the defaults, which the 5 / gain of
  // stopTimeBound() covers. Slack: the sampling of the loop only.
  result.slack = 5 * dt;

  const double t_last_command = last_command_step * dt;
  double t_stopping = -1.0, t_hold = -1.0;
  Eigen::VectorXd qd_previous = plant.qd();
  for (; k < last_command_step + 3000 && t_hold < 0.0; ++k) {
    supervisor.cycle(k * dt, k, plant.q(), plant.qd(), nullptr, tau);
    for (const SupervisorEvent& event : drainEvents(supervisor)) {
      if (event.reason == reason::kCommandDeadlineMissed) t_stopping = k * dt;
      if (event.reason == reason::kStopComplete) t_hold = k * dt;
    }
    if (supervisor.state() == state::kStopping && t_stopping > 0.0 && k * dt > t_stopping + 0.02) {
      // Deceleration bounded: the velocity does not change faster than stop_deceleration (+ model error), or
      // twice that while a joint catches up with its profile (after the rate limit held the torque back).
      for (int i = 0; i < n; ++i) {
        EXPECT_LE(std::abs(plant.qd()[i] - qd_previous[i]), max_deceleration_factor * deceleration * dt);
      }
    }
    qd_previous = plant.qd();
    plant.step(tau, dt);
  }
  EXPECT_GT(t_stopping, t_last_command + config.command_timeout_s - 1e-12);
  EXPECT_LE(t_stopping, t_last_command + config.command_timeout_s + dt + 1e-12);
  EXPECT_GT(t_hold, 0.0) << "never reached HOLD";
  result.measured = t_hold - t_last_command;
  EXPECT_LE(result.measured, result.bound + result.slack);
  EXPECT_EQ(supervisor.state(), state::kHold);

  // HOLD: one second at q_hold.
  const Eigen::VectorXd q_hold = plant.q();
  for (int j = 0; j < 1000; ++j, ++k) {
    supervisor.cycle(k * dt, k, plant.q(), plant.qd(), nullptr, tau);
    plant.step(tau, dt);
    result.hold_drift = std::max(result.hold_drift, (plant.q() - q_hold).cwiseAbs().maxCoeff());
  }
  EXPECT_EQ(supervisor.state(), state::kHold);
  EXPECT_LT(result.hold_drift, 1e-3);
  std::cout << scenario_name << ": stop time " << result.measured << " s, stopTimeBound " << result.bound
            << " s + tail slack " << result.slack << " s; hold drift over 1 s " << result.hold_drift << " rad\n";
  return result;
}

TEST(SafetySupervisor, ControlledStopOnPlanar2WithinBoundThenHolds) {
  controlledStop("planar2_pd", Eigen::Vector2d(1.5, -1.0), 0.0);
}

TEST(SafetySupervisor, ControlledStopOnPandaWithinBoundThenHolds) {
  Eigen::VectorXd cruise(7);
  cruise << 0.8, -0.5, 0.6, 0.7, -1.0, 0.9, 1.2;
  controlledStop("panda_pd", cruise, 0.0);
}

TEST(SafetySupervisor, ControlledStopOnPandaWithRateLimit) {
  Eigen::VectorXd cruise(7);
  cruise << 0.8, -0.5, 0.6, 0.7, -1.0, 0.9, 1.2;
  controlledStop("panda_pd", cruise, 5000.0, 2.0);   // 5 N m per 1 ms cycle
}

TEST(SafetySupervisor, RateLimitSpreadsAStep) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.max_torque_rate = 1000.0;   // 1 N m per ms
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau(7);
  supervisor.start(q, 0);
  supervisor.cycle(0.0, 0, q, qd, nullptr, tau);   // HOLD: g(q)
  const Eigen::VectorXd hold_torque = tau;
  Eigen::VectorXd command = hold_torque;
  command[1] += 10.0;   // a 10 N m step on joint 1 (within 87), -5 N m on joint 5 (within 12)
  command[5] -= 5.0;
  Eigen::VectorXd previous = tau;
  for (int k = 1; k <= 10; ++k) {
    supervisor.cycle(k * 1e-3, k, q, qd, &command, tau);
    EXPECT_EQ(supervisor.state(), state::kActive);
    EXPECT_NEAR(tau[1] - previous[1], 1.0, 1e-9) << "k " << k;
    if (k <= 5) {
      EXPECT_NEAR(tau[5] - previous[5], -1.0, 1e-9) << "k " << k;
    } else {
      EXPECT_NEAR(tau[5], command[5], 1e-12) << "k " << k;
    }
    EXPECT_NEAR(tau[0], command[0], 1e-12);   // unchanged joints pass
    if (k < 10) {
      EXPECT_TRUE(supervisor.lastCycleClamped()) << "k " << k;
    }
    previous = tau;
  }
  supervisor.cycle(11e-3, 11, q, qd, &command, tau);
  EXPECT_LT((tau - command).cwiseAbs().maxCoeff(), 1e-9);
  // A clock that does not advance allows no change.
  command[1] -= 10.0;
  supervisor.cycle(11e-3, 12, q, qd, &command, tau);
  EXPECT_NEAR(tau[1], previous[1], 1e-9);
}

TEST(SafetySupervisor, LockstepIsTransparent) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.lockstep = true;
  config.max_torque_rate = 1.0;   // ignored in lockstep
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd effort = supervisor.effortLimits();
  std::mt19937 random(42);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau(7), command(7);
  supervisor.start(q, 0);
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < 7; ++i) command[i] = effort[i] * unit(random);
    supervisor.cycle(k * 1e-3, k, q, qd, &command, tau);
    ASSERT_EQ(supervisor.state(), state::kActive) << "k " << k;   // from the very first command
    ASSERT_EQ(std::memcmp(tau.data(), command.data(), 7 * sizeof(double)), 0) << "k " << k;
    ASSERT_FALSE(supervisor.lastCycleClamped());
  }
  command[0] = 1000.0;
  command[6] = -13.0;
  supervisor.cycle(2.0, 2000, q, qd, &command, tau);
  EXPECT_EQ(tau[0], 87.0);
  EXPECT_EQ(tau[6], -12.0);
  EXPECT_EQ(tau[3], command[3]);
  EXPECT_TRUE(supervisor.lastCycleClamped());
}

TEST(SafetySupervisor, EstopGivesZeroTorqueUntilResetThenHoldsUntilEnabled) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.max_torque_rate = 100.0;   // the zero torque of FAULT is not rate limited
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  const Eigen::VectorXd command = Eigen::VectorXd::Constant(7, 5.0);
  Eigen::VectorXd tau(7);
  activate(supervisor, q, command, tau);
  drainEvents(supervisor);
  supervisor.requestEstop(5);
  EXPECT_EQ(supervisor.state(), state::kFault);
  std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].reason, reason::kEstop);
  EXPECT_EQ(events[0].from_state, state::kActive);
  EXPECT_EQ(events[0].step, 5);
  for (int k = 1; k < 5; ++k) {
    supervisor.cycle(k * 1e-3, k, q, qd, &command, tau);
    EXPECT_EQ(tau, Eigen::VectorXd::Zero(7));
    EXPECT_EQ(supervisor.state(), state::kFault);
  }
  supervisor.requestEstop(6);   // already in FAULT: no new event
  supervisor.requestEnable(6);  // enable does not leave FAULT
  supervisor.cycle(5e-3, 6, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kFault);
  EXPECT_TRUE(drainEvents(supervisor).empty());

  supervisor.requestReset(7);
  EXPECT_EQ(supervisor.state(), state::kHold);
  events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].reason, reason::kReset);
  EXPECT_EQ(events[0].from_state, state::kFault);
  EXPECT_EQ(events[0].to_state, state::kHold);
  // After an e-stop, commands do not re-activate without an explicit enable (even with auto_enable).
  supervisor.cycle(6e-3, 7, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);
  supervisor.requestEnable(8);
  supervisor.cycle(7e-3, 8, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
}

TEST(SafetySupervisor, NonFiniteMeasurementFaultsWithZeroTorque) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SafetySupervisor supervisor(model, {});
  Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  const Eigen::VectorXd command = Eigen::VectorXd::Constant(7, 1.0);
  Eigen::VectorXd tau(7);
  activate(supervisor, q, command, tau);
  drainEvents(supervisor);
  qd[4] = kNan;
  supervisor.cycle(1e-3, 1, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kFault);
  EXPECT_EQ(tau, Eigen::VectorXd::Zero(7));
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kDriverError));
  supervisor.driverError(2, "link down");   // already FAULT: no second event
  EXPECT_TRUE(drainEvents(supervisor).empty());
}

TEST(SafetySupervisor, DriverErrorFaultsWithItsMessage) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, {});
  supervisor.start(Eigen::Vector2d(0.1, 0.2), 0);
  drainEvents(supervisor);
  supervisor.driverError(3, "EtherCAT: slave 2 lost");
  EXPECT_EQ(supervisor.state(), state::kFault);
  const std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].reason, reason::kDriverError);
  EXPECT_NE(std::string(events[0].detail.data()).find("EtherCAT: slave 2 lost"), std::string::npos);
}

void expectLimitTrip(bool lockstep) {
  const rmc::dynamics::Model model = loadRobot("panda");
  SupervisorConfig config;
  config.lockstep = lockstep;
  config.position_limit_margin = 0.01;
  for (const bool velocity : {false, true}) {
    SafetySupervisor supervisor(model, config);
    Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
    const Eigen::VectorXd command = Eigen::VectorXd::Zero(7);
    Eigen::VectorXd tau(7);
    activate(supervisor, q, command, tau);
    drainEvents(supervisor);
    int joint = 0;
    double limit = 0.0;
    if (velocity) {
      joint = 5, limit = 2.61;
      qd[joint] = -2.62;
    } else {
      joint = 3, limit = -0.0698 + 0.01;   // upper limit of panda_joint4 plus the margin
      q[joint] = -0.0698 + 0.005;          // beyond the URDF limit but within the margin: no trip
      supervisor.cycle(1e-3, 1, q, qd, &command, tau);
      EXPECT_EQ(supervisor.state(), state::kActive);
      q[joint] = -0.0698 + 0.02;
    }
    supervisor.cycle(2e-3, 2, q, qd, &command, tau);
    EXPECT_EQ(supervisor.state(), state::kStopping);
    const std::vector<SupervisorEvent> events = drainEvents(supervisor);
    ASSERT_GE(events.size(), 1u);
    EXPECT_EQ(events[0].reason, velocity ? reason::kVelocityLimit : reason::kPositionLimit);
    EXPECT_EQ(events[0].joint, joint);
    EXPECT_EQ(events[0].value, velocity ? qd[joint] : q[joint]);
    EXPECT_NEAR(events[0].limit, limit, 1e-12);
    EXPECT_EQ(events[0].from_state, state::kActive);
    EXPECT_NE(std::string(events[0].detail.data()).find(model.joint_names[static_cast<std::size_t>(joint)]),
              std::string::npos)
        << events[0].detail.data();
    expectBounded(tau, supervisor.effortLimits(), "after trip");
  }
}

TEST(SafetySupervisor, PositionAndVelocityLimitsTripWithTheJoint) { expectLimitTrip(false); }
TEST(SafetySupervisor, PositionAndVelocityLimitsTripInLockstepToo) { expectLimitTrip(true); }

TEST(SafetySupervisor, LimitChecksCanBeTurnedOff) {
  SupervisorConfig config;
  config.check_position_limits = false;
  config.check_velocity_limits = false;
  const rmc::dynamics::Model model = loadRobot("panda");
  SafetySupervisor supervisor(model, config);
  Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7);
  const Eigen::VectorXd command = Eigen::VectorXd::Zero(7);
  Eigen::VectorXd tau(7);
  activate(supervisor, q, command, tau);
  q[3] = 1.0;
  qd[0] = 5.0;
  supervisor.cycle(1e-3, 1, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
}

TEST(SafetySupervisor, CommandsWhileStoppingDoNotReactivateBeforeHold) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, {});
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.4);
  Eigen::VectorXd qd = Eigen::Vector2d(0.5, 0.0);
  const Eigen::VectorXd command = Eigen::Vector2d(0.01, 0.01);
  Eigen::VectorXd tau(2);
  supervisor.start(q, 0);
  supervisor.cycle(0.0, 0, q, qd, &command, tau);
  supervisor.livelinessLost(1);
  EXPECT_EQ(supervisor.state(), state::kStopping);
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kControllerLivelinessLost));
  for (int k = 1; k < 5; ++k) {
    supervisor.cycle(k * 1e-3, k, q, qd, &command, tau);
    EXPECT_EQ(supervisor.state(), state::kStopping);
  }
  // STOPPING torque: M a + C qd + g minus the observer's estimate of what the model does not explain (here: a
  // joint that moves at 0.5 rad/s without changing q), with a on the stop profile of joint 0 (10 rad/s^2 from
  // 0.5 rad/s, started at the first cycle in STOPPING, t = 1 ms: 0.47 rad/s at t = 4 ms) plus the feedback
  // stop_tracking_gain (0.47 - 0.5); joint 1 at rest: a = 0.
  rmc::dynamics::Data data(model);
  EXPECT_GT(supervisor.compensationTorque().norm(), 0.0);
  const Eigen::VectorXd expected =
      rmc::dynamics::rnea(model, data, q, qd, Eigen::Vector2d(-10.0 - 0.03 * SupervisorConfig{}.stop_tracking_gain, 0.0)) -
      supervisor.compensationTorque();
  EXPECT_LT((tau - expected).norm(), 1e-9);
  qd.setZero();
  supervisor.cycle(5e-3, 5, q, qd, nullptr, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kStopComplete));
  // auto_enable: the stream resumes, but only after reactivate_delay_s (0.1 s) at rest in HOLD.
  supervisor.cycle(6e-3, 6, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);
  supervisor.cycle(5e-3 + 0.1, 105, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kCommandsArrived));
}

TEST(SafetySupervisor, OperatorStopHoldsUntilEnable) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, {});
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.4), qd = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd command = Eigen::Vector2d(0.01, 0.01);
  Eigen::VectorXd tau(2);
  activate(supervisor, q, command, tau);
  supervisor.requestStop(1);
  EXPECT_EQ(supervisor.state(), state::kStopping);
  EXPECT_TRUE(hasEvent(drainEvents(supervisor), reason::kOperatorRequest));
  for (int k = 1; k < 4; ++k) supervisor.cycle(k * 1e-3, k, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);
  supervisor.requestEnable(4);
  supervisor.cycle(4e-3, 4, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);   // enabled, but not yet reactivate_delay_s in HOLD
  supervisor.cycle(0.2, 200, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
}

TEST(SafetySupervisor, AutoEnableOffWaitsForEnable) {
  SupervisorConfig config;
  config.auto_enable = false;
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, config);
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.4), qd = Eigen::VectorXd::Zero(2);
  const Eigen::VectorXd command = Eigen::Vector2d(0.01, 0.01);
  Eigen::VectorXd tau(2);
  supervisor.start(q, 0);
  supervisor.cycle(0.0, 0, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kHold);
  supervisor.requestEnable(1);
  supervisor.cycle(1e-3, 1, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
}

TEST(SafetySupervisor, RejectInHoldIsAWarningInActiveAStop) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, {});
  const Eigen::VectorXd q = Eigen::Vector2d(0.3, -0.4), qd = Eigen::VectorXd::Zero(2);
  Eigen::VectorXd tau(2);
  supervisor.start(q, 0);
  drainEvents(supervisor);
  const double bad[2] = {0.0, kInf};
  supervisor.reject(supervisor.checkCommand(bad, 2), 1);
  EXPECT_EQ(supervisor.state(), state::kHold);
  std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].from_state, state::kHold);
  EXPECT_EQ(events[0].to_state, state::kHold);
  EXPECT_EQ(events[0].reason, reason::kCommandNonFinite);
  EXPECT_EQ(events[0].joint, 1);
  const Eigen::VectorXd command = Eigen::Vector2d(0.01, 0.01);
  supervisor.cycle(1e-3, 2, q, qd, &command, tau);
  EXPECT_EQ(supervisor.state(), state::kActive);
  supervisor.reject(supervisor.checkCommand(bad, 2), 3);
  EXPECT_EQ(supervisor.state(), state::kStopping);
}

TEST(SafetySupervisor, EventRingKeepsTheNewest64AndCountsTheDropped) {
  const rmc::dynamics::Model model = loadRobot("planar2");
  SafetySupervisor supervisor(model, {});
  supervisor.start(Eigen::Vector2d(0.1, 0.2), 0);
  drainEvents(supervisor);
  const double bad[2] = {kNan, 0.0};
  for (int k = 1; k <= 100; ++k) supervisor.reject(supervisor.checkCommand(bad, 2), k);
  const std::vector<SupervisorEvent> events = drainEvents(supervisor);
  ASSERT_EQ(events.size(), 64u);
  EXPECT_EQ(events.front().step, 37);
  EXPECT_EQ(events.back().step, 100);
  EXPECT_EQ(supervisor.droppedEvents(), 36);
}

TEST(SafetySupervisor, StopTimeBoundAsDocumented) {
  SupervisorConfig config;
  config.command_timeout_s = 5e-3;
  config.stop_deceleration = Eigen::Vector2d(10.0, 4.0);
  const rmc::dynamics::Model model = loadRobot("planar2");
  const SafetySupervisor supervisor(model, config);
  EXPECT_DOUBLE_EQ(supervisor.stopTimeBound(Eigen::Vector2d(2.0, -1.0)), 5e-3 + 0.25 + 5.0 / config.stop_gain);
  EXPECT_DOUBLE_EQ(supervisor.stopTimeBound(Eigen::Vector2d(-3.0, 0.4)), 5e-3 + 0.3 + 5.0 / config.stop_gain);
}

}  // namespace
