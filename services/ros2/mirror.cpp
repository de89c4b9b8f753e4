#include "ros2/mirror.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "rmc/trajectory/trajectory.hpp"

namespace rmc::services::ros2_mirror {

Ros2Topics ros2Topics(const std::string& robot) {
  return {ros2::ddsTopicName(robot + "/joint_states"), ros2::ddsTopicName(robot + "/joint_setpoint"),
          ros2::ddsTopicName(robot + "/tracking_error"), ros2::ddsTopicName("diagnostics"),
          ros2::ddsTopicName(robot + "/joint_trajectory")};
}

// ---- JointStateEncoder --------------------------------------------------------------------------------------
JointStateEncoder::JointStateEncoder(std::vector<std::string> joint_names) : names_(std::move(joint_names)) {
  std::size_t size = 64 + 3 * (8 + tr::kMaxDof * 8);
  for (const std::string& n : names_) size += 8 + n.size();
  bytes_.reserve(size);
}

const std::vector<std::uint8_t>& JointStateEncoder::state(const tr::JointState& m) {
  const std::size_t n = std::min(m.q.size(), names_.size());
  ros2::encodeJointState(ros2::timeFromNs(m.stamp_ns), "", names_, m.q.data(), m.qd.size() == n ? m.qd.data() : nullptr,
                         m.tau_measured.size() == n ? m.tau_measured.data() : nullptr, n, bytes_);
  return bytes_;
}

const std::vector<std::uint8_t>& JointStateEncoder::setpoint(const tr::JointState& state, const tr::Setpoint& sp) {
  const std::size_t n = std::min(sp.q_d.size(), names_.size());
  ros2::encodeJointState(ros2::timeFromNs(state.stamp_ns), "", names_, sp.q_d.data(),
                         sp.qd_d.size() == n ? sp.qd_d.data() : nullptr, nullptr, n, bytes_);
  return bytes_;
}

const std::vector<std::uint8_t>& JointStateEncoder::trackingError(const tr::JointState& state, const tr::Setpoint& sp) {
  const std::size_t n = std::min({sp.q_d.size(), state.q.size(), names_.size()});
  const bool velocity = sp.qd_d.size() >= n && state.qd.size() >= n;
  for (std::size_t i = 0; i < n; ++i) {
    e_[i] = sp.q_d[i] - state.q[i];
    ed_[i] = velocity ? sp.qd_d[i] - state.qd[i] : 0.0;
  }
  ros2::encodeJointState(ros2::timeFromNs(state.stamp_ns), "", names_, e_.data(), velocity ? ed_.data() : nullptr,
                         nullptr, n, bytes_);
  return bytes_;
}

// ---- SetpointRing ---------------------------------------------------------------------------------------------
void SetpointRing::put(const tr::Setpoint& sp) {
  const std::size_t slot = static_cast<std::size_t>(sp.step & 63);
  slots_[slot] = sp;
  used_[slot] = true;
}

const tr::Setpoint* SetpointRing::find(std::uint32_t session, std::int64_t step) const {
  const std::size_t slot = static_cast<std::size_t>(step & 63);
  if (!used_[slot] || slots_[slot].step != step || slots_[slot].session != session) return nullptr;
  return &slots_[slot];
}

// ---- LoopStatsWindow -------------------------------------------------------------------------------------------
void LoopStatsWindow::addState(std::int64_t now_ns) { state_times_.push_back(now_ns); }

void LoopStatsWindow::addCommand(const tr::TorqueCommand& c, std::int64_t now_ns) {
  if (c.state_stamp_ns > 0 && c.stamp_ns >= c.state_stamp_ns)
    latencies_.emplace_back(now_ns, static_cast<double>(c.stamp_ns - c.state_stamp_ns) * 1e-3);
}

LoopStats LoopStatsWindow::stats(std::int64_t now_ns) {
  const std::int64_t since = now_ns - 1'000'000'000;
  while (!state_times_.empty() && state_times_.front() < since) state_times_.pop_front();
  while (!latencies_.empty() && latencies_.front().first < since) latencies_.pop_front();
  LoopStats s;
  s.rate_hz = static_cast<double>(state_times_.size());
  scratch_.clear();
  for (const auto& l : latencies_) scratch_.push_back(l.second);
  s.commands = scratch_.size();
  if (!scratch_.empty()) {
    std::sort(scratch_.begin(), scratch_.end());
    s.latency_median_us = scratch_[scratch_.size() / 2];
    s.latency_p99_us = scratch_[std::min(scratch_.size() - 1, scratch_.size() * 99 / 100)];
    s.latency_max_us = scratch_.back();
  }
  return s;
}

// ---- diagnostics ----------------------------------------------------------------------------------------------
namespace {
std::string number(double v, int precision = 1) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", precision, v);
  return buffer;
}
}  // namespace

ros2::DiagnosticArray buildDiagnostics(const DiagnosticsInput& in) {
  namespace level = ros2::diagnostic_level;
  ros2::DiagnosticArray a;
  a.header.stamp = ros2::timeFromNs(in.now_ns);
  for (const tr::ServiceStatus& s : in.services) {
    ros2::DiagnosticStatus d;
    d.name = in.robot + "/" + s.service.str();
    d.hardware_id = s.host.str() + " pid " + std::to_string(s.pid);
    switch (s.state) {
      case tr::service_state::kRunning: d.level = level::kOk; break;
      case tr::service_state::kFault: d.level = level::kError; break;
      case tr::service_state::kExited: d.level = level::kStale; break;
      default: d.level = level::kWarn; break;
    }
    // A status older than 3 s: the service is gone or cut off (services publish theirs every second).
    const bool stale = in.now_ns - s.stamp_ns > 3'000'000'000LL && s.state != tr::service_state::kExited;
    if (stale) d.level = level::kStale;
    d.message = std::string(tr::service_state::name(s.state)) + (stale ? " (stale)" : "") +
                (s.detail.view().empty() ? "" : ": " + s.detail.str());
    d.values = {{"state", tr::service_state::name(s.state)},
                {"role", tr::role::name(s.role)},
                {"session", std::to_string(s.session)},
                {"last_step", std::to_string(s.last_step)},
                {"samples_received", std::to_string(s.samples_received)},
                {"samples_published", std::to_string(s.samples_published)},
                {"samples_rejected", std::to_string(s.samples_rejected)},
                {"deadline_misses", std::to_string(s.deadline_misses)},
                {"watchdog_trips", std::to_string(s.watchdog_trips)},
                {"last_error", s.last_error.str()},
                {"age_s", number(static_cast<double>(in.now_ns - s.stamp_ns) * 1e-9, 3)}};
    a.status.push_back(std::move(d));
  }
  {
    ros2::DiagnosticStatus d;
    d.name = in.robot + "/supervisor";
    d.hardware_id = in.robot;
    const std::uint8_t st = in.supervisor_state;
    d.level = !in.have_state ? level::kStale
              : st == tr::supervisor::kActive ? level::kOk
              : st == tr::supervisor::kFault ? level::kError
                                              : level::kWarn;
    d.message = in.have_state ? tr::supervisor::name(st) : "no joint_state";
    if (in.have_event) d.message += std::string("; last event: ") + tr::reason::name(in.last_event.reason);
    d.values = {{"state", in.have_state ? tr::supervisor::name(st) : "unknown"}};
    if (in.have_event) {
      const tr::SafetyEvent& e = in.last_event;
      d.values.push_back({"last_event", std::string(tr::supervisor::name(e.from_state)) + " -> " +
                                            tr::supervisor::name(e.to_state)});
      d.values.push_back({"last_event_reason", tr::reason::name(e.reason)});
      d.values.push_back({"last_event_step", std::to_string(e.step)});
      d.values.push_back({"last_event_joint", std::to_string(e.joint)});
      d.values.push_back({"last_event_value", std::isnan(e.value) ? "" : number(e.value, 6)});
      d.values.push_back({"last_event_limit", std::isnan(e.limit) ? "" : number(e.limit, 6)});
      d.values.push_back({"last_event_detail", e.detail.str()});
    }
    a.status.push_back(std::move(d));
  }
  {
    ros2::DiagnosticStatus d;
    d.name = in.robot + "/loop";
    d.hardware_id = in.robot;
    const bool slow = in.loop.rate_hz < 0.9 * in.rate_hz;
    d.level = in.loop.rate_hz == 0 ? level::kStale : slow ? level::kWarn : level::kOk;
    d.message = "joint_state " + number(in.loop.rate_hz, 0) + " Hz, state->command median " +
                number(in.loop.latency_median_us) + " us, p99 " + number(in.loop.latency_p99_us) + " us";
    d.values = {{"joint_state_rate_hz", number(in.loop.rate_hz, 0)},
                {"expected_rate_hz", number(in.rate_hz, 0)},
                {"state_to_command_median_us", number(in.loop.latency_median_us)},
                {"state_to_command_p99_us", number(in.loop.latency_p99_us)},
                {"state_to_command_max_us", number(in.loop.latency_max_us)},
                {"commands_last_second", std::to_string(in.loop.commands)}};
    a.status.push_back(std::move(d));
  }
  {
    ros2::DiagnosticStatus d;
    d.name = in.robot + "/ros2_goals";
    d.hardware_id = in.robot;
    d.level = in.goal_error ? level::kWarn : level::kOk;
    d.message = in.goal_status.empty() ? "no joint_trajectory received" : in.goal_status;
    a.status.push_back(std::move(d));
  }
  return a;
}

// ---- trajectories -> goals ------------------------------------------------------------------------------------
std::string planTrajectory(const ros2::JointTrajectory& t, const rmc::dynamics::Model& model, const std::string& robot,
                           const std::string& issuer, std::uint32_t first_goal_id, std::int64_t now_ns,
                           TrajectoryPlan& plan) {
  plan = TrajectoryPlan{};
  const std::size_t n = static_cast<std::size_t>(model.dof());
  if (t.joint_names.size() != n) {
    std::string expected;
    for (const std::string& j : model.joint_names) expected += (expected.empty() ? "" : ", ") + j;
    return "joint_names: expected the " + std::to_string(n) + " joints of " + robot + " (" + expected + "), got " +
           std::to_string(t.joint_names.size());
  }
  std::vector<std::size_t> index(n);   // message column -> URDF joint
  std::set<std::size_t> seen;
  for (std::size_t c = 0; c < n; ++c) {
    const auto it = std::find(model.joint_names.begin(), model.joint_names.end(), t.joint_names[c]);
    if (it == model.joint_names.end()) {
      std::string expected;
      for (const std::string& j : model.joint_names) expected += (expected.empty() ? "" : ", ") + j;
      return "joint_names[" + std::to_string(c) + "]: \"" + t.joint_names[c] + "\" is not a joint of " + robot +
             " (expected one of " + expected + ")";
    }
    index[c] = static_cast<std::size_t>(it - model.joint_names.begin());
    if (!seen.insert(index[c]).second)
      return "joint_names[" + std::to_string(c) + "]: \"" + t.joint_names[c] + "\" appears twice";
  }
  if (t.points.empty()) return "points: expected at least one point";
  if (t.points.size() > 1000) return "points: at most 1000 points, got " + std::to_string(t.points.size());
  double previous = 0.0;
  for (std::size_t p = 0; p < t.points.size(); ++p) {
    const ros2::JointTrajectoryPoint& point = t.points[p];
    const std::string where = "points[" + std::to_string(p) + "]";
    if (point.positions.size() != n)
      return where + ".positions: expected " + std::to_string(n) + " values (one per joint_names entry), got " +
             std::to_string(point.positions.size());
    const std::pair<const char*, const std::vector<double>*> optional[] = {
        {"velocities", &point.velocities}, {"accelerations", &point.accelerations}, {"effort", &point.effort}};
    for (const auto& [field, values] : optional)
      if (!values->empty() && values->size() != n)
        return where + "." + field + ": expected 0 or " + std::to_string(n) + " values, got " +
               std::to_string(values->size());
    for (const auto& [field, values] : std::initializer_list<std::pair<const char*, const std::vector<double>*>>{
             {"positions", &point.positions}, optional[0], optional[1], optional[2]})
      for (std::size_t c = 0; c < values->size(); ++c)
        if (!std::isfinite((*values)[c]))
          return where + "." + field + "[" + std::to_string(c) + "] (" + t.joint_names[c] + "): not finite";
    if (point.time_from_start.nanosec >= 1'000'000'000u)
      return where + ".time_from_start.nanosec: expected < 1000000000, got " + std::to_string(point.time_from_start.nanosec);
    const double tfs = static_cast<double>(ros2::nsFromTime(point.time_from_start)) * 1e-9;
    if (!(tfs > previous))
      return where + ".time_from_start: expected strictly increasing times after " + number(previous, 3) +
             " s (the first > 0: rmc starts from the current setpoint), got " + number(tfs, 3) + " s";
    Eigen::VectorXd target(static_cast<Eigen::Index>(n));
    for (std::size_t c = 0; c < n; ++c) target[static_cast<Eigen::Index>(index[c])] = point.positions[c];
    if (std::string e = rmc::trajectory::checkWithinJointLimits(model, target, (where + ".positions").c_str()); !e.empty())
      return e;
    tr::Goal g;
    g.robot.assign(robot);
    g.issuer.assignTruncated(issuer);
    g.goal_id = first_goal_id + static_cast<std::uint32_t>(p);
    g.stamp_ns = now_ns;
    g.kind = tr::goal_kind::kQuintic;
    g.start_time = 0.0;   // in the past: at the next step
    g.duration = tfs - previous;
    g.target.assign(target);
    if (p > 0) g.start.assign(plan.goals.back().target.data(), n);
    plan.goals.push_back(g);
    previous = tfs;
  }
  const std::int64_t stamp = ros2::nsFromTime(t.header.stamp);
  if (stamp > now_ns) plan.start_delay_s = static_cast<double>(stamp - now_ns) * 1e-9;
  if (plan.start_delay_s > 3600) return "header.stamp: more than an hour in the future";
  return {};
}

void GoalSequencer::start(TrajectoryPlan plan, std::int64_t now_ns) {
  goals_ = std::move(plan.goals);
  next_ = 0;
  waiting_ = false;
  start_ns_ = now_ns + static_cast<std::int64_t>(plan.start_delay_s * 1e9);
}

const tr::Goal* GoalSequencer::poll(const tr::Setpoint* setpoint, std::int64_t now_ns) {
  if (now_ns < start_ns_) return nullptr;
  if (waiting_) {
    const tr::Goal& current = goals_[next_ - 1];
    if (!setpoint || setpoint->goal_id != current.goal_id) return nullptr;
    const std::size_t n = current.target.size();
    if (setpoint->q_d.size() != n) return nullptr;
    for (std::size_t i = 0; i < n; ++i) {
      if (std::abs(setpoint->q_d[i] - current.target[i]) > 1e-9) return nullptr;
      if (setpoint->qd_d.size() == n && std::abs(setpoint->qd_d[i]) > 1e-9) return nullptr;
    }
    waiting_ = false;   // reached at rest
  }
  if (next_ >= goals_.size()) return nullptr;
  waiting_ = true;
  return &goals_[next_++];
}

}  // namespace rmc::services::ros2_mirror
