// Shared pieces of the service-core tests: the panda, its scenario, and messages as the services send them.
#pragma once

#include <Eigen/Core>
#include <string>

#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::core::testing {

namespace tr = rmc::transport;

inline constexpr double kPeriod = 1e-3;
inline constexpr std::int64_t kMs = 1'000'000;

inline rmc::sim::Scenario scenario(const std::string& name) {
  return rmc::sim::loadScenarioFile(std::string(RMC_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
}

inline Eigen::VectorXd pandaHome() {
  Eigen::VectorXd q(7);
  q << 0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5708, 0.785398;
  return q;
}

// As the bridge fills it: t = step * period, lockstep the bridge's mode.
inline tr::JointState jointState(std::uint32_t session, std::int64_t step, const Eigen::VectorXd& q,
                                 std::uint8_t supervisor = tr::supervisor::kActive, std::uint32_t stops = 0,
                                 bool lockstep = false) {
  tr::JointState m{};
  m.robot.assign("panda");
  m.session = session;
  m.step = step;
  m.t = static_cast<double>(step) * kPeriod;
  m.period = kPeriod;
  m.q.assign(q);
  m.qd.assign(Eigen::VectorXd::Zero(q.size()));
  m.tau_measured.assign(Eigen::VectorXd::Zero(q.size()));
  m.supervisor_state = supervisor;
  m.protective_stops = stops;
  m.lockstep = lockstep;
  return m;
}

inline tr::JointState lockstepState(std::uint32_t session, std::int64_t step, const Eigen::VectorXd& q) {
  return jointState(session, step, q, tr::supervisor::kActive, 0, true);
}

inline tr::Setpoint setpoint(std::uint32_t session, std::int64_t step, const Eigen::VectorXd& q_d) {
  tr::Setpoint m{};
  m.robot.assign("panda");
  m.session = session;
  m.step = step;
  m.t = static_cast<double>(step) * kPeriod;
  m.q_d.assign(q_d);
  m.qd_d.assign(Eigen::VectorXd::Zero(q_d.size()));
  m.qdd_d.assign(Eigen::VectorXd::Zero(q_d.size()));
  return m;
}

inline tr::TorqueCommand command(std::uint32_t session, std::int64_t step, const char* id, int strength,
                                 double tau = 0.0) {
  tr::TorqueCommand m{};
  m.robot.assign("panda");
  m.session = session;
  m.step = step;
  m.controller_id.assign(id);
  m.strength = strength;
  m.tau.assign(Eigen::VectorXd::Constant(7, tau));
  return m;
}

}  // namespace rmc::core::testing
