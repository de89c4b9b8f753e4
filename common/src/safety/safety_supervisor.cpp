#include "rmc/safety/safety_supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "rmc/dynamics/crba.hpp"
#include "rmc/dynamics/gravity.hpp"
#include "rmc/dynamics/rnea.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::safety {

namespace {

namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;

constexpr double kNotApplicable = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Commands this close to the limit are accepted (a controller clamping to the same limit may round up).
constexpr double kEffortRelativeSlack = 1e-9;

[[noreturn]] void invalidField(const std::string& field, const std::string& problem) {
  throw std::invalid_argument("bridge.supervisor." + field + ": " + problem);
}

void requirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0)) {
    invalidField(field, "expected a finite number > 0, got " + std::to_string(value));
  }
}

void requireNonNegative(double value, const char* field) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    invalidField(field, "expected a finite number >= 0, got " + std::to_string(value));
  }
}

// A per-joint vector: empty -> `fallback`, otherwise exactly dof finite values > 0.
Eigen::VectorXd perJointPositive(const Eigen::VectorXd& given, const Eigen::VectorXd& fallback, const char* field) {
  if (given.size() == 0) return fallback;
  if (given.size() != fallback.size()) {
    invalidField(field, "expected " + std::to_string(fallback.size()) + " values, got " + std::to_string(given.size()));
  }
  for (Eigen::Index i = 0; i < given.size(); ++i) {
    if (!(std::isfinite(given[i]) && given[i] > 0.0)) {
      invalidField(field, "element " + std::to_string(i) + ": expected a finite number > 0, got " +
                              std::to_string(given[i]));
    }
  }
  return given;
}

bool allFinite(const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

SafetySupervisor::SafetySupervisor(const rmc::dynamics::Model& model, SupervisorConfig config)
    : model_(model), data_(model), config_(std::move(config)) {
  const int n = model_.dof();
  if (n <= 0) throw std::invalid_argument("bridge.supervisor: the model has no movable joint");
  requirePositive(config_.fallback_effort, "fallback_effort");
  requireNonNegative(config_.max_torque_rate, "max_torque_rate");
  requirePositive(config_.stop_gain, "stop_gain");
  requirePositive(config_.stop_velocity_tolerance, "stop_velocity_tolerance");
  requireNonNegative(config_.hold_kp, "hold_kp");
  requireNonNegative(config_.hold_kd, "hold_kd");
  requirePositive(config_.command_timeout_s, "command_timeout_s");
  requireNonNegative(config_.position_limit_margin, "position_limit_margin");
  requirePositive(config_.velocity_limit_factor, "velocity_limit_factor");

  Eigen::VectorXd model_effort(n);
  for (int i = 0; i < n; ++i) {
    const auto& limits = model_.limits[static_cast<std::size_t>(i)];
    model_effort[i] = limits.effortKnown() ? limits.effort : config_.fallback_effort;
  }
  effort_ = perJointPositive(config_.effort_limits, model_effort, "effort_limits");
  stop_deceleration_ = perJointPositive(config_.stop_deceleration, Eigen::VectorXd::Constant(n, 10.0),
                                        "stop_deceleration");

  // Limits as checked in cycle(): +-infinity where a joint has none (or the check is off), so the test is one compare.
  position_lower_ = Eigen::VectorXd::Constant(n, -kInfinity);
  position_upper_ = Eigen::VectorXd::Constant(n, kInfinity);
  velocity_limit_ = Eigen::VectorXd::Constant(n, kInfinity);
  for (int i = 0; i < n; ++i) {
    const auto& limits = model_.limits[static_cast<std::size_t>(i)];
    if (config_.check_position_limits && limits.hasPositionLimits()) {
      position_lower_[i] = limits.lower - config_.position_limit_margin;
      position_upper_[i] = limits.upper + config_.position_limit_margin;
    }
    if (config_.check_velocity_limits && limits.velocityKnown()) {
      velocity_limit_[i] = config_.velocity_limit_factor * limits.velocity;
    }
  }

  // Every vector cycle() touches is sized here: the cycle itself never allocates.
  q_hold_ = Eigen::VectorXd::Zero(n);
  tau_previous_ = Eigen::VectorXd::Zero(n);
  acceleration_ = Eigen::VectorXd::Zero(n);
  gravity_ = Eigen::VectorXd::Zero(n);
  last_command_ = Eigen::VectorXd::Zero(n);
  hold_stiffness_ = Eigen::VectorXd::Zero(n);
  hold_damping_ = Eigen::VectorXd::Zero(n);
  enabled_ = config_.auto_enable;
  state_ = state::kInit;
}

void SafetySupervisor::start(const Eigen::VectorXd& q, std::int64_t step) {
  if (state_ != state::kInit) return;
  if (q.size() != model_.dof() || !allFinite(q)) {
    transition(state::kFault, reason::kDriverError, step, -1, kNotApplicable, kNotApplicable,
               "start: the measured position is not finite or has the wrong size");
    return;
  }
  captureHold(q);
  transition(state::kHold, reason::kStartup, step, -1, kNotApplicable, kNotApplicable, "started: holding position");
}

CommandCheck SafetySupervisor::checkCommand(const double* tau, std::size_t size) const {
  CommandCheck check;
  const auto n = static_cast<std::size_t>(model_.dof());
  if (size != n || tau == nullptr) {
    check.reason = reason::kCommandOutOfRange;
    check.value = static_cast<double>(size);
    check.limit = static_cast<double>(n);
    return check;
  }
  // Non-finite first: it says more about the sender than an out-of-range value elsewhere in the vector.
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(tau[i])) {
      check.reason = reason::kCommandNonFinite;
      check.joint = static_cast<int>(i);
      check.value = tau[i];
      check.limit = effort_[static_cast<Eigen::Index>(i)];
      return check;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double limit = effort_[static_cast<Eigen::Index>(i)];
    if (std::abs(tau[i]) > limit * (1.0 + kEffortRelativeSlack)) {
      check.reason = reason::kCommandOutOfRange;
      check.joint = static_cast<int>(i);
      check.value = tau[i];
      check.limit = limit;
      return check;
    }
  }
  return check;
}

void SafetySupervisor::cycle(double t, std::int64_t step, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                             const Eigen::VectorXd* command, Eigen::VectorXd& tau_out) {
  const int n = model_.dof();
  if (tau_out.size() != n) tau_out.resize(n);   // the bridge sizes it once; this is for careless callers
  clamped_ = false;

  // A measurement we cannot trust: nothing model-based can be computed from it.
  if (q.size() != n || qd.size() != n || !allFinite(q) || !allFinite(qd)) {
    if (state_ != state::kFault) {
      transition(state::kFault, reason::kDriverError, step, -1, kNotApplicable, kNotApplicable,
                 "measurement not finite or of the wrong size: zero torque");
    }
    outputZero(t, tau_out);
    return;
  }

  // cycle() is given checked commands; a wrong size or non-finite value here is still refused, not clamped.
  if (command) {
    const CommandCheck check = checkCommand(command->data(), static_cast<std::size_t>(command->size()));
    if (check.reason == reason::kCommandNonFinite || (check.reason != reason::kNone && check.joint < 0)) {
      reject(check, step);
      command = nullptr;
    }
  }

  if (state_ == state::kInit || state_ == state::kFault) {
    outputZero(t, tau_out);
    return;
  }

  if (state_ == state::kActive && command == nullptr && t - last_command_t_ > config_.command_timeout_s) {
    char detail[128];
    std::snprintf(detail, sizeof detail, "no command for %.6g s (timeout %.6g s)", t - last_command_t_,
                  config_.command_timeout_s);
    transition(state::kStopping, reason::kCommandDeadlineMissed, step, -1, t - last_command_t_,
               config_.command_timeout_s, detail);
  }

  if (state_ == state::kStopping) {
    if (!stopping_timed_) {
      // The stop has a time budget: the deceleration time plus 5 time constants of the final exponential
      // approach. An unmodelled load (a payload the bridge's model does not know) makes the velocity servo
      // settle at a small non-zero velocity instead of 0; HOLD's position loop then takes over.
      stopping_timed_ = true;
      stopping_start_t_ = t;
      stopping_budget_s_ = stopTimeBound(qd) - config_.command_timeout_s;
    }
    bool stopped = true;
    for (int i = 0; i < n && stopped; ++i) stopped = std::abs(qd[i]) <= config_.stop_velocity_tolerance;
    const bool budget_spent = t - stopping_start_t_ >= stopping_budget_s_;
    if (stopped || budget_spent) {
      captureHold(q);
      hold_entered_after_stop_t_ = t;
      transition(state::kHold, reason::kStopComplete, step, -1, qd.cwiseAbs().maxCoeff(),
                 config_.stop_velocity_tolerance,
                 stopped ? "stopped: holding position" : "stop time budget spent: holding position");
    }
  }
  if (state_ != state::kStopping) stopping_timed_ = false;

  if (state_ == state::kHold) {
    if (hold_capture_pending_) captureHold(q);
    // After a controlled stop, commands re-activate only after reactivate_delay_s in HOLD: the trajectory
    // generator and the controller first see the robot at rest (their setpoints and states restart there).
    const bool settled = config_.lockstep || hold_entered_after_stop_t_ < 0.0 ||
                         t - hold_entered_after_stop_t_ >= config_.reactivate_delay_s;
    if (command && enabled_ && settled) {
      hold_entered_after_stop_t_ = -1.0;
      transition(state::kActive, reason::kCommandsArrived, step, -1, kNotApplicable, kNotApplicable,
                 config_.lockstep ? "commands arrived (lockstep)" : "commands arrived");
    }
  }

  if (state_ == state::kActive) {
    if (command) {
      last_command_ = *command;
      last_command_t_ = t;
    }
    checkLimits(step, q, qd);   // may leave ACTIVE for STOPPING
  }

  switch (state_) {
    case state::kActive:
      tau_out = last_command_;   // zero-order hold between commands, up to the timeout
      break;
    case state::kStopping: {
      // a_i = -clamp(stop_gain qd_i, +-stop_deceleration_i), made by inverse dynamics on the bridge's model.
      // rnea(q, qd, a) = M(q) a + C(q, qd) qd + g(q): the velocity-product term is included so the joints
      // decelerate at a (on the model) rather than at a plus whatever Coriolis forces add.
      for (int i = 0; i < n; ++i) {
        acceleration_[i] = -std::clamp(config_.stop_gain * qd[i], -stop_deceleration_[i], stop_deceleration_[i]);
      }
      tau_out = rmc::dynamics::rnea(model_, data_, q, qd, acceleration_);
      break;
    }
    case state::kHold: {
      gravity_ = rmc::dynamics::computeGravity(model_, data_, q);
      for (int i = 0; i < n; ++i) {
        tau_out[i] = gravity_[i] + hold_stiffness_[i] * (q_hold_[i] - q[i]) - hold_damping_[i] * qd[i];
      }
      break;
    }
    default:
      outputZero(t, tau_out);
      return;
  }
  envelope(t, tau_out);
}

void SafetySupervisor::checkLimits(std::int64_t step, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const int n = model_.dof();
  for (int i = 0; i < n; ++i) {
    if (q[i] < position_lower_[i] || q[i] > position_upper_[i]) {
      const double limit = q[i] < position_lower_[i] ? position_lower_[i] : position_upper_[i];
      char detail[160];
      std::snprintf(detail, sizeof detail, "joint %d (%s): position %.6g beyond limit %.6g", i,
                    model_.joint_names[static_cast<std::size_t>(i)].c_str(), q[i], limit);
      enabled_ = false;   // a limit trip ends the run: re-activation needs an enable request
      transition(state::kStopping, reason::kPositionLimit, step, i, q[i], limit, detail);
      return;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (std::abs(qd[i]) > velocity_limit_[i]) {
      char detail[160];
      std::snprintf(detail, sizeof detail, "joint %d (%s): velocity %.6g beyond limit %.6g", i,
                    model_.joint_names[static_cast<std::size_t>(i)].c_str(), qd[i], velocity_limit_[i]);
      enabled_ = false;
      transition(state::kStopping, reason::kVelocityLimit, step, i, qd[i], velocity_limit_[i], detail);
      return;
    }
  }
}

void SafetySupervisor::captureHold(const Eigen::VectorXd& q) {
  q_hold_ = q;
  hold_capture_pending_ = false;
  // Gains scaled by the joint's own inertia M_ii(q_hold): hold_kp, hold_kd act as omega^2 and 2 zeta omega
  // of each joint on its own, so one setting works from a 0.3 kg planar arm to a 20 kg manipulator.
  const Eigen::MatrixXd& mass_matrix = rmc::dynamics::crba(model_, data_, q);
  for (int i = 0; i < model_.dof(); ++i) {
    hold_stiffness_[i] = config_.hold_kp * mass_matrix(i, i);
    hold_damping_[i] = config_.hold_kd * mass_matrix(i, i);
  }
}

void SafetySupervisor::outputZero(double t, Eigen::VectorXd& tau_out) {
  // Zero torque (INIT, FAULT) is the safe output: it is not rate limited.
  tau_out.setZero();
  tau_previous_.setZero();
  have_previous_ = true;
  last_cycle_t_ = t;
}

void SafetySupervisor::envelope(double t, Eigen::VectorXd& tau) {
  const Eigen::Index n = tau.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    double value = tau[i];
    if (!std::isfinite(value)) value = 0.0, clamped_ = true;
    if (value > effort_[i]) value = effort_[i], clamped_ = true;
    if (value < -effort_[i]) value = -effort_[i], clamped_ = true;
    tau[i] = value;
  }
  if (config_.max_torque_rate > 0.0 && !config_.lockstep && have_previous_) {
    const double elapsed = t - last_cycle_t_;
    // A clock that stands still or runs backwards allows no change at all.
    const double max_change = std::isfinite(elapsed) && elapsed > 0.0 ? config_.max_torque_rate * elapsed : 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double change = tau[i] - tau_previous_[i];
      if (change > max_change) tau[i] = tau_previous_[i] + max_change, clamped_ = true;
      if (change < -max_change) tau[i] = tau_previous_[i] - max_change, clamped_ = true;
    }
  }
  tau_previous_ = tau;
  have_previous_ = true;
  last_cycle_t_ = t;
}

void SafetySupervisor::reject(const CommandCheck& check, std::int64_t step) {
  char detail[192];
  if (check.joint < 0) {
    std::snprintf(detail, sizeof detail, "command rejected: %.0f values, expected %.0f", check.value, check.limit);
  } else {
    std::snprintf(detail, sizeof detail, "command rejected: joint %d (%s) %s %.6g (limit +-%.6g)", check.joint,
                  model_.joint_names[static_cast<std::size_t>(check.joint)].c_str(),
                  check.reason == reason::kCommandNonFinite ? "non-finite" : "out of range", check.value,
                  check.limit);
  }
  const std::uint16_t why = check.reason == reason::kNone ? reason::kCommandOutOfRange : check.reason;
  // From ACTIVE the controller is no longer trusted: controlled stop. Otherwise a warning (same state).
  transition(state_ == state::kActive ? state::kStopping : state_, why, step, check.joint, check.value, check.limit,
             detail);
}

void SafetySupervisor::livelinessLost(std::int64_t step) {
  if (state_ != state::kActive) return;
  transition(state::kStopping, reason::kControllerLivelinessLost, step, -1, kNotApplicable, kNotApplicable,
             "controller liveliness lost");
}

void SafetySupervisor::commandDeadlineMissed(std::int64_t step) {
  if (state_ != state::kActive) return;
  transition(state::kStopping, reason::kCommandDeadlineMissed, step, -1, kNotApplicable, kNotApplicable,
             "command deadline missed");
}

void SafetySupervisor::driverError(std::int64_t step, const char* what) {
  enabled_ = false;
  if (state_ == state::kFault) return;
  char detail[256];
  std::snprintf(detail, sizeof detail, "driver error: %s", what ? what : "(no message)");
  transition(state::kFault, reason::kDriverError, step, -1, kNotApplicable, kNotApplicable, detail);
}

void SafetySupervisor::requestStop(std::int64_t step) {
  enabled_ = false;   // an operator stop holds until an explicit enable, even with auto_enable
  if (state_ == state::kActive) {
    transition(state::kStopping, reason::kOperatorRequest, step, -1, kNotApplicable, kNotApplicable,
               "operator stop request");
  } else if (state_ == state::kHold || state_ == state::kStopping) {
    transition(state_, reason::kOperatorRequest, step, -1, kNotApplicable, kNotApplicable,
               "operator stop request: disabled until enable");
  }
}

void SafetySupervisor::requestEstop(std::int64_t step) {
  enabled_ = false;
  if (state_ == state::kFault) return;
  transition(state::kFault, reason::kEstop, step, -1, kNotApplicable, kNotApplicable, "e-stop request: zero torque");
}

void SafetySupervisor::requestReset(std::int64_t step) {
  if (state_ != state::kFault) return;
  enabled_ = false;   // a reset acknowledges the fault; resuming is a separate, explicit enable
  // The robot may have moved under zero torque: hold where the next measurement finds it.
  hold_capture_pending_ = true;
  transition(state::kHold, reason::kReset, step, -1, kNotApplicable, kNotApplicable,
             "reset: holding position (enable to resume)");
}

void SafetySupervisor::requestEnable(std::int64_t /*step*/) {
  enabled_ = true;
}

void SafetySupervisor::transition(std::uint8_t to, std::uint16_t why, std::int64_t step, int joint, double value,
                                  double limit, const char* detail) {
  if (event_count_ == events_.size()) {   // full: drop the oldest
    event_head_ = (event_head_ + 1) % events_.size();
    --event_count_;
    ++dropped_events_;
  }
  SupervisorEvent& event = events_[(event_head_ + event_count_) % events_.size()];
  ++event_count_;
  event.from_state = state_;
  event.to_state = to;
  event.reason = why;
  event.joint = joint;
  event.value = value;
  event.limit = limit;
  event.step = step;
  std::snprintf(event.detail.data(), event.detail.size(), "%s", detail ? detail : "");
  state_ = to;
}

bool SafetySupervisor::popEvent(SupervisorEvent& event) {
  if (event_count_ == 0) return false;
  event = events_[event_head_];
  event_head_ = (event_head_ + 1) % events_.size();
  --event_count_;
  return true;
}

double SafetySupervisor::stopTimeBound(const Eigen::VectorXd& qd) const {
  double longest = 0.0;
  for (Eigen::Index i = 0; i < qd.size() && i < stop_deceleration_.size(); ++i) {
    longest = std::max(longest, std::abs(qd[i]) / stop_deceleration_[i]);
  }
  // + 5 / stop_gain: below stop_deceleration / stop_gain the velocity decays exponentially (time constant
  // 1 / stop_gain); STOPPING ends at this budget at the latest (see cycle()).
  return config_.command_timeout_s + longest + 5.0 / std::max(config_.stop_gain, 1e-9);
}

}  // namespace rmc::safety
