// rmc-trajectory: the trajectory generator. Setpoint k is a pure function of t_k and the goals (the scenario's
// trajectory, then goals from the `goal` topic), within the URDF's limits.
//
// @system rmc-trajectory
//   in   rmc/<robot>/joint_state  JointState     real time: BE, keep last 1, deadline 2 T (the clock)
//   in   rmc/<robot>/goal         Goal           reliable, keep all (64)
//   out  rmc/<robot>/setpoint     Setpoint       real time: BE, keep last 1, deadline 2 T
//   out  rmc/<robot>/status       ServiceStatus  reliable, transient local, lease 1 s
//   On joint_state k it publishes setpoint k + 1 (one step of look-ahead, so the controller never waits for
//   it); on the first joint_state of a bridge session also setpoint k itself.
//   Goals outside the joint limits (or malformed) are refused; the reason goes to the log and the status.
//   Real time: after a protective stop (STOPPING -> HOLD, or a joint_state gap longer than the bridge's
//   20-step command timeout: a link outage) and after a bridge restart (a new session once one was followed)
//   the setpoint holds the measured position until a new goal, so nothing races to catch up.
#include <spdlog/spdlog.h>

#include <thread>

#include "../common/service.hpp"
#include "rmc/sim/trajectory.hpp"

namespace rmc::services {
namespace {

namespace sim = rmc::sim;

class TrajectoryService {
 public:
  explicit TrajectoryService(const ServiceSetup& setup)
      : setup_(setup),
        participant_(tr::makeParticipant(setup.participant)),
        status_(*participant_, setup),
        state_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kJointState]),
        goal_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kGoal]),
        setpoint_pub_(*participant_, setup.robot, setup.qos[tr::TopicId::kSetpoint]),
        board_(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus]),
        n_(setup.scenario.controller_model.dof()),
        trajectory_(std::make_unique<sim::Trajectory>(sim::makeTrajectory(setup.scenario))) {
    q_d_ = Eigen::VectorXd::Zero(n_);
    qd_d_ = q_d_;
    qdd_d_ = q_d_;
    message_.robot.assign(setup.robot);
    lockstep_ = setup.mode == tr::Mode::kLockstep;
    // Goals respect the limits of the scenario's trajectory (URDF velocities, trajectory.max_acceleration).
    limits_ = setup.scenario.trajectory.limits.velocity.size() ? setup.scenario.trajectory.limits
                                                                : sim::trajectoryLimits(setup.scenario.controller_model);
    // setpoint readers: controller, estimator (if the scheme has one), recorder (rmc launch)
    expected_readers_ = 1 + (setup.scenario.scheme->make_estimation_law ? 1 : 0) + (setup.with_recorder ? 1 : 0);
  }

  int run() {
    status_.setState(tr::service_state::kWaiting, "waiting for the bridge and the setpoint readers");
    if (lockstep_) {
      while (!stopRequested() && !(setpoint_pub_.matched() >= expected_readers_ && state_sub_.matched() >= 1)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        status_.publish();
      }
    }
    status_.setState(tr::service_state::kRunning, "running");
    while (!stopRequested()) {
      takeGoals();
      if (!takeState()) {
        state_sub_.waitForData(std::chrono::milliseconds(lockstep_ ? 5 : 20));
        status_.publish();
        if (lockstep_ && bridgeExited()) break;
        continue;
      }
      if (state_.session != session_) {
        const bool restarted = session_ != 0;
        session_ = state_.session;
        status_.setSession(session_);
        spdlog::info("following bridge session {:08x}", session_);
        started_ = lockstep_;
        time_offset_ = 0.0;
        // The supervisor state seen so far belongs to the old session (ACTIVE before a bridge died): it says
        // nothing about a stop of the new one.
        last_supervisor_state_ = state_.supervisor_state;
        stopping_seen_ = false;
        last_state_step_ = state_.step;
        // Real time, the bridge restarted (new session; it died or was restarted while we ran): the robot is
        // wherever it is now, not at the scenario's start, so hold the measured position until a new goal.
        if (restarted && !lockstep_) holdMeasured("the bridge restarted (new session)");
        publish(state_.step, state_.t);
      }
      // Real time: the scenario's trajectory starts when the bridge first applies commands (ACTIVE), not at
      // the bridge's t = 0: until then the robot is held, and a trajectory already under way would kick it.
      // Lockstep: the bridge is ACTIVE from step 0, so the times are those of rmc sim.
      if (!started_ && state_.supervisor_state == tr::supervisor::kActive) {
        started_ = true;
        time_offset_ = state_.t;
        spdlog::info("bridge ACTIVE at t = {:.3f} s: the trajectory starts", state_.t);
      }
      protectiveStop();
      last_state_step_ = state_.step;
      const std::int64_t next = state_.step + 1;
      publish(next, static_cast<double>(next) * state_.period);   // the expression of runClosedLoop's t_k
      status_.setLastStep(state_.step);
      status_.publish();
    }
    if (lockstep_) setpoint_pub_.waitForAcknowledgments(std::chrono::seconds(2));   // the recorder's last rows
    status_.setState(tr::service_state::kExited, "exited");
    status_.flush();
    return 0;
  }

 private:
  bool bridgeExited() { return lockstep_end_.reached(board_, session_, state_.step, setup_.steps); }


  bool takeState() { return takeJointState(state_sub_, setup_, status_, state_in_, state_, lockstep_); }

  // Real time: when the bridge's supervisor stops the robot (controller lost, limit, operator), the old
  // trajectory is dropped and the setpoint holds where the robot came to rest, so a restarted controller
  // resumes without a jump and the robot never races to catch up. A new goal continues the motion.
  void protectiveStop() {
    const std::uint8_t supervisor = state_.supervisor_state;
    const bool was_active = last_supervisor_state_ == tr::supervisor::kActive;
    last_supervisor_state_ = supervisor;
    if (lockstep_) return;
    // A gap in joint_state longer than the bridge's command timeout (a link outage): the bridge has most likely
    // stopped and may already be ACTIVE again, and the samples that said so can be lost (best effort; seen
    // with Fast DDS after a 1 s link outage: the first state this reader got was ACTIVE again, the old
    // trajectory went on from the new time and the setpoint jumped 0.4 rad). Hold where the robot is.
    const std::int64_t gap = state_.step - last_state_step_;
    if (started_ && gap > kMaxStateGapSteps) {
      stopping_seen_ = false;
      holdMeasured(("joint_state interrupted for " + std::to_string(gap) + " steps").c_str());
      return;
    }
    if (supervisor == tr::supervisor::kStopping) {   // the robot is being stopped: wait until it is at rest
      stopping_seen_ = true;
      return;
    }
    // At rest again: after a stop (HOLD, or straight back to ACTIVE), or ACTIVE -> HOLD / FAULT directly.
    const bool after_stop = stopping_seen_ || (was_active && supervisor != tr::supervisor::kActive);
    if (!after_stop) return;
    stopping_seen_ = false;
    holdMeasured("the bridge stopped the robot");
  }

  // The setpoint holds the measured position (zero velocity) until a new goal.
  void holdMeasured(const char* why) {
    sim::TrajectorySpec spec;
    spec.kind = sim::TrajectoryKind::kHold;
    state_.q.copyTo(spec.target);
    trajectory_ = std::make_unique<sim::Trajectory>(spec, spec.target);
    goal_id_ = 0;
    spdlog::warn("{} (step {}): holding the measured position; send a goal to continue", why, state_.step);
    status_.setState(status_.state(), std::string(why) + " at step " + std::to_string(state_.step) +
                                          ": holding the measured position until a new goal");
  }

  void publish(std::int64_t step, double t) {
    trajectory_->evaluate(started_ ? t - time_offset_ : 0.0, q_d_, qd_d_, qdd_d_);
    message_.session = session_;
    message_.step = step;
    message_.stamp_ns = tr::wallClockNs();
    message_.t = t;
    message_.goal_id = goal_id_;
    message_.q_d.assign(q_d_);
    message_.qd_d.assign(qd_d_);
    message_.qdd_d.assign(qdd_d_);
    if (setpoint_pub_.write(message_)) status_.countPublished();
    last_t_ = t;
  }

  void takeGoals() {
    while (goal_sub_.take(goal_)) {
      status_.countReceived();
      std::string why = acceptGoal(goal_);
      if (!why.empty()) {
        reject("goal " + std::to_string(goal_.goal_id) + " from \"" + goal_.issuer.str() + "\" refused: " + why);
        status_.setState(status_.state(), "goal " + std::to_string(goal_.goal_id) + " refused: " + why);
      }
    }
  }

  // Empty if the goal was accepted (and now drives the setpoints), else the reason.
  std::string acceptGoal(const tr::Goal& goal) {
    if (goal.robot.view() != setup_.robot) return "robot \"" + goal.robot.str() + "\", expected \"" + setup_.robot + "\"";
    if (goal.goal_id == 0) return "goal_id: expected > 0";
    if (!tr::validate(goal, n_, &why_)) return why_;
    const auto& model = setup_.scenario.controller_model;
    // In the trajectory's own time (real time: the bridge's t minus the start offset).
    const double start_time = std::max(goal.start_time, last_t_) - (started_ ? time_offset_ : 0.0);
    Eigen::VectorXd start(n_), unused_v(n_), unused_a(n_);
    trajectory_->evaluate(start_time, start, unused_v, unused_a);
    if (!goal.start.empty()) goal.start.copyTo(start);
    sim::TrajectorySpec spec;
    spec.start_time_s = start_time;
    Eigen::VectorXd target(n_);
    switch (goal.kind) {
      case tr::goal_kind::kHold:
        spec.kind = sim::TrajectoryKind::kHold;
        goal.target.copyTo(spec.target);
        if (std::string e = sim::checkWithinJointLimits(model, spec.target, "goal target"); !e.empty()) return e;
        break;
      case tr::goal_kind::kQuintic:
        spec.kind = sim::TrajectoryKind::kQuintic;
        goal.target.copyTo(spec.target);
        spec.duration_s = goal.duration;
        if (std::string e = sim::checkWithinJointLimits(model, spec.target, "goal target"); !e.empty()) return e;
        if (std::string e = sim::checkWithinJointLimits(model, start, "goal start"); !e.empty()) return e;
        break;
      case tr::goal_kind::kSine: {
        spec.kind = sim::TrajectoryKind::kSine;
        goal.center.copyTo(spec.center);
        goal.amplitude.copyTo(spec.amplitude);
        goal.frequency.copyTo(spec.frequency_hz);
        const Eigen::VectorXd high = spec.center + spec.amplitude.cwiseAbs();
        const Eigen::VectorXd low = spec.center - spec.amplitude.cwiseAbs();
        if (std::string e = sim::checkWithinJointLimits(model, high, "goal center + amplitude"); !e.empty()) return e;
        if (std::string e = sim::checkWithinJointLimits(model, low, "goal center - amplitude"); !e.empty()) return e;
        break;
      }
    }
    try {
      spec.respect_limits = true;
      spec.limits = limits_;
      auto next = std::make_unique<sim::Trajectory>(spec, start);
      for (const sim::TimeScaling& scaling : next->timeScaling())
        spdlog::warn("goal {}: {}", goal.goal_id, scaling.message);
      trajectory_ = std::move(next);
    } catch (const std::exception& e) {
      return e.what();
    }
    goal_id_ = goal.goal_id;
    spdlog::info("goal {} from \"{}\" accepted (kind {}, from t = {:.3f} s)", goal.goal_id, goal.issuer.str(),
                 static_cast<int>(goal.kind), start_time);
    status_.setState(status_.state(), "following goal " + std::to_string(goal.goal_id));
    return {};
  }

  void reject(const std::string& why) { status_.reject(why); }

  LockstepEnd lockstep_end_;
  const ServiceSetup& setup_;
  std::unique_ptr<tr::Participant> participant_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kGoal> goal_sub_;
  tr::Publisher<tr::TopicId::kSetpoint> setpoint_pub_;
  StatusBoard board_;
  int n_;
  std::unique_ptr<sim::Trajectory> trajectory_;
  sim::TrajectoryLimits limits_;
  Eigen::VectorXd q_d_, qd_d_, qdd_d_;
  tr::JointState state_in_, state_;
  tr::Goal goal_;
  tr::Setpoint message_;
  std::string why_;
  std::uint32_t session_ = 0, goal_id_ = 0;
  double last_t_ = 0.0;
  double time_offset_ = 0.0;   // real time: the bridge's t at which the trajectory started
  bool started_ = false;
  int expected_readers_ = 1;
  std::uint8_t last_supervisor_state_ = tr::supervisor::kInit;
  std::int64_t last_state_step_ = 0;                  // the previous joint_state's step (this session)
  static constexpr std::int64_t kMaxStateGapSteps = 20;   // the bridge's command timeout (20 T)
  bool lockstep_ = false, stopping_seen_ = false;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  CLI::App app{"rmc-trajectory: the trajectory generator (setpoints from the scenario's trajectory and goals)"};
  CommonOptions options;
  addCommonOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  try {
    ServiceSetup setup = makeServiceSetup(options, rmc::transport::role::kTrajectory);
    makeLogger(setup.instance, options.log_level);
    TrajectoryService service(setup);
    const int code = service.run();
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc-trajectory: error: %s\n", e.what());
    return 1;
  }
}
