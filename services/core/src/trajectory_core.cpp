#include "rmc/core/trajectory_core.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <stdexcept>

namespace rmc::core {

namespace traj = rmc::trajectory;

TrajectoryCore::TrajectoryCore(TrajectoryCoreConfig config) : config_(std::move(config)), bridge_(config_.bridge_timeout_ns) {
  if (!config_.model) throw std::invalid_argument("TrajectoryCore: a model is required");
  n_ = config_.model->dof();
  if (config_.has_initial && config_.initial_start.size() == n_) {
    trajectory_ = std::make_unique<traj::Trajectory>(config_.initial, config_.initial_start);
    if (std::string e = traj::checkReference(*trajectory_, *config_.model, config_.limits, "trajectory"); !e.empty())
      throw std::invalid_argument(e);
  }
  q_d_ = Eigen::VectorXd::Zero(n_);
  qd_d_ = q_d_;
  qdd_d_ = q_d_;
  q_measured_ = q_d_;
  service_state_ = tr::service_state::kRunning;   // ready: the bridge waits for RUNNING peers
  setDetail("ready: waiting for the bridge's joint_state");
}

TrajectoryCore::~TrajectoryCore() = default;

void TrajectoryCore::setBaseDetail(const char* format, va_list arguments) {
  char text[tr::Text::kCapacity + 1];
  std::vsnprintf(text, sizeof text, format, arguments);
  base_detail_.assignTruncated(text);
  composeDetail();
}

void TrajectoryCore::setDetail(const char* format, ...) {
  va_list arguments;
  va_start(arguments, format);
  setBaseDetail(format, arguments);
  va_end(arguments);
  ++status_version_;
}

// The detail: the last answer or event, and while a second joint_state writer is refused, a note naming it
// (appended, so that `rmc goal` still reads "following goal N" / "goal N refused" at its start).
void TrajectoryCore::composeDetail() {
  if (second_writer_shown_ == 0) {
    detail_ = base_detail_;
    return;
  }
  formatText(detail_, "%s; a second joint_state writer (writer %016llx) is refused: another bridge or a rogue "
                      "participant (counted in samples_rejected)",
             base_detail_.c_str(), static_cast<unsigned long long>(second_writer_shown_));
}

// A goal's answer (the status detail `rmc goal` waits for) and its log lines: the first kGoalAnswerBurst at once,
// then at most one per second; the detail always holds the newest answer, and tick() publishes one held back.
bool TrajectoryCore::answerGoal(std::int64_t now_ns, const char* format, ...) {
  va_list arguments;
  va_start(arguments, format);
  setBaseDetail(format, arguments);
  va_end(arguments);
  std::int64_t suppressed = 0;
  if (!goal_answers_.allow(now_ns, suppressed)) return false;
  if (suppressed > 0) spdlog::warn("goals: {} answers not logged since the last line ({} goals in all)", suppressed, goal_answers_.total());
  ++status_version_;
  return true;
}

void TrajectoryCore::tick(std::int64_t now_ns) {
  std::int64_t suppressed = 0;
  if (goal_answers_.summary(now_ns, suppressed)) {
    spdlog::warn("goals: {} answers not logged since the last line ({} goals in all); the last: {}", suppressed,
                 goal_answers_.total(), base_detail_.c_str());
    ++status_version_;   // the newest answer, held back
  }
  if (config_.lockstep || session_ == 0) return;
  const std::uint64_t writer = bridge_.secondWriterActive(now_ns) ? bridge_.reportedSecondWriter(now_ns) : 0;
  if (writer == second_writer_shown_) return;
  second_writer_shown_ = writer;
  service_state_ = writer ? tr::service_state::kDegraded : tr::service_state::kRunning;
  composeDetail();
  ++status_version_;
}

void TrajectoryCore::holdMeasured(const char* why) {
  traj::TrajectorySpec spec;
  spec.kind = traj::TrajectoryKind::kHold;
  state_.q.copyTo(spec.target);
  trajectory_ = std::make_unique<traj::Trajectory>(spec, spec.target);
  goal_id_ = 0;
  spdlog::warn("{} (step {}): holding the measured position; send a goal to continue", why, state_.step);
  setDetail("%s at step %lld: holding the measured position until a new goal", why,
            static_cast<long long>(state_.step));
}

void TrajectoryCore::startConfigured() {
  if (!config_.has_initial) {
    traj::TrajectorySpec spec;
    spec.kind = traj::TrajectoryKind::kHold;
    state_.q.copyTo(spec.target);
    trajectory_ = std::make_unique<traj::Trajectory>(spec, spec.target);
    spdlog::info("no configured trajectory: holding the measured position until a goal");
    return;
  }
  Eigen::VectorXd start(n_);
  state_.q.copyTo(start);
  std::string e;
  try {
    trajectory_ = std::make_unique<traj::Trajectory>(config_.initial, start);
    e = traj::checkReference(*trajectory_, *config_.model, config_.limits, "trajectory");
  } catch (const std::exception& error) {
    e = std::string("trajectory: ") + error.what();
  }
  if (e.empty()) return;
  spdlog::error("the configured trajectory from the measured position is refused: {}", e);
  holdMeasured("configured trajectory refused");
}

void TrajectoryCore::produce(std::int64_t step, double t) {
  trajectory_->evaluate(started_ ? t - time_offset_ : 0.0, q_d_, qd_d_, qdd_d_);
  if (config_.lockstep) stop_hold_.apply(q_d_, qd_d_, qdd_d_);
  tr::Setpoint& m = out_[out_count_++];
  m.robot.assign(config_.robot);
  m.session = session_;
  m.step = step;
  m.t = t;
  m.goal_id = goal_id_;
  m.q_d.assign(q_d_);
  m.qd_d.assign(qd_d_);
  m.qdd_d.assign(qdd_d_);
  last_t_ = t;
}

InputResult TrajectoryCore::onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns) {
  out_count_ = 0;
  InputResult check = checkJointState(m, config_.robot.c_str(), static_cast<std::size_t>(n_), config_.period_s,
                                      config_.lockstep);
  if (!check.accepted()) return check;
  if (bridge_.offer(writer, now_ns) == WriterFollower::Decision::kSecondWriter)
    return InputResult::make(Verdict::kSecondWriter,
                             "joint_state: a second writer (session %08x) while following the bridge of session %08x: "
                             "refused",
                             m.session, session_);
  if (m.session == session_ && m.step <= state_.step)
    return InputResult::make(Verdict::kIgnored, "joint_state: step %lld not after %lld", static_cast<long long>(m.step),
                             static_cast<long long>(state_.step));
  state_ = m;
  if (!trajectory_) startConfigured();
  if (m.session != session_) {
    const bool restarted = session_ != 0;
    session_ = m.session;
    started_ = config_.lockstep;
    time_offset_ = 0.0;
    // Stops of an older session say nothing about this one.
    last_supervisor_state_ = m.supervisor_state;
    protective_stops_ = m.protective_stops;
    stopping_seen_ = false;
    stop_hold_ = traj::ProtectiveStopHold{};
    service_state_ = second_writer_shown_ ? tr::service_state::kDegraded : tr::service_state::kRunning;
    setDetail("following bridge session %08x", session_);
    // Real time, the bridge restarted: the robot is wherever it is now, not at the start, so hold it there.
    if (restarted && !config_.lockstep) holdMeasured("the bridge restarted (new session)");
    produce(m.step, m.t);
  }
  // Real time: the configured trajectory starts when the bridge first applies commands (ACTIVE), not at the
  // bridge's t = 0 (until then the robot is held, and a trajectory already under way would kick it).
  if (!started_ && m.supervisor_state == tr::supervisor::kActive) {
    started_ = true;
    time_offset_ = m.t;
    spdlog::info("bridge ACTIVE at t = {:.3f} s: the trajectory starts", m.t);
  }
  if (!config_.lockstep) {
    // A protective stop (the bridge counts them): drop the trajectory and hold where the robot comes to rest,
    // so a restarted controller resumes without a jump and the robot never races to catch up.
    if (m.protective_stops != protective_stops_) {
      protective_stops_ = m.protective_stops;
      stopping_seen_ = true;
    }
    if (m.supervisor_state == tr::supervisor::kStopping) stopping_seen_ = true;
    if (stopping_seen_ && m.supervisor_state != tr::supervisor::kStopping) {
      stopping_seen_ = false;
      holdMeasured("the bridge stopped the robot");
    }
    last_supervisor_state_ = m.supervisor_state;
  }
  if (config_.lockstep) {   // setpoint k answers joint_state k-1 (runSupervisedLoop)
    m.q.copyTo(q_measured_);
    stop_hold_.observe(m.supervisor_state, q_measured_);
  }
  last_step_ = m.step;
  const std::int64_t next = m.step + 1;
  produce(next, static_cast<double>(next) * m.period);   // the expression of runClosedLoop's t_k
  return InputResult::accept();
}

std::size_t TrajectoryCore::takeSetpoints(std::array<tr::Setpoint, 2>& out) {
  const std::size_t count = out_count_;
  for (std::size_t i = 0; i < count; ++i) out[i] = out_[i];
  out_count_ = 0;
  return count;
}

InputResult TrajectoryCore::onGoal(const tr::Goal& goal, std::int64_t now_ns) {
  auto refuse = [&](const std::string& why) {
    answerGoal(now_ns, "goal %u refused: %s", goal.goal_id, why.c_str());
    return InputResult::make(Verdict::kRejected, "goal %u from \"%s\" refused: %s", goal.goal_id, goal.issuer.c_str(),
                             why.c_str());
  };
  if (goal.robot.view() != config_.robot)
    return refuse("robot \"" + goal.robot.str() + "\", expected \"" + config_.robot + "\"");
  if (goal.goal_id == 0) return refuse("goal_id: expected > 0");
  std::string why;
  if (!tr::validate(goal, static_cast<std::size_t>(n_), &why)) return refuse(why);
  const auto& model = *config_.model;
  // In the trajectory's own time (real time: the bridge's t minus the start offset).
  const double start_time = std::max(goal.start_time, last_t_) - (started_ ? time_offset_ : 0.0);
  if (!std::isfinite(start_time) || std::fabs(start_time) > 1e9)
    return refuse("start_time: " + std::to_string(goal.start_time) + " s, expected a finite time within 1e9 s");
  if (!trajectory_) return refuse("no joint_state from the bridge yet: the robot's position is not known");
  Eigen::VectorXd start(n_), unused_v(n_), unused_a(n_);
  trajectory_->evaluate(start_time, start, unused_v, unused_a);
  if (!goal.start.empty()) goal.start.copyTo(start);
  traj::TrajectorySpec spec;
  spec.start_time_s = start_time;
  switch (goal.kind) {
    case tr::goal_kind::kHold:
      spec.kind = traj::TrajectoryKind::kHold;
      goal.target.copyTo(spec.target);
      if (std::string e = traj::checkWithinJointLimits(model, spec.target, "goal target"); !e.empty()) return refuse(e);
      break;
    case tr::goal_kind::kQuintic:
      spec.kind = traj::TrajectoryKind::kQuintic;
      goal.target.copyTo(spec.target);
      spec.duration_s = goal.duration;
      if (!(goal.duration > 0.0) || goal.duration > 1e6)
        return refuse("duration: " + std::to_string(goal.duration) + " s, expected > 0 and <= 1e6 s");
      if (std::string e = traj::checkWithinJointLimits(model, spec.target, "goal target"); !e.empty()) return refuse(e);
      if (std::string e = traj::checkWithinJointLimits(model, start, "goal start"); !e.empty()) return refuse(e);
      break;
    case tr::goal_kind::kSine:
      spec.kind = traj::TrajectoryKind::kSine;
      goal.center.copyTo(spec.center);
      goal.amplitude.copyTo(spec.amplitude);
      goal.frequency.copyTo(spec.frequency_hz);
      break;
  }
  std::unique_ptr<traj::Trajectory> next;
  try {
    spec.respect_limits = true;
    spec.limits = config_.limits;
    next = std::make_unique<traj::Trajectory>(spec, start);
  } catch (const std::exception& e) {
    return refuse(e.what());
  }
  // Positions, velocities and accelerations finite and within the limits, at all times (a sine is not
  // stretched: an amplitude of 1e-300 at 1e300 Hz has finite positions and an infinite acceleration).
  if (std::string e = traj::checkReference(*next, model, config_.limits, "goal"); !e.empty()) return refuse(e);
  trajectory_ = std::move(next);
  goal_id_ = goal.goal_id;
  if (answerGoal(now_ns, "following goal %u", goal.goal_id)) {   // rate-limited with the status line
    for (const traj::TimeScaling& scaling : trajectory_->timeScaling())
      spdlog::warn("goal {}: {}", goal.goal_id, scaling.message);
    spdlog::info("goal {} from \"{}\" accepted (kind {}, from t = {:.3f} s)", goal.goal_id, goal.issuer.str(),
                 static_cast<int>(goal.kind), start_time);
  }
  return InputResult::accept();
}

std::string TrajectoryCore::setLimits(const Eigen::VectorXd* velocity, const Eigen::VectorXd* acceleration) {
  const rmc::dynamics::Model& model = *config_.model;
  auto check = [&](const Eigen::VectorXd& v, const char* key, bool is_velocity) -> std::string {
    if (v.size() != n_) return std::string(key) + ": expected " + std::to_string(n_) + " values, got " + std::to_string(v.size());
    for (int i = 0; i < n_; ++i) {
      const double urdf = model.limits[static_cast<std::size_t>(i)].velocity;
      const bool bad = !std::isfinite(v[i]) || v[i] < 0.0 || (is_velocity && urdf > 0.0 && v[i] > urdf);
      if (bad) {
        char text[256];
        std::snprintf(text, sizeof text, "%s[%d] (joint %s): %g is out of range, expected %s", key, i,
                      model.joint_names[static_cast<std::size_t>(i)].c_str(), v[i],
                      is_velocity && urdf > 0.0 ? ("in [0, " + std::to_string(urdf) + "] rad/s (the URDF limit)").c_str()
                                                : "a finite number >= 0");
        return text;
      }
    }
    return {};
  };
  if (velocity)
    if (std::string e = check(*velocity, "trajectory.max_velocity", true); !e.empty()) return e;
  if (acceleration)
    if (std::string e = check(*acceleration, "trajectory.max_acceleration", false); !e.empty()) return e;
  if (velocity) config_.limits.velocity = *velocity;
  if (acceleration) config_.limits.acceleration = *acceleration;
  return {};
}

}  // namespace rmc::core
