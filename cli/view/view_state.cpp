#include "view/view_state.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace rmc::cli::view {

namespace {
using nlohmann::json;
json range(const Range& r) {
  if (r.empty) return nullptr;
  return json::array({r.min, r.max, r.last});
}
double finiteOr(double v, double fallback) { return std::isfinite(v) ? v : fallback; }
}  // namespace

void Range::add(double v) {
  if (!std::isfinite(v)) return;
  if (empty) {
    min = max = v;
    empty = false;
  } else {
    min = std::min(min, v);
    max = std::max(max, v);
  }
  last = v;
}

ViewState::ViewState(ViewConfig config)
    : config_(std::move(config)), n_(config_.joint_names.size()), q_(n_), q_d_(n_), error_(n_), tau_(n_) {}

void ViewState::addSetpoint(const tr::Setpoint& m) {
  const std::size_t slot = static_cast<std::size_t>(m.step & 63);
  setpoints_[slot] = m;
  have_setpoint_[slot] = true;
}

void ViewState::addJointState(const tr::JointState& m, std::int64_t now_ns) {
  if (m.robot.view() != config_.robot) return;
  if (have_state_ && m.session == last_state_.session && m.step > last_state_.step + 1)
    steps_missed_ += m.step - last_state_.step - 1;
  last_state_ = m;
  have_state_ = true;
  ++samples_;
  ++states_total_;
  stats_.addState(now_ns);
  const std::size_t n = std::min(n_, m.q.size());
  for (std::size_t i = 0; i < n; ++i) q_[i].add(m.q[i]);
  for (std::size_t i = 0; i < std::min(n_, m.tau_measured.size()); ++i) tau_[i].add(m.tau_measured[i]);
  const std::size_t slot = static_cast<std::size_t>(m.step & 63);
  const tr::Setpoint& sp = setpoints_[slot];
  if (have_setpoint_[slot] && sp.step == m.step && sp.session == m.session) {
    for (std::size_t i = 0; i < std::min(n, sp.q_d.size()); ++i) {
      q_d_[i].add(sp.q_d[i]);
      error_[i].add(sp.q_d[i] - m.q[i]);
    }
  }
}

void ViewState::addTorqueCommand(const tr::TorqueCommand& m, std::int64_t now_ns) { stats_.addCommand(m, now_ns); }

void ViewState::addStatus(const tr::ServiceStatus& m) {
  if (m.robot.view() != config_.robot) return;
  for (tr::ServiceStatus& s : services_)
    if (s.service == m.service) {
      s = m;
      return;
    }
  services_.push_back(m);
}

void ViewState::addSafetyEvent(const tr::SafetyEvent& m) {
  if (m.robot.view() != config_.robot) return;
  events_.push_back(m);
  while (events_.size() > 10) events_.pop_front();
}

bool ViewState::takeFrame(std::int64_t now_ns, std::string& out) {
  if (frame_start_ns_ == 0) frame_start_ns_ = now_ns;
  if (now_ns - frame_start_ns_ < config_.frame_ns) return false;
  json f;
  f["wall_ns"] = now_ns;
  f["frame"] = frames_++;
  f["samples"] = samples_;
  f["joint_states_total"] = states_total_;
  f["steps_missed"] = steps_missed_;
  if (have_state_) {
    f["step"] = last_state_.step;
    f["t"] = last_state_.t;
    f["session"] = last_state_.session;
    f["supervisor"] = tr::supervisor::name(last_state_.supervisor_state);
    f["lockstep"] = last_state_.lockstep;
    f["tau_clamped"] = last_state_.tau_clamped;
  } else {
    f["supervisor"] = nullptr;
  }
  auto ranges = [](std::vector<Range>& v) {
    json a = json::array();
    for (Range& r : v) {
      a.push_back(range(r));
      r = Range{};
    }
    return a;
  };
  f["q"] = ranges(q_);
  f["q_d"] = ranges(q_d_);
  f["error"] = ranges(error_);
  f["tau"] = ranges(tau_);
  const auto loop = stats_.stats(now_ns);
  f["loop"] = {{"rate_hz", loop.rate_hz},
               {"latency_median_us", loop.latency_median_us},
               {"latency_p99_us", loop.latency_p99_us},
               {"latency_max_us", loop.latency_max_us},
               {"commands", loop.commands}};
  json services = json::array();
  for (const tr::ServiceStatus& s : services_)
    services.push_back({{"service", s.service.str()},
                        {"role", tr::role::name(s.role)},
                        {"state", tr::service_state::name(s.state)},
                        {"detail", s.detail.str()},
                        {"host", s.host.str()},
                        {"pid", s.pid},
                        {"age_s", static_cast<double>(now_ns - s.stamp_ns) * 1e-9},
                        {"last_step", s.last_step},
                        {"received", s.samples_received},
                        {"published", s.samples_published},
                        {"rejected", s.samples_rejected},
                        {"deadline_misses", s.deadline_misses},
                        {"watchdog_trips", s.watchdog_trips},
                        {"last_error", s.last_error.str()}});
  f["services"] = services;
  json events = json::array();
  for (const tr::SafetyEvent& e : events_)
    events.push_back({{"step", e.step},
                      {"from", tr::supervisor::name(e.from_state)},
                      {"to", tr::supervisor::name(e.to_state)},
                      {"reason", tr::reason::name(e.reason)},
                      {"joint", e.joint},
                      {"value", finiteOr(e.value, 0)},
                      {"limit", finiteOr(e.limit, 0)},
                      {"detail", e.detail.str()},
                      {"source", e.source.str()}});
  f["events"] = events;
  out = f.dump();
  samples_ = 0;
  // The next frame starts where this one was due: no drift, and a late call does not shorten the next one.
  frame_start_ns_ += config_.frame_ns * ((now_ns - frame_start_ns_) / config_.frame_ns);
  return true;
}

std::string ViewState::configJson() const {
  json c;
  c["robot"] = config_.robot;
  c["joints"] = config_.joint_names;
  json effort = json::array(), lower = json::array(), upper = json::array();
  for (double e : config_.effort_limits) effort.push_back(std::isfinite(e) ? json(e) : json(nullptr));
  for (double v : config_.lower) lower.push_back(std::isfinite(v) ? json(v) : json(nullptr));
  for (double v : config_.upper) upper.push_back(std::isfinite(v) ? json(v) : json(nullptr));
  c["effort_limits"] = effort;
  c["lower"] = lower;
  c["upper"] = upper;
  c["rate_hz"] = config_.rate_hz;
  c["frame_hz"] = 1e9 / static_cast<double>(config_.frame_ns);
  return c.dump();
}

}  // namespace rmc::cli::view
