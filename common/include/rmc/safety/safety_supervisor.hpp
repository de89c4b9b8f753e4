// The safety supervisor: the last thing before the driver (libfranka style: finite check, limits, rate limit,
// then the driver). Transport-free: the bridge and `rmc sim` feed it commands and measurements and send its
// output torque to the driver / plant. Whatever the input, the output torque is finite and within the effort
// limits. Its behaviour is a pure function of the configuration and the inputs of each cycle (t, step, q, qd,
// command, applied torque, setpoint, parameter estimate) plus the requests, so a lockstep bridge at t = k T
// and `rmc sim` produce the same torques.
//
// States (values = supervisor::k* of messages.hpp):
//   INIT -> HOLD       on start() (REASON_STARTUP)
//   HOLD -> ACTIVE     a valid command arrives and the supervisor is enabled (REASON_COMMANDS_ARRIVED)
//   ACTIVE -> STOPPING command timeout (REASON_COMMAND_DEADLINE_MISSED), controller liveliness lost, rejected
//                      command (non-finite / out of range / wrong size), position limit (beyond it, or the
//                      braking distance would pass it), velocity limit, collision (momentum observer),
//                      tracking error, operator stop request
//   STOPPING -> HOLD   all |qd_i| <= stop_velocity_tolerance (REASON_STOP_COMPLETE), or the time budget is
//                      spent with all |qd_i| <= stop_hold_velocity
//   STOPPING -> FAULT  the budget is spent with a joint faster than stop_hold_velocity (REASON_STOP_TIMEOUT)
//   any -> FAULT       e-stop request, driver error (zero torque); FAULT -> HOLD only on a reset request
//
// Torques, with d the estimate of everything the nominal model does not explain (an unknown payload,
// friction, a model error: the momentum observer of compensation_gain; in the HOLD after a collision, its
// estimate from collision_lookback_steps before the detection, so that the robot yields to the contact):
//   HOLD:     g(q) + M(q_hold) (hold_kp (q_hold - q) - hold_kd qd) - d    (q_hold: q when HOLD was entered)
//   STOPPING: M(q) a + C(q, qd) qd + g(q) - d, each a_i tracking a velocity profile from the joint's speed at
//             the start of the stop to rest (constant stop_deceleration_i, then an exponential tail at
//             stop_gain) with the feedback stop_tracking_gain, and never along the joint's motion
//   ACTIVE:   the command
// Then, in every state: non-finite -> 0, clamp to +-effort, rate limit (max_torque_rate).
// Lockstep (`lockstep`): no rate limit, so that a lockstep run reproduces `rmc sim`.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/safety/momentum_observer.hpp"

namespace rmc::safety {

class BlackBox;

// STOPPING's deceleration of every joint unless configured [rad/s^2].
inline constexpr double kDefaultStopDeceleration = 10.0;

// The fields' defaults are the bridge's (bridgeSupervisorDefaults and the deployment config's declarations,
// services/common/deployment_config.cpp, agree; a test checks them) except command_timeout_s and max_torque_rate,
// which the bridge sets from its period and mode.
struct SupervisorConfig {
  Eigen::VectorXd effort_limits;          // [N m]; empty = the model's (unknown ones: fallback_effort)
  double fallback_effort = 1000.0;        // for joints whose URDF effort limit is unknown (0)
  double max_torque_rate = 0.0;           // [N m / s] per joint, 0 = off
  Eigen::VectorXd stop_deceleration;      // [rad/s^2]; empty = 10 for every joint
  double stop_gain = 50.0;                // [1/s] a = -stop_gain qd, clamped to stop_deceleration
  double stop_velocity_tolerance = 1e-3;  // [rad/s] STOPPING -> HOLD when every |qd_i| is below
  double stop_hold_velocity = 0.05;       // [rad/s] budget spent: HOLD if every |qd_i| is below, else FAULT
  double stop_tracking_gain = 200.0;      // [1/s] feedback of a joint's velocity onto its stop profile
  double compensation_gain = 300.0;       // [1/s] observer whose estimate d HOLD and STOPPING compensate
  double hold_kp = 400.0;                 // [1/s^2] HOLD stiffness, through M(q_hold): 20 rad/s
  double hold_kd = 40.0;                  // [1/s] HOLD damping, through M(q_hold): critical
  double command_timeout_s = 2e-3;        // no valid command for longer than this in ACTIVE -> STOPPING
  bool check_position_limits = true;      // q outside [lower, upper] (URDF, revolute joints with limits)
  double position_limit_margin = 0.0;     // [rad] tolerance beyond the limits
  bool check_velocity_limits = true;      // |qd_i| > velocity limit (URDF; unknown limits not checked)
  double velocity_limit_factor = 1.0;     // limit = factor * URDF velocity
  bool lockstep = false;                  // no rate limit (see above)
  bool auto_enable = true;          // HOLD -> ACTIVE on the first valid command without an enable request
  double reactivate_delay_s = 0.1;  // after a controlled stop: time in HOLD before commands re-activate

  // The `safety:` settings (safety_settings.hpp; applySafetySettings() fills them). The defaults here keep
  // the supervisor as it was before them: no collision, tracking-error or braking-distance check.
  bool collision_detection = false;  // |tau_ext,i| > collision_threshold_i in ACTIVE -> STOPPING (COLLISION)
  Eigen::VectorXd collision_threshold;  // [N m]; empty = 20 for every joint
  Eigen::VectorXd observer_gain;        // [1/s] momentum observer K_O; empty = 100 for every joint
  int collision_lookback_steps = 20;    // after a collision, d = the estimate this many cycles before it
  Eigen::VectorXd max_tracking_error;   // [rad] |q_d,i - q_i| above -> STOPPING (TRACKING_ERROR); empty = off
  bool braking_distance_check = false;  // the stopping point would pass [lower + margin, upper - margin]
  Eigen::VectorXd limit_margin;         // [rad] per joint >= 0; empty = 0
  bool clamp_setpoints = false;         // clampSetpoint() clamps into the same window (false: leaves them)
  Eigen::VectorXd soft_lower_limits, soft_upper_limits;  // URDF <safety_controller>; empty or +-inf = none
};

// The bridge's configuration before its `bridge.supervisor` keys: a controlled stop after 20 periods without
// a valid command, fallback_effort 1000 N m, and in real time a torque rate limit of 5 N m per 1 ms (off in
// lockstep). `rmc sim` uses bridgeSupervisorDefaults(T, true) plus the scenario's `safety:` section.
SupervisorConfig bridgeSupervisorDefaults(double period_s, bool lockstep);

// A transition or a warning, with its reason (REASON_* of messages.hpp).
struct SupervisorEvent {
  std::uint8_t from_state = 0, to_state = 0;
  std::uint16_t reason = 0;
  int joint = -1;
  double value = 0.0, limit = 0.0;  // NaN when not applicable
  std::int64_t step = -1;
  std::array<char, 256> detail{};  // NUL-terminated, fixed size: raising an event does not allocate
};

// Result of checkCommand.
struct CommandCheck {
  std::uint16_t reason = 0;  // REASON_NONE if acceptable
  int joint = -1;
  double value = 0.0, limit = 0.0;
};

// The inputs of one cycle. Only t, step, q and qd are required; the pointers may be null.
struct SupervisorInput {
  double t = 0.0;  // [s], monotonic (timeout, rate limit, observer)
  std::int64_t step = 0;
  const Eigen::VectorXd* q = nullptr;        // measured at t (required)
  const Eigen::VectorXd* qd = nullptr;       // (required)
  const Eigen::VectorXd* command = nullptr;  // the valid command of this cycle (checkCommand passed) or null
  const Eigen::VectorXd* tau_measured = nullptr;  // torque applied over the last period (the driver's
                                                  //   tau_measured); null: the supervisor's own last output
  const Eigen::VectorXd* q_d = nullptr;      // the setpoint the command answers, for the tracking-error check
  const Eigen::VectorXd* phi_hat = nullptr;  // the scheme's current parameter estimate (10 n) for the
                                             //   observer's model; null: keep the parameters it has
};

class SafetySupervisor {
 public:
  // Throws std::invalid_argument naming the field (e.g. "bridge.supervisor.effort_limits: expected 7
  // values").
  SafetySupervisor(const rmc::dynamics::Model& model, SupervisorConfig config);
  // The model is kept by reference: it must outlive the supervisor (a temporary would dangle).
  SafetySupervisor(rmc::dynamics::Model&& model, SupervisorConfig config) = delete;

  std::uint8_t state() const { return state_; }
  // Why the supervisor is not ACTIVE: the reason of the stop, fault or disabling request in effect (e.g.
  // REASON_COLLISION through STOPPING and the HOLD after it); REASON_NONE while ACTIVE and before any stop.
  std::uint16_t stopReason() const { return stop_reason_; }
  const Eigen::VectorXd& effortLimits() const { return effort_; }
  const SupervisorConfig& config() const { return config_; }
  // The estimate of the external joint torques at the last cycle [N m] (zero until the observer runs): the
  // momentum observer of observer_gain on the scheme's parameter estimate when one is given
  // (SupervisorInput::phi_hat), on the nominal model otherwise. The collision check uses it.
  const Eigen::VectorXd& externalTorque() const { return detector_.residual(); }
  // d, the torque HOLD and STOPPING subtract (see the top of this file) [N m].
  const Eigen::VectorXd& compensationTorque() const { return compensation(); }
  // The position window of the braking-distance check and the setpoint clamp: the URDF limits intersected
  // with the soft limits, shrunk by limit_margin (+-inf where a joint has none).
  const Eigen::VectorXd& windowLower() const { return window_lower_; }
  const Eigen::VectorXd& windowUpper() const { return window_upper_; }

  // INIT -> HOLD at measured q.
  void start(const Eigen::VectorXd& q, std::int64_t step);

  // Checks a received torque: size == dof, every element finite, |tau_i| <= effort_i (1e-9 relative slack).
  CommandCheck checkCommand(const double* tau, std::size_t size) const;

  // With clamp_setpoints: q_d,i clamped into the window; where clamped, qd_d,i and qdd_d,i become 0. Returns
  // true if anything changed. Sizes must be dof (otherwise nothing is done). Never allocates.
  bool clampSetpoint(Eigen::VectorXd& q_d, Eigen::VectorXd& qd_d, Eigen::VectorXd& qdd_d) const;

  // One control cycle. Writes the torque for the driver into tau_out (sized dof). Never allocates.
  void cycle(const SupervisorInput& input, Eigen::VectorXd& tau_out);
  // The same with only the required inputs (as before the safety settings).
  void cycle(double t,
             std::int64_t step,
             const Eigen::VectorXd& q,
             const Eigen::VectorXd& qd,
             const Eigen::VectorXd* command,
             Eigen::VectorXd& tau_out);
  // True if the last cycle's output torque was changed by the clamp or the rate limit.
  bool lastCycleClamped() const { return clamped_; }

  // External triggers. reject(): a command failed checkCommand (-> STOPPING from ACTIVE, event either way).
  void reject(const CommandCheck& check, std::int64_t step);
  void livelinessLost(std::int64_t step);                 // -> STOPPING (from ACTIVE)
  void driverError(std::int64_t step, const char* what);  // -> FAULT
  void requestStop(std::int64_t step);                    // -> STOPPING (ACTIVE) / stays HOLD
  void requestEstop(std::int64_t step);                   // -> FAULT
  void requestReset(std::int64_t step);                   // FAULT -> HOLD
  void requestEnable(std::int64_t step);                  // allows HOLD -> ACTIVE (when auto_enable is false)

  // Events since the last call, oldest first (a fixed ring of 64; older ones are dropped and counted).
  bool popEvent(SupervisorEvent& event);
  std::int64_t droppedEvents() const { return dropped_events_; }

  // The black box (black_box.hpp) records every cycle and is triggered by every protective stop and fault;
  // the event that triggers it names its file. The box must outlive the supervisor (or be detached with
  // nullptr).
  void attachBlackBox(BlackBox* box) { black_box_ = box; }

  // Live thresholds (`rmc param set safety.collision.threshold=...`, applied between cycles). Each takes n
  // finite values > 0; false (nothing changed) otherwise, or for the collision threshold while the collision
  // detection is off. No allocation (the sizes are the joints').
  bool setCollisionThreshold(const Eigen::VectorXd& threshold);
  bool setMaxTrackingError(const Eigen::VectorXd& limit);   // +inf: off for that joint
  const Eigen::VectorXd& collisionThreshold() const { return collision_threshold_; }
  const Eigen::VectorXd& maxTrackingError() const { return max_tracking_error_; }
  bool collisionDetection() const { return config_.collision_detection; }

  // Controlled-stop bound for the docs / tests: command_timeout_s + max_i(|qd_i| / stop_deceleration_i)
  // + 5 / stop_gain. STOPPING ends (-> HOLD) when every |qd_i| <= stop_velocity_tolerance or, at the latest,
  // when this budget (measured from entering STOPPING, without the timeout) is spent (-> HOLD if every |qd_i|
  // <= stop_hold_velocity, otherwise -> FAULT).
  double stopTimeBound(const Eigen::VectorXd& qd) const;
  // Stops in which a joint became faster than its slowest speed so far in that stop (+
  // stop_velocity_tolerance): each raises a warning event; the count is for tests and diagnostics.
  std::int64_t speedIncreases() const { return speed_increases_; }

 private:
  void transition(std::uint8_t to,
                  std::uint16_t reason,
                  std::int64_t step,
                  int joint,
                  double value,
                  double limit,
                  const char* detail);
  void protectiveStop(std::uint16_t reason,
                      std::int64_t step,
                      int joint,
                      double value,
                      double limit,
                      const char* detail,
                      bool disable);
  void envelope(double t, Eigen::VectorXd& tau);  // finite -> clamp -> rate limit
  void checkActive(const SupervisorInput& in);    // limits, braking distance, collision, tracking error
  void captureHold(const Eigen::VectorXd& q);     // q_hold = q, hold gains from M(q_hold)
  void outputZero(double t, Eigen::VectorXd& tau_out);
  void updateObserver(const SupervisorInput& in);
  void beginStop(double t, const Eigen::VectorXd& qd);  // profile start, budget, speed watch
  const Eigen::VectorXd& compensation() const;          // d of HOLD / STOPPING
  void recordBlackBox(const SupervisorInput& in, const Eigen::VectorXd& tau_out);

  const rmc::dynamics::Model& model_;
  rmc::dynamics::Data data_;
  SupervisorConfig config_;
  // Two observers: `observer_` (compensation_gain) on the nominal model, whose estimate d HOLD and STOPPING
  // compensate (their inverse dynamics use the nominal model: d must be the residual of that same model), and
  // `detector_` (observer_gain) on the scheme's current parameter estimate, for collision detection (an
  // adapted model explains an unknown payload, a collision it does not) and externalTorque().
  MomentumObserver observer_, detector_;
  Eigen::VectorXd effort_, stop_deceleration_, q_hold_, tau_previous_, acceleration_, gravity_;
  Eigen::VectorXd position_lower_, position_upper_, velocity_limit_;  // +-inf where not checked
  Eigen::VectorXd window_lower_, window_upper_;                       // braking check and setpoint clamp
  Eigen::VectorXd collision_threshold_, max_tracking_error_;          // +inf where not checked
  Eigen::VectorXd last_command_;                                      // held between commands in ACTIVE
  Eigen::MatrixXd hold_mass_;                                         // M(q_hold)
  Eigen::VectorXd hold_acceleration_;
  Eigen::MatrixXd residual_history_;  // n x lookback: the observer's estimates of the last cycles
  Eigen::VectorXd frozen_compensation_, speed_floor_, stop_v0_;
  int history_next_ = 0, history_count_ = 0;
  bool compensation_frozen_ = false;
  bool hold_capture_pending_ = false;  // after a reset: q_hold from the next measurement
  std::uint8_t state_ = 0;
  std::uint16_t stop_reason_ = 0;
  bool enabled_ = true;
  bool clamped_ = false;
  double last_command_t_ = 0.0;
  double last_cycle_t_ = 0.0;
  bool have_previous_ = false;
  double last_observer_t_ = 0.0;
  std::array<SupervisorEvent, 64> events_{};
  std::size_t event_head_ = 0, event_count_ = 0;
  std::int64_t dropped_events_ = 0;
  bool stopping_timed_ = false, speed_warned_ = false;
  double stopping_start_t_ = 0.0, stopping_budget_s_ = 0.0;
  double hold_entered_after_stop_t_ = -1.0;  // HOLD reached by a controlled stop at this t (-1: not)
  std::int64_t speed_increases_ = 0;
  BlackBox* black_box_ = nullptr;
};

// "INIT", "HOLD", "ACTIVE", "STOPPING", "FAULT" (the run record's safety_state).
const char* stateName(std::uint8_t state);
// "NONE", "COMMAND_DEADLINE_MISSED", "POSITION_LIMIT", "COLLISION", ... (the run record's safety_reason): the
// upper-case names of the REASON_* constants of the IDL.
const char* reasonName(std::uint16_t reason);

}  // namespace rmc::safety
