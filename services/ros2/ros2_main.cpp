// rmc-ros2: the ROS 2 mirror. Off the control loop (its own process; best-effort readers in real time, so
// the loop's writers never wait for it), on the same domain, it republishes rmc's topics as ROS 2 messages
// and turns ROS 2 trajectories into goals of the trajectory generator (docs/ros2.md).
//
// @system rmc-ros2
//   in   rmc/<robot>/joint_state     JointState      real time: BE keep last 256; lockstep: reliable keep all
//   in   rmc/<robot>/setpoint        Setpoint        likewise
//   in   rmc/<robot>/torque_command  TorqueCommand   BE keep last 256 (latency for /diagnostics)
//   in   rmc/<robot>/status          ServiceStatus   reliable, transient local (every service's state)
//   in   rmc/<robot>/safety_event    SafetyEvent     reliable, transient local
//   out  rmc/<robot>/goal            Goal            reliable, keep all (from rt/<robot>/joint_trajectory)
//   out  rmc/<robot>/status          ServiceStatus   instance "ros2"
//   out  rt/<robot>/joint_states     sensor_msgs/msg/JointState       every joint_state (reliable, keep last 100)
//   out  rt/<robot>/joint_setpoint   sensor_msgs/msg/JointState       q_d, qd_d of the same step
//   out  rt/<robot>/tracking_error   sensor_msgs/msg/JointState       q_d - q, qd_d - qd of the same step
//   out  rt/diagnostics              diagnostic_msgs/msg/DiagnosticArray   1 Hz and on every state change
//   in   rt/<robot>/joint_trajectory trajectory_msgs/msg/JointTrajectory  reliable, keep last 10
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <thread>

#include "../common/service.hpp"
#include "rmc/raw_dds/raw_dds.hpp"
#include "ros2/mirror.hpp"

namespace rmc::services {
namespace {

namespace mirror = ros2_mirror;
namespace ros2 = rmc::ros2;

tr::QosProfile deepReader(const ServiceSetup& setup, tr::TopicId topic) {
  tr::QosProfile q = setup.qos[topic];
  if (q.history == tr::History::kKeepLast) q.depth = std::max(q.depth, 256);
  q.deadline = tr::Nanoseconds(0);
  q.watchdog = tr::Nanoseconds(0);
  q.liveliness_lease = tr::Nanoseconds(0);
  return q;
}

tr::QosProfile rosWriterQos(int depth) {
  tr::QosProfile q;
  q.reliability = tr::Reliability::kReliable;   // matches ROS subscribers of either reliability
  q.durability = tr::Durability::kVolatile;
  q.history = tr::History::kKeepLast;
  q.depth = depth;
  q.max_blocking = tr::Nanoseconds(5'000'000);
  return q;
}

class MirrorService {
 public:
  MirrorService(const ServiceSetup& setup, const std::string& ros_dds)
      : setup_(setup),
        participant_(tr::makeParticipant(setup.participant)),
        status_(*participant_, setup),
        state_sub_(*participant_, setup.robot, deepReader(setup, tr::TopicId::kJointState)),
        setpoint_sub_(*participant_, setup.robot, deepReader(setup, tr::TopicId::kSetpoint)),
        command_sub_(*participant_, setup.robot, deepReader(setup, tr::TopicId::kTorqueCommand)),
        event_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kSafetyEvent]),
        goal_pub_(*participant_, setup.robot, setup.qos[tr::TopicId::kGoal]),
        board_(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus]),
        encoder_(setup.robot_config.controller_model.joint_names),
        topics_(mirror::ros2Topics(setup.robot)) {
    tr::ParticipantOptions ros_options = setup.participant;
    ros_options.backend = ros_dds.empty() ? setup.participant.backend : ros_dds;
    if (ros_options.backend == "inprocess")
      throw std::runtime_error("--dds inprocess: the ROS 2 side needs a DDS vendor; pass --ros2-dds fastdds|cyclonedds");
    ros_options.name = setup.instance + "-ros2";
    ros_ = rmc::raw_dds::makeSerializedParticipant(ros_options);
    const bool lockstep = setup.mode == tr::Mode::kLockstep;
    // Lockstep: every step must reach ROS (keep all); real time: a slow ROS reader loses old samples only.
    tr::QosProfile stream = rosWriterQos(100);
    if (lockstep) {
      stream.history = tr::History::kKeepAll;
      stream.max_blocking = tr::Nanoseconds(100'000'000);
    }
    joint_states_ = ros_->createWriter(topics_.joint_states, ros2::kJointStateType.dds_name, stream);
    joint_setpoint_ = ros_->createWriter(topics_.joint_setpoint, ros2::kJointStateType.dds_name, stream);
    tracking_error_ = ros_->createWriter(topics_.tracking_error, ros2::kJointStateType.dds_name, stream);
    diagnostics_ = ros_->createWriter(topics_.diagnostics, ros2::kDiagnosticArrayType.dds_name, rosWriterQos(10));
    tr::QosProfile in = rosWriterQos(10);
    in.max_blocking = tr::Nanoseconds(100'000'000);
    trajectory_in_ = ros_->createReader(topics_.joint_trajectory, ros2::kJointTrajectoryType.dds_name, in);
    issuer_ = "rmc-ros2-" + std::to_string(getpid());
    next_goal_id_ = static_cast<std::uint32_t>(tr::wallClockNs() / 1'000'000'000 & 0x3fffffff) * 2 + 1;
    spdlog::info("ROS 2 mirror of robot {} on {} (ROS side {}): {}, {}, {}, {}; goals from {}", setup.robot,
                 setup.participant.backend, ros_->backend(), topics_.joint_states, topics_.joint_setpoint,
                 topics_.tracking_error, topics_.diagnostics, topics_.joint_trajectory);
  }

  // Subscribers that must have matched rt/<robot>/joint_states before the mirror reports RUNNING (lockstep: the
  // bridge waits for that status, so a ROS 2 recording started before the run gets it from the first step).
  bool waitForSubscribers(int wanted) {
    if (wanted <= 0) return true;
    status_.setState(tr::service_state::kWaiting,
                     "waiting for " + std::to_string(wanted) + " ROS 2 subscriber(s) of " + topics_.joint_states);
    while (!stopRequested()) {
      if (joint_states_->matched() >= wanted) return true;
      status_.publish();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }

  int run(int wait_subscribers) {
    if (!waitForSubscribers(wait_subscribers)) {
      status_.setState(tr::service_state::kExited, "stopped while waiting for ROS 2 subscribers");
      status_.flush();
      return 0;
    }
    status_.setState(tr::service_state::kRunning, "mirroring to ROS 2");
    const bool lockstep = setup_.mode == tr::Mode::kLockstep;
    std::int64_t last_diagnostics_ns = 0, exit_seen_ns = 0;
    while (!stopRequested()) {
      state_sub_.waitForData(std::chrono::milliseconds(10));
      const std::int64_t now = tr::wallClockNs();
      while (setpoint_sub_.take(setpoint_)) {
        status_.countReceived();
        ring_.put(setpoint_);
        newest_setpoint_ = setpoint_;
        have_setpoint_ = true;
      }
      while (state_sub_.take(state_)) {
        status_.countReceived();
        if (state_.robot.view() != setup_.robot) continue;
        stats_.addState(now);
        have_state_ = true;
        if (state_.supervisor_state != supervisor_state_) diagnostics_due_ = true;
        supervisor_state_ = state_.supervisor_state;
        const auto& bytes = encoder_.state(state_);
        if (joint_states_->write(bytes.data(), bytes.size())) status_.countPublished();
        if (const tr::Setpoint* sp = ring_.find(state_.session, state_.step)) {
          const auto& s = encoder_.setpoint(state_, *sp);
          if (joint_setpoint_->write(s.data(), s.size())) status_.countPublished();
          const auto& e = encoder_.trackingError(state_, *sp);
          if (tracking_error_->write(e.data(), e.size())) status_.countPublished();
        }
        status_.setSession(state_.session);
        status_.setLastStep(state_.step);
      }
      while (command_sub_.take(command_)) stats_.addCommand(command_, now);
      while (event_sub_.take(event_)) {
        last_event_ = event_;
        have_event_ = true;
        diagnostics_due_ = true;
      }
      board_.poll();
      takeTrajectories(now);
      sendGoals(now);
      if (diagnostics_due_ || now - last_diagnostics_ns >= 1'000'000'000) {
        publishDiagnostics(now);
        last_diagnostics_ns = now;
        diagnostics_due_ = false;
      }
      status_.publish();
      if (lockstep) {   // the run is over when the bridge exited (and what it sent has been mirrored)
        const tr::ServiceStatus* bridge = board_.find("bridge");
        if (bridge && bridge->state == tr::service_state::kExited && bridge->session == state_.session &&
            have_state_) {
          if (exit_seen_ns == 0) exit_seen_ns = now;
          if (now - exit_seen_ns > 1'000'000'000) break;
        }
      }
    }
    joint_states_->waitForAcknowledgments(std::chrono::seconds(1));
    status_.setState(tr::service_state::kExited, "exited");
    status_.flush();
    return 0;
  }

 private:
  void takeTrajectories(std::int64_t now) {
    while (trajectory_in_->take(sample_)) {
      status_.countReceived();
      ros2::JointTrajectory t;
      std::string why;
      if (!ros2::decode(sample_.cdr, t, &why)) {
        refuse("rejected: " + why);
        continue;
      }
      mirror::TrajectoryPlan plan;
      why = mirror::planTrajectory(t, setup_.robot_config.controller_model, setup_.robot, issuer_, next_goal_id_, now, plan);
      if (!why.empty()) {
        refuse("refused: " + why);
        continue;
      }
      next_goal_id_ += static_cast<std::uint32_t>(plan.goals.size());
      goal_text_ = "joint_trajectory with " + std::to_string(plan.goals.size()) + " points accepted (goals " +
                   std::to_string(plan.goals.front().goal_id) + ".." + std::to_string(plan.goals.back().goal_id) + ")";
      goal_error_ = false;
      spdlog::info("{}", goal_text_);
      status_.setState(tr::service_state::kRunning, goal_text_);
      if (sequencer_.active()) spdlog::info("the previous joint_trajectory is replaced");
      sequencer_.start(std::move(plan), now);
      diagnostics_due_ = true;
    }
  }

  void sendGoals(std::int64_t now) {
    if (!sequencer_.active()) return;
    // The trajectory generator refuses a goal on its status ("goal N refused: ..."): stop the sequence.
    if (const std::uint32_t id = sequencer_.currentGoalId(); id != 0) {
      for (const tr::ServiceStatus& s : board_.all()) {
        if (s.role != tr::role::kTrajectory) continue;
        const std::string refused = "goal " + std::to_string(id) + " refused";
        if (s.detail.view().rfind(refused, 0) == 0) {
          sequencer_.cancel();
          refuse("point " + std::to_string(sequencer_.sent()) + " " + s.detail.str() + " (by " + s.service.str() + ")");
          return;
        }
      }
    }
    if (const tr::Goal* g = sequencer_.poll(have_setpoint_ ? &newest_setpoint_ : nullptr, now)) {
      tr::Goal goal = *g;
      goal.stamp_ns = now;
      if (goal_pub_.write(goal)) status_.countPublished();
      spdlog::info("goal {} sent (point {} of {})", goal.goal_id, sequencer_.sent(), sequencer_.total());
      if (!sequencer_.active() || sequencer_.sent() == sequencer_.total()) diagnostics_due_ = true;
    }
  }

  void refuse(const std::string& why) {
    goal_text_ = "joint_trajectory " + why;
    goal_error_ = true;
    status_.reject(goal_text_);
    status_.setError(goal_text_);
    status_.setState(tr::service_state::kRunning, goal_text_);
    diagnostics_due_ = true;
  }

  void publishDiagnostics(std::int64_t now) {
    mirror::DiagnosticsInput in;
    in.robot = setup_.robot;
    in.services = board_.all();
    in.have_state = have_state_;
    in.supervisor_state = supervisor_state_;
    in.have_event = have_event_;
    in.last_event = last_event_;
    in.loop = stats_.stats(now);
    in.rate_hz = setup_.robot_config.rate_hz;
    in.goal_status = goal_text_;
    in.goal_error = goal_error_;
    in.now_ns = now;
    ros2::encode(mirror::buildDiagnostics(in), diagnostics_bytes_);
    if (diagnostics_->write(diagnostics_bytes_.data(), diagnostics_bytes_.size())) status_.countPublished();
  }

  const ServiceSetup& setup_;
  std::unique_ptr<tr::Participant> participant_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kSetpoint> setpoint_sub_;
  tr::Subscriber<tr::TopicId::kTorqueCommand> command_sub_;
  tr::Subscriber<tr::TopicId::kSafetyEvent> event_sub_;
  tr::Publisher<tr::TopicId::kGoal> goal_pub_;
  StatusBoard board_;
  mirror::JointStateEncoder encoder_;
  mirror::Ros2Topics topics_;
  std::unique_ptr<rmc::raw_dds::SerializedParticipant> ros_;
  std::unique_ptr<rmc::raw_dds::SerializedWriter> joint_states_, joint_setpoint_, tracking_error_, diagnostics_;
  std::unique_ptr<rmc::raw_dds::SerializedReader> trajectory_in_;
  mirror::SetpointRing ring_;
  mirror::LoopStatsWindow stats_;
  mirror::GoalSequencer sequencer_;
  tr::JointState state_;
  tr::Setpoint setpoint_, newest_setpoint_;
  tr::TorqueCommand command_;
  tr::SafetyEvent event_, last_event_;
  rmc::raw_dds::SerializedSample sample_;
  std::vector<std::uint8_t> diagnostics_bytes_;
  std::string issuer_, goal_text_;
  std::uint32_t next_goal_id_ = 1;
  std::uint8_t supervisor_state_ = tr::supervisor::kInit;
  bool have_state_ = false, have_setpoint_ = false, have_event_ = false, goal_error_ = false, diagnostics_due_ = true;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  CLI::App app{"rmc-ros2: the ROS 2 mirror (sensor_msgs/JointState, diagnostic_msgs/DiagnosticArray, goals from "
               "trajectory_msgs/JointTrajectory; docs/ros2.md)"};
  CommonOptions options;
  addCommonOptions(app, options);
  std::string ros_dds;
  app.add_option("--ros2-dds", ros_dds, "Vendor of the ROS 2 side (default: --dds)")
      ->check(CLI::IsMember({"fastdds", "cyclonedds"}));
  int wait_subscribers = 0;
  app.add_option("--wait-subscribers", wait_subscribers,
                 "Report RUNNING only once this many ROS 2 subscribers of rt/<robot>/joint_states matched (lockstep: "
                 "the run starts after; default 0)")
      ->check(CLI::Range(0, 64));
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  if (options.name.empty()) options.name = "ros2";
  try {
    ServiceSetup setup = makeServiceSetup(options, rmc::transport::role::kCli);
    makeLogger(setup.instance, options.log_level);
    warnIfUnsecured(setup);   // its goals reach the trajectory generator as an operator's would
    MirrorService service(setup, ros_dds);
    const int code = service.run(wait_subscribers);
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc-ros2: error: %s\n", e.what());
    return 1;
  }
}
