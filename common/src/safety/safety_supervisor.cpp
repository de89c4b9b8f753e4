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
#include "rmc/safety/black_box.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::safety {

namespace {

namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;

constexpr double kNotApplicable = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Commands this close to the limit are accepted (a controller clamping to the same limit may round up).
constexpr double kEffortRelativeSlack = 1e-9;
constexpr double kDefaultCollisionThreshold = 20.0;  // [N m]
constexpr double kDefaultObserverGain = 100.0;       // [1/s]
// The correction of a joint off its stop profile is at most this many times its stop_deceleration (the effort
// limits clamp it further): enough to hold back a joint that the others' deceleration drags along through a
// payload the model does not know.
constexpr double kStopCorrectionLimit = 10.0;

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

// A per-joint vector: empty -> `fallback`, otherwise exactly dof values, each finite and > 0 (>= 0 with
// `allow_zero`), or +inf with `allow_infinity`. Errors name the joint.
Eigen::VectorXd perJoint(const Eigen::VectorXd& given,
                         const Eigen::VectorXd& fallback,
                         const char* field,
                         const rmc::dynamics::Model& model,
                         bool allow_zero = false,
                         bool allow_infinity = false) {
  if (given.size() == 0) return fallback;
  if (given.size() != fallback.size()) {
    invalidField(field, "expected " + std::to_string(fallback.size()) + " values, got " +
                            std::to_string(given.size()));
  }
  for (Eigen::Index i = 0; i < given.size(); ++i) {
    const double v = given[i];
    const bool ok =
        (std::isfinite(v) && (allow_zero ? v >= 0.0 : v > 0.0)) || (allow_infinity && v == kInfinity);
    if (!ok) {
      invalidField(field, "element " + std::to_string(i) + " (joint " +
                              model.joint_names[static_cast<std::size_t>(i)] +
                              "): expected a finite number " + (allow_zero ? ">= 0" : "> 0") + ", got " +
                              std::to_string(v));
    }
  }
  return given;
}

bool allFinite(const Eigen::VectorXd& v) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// The speed profile of a controlled stop from speed v0 >= 0: the motion of dv/dt = -clamp(g v, +-a) (constant
// deceleration a down to a / g, then the exponential approach at rate g), t seconds after its start. Its
// acceleration is continuous (-a at the switch on both sides), so joints that end their constant-deceleration
// phase at different times do not jerk each other through the coupling.
double profileSpeed(double v0, double a, double g, double t) {
  const double switch_speed = a / g;
  const double t_switch = v0 > switch_speed ? (v0 - switch_speed) / a : 0.0;
  if (t < t_switch) return v0 - a * t;
  return std::min(v0, switch_speed) * std::exp(-g * (t - t_switch));
}

Eigen::VectorXd observerGain(const SupervisorConfig& c, const rmc::dynamics::Model& model) {
  return perJoint(c.observer_gain, Eigen::VectorXd::Constant(model.dof(), kDefaultObserverGain),
                  "observer_gain", model);
}

Eigen::VectorXd compensationGain(const SupervisorConfig& c, const rmc::dynamics::Model& model) {
  requirePositive(c.compensation_gain, "compensation_gain");
  return Eigen::VectorXd::Constant(model.dof(), c.compensation_gain);
}

}  // namespace

SupervisorConfig bridgeSupervisorDefaults(double period_s, bool lockstep) {
  SupervisorConfig c;
  // A controlled stop after 20 periods without a valid command (20 ms at 1 kHz): one late sample on a shared,
  // non-real-time machine must not stop the robot (libfranka likewise tolerates a few lost packets).
  c.command_timeout_s = 20.0 * period_s;
  c.lockstep = lockstep;
  // Joints whose URDF has no effort limit (effort="0", e.g. planar2, puma560): the supervisor still needs
  // one.
  c.fallback_effort = 1000.0;
  // Real time: torque changes are rate limited (5 N m per 1 ms step), so that HOLD -> ACTIVE, a controller
  // restart or a failover never jumps the torque. Lockstep: off (the run must equal `rmc sim`).
  c.max_torque_rate = lockstep ? 0.0 : 5000.0;
  return c;
}

SafetySupervisor::SafetySupervisor(const rmc::dynamics::Model& model, SupervisorConfig config)
    : model_(model),
      data_(model),
      config_(std::move(config)),
      observer_(model, compensationGain(config_, model)),
      detector_(model, observerGain(config_, model)) {
  const int n = model_.dof();
  if (n <= 0) throw std::invalid_argument("bridge.supervisor: the model has no movable joint");
  requirePositive(config_.fallback_effort, "fallback_effort");
  requireNonNegative(config_.max_torque_rate, "max_torque_rate");
  requirePositive(config_.stop_gain, "stop_gain");
  requirePositive(config_.stop_velocity_tolerance, "stop_velocity_tolerance");
  requirePositive(config_.stop_hold_velocity, "stop_hold_velocity");
  requirePositive(config_.stop_tracking_gain, "stop_tracking_gain");
  requireNonNegative(config_.hold_kp, "hold_kp");
  requireNonNegative(config_.hold_kd, "hold_kd");
  requirePositive(config_.command_timeout_s, "command_timeout_s");
  requireNonNegative(config_.position_limit_margin, "position_limit_margin");
  requirePositive(config_.velocity_limit_factor, "velocity_limit_factor");
  if (config_.collision_lookback_steps < 1 || config_.collision_lookback_steps > 100000) {
    invalidField("collision_lookback_steps",
                 "expected 1 .. 100000 cycles, got " + std::to_string(config_.collision_lookback_steps));
  }

  Eigen::VectorXd model_effort(n);
  for (int i = 0; i < n; ++i) {
    const auto& limits = model_.limits[static_cast<std::size_t>(i)];
    model_effort[i] = limits.effortKnown() ? limits.effort : config_.fallback_effort;
  }
  effort_ = perJoint(config_.effort_limits, model_effort, "effort_limits", model_);
  stop_deceleration_ =
      perJoint(config_.stop_deceleration, Eigen::VectorXd::Constant(n, kDefaultStopDeceleration), "stop_deceleration", model_);
  collision_threshold_ =
      perJoint(config_.collision_threshold, Eigen::VectorXd::Constant(n, kDefaultCollisionThreshold),
               "collision_threshold", model_);
  if (!config_.collision_detection) collision_threshold_.setConstant(kInfinity);
  max_tracking_error_ = perJoint(config_.max_tracking_error, Eigen::VectorXd::Constant(n, kInfinity),
                                 "max_tracking_error", model_, false, true);
  const Eigen::VectorXd margin =
      perJoint(config_.limit_margin, Eigen::VectorXd::Zero(n), "limit_margin", model_, true);
  const Eigen::VectorXd none_lower = Eigen::VectorXd::Constant(n, -kInfinity);
  const Eigen::VectorXd none_upper = Eigen::VectorXd::Constant(n, kInfinity);
  for (const auto* soft : {&config_.soft_lower_limits, &config_.soft_upper_limits}) {
    if (soft->size() != 0 && soft->size() != n) {
      invalidField(soft == &config_.soft_lower_limits ? "soft_lower_limits" : "soft_upper_limits",
                   "expected " + std::to_string(n) + " values, got " + std::to_string(soft->size()));
    }
  }

  // Limits as checked in cycle(): +-infinity where a joint has none (or the check is off), so the test is one
  // compare.
  position_lower_ = none_lower;
  position_upper_ = none_upper;
  velocity_limit_ = none_upper;
  window_lower_ = none_lower;
  window_upper_ = none_upper;
  for (int i = 0; i < n; ++i) {
    const auto& limits = model_.limits[static_cast<std::size_t>(i)];
    if (config_.check_position_limits && limits.hasPositionLimits()) {
      position_lower_[i] = limits.lower - config_.position_limit_margin;
      position_upper_[i] = limits.upper + config_.position_limit_margin;
    }
    if (config_.check_velocity_limits && limits.velocityKnown()) {
      velocity_limit_[i] = config_.velocity_limit_factor * limits.velocity;
    }
    // The window: URDF limits intersected with the soft limits, shrunk by the margin (never inverted).
    double lower = limits.hasPositionLimits() ? limits.lower : -kInfinity;
    double upper = limits.hasPositionLimits() ? limits.upper : kInfinity;
    if (config_.soft_lower_limits.size() == n && std::isfinite(config_.soft_lower_limits[i]))
      lower = std::max(lower, config_.soft_lower_limits[i]);
    if (config_.soft_upper_limits.size() == n && std::isfinite(config_.soft_upper_limits[i]))
      upper = std::min(upper, config_.soft_upper_limits[i]);
    if (std::isfinite(lower)) lower += margin[i];
    if (std::isfinite(upper)) upper -= margin[i];
    if (lower > upper) lower = upper = 0.5 * (lower + upper);
    window_lower_[i] = lower;
    window_upper_[i] = upper;
  }

  // Every vector cycle() touches is sized here: the cycle itself never allocates.
  q_hold_ = Eigen::VectorXd::Zero(n);
  tau_previous_ = Eigen::VectorXd::Zero(n);
  acceleration_ = Eigen::VectorXd::Zero(n);
  gravity_ = Eigen::VectorXd::Zero(n);
  last_command_ = Eigen::VectorXd::Zero(n);
  hold_mass_ = Eigen::MatrixXd::Zero(n, n);
  hold_acceleration_ = Eigen::VectorXd::Zero(n);
  frozen_compensation_ = Eigen::VectorXd::Zero(n);
  speed_floor_ = Eigen::VectorXd::Zero(n);
  stop_v0_ = Eigen::VectorXd::Zero(n);
  residual_history_ = Eigen::MatrixXd::Zero(n, config_.collision_lookback_steps);
  enabled_ = config_.auto_enable;
  state_ = state::kInit;
}

void SafetySupervisor::start(const Eigen::VectorXd& q, std::int64_t step) {
  if (state_ != state::kInit) return;
  if (q.size() != model_.dof() || !allFinite(q)) {
    protectiveStop(reason::kDriverError, step, -1, kNotApplicable, kNotApplicable,
                   "start: the measured position is not finite or has the wrong size", true);
    return;
  }
  captureHold(q);
  observer_.reset();
  detector_.reset();
  transition(state::kHold, reason::kStartup, step, -1, kNotApplicable, kNotApplicable,
             "started: holding position");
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

bool SafetySupervisor::clampSetpoint(Eigen::VectorXd& q_d,
                                     Eigen::VectorXd& qd_d,
                                     Eigen::VectorXd& qdd_d) const {
  const int n = model_.dof();
  if (!config_.clamp_setpoints || q_d.size() != n || qd_d.size() != n || qdd_d.size() != n) return false;
  bool changed = false;
  for (int i = 0; i < n; ++i) {
    // Comparisons false for NaN: a non-finite setpoint is left to the controller's own checks.
    if (q_d[i] < window_lower_[i] || q_d[i] > window_upper_[i]) {
      q_d[i] = q_d[i] < window_lower_[i] ? window_lower_[i] : window_upper_[i];
      qd_d[i] = 0.0;
      qdd_d[i] = 0.0;
      changed = true;
    }
  }
  return changed;
}

void SafetySupervisor::cycle(double t,
                             std::int64_t step,
                             const Eigen::VectorXd& q,
                             const Eigen::VectorXd& qd,
                             const Eigen::VectorXd* command,
                             Eigen::VectorXd& tau_out) {
  SupervisorInput input;
  input.t = t;
  input.step = step;
  input.q = &q;
  input.qd = &qd;
  input.command = command;
  cycle(input, tau_out);
}

void SafetySupervisor::updateObserver(const SupervisorInput& in) {
  const Eigen::VectorXd& applied =
      in.tau_measured && in.tau_measured->size() == model_.dof() ? *in.tau_measured : tau_previous_;
  const double dt = in.t - last_observer_t_;
  observer_.update(*in.q, *in.qd, applied, dt);
  // A wrong size or non-finite estimate is ignored (the detector keeps the parameters it has).
  if (in.phi_hat) detector_.setParameters(*in.phi_hat);
  detector_.update(*in.q, *in.qd, applied, dt);
  last_observer_t_ = in.t;
  // The estimates of the last cycles: after a collision, d is the one from before the contact.
  residual_history_.col(history_next_) = observer_.residual();
  history_next_ = (history_next_ + 1) % static_cast<int>(residual_history_.cols());
  history_count_ = std::min(history_count_ + 1, static_cast<int>(residual_history_.cols()));
}

const Eigen::VectorXd& SafetySupervisor::compensation() const {
  // STOPPING always compensates the live estimate: the joints follow their profiles and come to rest within
  // the bound, also against a contact that persists. HOLD after a collision uses the estimate from before the
  // contact: the robot then yields to a persisting contact like the spring M(q_hold) hold_kp instead of holding
  // its place against it with the observer's integral action.
  return compensation_frozen_ && state_ == rmc::transport::supervisor::kHold ? frozen_compensation_
                                                                             : observer_.residual();
}

void SafetySupervisor::cycle(const SupervisorInput& in, Eigen::VectorXd& tau_out) {
  const int n = model_.dof();
  if (tau_out.size() != n) tau_out.resize(n);  // the bridge sizes it once; this is for careless callers
  clamped_ = false;
  const Eigen::VectorXd* command = in.command;

  // A measurement we cannot trust: nothing model-based can be computed from it.
  if (!in.q || !in.qd || in.q->size() != n || in.qd->size() != n || !allFinite(*in.q) || !allFinite(*in.qd)) {
    if (state_ != state::kFault) {
      protectiveStop(reason::kDriverError, in.step, -1, kNotApplicable, kNotApplicable,
                     "measurement not finite or of the wrong size: zero torque", true);
    }
    observer_.reset();
    detector_.reset();
    outputZero(in.t, tau_out);
    recordBlackBox(in, tau_out);
    return;
  }
  const Eigen::VectorXd& q = *in.q;
  const Eigen::VectorXd& qd = *in.qd;
  if (state_ != state::kInit) updateObserver(in);

  // cycle() is given checked commands; a wrong size or non-finite value here is still refused, not clamped.
  if (command) {
    const CommandCheck check = checkCommand(command->data(), static_cast<std::size_t>(command->size()));
    if (check.reason == reason::kCommandNonFinite || (check.reason != reason::kNone && check.joint < 0)) {
      reject(check, in.step);
      command = nullptr;
    }
  }

  if (state_ == state::kInit || state_ == state::kFault) {
    outputZero(in.t, tau_out);
    recordBlackBox(in, tau_out);
    return;
  }

  if (state_ == state::kActive && command == nullptr && in.t - last_command_t_ > config_.command_timeout_s) {
    char detail[128];
    std::snprintf(detail, sizeof detail, "no command for %.6g s (timeout %.6g s)", in.t - last_command_t_,
                  config_.command_timeout_s);
    protectiveStop(reason::kCommandDeadlineMissed, in.step, -1, in.t - last_command_t_,
                   config_.command_timeout_s, detail, false);
  }

  if (state_ == state::kStopping) {
    if (!stopping_timed_) beginStop(in.t, qd);
    int faster = -1;
    for (int i = 0; i < n; ++i) {
      const double speed = std::abs(qd[i]);
      if (speed > speed_floor_[i] + config_.stop_velocity_tolerance && faster < 0) faster = i;
      speed_floor_[i] = std::min(speed_floor_[i], speed);
    }
    if (faster >= 0 && !speed_warned_) {
      speed_warned_ = true;
      ++speed_increases_;
      char detail[192];
      std::snprintf(detail, sizeof detail,
                    "controlled stop: joint %d (%s) sped up to %.4g rad/s (slowest so far %.4g)", faster,
                    model_.joint_names[static_cast<std::size_t>(faster)].c_str(), std::abs(qd[faster]),
                    speed_floor_[faster]);
      transition(state_, reason::kStopSpeedIncrease, in.step, faster, std::abs(qd[faster]),
                 speed_floor_[faster], detail);
    }
    double fastest = 0.0;
    int fastest_joint = 0;
    for (int i = 0; i < n; ++i) {
      if (std::abs(qd[i]) > fastest) fastest = std::abs(qd[i]), fastest_joint = i;
    }
    const bool stopped = fastest <= config_.stop_velocity_tolerance;
    const bool budget_spent = in.t - stopping_start_t_ >= stopping_budget_s_;
    if (stopped || (budget_spent && fastest <= config_.stop_hold_velocity)) {
      captureHold(q);
      hold_entered_after_stop_t_ = in.t;
      transition(
          state::kHold, reason::kStopComplete, in.step, -1, fastest, config_.stop_velocity_tolerance,
          stopped ? "stopped: holding position" : "stop time budget spent, nearly at rest: holding position");
    } else if (budget_spent) {
      // The controlled stop failed to bring the robot to rest in its budget: a category-0 stop (zero torque,
      // brakes on a real robot) instead of holding a moving robot.
      char detail[192];
      std::snprintf(
          detail, sizeof detail,
          "controlled stop not at rest after its budget of %.4g s: joint %d (%s) at %.4g rad/s (> %.4g)",
          stopping_budget_s_, fastest_joint,
          model_.joint_names[static_cast<std::size_t>(fastest_joint)].c_str(), fastest,
          config_.stop_hold_velocity);
      protectiveStop(reason::kStopTimeout, in.step, fastest_joint, fastest, config_.stop_hold_velocity,
                     detail, true);
    }
  }
  if (state_ != state::kStopping) stopping_timed_ = false;

  if (state_ == state::kHold) {
    if (hold_capture_pending_) captureHold(q);
    // After a controlled stop, commands re-activate only after reactivate_delay_s in HOLD: the trajectory
    // generator and the controller first see the robot at rest (their setpoints and states restart there).
    const bool settled =
        hold_entered_after_stop_t_ < 0.0 || in.t - hold_entered_after_stop_t_ >= config_.reactivate_delay_s;
    if (command && enabled_ && settled) {
      hold_entered_after_stop_t_ = -1.0;
      compensation_frozen_ = false;
      stop_reason_ = reason::kNone;
      transition(state::kActive, reason::kCommandsArrived, in.step, -1, kNotApplicable, kNotApplicable,
                 config_.lockstep ? "commands arrived (lockstep)" : "commands arrived");
    }
  }

  if (state_ == state::kActive) {
    if (command) {
      last_command_ = *command;
      last_command_t_ = in.t;
    }
    checkActive(in);  // may leave ACTIVE for STOPPING
  }

  const Eigen::VectorXd& d = compensation();
  switch (state_) {
    case state::kActive:
      tau_out = last_command_;  // zero-order hold between commands, up to the timeout
      break;
    case state::kStopping: {
      if (!stopping_timed_) beginStop(in.t, qd);  // entered in this cycle (after the STOPPING block)
      // Each joint follows a velocity profile from its speed v0_i at the start of the stop to rest: constant
      // deceleration stop_deceleration_i down to a_i / stop_gain, then exponential (profileSpeed), with
      //   a_i = dv_ref,i/dt - stop_tracking_gain (qd_i - v_ref,i),
      // the correction at most kStopCorrectionLimit stop_deceleration_i (a joint that falls behind its
      // profile catches up, one the others drag along is held back), and a_i never along the joint's motion.
      // The torque is the inverse dynamics on the bridge's model,
      //   rnea(q, qd, a) = M(q) a + C(q, qd) qd + g(q),
      // minus d: what the model does not explain (an unknown payload, friction) is compensated, so the joints
      // follow the profile whatever the payload and the stop ends within stopTimeBound(). The reference
      // acceleration over the coming period T (the last cycle's) lands exactly on the profile, also where the
      // profile ends within the period, so that a joint does not overshoot zero speed.
      const double elapsed = std::max(in.t - stopping_start_t_, 0.0);
      const double period = have_previous_ && in.t > last_cycle_t_ ? in.t - last_cycle_t_ : 0.0;
      const double g = config_.stop_gain;
      for (int i = 0; i < n; ++i) {
        const double a = stop_deceleration_[i];
        const double v0 = stop_v0_[i];
        const double direction = v0 > 0.0 ? 1.0 : (v0 < 0.0 ? -1.0 : 0.0);
        const double speed_ref = profileSpeed(std::abs(v0), a, g, elapsed);
        const double speed_next = profileSpeed(std::abs(v0), a, g, elapsed + period);
        const double a_ref = period > 0.0 ? direction * (speed_next - speed_ref) / period
                                          : -direction * std::min(a, g * speed_ref);
        const double correction = -config_.stop_tracking_gain * (qd[i] - direction * speed_ref);
        double wanted = a_ref + std::clamp(correction, -kStopCorrectionLimit * a, kStopCorrectionLimit * a);
        if (wanted * qd[i] > 0.0) wanted = 0.0;
        acceleration_[i] = wanted;
      }
      tau_out = rmc::dynamics::rnea(model_, data_, q, qd, acceleration_);
      tau_out -= d;
      break;
    }
    case state::kHold: {
      // g(q) + M(q_hold) (hold_kp (q_hold - q) - hold_kd qd) - d: on the model, every joint and every mode of
      // the arm is a critically damped 20 rad/s (with the defaults) second-order system. (Gains scaled by
      // M_ii alone leave modes of coupled joints, e.g. panda_joint1 and panda_joint3 when panda_joint2 is at
      // 0, hundreds of times faster than that: unstable at 1 kHz.)
      for (int i = 0; i < n; ++i) {
        hold_acceleration_[i] = config_.hold_kp * (q_hold_[i] - q[i]) - config_.hold_kd * qd[i];
      }
      tau_out.noalias() = hold_mass_ * hold_acceleration_;
      tau_out += rmc::dynamics::computeGravity(model_, data_, q);
      tau_out -= d;
      break;
    }
    default:
      outputZero(in.t, tau_out);
      recordBlackBox(in, tau_out);
      return;
  }
  envelope(in.t, tau_out);
  recordBlackBox(in, tau_out);
}

void SafetySupervisor::beginStop(double t, const Eigen::VectorXd& qd) {
  // The stop has a time budget: the profile's deceleration time plus 5 time constants of the final
  // exponential approach (stopTimeBound). Speeds are watched from here on: none may grow.
  stopping_timed_ = true;
  speed_warned_ = false;
  stopping_start_t_ = t;
  stopping_budget_s_ = stopTimeBound(qd) - config_.command_timeout_s;
  speed_floor_ = qd.cwiseAbs();
  stop_v0_ = qd;
}

void SafetySupervisor::checkActive(const SupervisorInput& in) {
  const int n = model_.dof();
  const Eigen::VectorXd& q = *in.q;
  const Eigen::VectorXd& qd = *in.qd;
  char detail[200];
  for (int i = 0; i < n; ++i) {
    if (q[i] < position_lower_[i] || q[i] > position_upper_[i]) {
      const double limit = q[i] < position_lower_[i] ? position_lower_[i] : position_upper_[i];
      std::snprintf(detail, sizeof detail, "joint %d (%s): position %.6g beyond limit %.6g", i,
                    model_.joint_names[static_cast<std::size_t>(i)].c_str(), q[i], limit);
      protectiveStop(reason::kPositionLimit, in.step, i, q[i], limit, detail, true);  // needs an enable
      return;
    }
  }
  if (config_.braking_distance_check) {
    // Where the joint would come to rest if the stop began now: one more period at qd (the command is applied
    // a period after the measurement at the latest), the constant deceleration qd|qd| / (2 a), and the
    // exponential tail of a = -stop_gain qd below a / stop_gain, a / (2 stop_gain^2) further.
    const double period = have_previous_ ? std::max(in.t - last_cycle_t_, 0.0) : 0.0;
    for (int i = 0; i < n; ++i) {
      if (qd[i] == 0.0) continue;
      const double a = stop_deceleration_[i];
      const double direction = qd[i] > 0.0 ? 1.0 : -1.0;
      const double rest = q[i] + qd[i] * period + qd[i] * std::abs(qd[i]) / (2.0 * a) +
                          direction * a / (2.0 * config_.stop_gain * config_.stop_gain);
      const double limit = direction > 0.0 ? window_upper_[i] : window_lower_[i];
      if (direction > 0.0 ? rest > limit : rest < limit) {
        std::snprintf(
            detail, sizeof detail,
            "joint %d (%s): braking distance: at %.6g rad/s from %.6g it would stop at %.6g, beyond %.6g "
            "(limit - margin)",
            i, model_.joint_names[static_cast<std::size_t>(i)].c_str(), qd[i], q[i], rest, limit);
        protectiveStop(reason::kPositionLimit, in.step, i, rest, limit, detail, true);
        return;
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    if (std::abs(qd[i]) > velocity_limit_[i]) {
      std::snprintf(detail, sizeof detail, "joint %d (%s): velocity %.6g beyond limit %.6g", i,
                    model_.joint_names[static_cast<std::size_t>(i)].c_str(), qd[i], velocity_limit_[i]);
      protectiveStop(reason::kVelocityLimit, in.step, i, qd[i], velocity_limit_[i], detail, true);
      return;
    }
  }
  if (config_.collision_detection && detector_.running()) {
    const Eigen::VectorXd& r = externalTorque();
    int worst = -1;
    double worst_ratio = 1.0;
    for (int i = 0; i < n; ++i) {
      const double ratio = std::abs(r[i]) / collision_threshold_[i];
      if (ratio > worst_ratio) worst_ratio = ratio, worst = i;
    }
    if (worst >= 0) {
      std::snprintf(
          detail, sizeof detail,
          "collision: joint %d (%s): estimated external torque %.4g N m beyond the threshold %.4g N m", worst,
          model_.joint_names[static_cast<std::size_t>(worst)].c_str(), r[worst], collision_threshold_[worst]);
      // d from before the contact: the stop compensates the model error, not the collision.
      const int lookback = std::min(history_count_, static_cast<int>(residual_history_.cols()));
      const int cols = static_cast<int>(residual_history_.cols());
      frozen_compensation_ = residual_history_.col(((history_next_ - lookback) % cols + cols) % cols);
      compensation_frozen_ = true;
      protectiveStop(reason::kCollision, in.step, worst, r[worst], collision_threshold_[worst], detail, true);
      return;
    }
  }
  if (in.q_d && in.q_d->size() == n) {
    for (int i = 0; i < n; ++i) {
      const double error = (*in.q_d)[i] - q[i];
      if (std::abs(error) >
          max_tracking_error_[i]) {  // false for NaN: a bad setpoint is not a tracking error
        std::snprintf(detail, sizeof detail, "joint %d (%s): tracking error %.6g rad beyond %.6g", i,
                      model_.joint_names[static_cast<std::size_t>(i)].c_str(), error, max_tracking_error_[i]);
        protectiveStop(reason::kTrackingError, in.step, i, error, max_tracking_error_[i], detail, true);
        return;
      }
    }
  }
}

void SafetySupervisor::captureHold(const Eigen::VectorXd& q) {
  q_hold_ = q;
  hold_capture_pending_ = false;
  // The gains act through M(q_hold): hold_kp, hold_kd are omega^2 and 2 zeta omega of every mode, so one
  // setting works from a 0.3 kg planar arm to a 20 kg manipulator.
  hold_mass_ = rmc::dynamics::crba(model_, data_, q);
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
    const double max_change =
        std::isfinite(elapsed) && elapsed > 0.0 ? config_.max_torque_rate * elapsed : 0.0;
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

void SafetySupervisor::recordBlackBox(const SupervisorInput& in, const Eigen::VectorXd& tau_out) {
  if (!black_box_) return;
  BlackBoxSample s;
  s.t = in.t;
  s.step = in.step;
  s.state = state_;
  s.reason = stop_reason_;
  s.q = in.q;
  s.qd = in.qd;
  s.q_d = in.q_d;
  s.command = in.command;
  s.tau = &tau_out;
  s.tau_measured = in.tau_measured;
  s.tau_ext = &externalTorque();
  black_box_->record(s);
}

void SafetySupervisor::protectiveStop(std::uint16_t why,
                                      std::int64_t step,
                                      int joint,
                                      double value,
                                      double limit,
                                      const char* detail,
                                      bool disable) {
  if (disable) enabled_ = false;  // needs an enable request to resume, even with auto_enable
  const bool fault = why == reason::kDriverError || why == reason::kEstop || why == reason::kStopTimeout;
  const std::uint8_t to = fault ? state::kFault : (state_ == state::kActive ? state::kStopping : state_);
  if (to != state_) stop_reason_ = why;
  char text[256];
  const char* shown = detail ? detail : "";
  char path[200];
  if (to != state_ && black_box_ && black_box_->trigger(step, why, path, sizeof path)) {
    std::snprintf(text, sizeof text, "%s; black box: %s", shown, path);
    shown = text;
  }
  transition(to, why, step, joint, value, limit, shown);
}

void SafetySupervisor::reject(const CommandCheck& check, std::int64_t step) {
  char detail[192];
  if (check.joint < 0) {
    std::snprintf(detail, sizeof detail, "command rejected: %.0f values, expected %.0f", check.value,
                  check.limit);
  } else {
    std::snprintf(detail, sizeof detail, "command rejected: joint %d (%s) %s %.6g (limit +-%.6g)",
                  check.joint, model_.joint_names[static_cast<std::size_t>(check.joint)].c_str(),
                  check.reason == reason::kCommandNonFinite ? "non-finite" : "out of range", check.value,
                  check.limit);
  }
  const std::uint16_t why = check.reason == reason::kNone ? reason::kCommandOutOfRange : check.reason;
  // From ACTIVE the controller is no longer trusted: controlled stop. Otherwise a warning (same state).
  protectiveStop(why, step, check.joint, check.value, check.limit, detail, false);
}

void SafetySupervisor::livelinessLost(std::int64_t step) {
  if (state_ != state::kActive) return;
  protectiveStop(reason::kControllerLivelinessLost, step, -1, kNotApplicable, kNotApplicable,
                 "controller liveliness lost", false);
}

void SafetySupervisor::driverError(std::int64_t step, const char* what) {
  enabled_ = false;
  if (state_ == state::kFault) return;
  char detail[256];
  std::snprintf(detail, sizeof detail, "driver error: %s", what ? what : "(no message)");
  protectiveStop(reason::kDriverError, step, -1, kNotApplicable, kNotApplicable, detail, true);
}

void SafetySupervisor::requestStop(std::int64_t step) {
  if (state_ == state::kActive) {
    protectiveStop(reason::kOperatorRequest, step, -1, kNotApplicable, kNotApplicable,
                   "operator stop request", true);
  } else if (state_ == state::kHold || state_ == state::kStopping) {
    enabled_ = false;  // an operator stop holds until an explicit enable, even with auto_enable
    stop_reason_ = reason::kOperatorRequest;
    transition(state_, reason::kOperatorRequest, step, -1, kNotApplicable, kNotApplicable,
               "operator stop request: disabled until enable");
  } else {
    enabled_ = false;
  }
}

void SafetySupervisor::requestEstop(std::int64_t step) {
  enabled_ = false;
  if (state_ == state::kFault) return;
  protectiveStop(reason::kEstop, step, -1, kNotApplicable, kNotApplicable, "e-stop request: zero torque",
                 true);
}

void SafetySupervisor::requestReset(std::int64_t step) {
  if (state_ != state::kFault) return;
  enabled_ = false;  // a reset acknowledges the fault; resuming is a separate, explicit enable
  // The robot may have moved under zero torque: hold where the next measurement finds it.
  hold_capture_pending_ = true;
  compensation_frozen_ = false;
  transition(state::kHold, reason::kReset, step, -1, kNotApplicable, kNotApplicable,
             "reset: holding position (enable to resume)");
}

void SafetySupervisor::requestEnable(std::int64_t /*step*/) {
  enabled_ = true;
}

void SafetySupervisor::transition(std::uint8_t to,
                                  std::uint16_t why,
                                  std::int64_t step,
                                  int joint,
                                  double value,
                                  double limit,
                                  const char* detail) {
  if (event_count_ == events_.size()) {  // full: drop the oldest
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

const char* stateName(std::uint8_t value) {
  switch (value) {
    case state::kInit:
      return "INIT";
    case state::kHold:
      return "HOLD";
    case state::kActive:
      return "ACTIVE";
    case state::kStopping:
      return "STOPPING";
    case state::kFault:
      return "FAULT";
  }
  return "UNKNOWN";
}

const char* reasonName(std::uint16_t value) {
  switch (value) {
    case reason::kNone:
      return "NONE";
    case reason::kStartup:
      return "STARTUP";
    case reason::kCommandsArrived:
      return "COMMANDS_ARRIVED";
    case reason::kCommandDeadlineMissed:
      return "COMMAND_DEADLINE_MISSED";
    case reason::kControllerLivelinessLost:
      return "CONTROLLER_LIVELINESS_LOST";
    case reason::kCommandNonFinite:
      return "COMMAND_NON_FINITE";
    case reason::kCommandOutOfRange:
      return "COMMAND_OUT_OF_RANGE";
    case reason::kCommandStale:
      return "COMMAND_STALE";
    case reason::kPositionLimit:
      return "POSITION_LIMIT";
    case reason::kVelocityLimit:
      return "VELOCITY_LIMIT";
    case reason::kEstop:
      return "ESTOP";
    case reason::kDriverError:
      return "DRIVER_ERROR";
    case reason::kStopComplete:
      return "STOP_COMPLETE";
    case reason::kReset:
      return "RESET";
    case reason::kOperatorRequest:
      return "OPERATOR_REQUEST";
    case reason::kShutdown:
      return "SHUTDOWN";
    case reason::kCollision:
      return "COLLISION";
    case reason::kTrackingError:
      return "TRACKING_ERROR";
    case reason::kControllerFault:
      return "CONTROLLER_FAULT";
    case reason::kControllerChanged:
      return "CONTROLLER_CHANGED";
    case reason::kRejectedPeer:
      return "REJECTED_PEER";
    case reason::kStopTimeout:
      return "STOP_TIMEOUT";
    case reason::kStopSpeedIncrease:
      return "STOP_SPEED_INCREASE";
  }
  return "UNKNOWN";
}

bool SafetySupervisor::setCollisionThreshold(const Eigen::VectorXd& threshold) {
  if (!config_.collision_detection || threshold.size() != collision_threshold_.size()) return false;
  for (Eigen::Index i = 0; i < threshold.size(); ++i)
    if (!std::isfinite(threshold[i]) || !(threshold[i] > 0.0)) return false;
  collision_threshold_ = threshold;
  return true;
}

bool SafetySupervisor::setMaxTrackingError(const Eigen::VectorXd& limit) {
  if (limit.size() != max_tracking_error_.size()) return false;
  for (Eigen::Index i = 0; i < limit.size(); ++i)
    if (std::isnan(limit[i]) || !(limit[i] > 0.0)) return false;
  max_tracking_error_ = limit;
  return true;
}

}  // namespace rmc::safety
