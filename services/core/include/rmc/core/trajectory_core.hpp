// The trajectory generator's logic, without transport (injected clock). Setpoint k is a pure function of t_k and
// the goals: the configured trajectory first, then goals from the `goal` topic, each refused with the reason
// (naming the key and the joint) when its positions, velocities or accelerations are not finite or leave the
// robot's limits.
//
// On joint_state k (of the followed bridge) it produces setpoint k + 1 (one step of look-ahead, so the
// controller never waits for it), and on the first joint_state of a session setpoint k as well.
// Real time: the configured trajectory starts when the bridge first applies commands (ACTIVE); after a
// protective stop (the bridge counts them in joint_state.protective_stops) and after a bridge restart (a new
// session once one was followed) the setpoint holds the measured position until a new goal.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdarg>
#include <cstdint>
#include <memory>
#include <string>

#include "rmc/core/input_check.hpp"
#include "rmc/core/rate_limited_log.hpp"
#include "rmc/core/writer_follower.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/trajectory/protective_stop_hold.hpp"
#include "rmc/trajectory/trajectory.hpp"

namespace rmc::core {

struct TrajectoryCoreConfig {
  const rmc::dynamics::Model* model = nullptr;
  bool has_initial = true;                          // false: no configured trajectory (hold until a goal)
  rmc::trajectory::TrajectorySpec initial;          // the configured trajectory (from t = 0)
  // Its start. Empty: the position measured in the first joint_state (a robot has no "initial state" to
  // configure); the trajectory is built and checked then, and held at the measured position when it fails.
  Eigen::VectorXd initial_start;
  rmc::trajectory::TrajectoryLimits limits;         // goals respect these (URDF velocity, acceleration limits)
  bool lockstep = false;
  std::string robot;
  double period_s = 1e-3;
  std::int64_t bridge_timeout_ns = 50'000'000;
};

class TrajectoryCore {
 public:
  // Throws std::invalid_argument when the configured trajectory itself is invalid (checkReference) and its start is
  // given.
  explicit TrajectoryCore(TrajectoryCoreConfig config);
  ~TrajectoryCore();

  // joint_state k: validated, followed; then takeSetpoints() returns the setpoints to publish.
  InputResult onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns);
  // At most two per joint_state (k on a new session, k + 1). Returns how many were written to `out`.
  std::size_t takeSetpoints(std::array<tr::Setpoint, 2>& out);

  // A goal: accepted (it drives the setpoints from its start time) or refused with the reason.
  // Its answer is the status detail ("following goal N", "goal N refused: why"); the first kGoalAnswerBurst
  // answers and their log lines go out at once, then at most one per second (tick() publishes the newest one
  // held back): a flood of goals does not publish a status or log a line per goal.
  InputResult onGoal(const tr::Goal& goal, std::int64_t now_ns);
  static constexpr int kGoalAnswerBurst = 5;
  // Housekeeping: publishes a held-back goal answer; real time: a second joint_state writer heard within the
  // last second makes the status DEGRADED with a note naming it (at most one change of the writer named per s).
  void tick(std::int64_t now_ns);

  std::uint8_t state() const { return service_state_; }
  const tr::Text& detail() const { return detail_; }
  std::uint64_t statusVersion() const { return status_version_; }
  std::uint32_t session() const { return session_; }
  std::int64_t lastStep() const { return last_step_; }
  std::uint32_t goalId() const { return goal_id_; }

  // Live limits (`rmc param set trajectory.max_velocity=...`): the limits goals accepted from now on respect
  // (the running goal keeps its timing). Each is n finite values >= 0 (velocity: at most the URDF's limit; 0 for
  // a joint without one: unlimited), or null to keep; "" or the error naming the key, the joint and the range.
  const rmc::trajectory::TrajectoryLimits& limits() const { return config_.limits; }
  std::string setLimits(const Eigen::VectorXd* velocity, const Eigen::VectorXd* acceleration);

 private:
  void holdMeasured(const char* why);
  void startConfigured();  // the configured trajectory from the measured position (first joint_state)
  void produce(std::int64_t step, double t);
  void setBaseDetail(const char* format, va_list arguments);  // the detail before the second-writer note
  void setDetail(const char* format, ...) __attribute__((format(printf, 2, 3)));
  bool answerGoal(std::int64_t now_ns, const char* format, ...) __attribute__((format(printf, 3, 4)));
  void composeDetail();

  TrajectoryCoreConfig config_;
  int n_;
  std::unique_ptr<rmc::trajectory::Trajectory> trajectory_;  // null until the start is known
  Eigen::VectorXd q_d_, qd_d_, qdd_d_, q_measured_;
  // Lockstep: after a protective stop the setpoint holds where the robot came to rest, exactly as rmc sim's
  // supervised loop does (the same class), so a lockstep run equals rmc sim through stops.
  rmc::trajectory::ProtectiveStopHold stop_hold_;
  tr::JointState state_{};
  WriterFollower bridge_;
  std::array<tr::Setpoint, 2> out_{};
  std::size_t out_count_ = 0;
  std::uint32_t session_ = 0, goal_id_ = 0, protective_stops_ = 0;
  std::uint8_t last_supervisor_state_ = 0;
  double last_t_ = 0.0, time_offset_ = 0.0;
  bool started_ = false, stopping_seen_ = false;
  std::int64_t last_step_ = -1;
  std::uint8_t service_state_ = 0;
  tr::Text detail_, base_detail_;   // detail_ = base_detail_ (+ the second writer's note)
  std::uint64_t status_version_ = 0;
  std::uint64_t second_writer_shown_ = 0;   // the second joint_state writer the detail names (0: none)
  RateLimitedLog goal_answers_{kGoalAnswerBurst, 1'000'000'000};
};

}  // namespace rmc::core
