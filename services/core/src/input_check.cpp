#include "rmc/core/input_check.hpp"

#include <cmath>
#include <cstring>

namespace rmc::core {

namespace {

// Largest magnitude accepted in a joint-space sequence: positions, velocities, accelerations and torques of a
// rigid manipulator are many orders below it; anything above is garbage (or an attack), not a measurement.
constexpr double kMaxMagnitude = 1e6;

bool robotMatches(const tr::Name& name, const char* robot) { return std::strcmp(name.c_str(), robot) == 0; }

template <std::size_t N>
bool vectorOk(const tr::BoundedVector<N>& v, const char* field, std::size_t expected, bool optional,
              InputResult& result) {
  if (optional && v.empty()) return true;
  if (v.size() != expected) {
    result = InputResult::make(Verdict::kRejected, "%s: expected %zu values, got %zu", field, expected, v.size());
    return false;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]) || std::fabs(v[i]) > kMaxMagnitude) {
      result = InputResult::make(Verdict::kRejected, "%s[%zu]: %g, expected a finite value within +-%g", field, i,
                                 v[i], kMaxMagnitude);
      return false;
    }
  }
  return true;
}

bool finiteOk(double v, const char* field, InputResult& result) {
  if (std::isfinite(v)) return true;
  result = InputResult::make(Verdict::kRejected, "%s: %g, expected a finite number", field, v);
  return false;
}

}  // namespace

InputResult checkJointState(const tr::JointState& m, const char* robot, std::size_t dof, double period_s,
                            bool lockstep) {
  if (!robotMatches(m.robot, robot))
    return InputResult::make(Verdict::kRejected, "joint_state: robot \"%s\", expected \"%s\"", m.robot.c_str(), robot);
  InputResult r;
  if (!vectorOk(m.q, "joint_state.q", dof, false, r) || !vectorOk(m.qd, "joint_state.qd", dof, false, r) ||
      !vectorOk(m.qdd, "joint_state.qdd", dof, true, r) ||
      !vectorOk(m.tau_measured, "joint_state.tau_measured", dof, false, r) ||
      !vectorOk(m.tau_ext, "joint_state.tau_ext", dof, true, r) || !finiteOk(m.t, "joint_state.t", r))
    return r;
  // The bridge's period is the deployment's: a sample with another one is not from our bridge.
  if (!(std::fabs(m.period - period_s) <= 1e-9 * period_s))
    return InputResult::make(Verdict::kRejected, "joint_state.period: %g s, expected %g s (rate_hz of the robot)",
                             m.period, period_s);
  if (m.step < 0) return InputResult::make(Verdict::kRejected, "joint_state.step: %lld, expected >= 0",
                                           static_cast<long long>(m.step));
  if (m.session == 0) return InputResult::make(Verdict::kRejected, "joint_state.session: 0, expected a bridge session");
  if (m.supervisor_state > tr::supervisor::kFault)
    return InputResult::make(Verdict::kRejected, "joint_state.supervisor_state: %u, expected 0..4",
                             static_cast<unsigned>(m.supervisor_state));
  // t is the bridge's own clock (step * period, not the driver's hardware time): anything else is not from it.
  const double expected_t = static_cast<double>(m.step) * period_s;
  if (!(std::fabs(m.t - expected_t) <= kJointStateTimeTolerance + 1e-12 * std::fabs(expected_t)))
    return InputResult::make(Verdict::kRejected, "joint_state.t: %.9g s, expected step * period = %.9g s (+-%g s)",
                             m.t, expected_t, kJointStateTimeTolerance);
  if (m.safety_reason > tr::reason::kStopSpeedIncrease)
    return InputResult::make(Verdict::kRejected, "joint_state.safety_reason: %u, expected 0..%u (a REASON_*)",
                             static_cast<unsigned>(m.safety_reason), static_cast<unsigned>(tr::reason::kStopSpeedIncrease));
  if (m.lockstep != lockstep)
    return InputResult::make(Verdict::kRejected, "joint_state.lockstep: %s, expected %s (this service runs %s)",
                             m.lockstep ? "true" : "false", lockstep ? "true" : "false",
                             lockstep ? "lockstep" : "real time");
  return InputResult::accept();
}

InputResult checkSetpoint(const tr::Setpoint& m, const char* robot, std::size_t dof) {
  if (!robotMatches(m.robot, robot))
    return InputResult::make(Verdict::kRejected, "setpoint: robot \"%s\", expected \"%s\"", m.robot.c_str(), robot);
  InputResult r;
  if (!vectorOk(m.q_d, "setpoint.q_d", dof, false, r) || !vectorOk(m.qd_d, "setpoint.qd_d", dof, false, r) ||
      !vectorOk(m.qdd_d, "setpoint.qdd_d", dof, false, r) || !finiteOk(m.t, "setpoint.t", r))
    return r;
  if (m.step < 0) return InputResult::make(Verdict::kRejected, "setpoint.step: %lld, expected >= 0",
                                           static_cast<long long>(m.step));
  return InputResult::accept();
}

InputResult checkEstimate(const tr::Estimate& m, const char* robot, std::size_t dof) {
  if (!robotMatches(m.robot, robot))
    return InputResult::make(Verdict::kRejected, "estimate: robot \"%s\", expected \"%s\"", m.robot.c_str(), robot);
  InputResult r;
  if (!vectorOk(m.phi_hat, "estimate.phi_hat", 10 * dof, true, r) ||
      !vectorOk(m.delta_hat, "estimate.delta_hat", m.delta_hat.size(), true, r) ||
      !vectorOk(m.d_hat, "estimate.d_hat", dof, true, r) || !finiteOk(m.epsilon, "estimate.epsilon", r))
    return r;
  return InputResult::accept();
}

InputResult checkTorqueCommand(const tr::TorqueCommand& m, const char* robot, std::size_t dof) {
  if (!robotMatches(m.robot, robot))
    return InputResult::make(Verdict::kRejected, "torque_command: robot \"%s\", expected \"%s\"", m.robot.c_str(),
                             robot);
  InputResult r;
  if (!vectorOk(m.q_d, "torque_command.q_d", dof, true, r)) return r;
  // tau itself is checked by the supervisor (its reasons: non-finite, out of range, size).
  return InputResult::accept();
}

}  // namespace rmc::core
