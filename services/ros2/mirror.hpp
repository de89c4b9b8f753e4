// The testable core of rmc-ros2 (no DDS): rmc messages -> ROS 2 messages (plain-CDR bytes), the services'
// status -> diagnostic_msgs/DiagnosticArray, and trajectory_msgs/JointTrajectory -> goals of the trajectory
// generator (validated, then sent one segment at a time). ros2_main.cpp wires it to the topics.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"
#include "rmc/ros2/messages.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::services::ros2_mirror {

namespace tr = rmc::transport;
namespace ros2 = rmc::ros2;

// The ROS 2 topics of one robot (DDS names, "rt/" + ROS name).
struct Ros2Topics {
  std::string joint_states, joint_setpoint, tracking_error, diagnostics, joint_trajectory;
};
Ros2Topics ros2Topics(const std::string& robot);

// joint_state k -> sensor_msgs/JointState (names from the URDF, effort = tau_measured, the torque applied over
// the step before; stamp = the bridge's stamp_ns); setpoint k -> JointState (q_d, qd_d); the pair ->
// tracking error as a JointState (position e = q_d - q, velocity q̇_d - q̇), all with joint_state k's stamp.
// Buffers are reserved once: encoding a sample does not allocate.
class JointStateEncoder {
 public:
  explicit JointStateEncoder(std::vector<std::string> joint_names);
  const std::vector<std::uint8_t>& state(const tr::JointState& m);
  const std::vector<std::uint8_t>& setpoint(const tr::JointState& state, const tr::Setpoint& sp);
  const std::vector<std::uint8_t>& trackingError(const tr::JointState& state, const tr::Setpoint& sp);
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_;
  std::vector<std::uint8_t> bytes_;
  std::array<double, tr::kMaxDof> e_{}, ed_{};
};

// Setpoints arrive one step before their joint_state: keep the last 64 by step.
class SetpointRing {
 public:
  void put(const tr::Setpoint& sp);
  const tr::Setpoint* find(std::uint32_t session, std::int64_t step) const;

 private:
  std::array<tr::Setpoint, 64> slots_{};
  std::array<bool, 64> used_{};
};

// State -> command latency of the last second (torque_command stamp_ns - state_stamp_ns, both the sender's
// CLOCK_REALTIME on one host) and the joint_state rate.
struct LoopStats {
  double rate_hz = 0;
  double latency_median_us = 0, latency_p99_us = 0, latency_max_us = 0;
  std::size_t commands = 0;
};
class LoopStatsWindow {
 public:
  void addState(std::int64_t now_ns);
  void addCommand(const tr::TorqueCommand& c, std::int64_t now_ns);
  LoopStats stats(std::int64_t now_ns);

 private:
  std::deque<std::int64_t> state_times_;
  std::deque<std::pair<std::int64_t, double>> latencies_;   // (arrival, latency us)
  std::vector<double> scratch_;
};

// Everything /diagnostics reports: one DiagnosticStatus per service (from its status topic), one for the safety
// supervisor (state of the newest joint_state, last safety event), one for the loop (rate, latency) and one for
// the ROS 2 goals of this mirror.
struct DiagnosticsInput {
  std::string robot;
  std::vector<tr::ServiceStatus> services;
  bool have_state = false;
  std::uint8_t supervisor_state = tr::supervisor::kInit;
  bool have_event = false;
  tr::SafetyEvent last_event;
  LoopStats loop;
  double rate_hz = 1000;       // the scenario's rate: below 90 % of it the loop is WARN
  std::string goal_status;     // the mirror's last goal outcome ("" none)
  bool goal_error = false;
  std::int64_t now_ns = 0;
};
ros2::DiagnosticArray buildDiagnostics(const DiagnosticsInput& in);

// trajectory_msgs/JointTrajectory -> quintic goals, one per point, each from the previous point (the first
// from the current setpoint) to its positions in the time between their time_from_start. rmc goals end at rest,
// so every point is reached with zero velocity; velocities, accelerations and efforts of the points are
// checked for size and finiteness but not followed (docs/ros2.md).
struct TrajectoryPlan {
  std::vector<tr::Goal> goals;
  double start_delay_s = 0;   // header.stamp in the future: start this much later
};
// "" and the plan, or the reason naming the field, the point and the joint.
std::string planTrajectory(const ros2::JointTrajectory& trajectory, const rmc::dynamics::Model& model,
                           const std::string& robot, const std::string& issuer, std::uint32_t first_goal_id,
                           std::int64_t now_ns, TrajectoryPlan& plan);

// Sends the plan's goals one after the other: the next one when the trajectory generator's setpoint has
// reached the current goal's target at rest.
class GoalSequencer {
 public:
  void start(TrajectoryPlan plan, std::int64_t now_ns);
  void cancel() { goals_.clear(); next_ = 0; }
  bool active() const { return next_ < goals_.size() || waiting_; }
  // The goal to send now, or nullptr. `setpoint` is the newest setpoint (nullptr: none yet).
  const tr::Goal* poll(const tr::Setpoint* setpoint, std::int64_t now_ns);
  std::uint32_t currentGoalId() const { return waiting_ ? goals_[next_ - 1].goal_id : 0; }
  std::size_t sent() const { return next_; }
  std::size_t total() const { return goals_.size(); }

 private:
  std::vector<tr::Goal> goals_;
  std::size_t next_ = 0;
  bool waiting_ = false;       // goals_[next_ - 1] sent, not yet reached
  std::int64_t start_ns_ = 0;
};

}  // namespace rmc::services::ros2_mirror
