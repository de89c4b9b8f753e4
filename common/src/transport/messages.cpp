#include "rmc/transport/messages.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

namespace rmc::transport {

template <std::size_t N>
bool BoundedVector<N>::allFinite() const {
  for (std::size_t i = 0; i < size_; ++i)
    if (!std::isfinite(values_[i])) return false;
  return true;
}
template class BoundedVector<kMaxDof>;
template class BoundedVector<kMaxParameters>;
template class BoundedVector<kMaxBounds>;

namespace supervisor {
const char* name(std::uint8_t state) {
  switch (state) {
    case kInit: return "INIT";
    case kHold: return "HOLD";
    case kActive: return "ACTIVE";
    case kStopping: return "STOPPING";
    case kFault: return "FAULT";
  }
  return "UNKNOWN";
}
}  // namespace supervisor

namespace role {
const char* name(std::uint8_t value) {
  switch (value) {
    case kTrajectory: return "trajectory";
    case kEstimator: return "estimator";
    case kController: return "controller";
    case kBridge: return "bridge";
    case kCli: return "cli";
    case kRecorder: return "recorder";
  }
  return "unknown";
}
}  // namespace role

namespace service_state {
const char* name(std::uint8_t state) {
  switch (state) {
    case kStarting: return "STARTING";
    case kWaiting: return "WAITING";
    case kRunning: return "RUNNING";
    case kDegraded: return "DEGRADED";
    case kStopping: return "STOPPING";
    case kFault: return "FAULT";
    case kExited: return "EXITED";
  }
  return "UNKNOWN";
}
}  // namespace service_state

namespace reason {
const char* name(std::uint16_t value) {
  switch (value) {
    case kNone: return "none";
    case kStartup: return "startup";
    case kCommandsArrived: return "commands_arrived";
    case kCommandDeadlineMissed: return "command_deadline_missed";
    case kControllerLivelinessLost: return "controller_liveliness_lost";
    case kCommandNonFinite: return "command_non_finite";
    case kCommandOutOfRange: return "command_out_of_range";
    case kCommandStale: return "command_stale";
    case kPositionLimit: return "position_limit";
    case kVelocityLimit: return "velocity_limit";
    case kEstop: return "estop";
    case kDriverError: return "driver_error";
    case kStopComplete: return "stop_complete";
    case kReset: return "reset";
    case kOperatorRequest: return "operator_request";
    case kShutdown: return "shutdown";
    case kCollision: return "collision";
    case kTrackingError: return "tracking_error";
    case kControllerFault: return "controller_fault";
    case kControllerChanged: return "controller_changed";
    case kRejectedPeer: return "rejected_peer";
  }
  return "unknown";
}
}  // namespace reason

namespace {

template <std::size_t N>
bool checkVector(const BoundedVector<N>& v, const char* field, std::size_t expected, std::string* why) {
  if (v.size() != expected) {
    if (why) *why = std::string(field) + ": expected " + std::to_string(expected) + " values, got " +
                    std::to_string(v.size());
    return false;
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      if (why) {
        char text[96];
        std::snprintf(text, sizeof text, "%s[%zu]: not finite (%g)", field, i, v[i]);
        *why = text;
      }
      return false;
    }
  }
  return true;
}

template <std::size_t N>
bool checkOptionalVector(const BoundedVector<N>& v, const char* field, std::size_t expected, std::string* why) {
  return v.empty() || checkVector(v, field, expected, why);
}

bool checkFinite(double v, const char* field, std::string* why) {
  if (std::isfinite(v)) return true;
  if (why) *why = std::string(field) + ": not finite";
  return false;
}

}  // namespace

bool validate(const JointState& m, std::size_t dof, std::string* why) {
  return checkVector(m.q, "q", dof, why) && checkVector(m.qd, "qd", dof, why) &&
         checkOptionalVector(m.qdd, "qdd", dof, why) && checkVector(m.tau_measured, "tau_measured", dof, why) &&
         checkFinite(m.t, "t", why) && checkFinite(m.period, "period", why);
}

bool validate(const Setpoint& m, std::size_t dof, std::string* why) {
  return checkVector(m.q_d, "q_d", dof, why) && checkVector(m.qd_d, "qd_d", dof, why) &&
         checkVector(m.qdd_d, "qdd_d", dof, why) && checkFinite(m.t, "t", why);
}

bool validate(const Estimate& m, std::size_t dof, std::string* why) {
  return checkOptionalVector(m.phi_hat, "phi_hat", 10 * dof, why) &&
         checkOptionalVector(m.delta_hat, "delta_hat", m.delta_hat.size(), why) &&
         checkOptionalVector(m.d_hat, "d_hat", dof, why) && checkFinite(m.epsilon, "epsilon", why);
}

bool validate(const TorqueCommand& m, std::size_t dof, std::string* why) {
  return checkVector(m.tau, "tau", dof, why);
}

bool validate(const Goal& m, std::size_t dof, std::string* why) {
  if (m.kind > goal_kind::kSine) {
    if (why) *why = "kind: expected 0 (hold), 1 (quintic) or 2 (sine), got " + std::to_string(m.kind);
    return false;
  }
  if (!checkFinite(m.start_time, "start_time", why) || !checkFinite(m.duration, "duration", why)) return false;
  if (m.kind == goal_kind::kSine)
    return checkVector(m.center, "center", dof, why) && checkVector(m.amplitude, "amplitude", dof, why) &&
           checkVector(m.frequency, "frequency", dof, why);
  if (m.kind == goal_kind::kQuintic && !(m.duration > 0.0)) {
    if (why) *why = "duration: expected > 0 s for a quintic goal";
    return false;
  }
  return checkOptionalVector(m.start, "start", dof, why) && checkVector(m.target, "target", dof, why);
}

std::int64_t wallClockNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t monotonicNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace rmc::transport
