// The safety supervisor: the last thing before the driver (libfranka style: finite check, limits, rate limit,
// then the driver). Transport-free; the bridge feeds it commands and measurements and sends its output torque
// to the driver. Whatever the input, the output torque is finite and within the effort limits.
//
// States (values = supervisor::k* of messages.hpp):
//   INIT -> HOLD      on start()                      (REASON_STARTUP)
//   HOLD -> ACTIVE    a valid command arrives and the supervisor is enabled (REASON_COMMANDS_ARRIVED)
//   ACTIVE -> STOPPING   command timeout (REASON_COMMAND_DEADLINE_MISSED), controller liveliness lost,
//                        rejected command (non-finite / out of range / wrong size), position or velocity
//                        limit, operator stop request
//   STOPPING -> HOLD  all |qd_i| <= stop_velocity_tolerance (REASON_STOP_COMPLETE)
//   any -> FAULT      e-stop request, driver error (zero torque); FAULT -> HOLD only on reset request
// HOLD: tau = g(q) + hold_kp (q_hold - q) - hold_kd qd (q_hold = q when HOLD was entered).
// STOPPING: tau = g(q) + M(q) a, a_i = -clamp(stop_gain qd_i, +-stop_deceleration_i): bounded deceleration.
// ACTIVE: the command. Then, in every state: non-finite -> 0, clamp to +-effort, rate limit (max_torque_rate).
// Lockstep: transparent (no rate limit; HOLD -> ACTIVE immediately; output = clamp(command)), so that a
// lockstep run reproduces `rmc sim`.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::safety {

struct SupervisorConfig {
  Eigen::VectorXd effort_limits;        // [N m]; empty = the model's (unknown ones: fallback_effort)
  double fallback_effort = 100.0;       // for joints whose URDF effort limit is unknown (0)
  double max_torque_rate = 0.0;         // [N m / s] per joint, 0 = off
  Eigen::VectorXd stop_deceleration;    // [rad/s^2]; empty = 10 for every joint
  double stop_gain = 50.0;              // [1/s] a = -stop_gain qd, clamped to stop_deceleration
  double stop_velocity_tolerance = 1e-3;  // [rad/s] STOPPING -> HOLD when every |qd_i| is below
  double hold_kp = 400.0;               // [N m / rad] HOLD stiffness (scaled by the joint's M_ii): 20 rad/s
  double hold_kd = 40.0;                // [N m s / rad] HOLD damping (scaled by the joint's M_ii): critical
  double command_timeout_s = 2e-3;      // no valid command for longer than this in ACTIVE -> STOPPING
  bool check_position_limits = true;    // q outside [lower, upper] (URDF, revolute joints with limits)
  double position_limit_margin = 0.0;   // [rad] tolerance beyond the limits
  bool check_velocity_limits = true;    // |qd_i| > velocity limit (URDF; unknown limits not checked)
  double velocity_limit_factor = 1.0;   // limit = factor * URDF velocity
  bool lockstep = false;                // transparent mode (see above)
  bool auto_enable = true;              // HOLD -> ACTIVE on the first valid command without an enable request
  double reactivate_delay_s = 0.1;      // after a controlled stop: time in HOLD before commands re-activate
};

// A transition or a warning, with its reason (REASON_* of messages.hpp).
struct SupervisorEvent {
  std::uint8_t from_state = 0, to_state = 0;
  std::uint16_t reason = 0;
  int joint = -1;
  double value = 0.0, limit = 0.0;   // NaN when not applicable
  std::int64_t step = -1;
  std::array<char, 256> detail{};    // NUL-terminated, fixed size: raising an event does not allocate
};

// Result of checkCommand.
struct CommandCheck {
  std::uint16_t reason = 0;   // REASON_NONE if acceptable
  int joint = -1;
  double value = 0.0, limit = 0.0;
};

class SafetySupervisor {
 public:
  // Throws std::invalid_argument naming the field (e.g. "bridge.supervisor.effort_limits: expected 7 values").
  SafetySupervisor(const rmc::dynamics::Model& model, SupervisorConfig config);
  // The model is kept by reference: it must outlive the supervisor (a temporary would dangle).
  SafetySupervisor(rmc::dynamics::Model&& model, SupervisorConfig config) = delete;

  std::uint8_t state() const { return state_; }
  const Eigen::VectorXd& effortLimits() const { return effort_; }

  // INIT -> HOLD at measured q.
  void start(const Eigen::VectorXd& q, std::int64_t step);

  // Checks a received torque: size == dof, every element finite, |tau_i| <= effort_i (1e-9 relative slack).
  CommandCheck checkCommand(const double* tau, std::size_t size) const;

  // One control cycle at time t [s] (monotonic, for timeout and rate limit) with the measurement q, qd.
  // `command`: the valid command for this cycle, or nullptr if none arrived. Writes the torque for the driver
  // into tau_out (sized dof). Never allocates.
  void cycle(double t, std::int64_t step, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
             const Eigen::VectorXd* command, Eigen::VectorXd& tau_out);
  // True if the last cycle's output torque was changed by the clamp or the rate limit.
  bool lastCycleClamped() const { return clamped_; }

  // External triggers. reject(): a command failed checkCommand (-> STOPPING from ACTIVE, event either way).
  void reject(const CommandCheck& check, std::int64_t step);
  void livelinessLost(std::int64_t step);           // -> STOPPING (from ACTIVE)
  void commandDeadlineMissed(std::int64_t step);    // -> STOPPING (from ACTIVE); DDS deadline event
  void driverError(std::int64_t step, const char* what);   // -> FAULT
  void requestStop(std::int64_t step);              // -> STOPPING (ACTIVE) / stays HOLD
  void requestEstop(std::int64_t step);             // -> FAULT
  void requestReset(std::int64_t step);             // FAULT -> HOLD
  void requestEnable(std::int64_t step);            // allows HOLD -> ACTIVE (when auto_enable is false)

  // Events since the last call, oldest first (a fixed ring of 64; older ones are dropped and counted).
  bool popEvent(SupervisorEvent& event);
  std::int64_t droppedEvents() const { return dropped_events_; }

  // Controlled-stop bound for the docs / tests: command_timeout_s + max_i(|qd_i| / stop_deceleration_i)
  // + 5 / stop_gain. STOPPING ends (-> HOLD) when every |qd_i| <= stop_velocity_tolerance or when this budget
  // (measured from entering STOPPING, without the timeout) is spent, whichever comes first.
  double stopTimeBound(const Eigen::VectorXd& qd) const;

 private:
  void transition(std::uint8_t to, std::uint16_t reason, std::int64_t step, int joint, double value,
                  double limit, const char* detail);
  void envelope(double t, Eigen::VectorXd& tau);   // finite -> clamp -> rate limit
  void checkLimits(std::int64_t step, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);   // ACTIVE only
  void captureHold(const Eigen::VectorXd& q);       // q_hold = q, hold gains from M(q_hold)
  void outputZero(double t, Eigen::VectorXd& tau_out);

  const rmc::dynamics::Model& model_;
  rmc::dynamics::Data data_;
  SupervisorConfig config_;
  Eigen::VectorXd effort_, stop_deceleration_, q_hold_, tau_previous_, acceleration_, gravity_;
  Eigen::VectorXd position_lower_, position_upper_, velocity_limit_;   // +-inf where not checked
  Eigen::VectorXd last_command_;                    // held between commands in ACTIVE
  Eigen::VectorXd hold_stiffness_, hold_damping_;   // hold_kp M_ii(q_hold), hold_kd M_ii(q_hold)
  bool hold_capture_pending_ = false;               // after a reset: q_hold from the next measurement
  std::uint8_t state_ = 0;
  bool enabled_ = true;
  bool clamped_ = false;
  double last_command_t_ = 0.0;
  double last_cycle_t_ = 0.0;
  bool have_previous_ = false;
  std::array<SupervisorEvent, 64> events_{};
  std::size_t event_head_ = 0, event_count_ = 0;
  std::int64_t dropped_events_ = 0;
  bool stopping_timed_ = false;
  double stopping_start_t_ = 0.0, stopping_budget_s_ = 0.0;
  double hold_entered_after_stop_t_ = -1.0;   // HOLD reached by a controlled stop at this t (-1: not)
};

}  // namespace rmc::safety
