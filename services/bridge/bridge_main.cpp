// rmc-bridge: the hardware bridge. Owns the clock (real time) or the step (lockstep), the driver (a plugin:
// the `sim` driver is the plant of `rmc sim`) and the safety supervisor, the last thing before the driver.
//
// @system rmc-bridge
//   out  rmc/<robot>/joint_state     JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/torque_command  TorqueCommand  real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/safety_request  SafetyRequest  reliable, keep all
//   out  rmc/<robot>/safety_event    SafetyEvent    reliable, transient local, keep last 50
//   out  rmc/<robot>/status          ServiceStatus  reliable, transient local, lease 1 s
//
// Per cycle k: driver.read -> publish joint_state k -> wait for torque_command k (real time: until 0.9 T
// after the state; lockstep: until it arrives, bounded by the step timeout) -> check (robot, session, step,
// size, finite, |tau| <= effort) -> supervisor (finite, clamp, rate limit; HOLD / STOPPING torques) ->
// driver.write. Nothing else ever writes to the driver.
//
// Hot standby: controllers publish with their ownership strength in every command; the bridge applies, for
// each step, the command of the strongest controller that answered it (failover in one cycle; see README
// "Hot standby" for why this is not left to DDS exclusive ownership alone).
//
// Controlled-stop bound (real time): no valid command for command_timeout_s (20 T) -> STOPPING, which brings
// every joint to rest at stop_deceleration: t_stop <= 20 T + T + max_i |qd_i| / a_stop,i + 5 / stop_gain
// (SafetySupervisor::stopTimeBound; 121 ms + max|qd| / 10 rad/s^2 with the defaults at 1 kHz).
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <thread>

#include "../common/service.hpp"
#include "rmc/bridge/driver.hpp"
#include "rmc/bridge/driver_loader.hpp"
#include "rmc/bridge/safety_supervisor.hpp"

namespace rmc::services {
namespace {

namespace br = rmc::bridge;

struct BridgeOptions {
  std::string driver;        // --driver (config bridge.driver, default sim)
  std::string latency_out;   // --latency-out CSV of per-step state -> command latency
};

br::SupervisorConfig supervisorConfig(const ServiceSetup& setup, std::string& driver, std::vector<std::string>& errors) {
  br::SupervisorConfig c;
  // A controlled stop after 20 periods without a valid command (20 ms at 1 kHz). The DDS deadline of
  // torque_command is 2 T and its misses are counted (status, diagnostics), but one late sample on a shared,
  // non-real-time machine must not stop the robot (libfranka likewise tolerates a few lost packets): measured
  // here, a Fast DDS participant joining the domain, or a Fast DDS controller failover, paused the command
  // stream for just over 10 ms.
  c.command_timeout_s = 20.0 * setup.period_s;
  c.lockstep = setup.mode == tr::Mode::kLockstep;
  // Joints whose URDF has no effort limit (effort="0", e.g. planar2, puma560): the supervisor still needs one.
  c.fallback_effort = 1000.0;
  // Real time: torque changes are rate limited (5 N m per 1 ms step), so that HOLD -> ACTIVE, a controller
  // restart or a failover never jumps the torque. Lockstep: off (the run must equal `rmc sim`).
  c.max_torque_rate = c.lockstep ? 0.0 : 5000.0;
  const int n = setup.scenario.controller_model.dof();
  if (!setup.section) return c;
  if (!setup.section.IsMap()) {
    errors.push_back(setup.config_name + ": bridge: expected a map");
    return c;
  }
  for (const auto& entry : setup.section) {
    const std::string key = entry.first.as<std::string>();
    if (key == "driver") {
      if (driver.empty()) driver = entry.second.as<std::string>();
      continue;
    }
    if (key == "driver_options") continue;   // passed to the driver as YAML (DriverConfig::options_yaml)
    if (key != "supervisor") {
      errors.push_back(setup.config_name + ": bridge." + key + ": unknown key, expected driver, driver_options or supervisor");
      continue;
    }
    for (const auto& field : entry.second) {
      const std::string name = field.first.as<std::string>();
      const std::string where = setup.config_name + ": bridge.supervisor." + name;
      const YAML::Node v = field.second;
      auto number = [&](double& out, double minimum) {
        try {
          const double x = v.as<double>();
          if (!std::isfinite(x) || x < minimum) throw YAML::Exception({}, "range");
          out = x;
        } catch (const YAML::Exception&) {
          errors.push_back(where + ": expected a number >= " + std::to_string(minimum));
        }
      };
      auto perJoint = [&](Eigen::VectorXd& out) {
        try {
          if (v.IsSequence()) {
            if (static_cast<int>(v.size()) != n) throw YAML::Exception({}, "size");
            out.resize(n);
            for (int i = 0; i < n; ++i) out[i] = v[static_cast<std::size_t>(i)].as<double>();
          } else {
            out = Eigen::VectorXd::Constant(n, v.as<double>());
          }
          if (!(out.array() > 0).all() || !out.allFinite()) throw YAML::Exception({}, "range");
        } catch (const YAML::Exception&) {
          errors.push_back(where + ": expected a number > 0 or a list of " + std::to_string(n) + " of them");
        }
      };
      auto flag = [&](bool& out) {
        try {
          out = v.as<bool>();
        } catch (const YAML::Exception&) {
          errors.push_back(where + ": expected true or false");
        }
      };
      double ms = 0;
      if (name == "max_torque_rate") number(c.max_torque_rate, 0);
      else if (name == "stop_deceleration") perJoint(c.stop_deceleration);
      else if (name == "effort_limits") perJoint(c.effort_limits);
      else if (name == "stop_gain") number(c.stop_gain, 0);
      else if (name == "fallback_effort") number(c.fallback_effort, 0);
      else if (name == "stop_velocity_tolerance") number(c.stop_velocity_tolerance, 0);
      else if (name == "hold_kp") number(c.hold_kp, 0);
      else if (name == "hold_kd") number(c.hold_kd, 0);
      else if (name == "command_timeout_ms") {
        number(ms, 0);
        if (ms > 0) c.command_timeout_s = ms * 1e-3;
      } else if (name == "check_position_limits") flag(c.check_position_limits);
      else if (name == "check_velocity_limits") flag(c.check_velocity_limits);
      else if (name == "position_limit_margin") number(c.position_limit_margin, 0);
      else if (name == "velocity_limit_factor") number(c.velocity_limit_factor, 0);
      else if (name == "auto_enable") flag(c.auto_enable);
      else if (name == "reactivate_delay_ms") {
        number(ms, 0);
        c.reactivate_delay_s = ms * 1e-3;
      }
      else
        errors.push_back(where + ": unknown key, expected max_torque_rate, stop_deceleration, effort_limits, stop_gain, "
                                 "stop_velocity_tolerance, hold_kp, hold_kd, command_timeout_ms, check_position_limits, "
                                 "check_velocity_limits, position_limit_margin, velocity_limit_factor, auto_enable or "
                                 "reactivate_delay_ms");
    }
  }
  return c;
}

class BridgeService {
 public:
  BridgeService(const ServiceSetup& setup, const CommonOptions& common, const BridgeOptions& options,
                const br::SupervisorConfig& config, const std::string& driver_name)
      : setup_(setup),
        options_(options),
        model_(setup.scenario.controller_model),
        n_(model_.dof()),
        participant_(tr::makeParticipant(setup.participant)),
        status_(*participant_, setup),
        board_(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus]),
        events_(*participant_, setup),
        state_pub_(*participant_, setup.robot, setup.qos[tr::TopicId::kJointState]),
        command_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kTorqueCommand],
                     [this](const tr::Event& e) { onCommandEvent(e); }),
        request_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kSafetyRequest]) {
    if (config.effort_limits.size() == 0) {
      for (int i = 0; i < n_; ++i)
        if (!model_.limits[static_cast<std::size_t>(i)].effortKnown())
          spdlog::warn("joint {} has no effort limit in the URDF: the supervisor limits it to {} N m "
                       "(bridge.supervisor.fallback_effort / effort_limits)", model_.joint_names[static_cast<std::size_t>(i)], config.fallback_effort);
    }
    supervisor_ = std::make_unique<br::SafetySupervisor>(model_, config);
    driver_ = std::make_unique<br::LoadedDriver>(br::loadDriver(driver_name));
    driver_config_.model = &model_;
    driver_config_.period_s = setup.period_s;
    driver_config_.scenario_path = common.scenario;
    driver_config_.scenario_overrides = common.sets;
    if (setup.section && setup.section["driver_options"]) driver_config_.options_yaml = YAML::Dump(setup.section["driver_options"]);
    measured_.q = Eigen::VectorXd::Zero(n_);
    measured_.qd = measured_.q;
    measured_.tau_measured = measured_.q;
    command_tau_ = measured_.q;
    tau_out_ = measured_.q;
    lockstep_ = setup.mode == tr::Mode::kLockstep;
    std::random_device random;
    do session_ = static_cast<std::uint32_t>(random()); while (session_ == 0);
    status_.setSession(session_);
    latency_ns_.assign(static_cast<std::size_t>(std::max<long>(setup.steps, 0)), -1);
    state_.robot.assign(setup.robot);
    state_.session = session_;
    state_.period = setup.period_s;
    state_.lockstep = lockstep_;
    state_.q.resize(n_);
  }

  int run() {
    if (!configureDriver()) return finish(3);
    status_.setState(tr::service_state::kWaiting, "session " + hex(session_) + ": waiting for the services");
    if (lockstep_ && !waitForLockstepPeers()) return finish(stopRequested() ? 0 : 4);
    supervisor_->start(measured_.q, 0);
    publishSupervisorEvents();
    status_.setState(tr::service_state::kRunning, std::string(lockstep_ ? "lockstep" : "real time") + ", session " +
                                                      hex(session_) + ", driver " + (*driver_)->name());
    const int code = lockstep_ ? runLockstep() : runRealTime();
    return finish(code);
  }

 private:
  static std::string hex(std::uint32_t v) {
    char text[16];
    std::snprintf(text, sizeof text, "%08x", v);
    return text;
  }

  bool configureDriver() {
    br::Driver& driver = **driver_;
    if (br::DriverStatus s = driver.configure(driver_config_); s != br::DriverStatus::kOk) {
      fail("driver " + std::string(driver.name()) + " configure: " + br::toString(s) + ": " + driver.lastError());
      return false;
    }
    if (br::DriverStatus s = driver.activate(); s != br::DriverStatus::kOk) {
      fail("driver " + std::string(driver.name()) + " activate: " + br::toString(s) + ": " + driver.lastError());
      driver.deactivate();
      return false;
    }
    if (br::DriverStatus s = driver.read(measured_); s != br::DriverStatus::kOk) {
      fail("driver " + std::string(driver.name()) + " read: " + br::toString(s) + ": " + driver.lastError());
      driver.deactivate();
      return false;
    }
    return true;
  }

  // Lockstep: start step 0 only when every service reads what it needs (reliable samples written before a
  // reader matched are lost) and all run the same scenario (config hash).
  bool waitForLockstepPeers() {
    const bool with_estimator = static_cast<bool>(setup_.scenario.scheme->make_estimation_law);
    const int expected = 2 + (with_estimator ? 1 : 0) + (setup_.with_recorder ? 1 : 0);
    std::vector<std::string> peers = {"trajectory", "controller"};
    if (with_estimator) peers.emplace_back("estimator");
    if (setup_.with_recorder) peers.emplace_back("recorder");
    while (!stopRequested()) {
      board_.poll();
      bool ready = state_pub_.matched() >= expected && command_sub_.matched() >= 1;
      for (const std::string& peer : peers) {
        const tr::ServiceStatus* s = board_.find(peer);
        if (!s || (s->state != tr::service_state::kRunning && s->state != tr::service_state::kDegraded)) {
          ready = false;
          continue;
        }
        if (s->config_hash != setup_.config_hash) {
          fail("lockstep: service \"" + peer + "\" runs a different scenario or overrides (config hash " +
               std::to_string(s->config_hash) + ", ours " + std::to_string(setup_.config_hash) + ")");
          return false;
        }
      }
      if (ready) return true;
      status_.publish();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }

  int runLockstep() {
    const std::int64_t timeout_ns = static_cast<std::int64_t>(setup_.qos_settings.lockstep_step_timeout_s * 1e9);
    for (std::int64_t k = 0; k <= setup_.steps && !stopRequested(); ++k) {
      if (k > 0 && !readDriver(k)) return 5;
      publishState(k);
      if (k == setup_.steps) break;   // the last state carries the torque applied over the last step
      const std::int64_t deadline = tr::monotonicNs() + timeout_ns;
      bool have = false;
      while (!(have = takeCommand(k)) && !stopRequested()) {
        if (tr::monotonicNs() > deadline) {
          fail("lockstep: no torque_command for step " + std::to_string(k) + " within " +
               std::to_string(setup_.qos_settings.lockstep_step_timeout_s) + " s");
          return 6;
        }
        command_sub_.waitForData(std::chrono::milliseconds(5));
      }
      if (!have) break;
      if (!applyCycle(k, static_cast<double>(k) * setup_.period_s, have)) return 5;
      if (supervisor_->state() != tr::supervisor::kActive) {
        fail(std::string("lockstep: supervisor left ACTIVE at step ") + std::to_string(k) + " (" +
             tr::supervisor::name(supervisor_->state()) + "): " + last_event_detail_);
        return 7;
      }
      last_step_ = k;
      status_.setLastStep(k);
      status_.publish();
    }
    return 0;
  }

  int runRealTime() {
    const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(setup_.period_s * 1e9));
    const std::int64_t answer_window_ns = period_ns * 9 / 10;
    const std::int64_t start_ns = tr::monotonicNs() + period_ns;
    sleepUntilNs(start_ns);
    for (std::int64_t k = 0; k < setup_.steps && !stopRequested(); ++k) {
      const std::int64_t cycle_ns = start_ns + k * period_ns;
      if (k > 0 && !readDriver(k)) return 5;
      const std::int64_t published_ns = tr::monotonicNs();
      publishState(k);
      bool have = false;
      while (!(have = takeCommand(k))) {
        const std::int64_t left = cycle_ns + answer_window_ns - tr::monotonicNs();
        if (left <= 0) break;
        command_sub_.waitForData(std::chrono::nanoseconds(std::min<std::int64_t>(left, 200'000)));
      }
      if (have_command_) {
        latency_ns_[static_cast<std::size_t>(k)] = command_arrival_ns_ - published_ns;
      } else if (supervisor_->state() == tr::supervisor::kActive) {
        ++missed_cycles_;
      }
      takeRequests(k);
      checkCommandStreamEvents(k);
      if (!applyCycle(k, static_cast<double>(k) * setup_.period_s, have)) return 5;
      last_step_ = k;
      status_.setLastStep(k);
      // DDS requested-deadline misses (2 T) of torque_command; cycles without a command are the local watchdog.
      status_.setDeadlineMisses(static_cast<std::uint32_t>(command_sub_.status().deadline_missed));
      status_.setWatchdogTrips(static_cast<std::uint32_t>(missed_cycles_));
      status_.publish();
      sleepUntilNs(cycle_ns + period_ns);
    }
    return 0;
  }

  bool readDriver(std::int64_t k) {
    if (br::DriverStatus s = (*driver_)->read(measured_); s != br::DriverStatus::kOk) {
      supervisor_->driverError(k, (*driver_)->lastError().c_str());
      publishSupervisorEvents();
      fail("driver read: " + std::string(br::toString(s)) + ": " + (*driver_)->lastError());
      return false;
    }
    return true;
  }

  void publishState(std::int64_t k) {
    state_.step = k;
    state_.stamp_ns = tr::wallClockNs();
    state_.t = static_cast<double>(k) * setup_.period_s;
    state_.q.assign(measured_.q);
    state_.qd.assign(measured_.qd);
    state_.tau_measured.assign(measured_.tau_measured);
    state_.tau_clamped = measured_.tau_clamped || supervisor_clamped_;
    state_.supervisor_state = supervisor_->state();
    if (state_pub_.write(state_)) status_.countPublished();
  }

  // Takes every command that arrived. Keeps, for step k, the command of the strongest controller; true when
  // the cycle can be decided: a command for k is there and no stronger controller that answered recently is
  // still expected (real time: the stronger one gets until the answer window closes).
  bool takeCommand(std::int64_t k) {
    if (cycle_step_ != k) {
      cycle_step_ = k;
      have_command_ = false;
    }
    while (command_sub_.take(command_in_)) {
      status_.countReceived();
      if (command_in_.robot.view() != setup_.robot) {
        reject("torque_command: robot \"" + command_in_.robot.str() + "\", expected \"" + setup_.robot + "\"");
        continue;
      }
      if (command_in_.session != session_ || command_in_.step > k) {
        stale("torque_command from \"" + command_in_.controller_id.str() + "\": session " + hex(command_in_.session) +
              " step " + std::to_string(command_in_.step) + ", expected session " + hex(session_) + " step " +
              std::to_string(k));
        continue;
      }
      noteController(command_in_.strength, command_in_.step);
      if (command_in_.step < k) continue;   // late answer to an earlier cycle: already decided without it
      const br::CommandCheck check = supervisor_->checkCommand(command_in_.tau.data(), command_in_.tau.size());
      if (check.reason != tr::reason::kNone) {
        std::string why;
        tr::validate(command_in_, static_cast<std::size_t>(n_), &why);
        reject("torque_command from \"" + command_in_.controller_id.str() + "\" step " + std::to_string(k) + ": " +
               tr::reason::name(check.reason) + (why.empty() ? "" : " (" + why + ")"));
        supervisor_->reject(check, k);
        publishSupervisorEvents();
        continue;
      }
      if (have_command_ && command_in_.strength <= command_.strength) continue;   // a weaker (standby) one
      command_ = command_in_;
      have_command_ = true;
      command_arrival_ns_ = tr::monotonicNs();
    }
    if (!have_command_) return false;
    if (lockstep_) return true;
    return command_.strength >= strongest_strength_ || strongest_seen_step_ < k - 1;
  }

  // The strongest controller heard from in the last two cycles (the one worth waiting for).
  void noteController(std::int32_t strength, std::int64_t step) {
    if (strength > strongest_strength_ || strongest_seen_step_ < step - 2) strongest_strength_ = strength;
    if (strength == strongest_strength_) strongest_seen_step_ = std::max(strongest_seen_step_, step);
  }

  bool applyCycle(std::int64_t k, double t, bool /*decided*/) {
    const Eigen::VectorXd* command = nullptr;
    if (have_command_ && cycle_step_ == k) {
      command_.tau.copyTo(command_tau_);
      command = &command_tau_;
    }
    supervisor_->cycle(t, k, measured_.q, measured_.qd, command, tau_out_);
    supervisor_clamped_ = supervisor_->lastCycleClamped();
    publishSupervisorEvents();
    if (br::DriverStatus s = (*driver_)->write(tau_out_); s != br::DriverStatus::kOk) {
      supervisor_->driverError(k, (*driver_)->lastError().c_str());
      publishSupervisorEvents();
      fail("driver write: " + std::string(br::toString(s)) + ": " + (*driver_)->lastError());
      return false;
    }
    return true;
  }

  void takeRequests(std::int64_t k) {
    while (request_sub_.take(request_)) {
      status_.countReceived();
      if (request_.robot.view() != setup_.robot) continue;
      spdlog::info("safety request {} from \"{}\": {}", static_cast<int>(request_.request), request_.issuer.str(),
                   request_.detail.str());
      switch (request_.request) {
        case tr::request::kEstop: supervisor_->requestEstop(k); break;
        case tr::request::kStop: supervisor_->requestStop(k); break;
        case tr::request::kReset: supervisor_->requestReset(k); break;
        case tr::request::kEnable: supervisor_->requestEnable(k); break;
        default: reject("safety_request: unknown request " + std::to_string(request_.request));
      }
    }
    publishSupervisorEvents();
  }

  // DDS events on torque_command (middleware threads store them; the loop acts here).
  void onCommandEvent(const tr::Event& e) {
    if (e.kind == tr::EventKind::kLivelinessChanged) {
      alive_writers_.store(e.count);
      liveliness_events_.fetch_add(1);
    }
  }

  void checkCommandStreamEvents(std::int64_t k) {
    const std::int64_t liveliness = liveliness_events_.load();
    if (liveliness != seen_liveliness_events_) {
      seen_liveliness_events_ = liveliness;
      if (alive_writers_.load() == 0 && supervisor_->state() == tr::supervisor::kActive) supervisor_->livelinessLost(k);
    }
  }

  void publishSupervisorEvents() {
    br::SupervisorEvent e;
    while (supervisor_->popEvent(e)) {
      event_.session = session_;
      event_.step = e.step;
      event_.from_state = e.from_state;
      event_.to_state = e.to_state;
      event_.reason = e.reason;
      event_.joint = static_cast<std::int16_t>(e.joint);
      event_.value = e.value;
      event_.limit = e.limit;
      event_.detail.assignTruncated(e.detail.data());
      last_event_detail_ = e.detail.data();
      events_.write(event_);
      const auto level = e.to_state == tr::supervisor::kFault || e.to_state == tr::supervisor::kStopping
                             ? spdlog::level::warn
                             : spdlog::level::info;
      spdlog::log(level, "supervisor {} -> {} at step {}: {} ({})", tr::supervisor::name(e.from_state),
                  tr::supervisor::name(e.to_state), e.step, tr::reason::name(e.reason), e.detail.data());
    }
  }

  void reject(const std::string& why) { status_.reject(why); }
  void stale(const std::string& why) {
    ++stale_;
    if (stale_ <= 5 || stale_ % 1000 == 0) spdlog::debug("dropped stale ({} so far): {}", stale_, why);
  }

  void fail(const std::string& why) {
    spdlog::error("{}", why);
    status_.setError(why);
    status_.setState(tr::service_state::kFault, why);
  }

  int finish(int code) {
    (*driver_)->deactivate();
    writeLatency();
    const char* verdict = code == 0 ? "exited" : "exited with an error";
    status_.setState(tr::service_state::kExited, std::string(verdict) + ": " + latencySummary());
    // The services that follow the bridge (and the recorder) end on this EXITED status, so every status reader
    // must get it. A reader that lacks an earlier status sample gets it only once the writer's next heartbeat
    // has repaired the gap (reliable, in order; Fast DDS 2.9 writers heartbeat every 3 s): seen across two
    // hosts (tests/netns), where a Fast DDS bridge's EXITED reached some Cyclone readers only after 3 s, i.e.
    // never, as the bridge had gone. So wait for the acknowledgments for up to 4 s, not one flush (0.5 s), or
    // until every other service has exited (the reader of one that has exited never acknowledges).
    const std::int64_t give_up_ns = tr::monotonicNs() + 4'000'000'000;
    while (true) {
      const std::int64_t begin_ns = tr::monotonicNs();
      status_.flush();
      if (tr::monotonicNs() - begin_ns < 400'000'000) break;   // acknowledged (flush waits 500 ms otherwise)
      board_.poll();
      bool followers_running = false;
      for (const tr::ServiceStatus& s : board_.all())   // (their session may not be published yet)
        followers_running |= s.service.view() != setup_.instance && s.state != tr::service_state::kExited;
      if (!followers_running || tr::monotonicNs() > give_up_ns) break;
    }
    events_.write(shutdownEvent());
    return code;
  }

  tr::SafetyEvent& shutdownEvent() {
    event_.session = session_;
    event_.step = last_step_;
    event_.from_state = supervisor_->state();
    event_.to_state = supervisor_->state();
    event_.reason = tr::reason::kShutdown;
    event_.joint = -1;
    event_.value = std::nan("");
    event_.limit = std::nan("");
    event_.detail.assignTruncated("bridge shut down: driver deactivated (zero torque)");
    return event_;
  }

  std::string latencySummary() const {
    std::vector<std::int64_t> v;
    for (std::int64_t x : latency_ns_)
      if (x >= 0) v.push_back(x);
    if (v.empty()) return "no latency samples";
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) { return static_cast<double>(v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))]) * 1e-3; };
    char text[200];
    std::snprintf(text, sizeof text, "latency us median %.1f p99 %.1f p99.9 %.1f max %.1f, missed cycles %lld, rejected %u",
                  pct(0.5), pct(0.99), pct(0.999), static_cast<double>(v.back()) * 1e-3,
                  static_cast<long long>(missed_cycles_), status_.rejected());
    return text;
  }

  void writeLatency() {
    if (options_.latency_out.empty() || lockstep_) return;
    std::ofstream out(options_.latency_out);
    out << "step,latency_ns\n";
    for (std::size_t k = 0; k < latency_ns_.size(); ++k) out << k << "," << latency_ns_[k] << "\n";
    spdlog::info("latency per step written to {}", options_.latency_out);
  }

  const ServiceSetup& setup_;
  BridgeOptions options_;
  const rmc::dynamics::Model& model_;
  int n_;
  std::unique_ptr<tr::Participant> participant_;
  StatusReporter status_;
  StatusBoard board_;
  SafetyEventWriter events_;
  tr::Publisher<tr::TopicId::kJointState> state_pub_;
  tr::Subscriber<tr::TopicId::kTorqueCommand> command_sub_;
  tr::Subscriber<tr::TopicId::kSafetyRequest> request_sub_;
  std::unique_ptr<br::SafetySupervisor> supervisor_;
  std::unique_ptr<br::LoadedDriver> driver_;
  br::DriverConfig driver_config_;
  br::DriverState measured_;
  Eigen::VectorXd command_tau_, tau_out_;
  tr::JointState state_;
  tr::TorqueCommand command_in_, command_;
  tr::SafetyRequest request_;
  tr::SafetyEvent event_;
  std::string last_event_detail_;
  std::vector<std::int64_t> latency_ns_;
  std::atomic<std::int32_t> alive_writers_{0};
  std::atomic<std::int64_t> liveliness_events_{0};
  std::int64_t seen_liveliness_events_ = 0;
  std::int64_t command_arrival_ns_ = 0, missed_cycles_ = 0, stale_ = 0, last_step_ = -1;
  std::int64_t cycle_step_ = -1, strongest_seen_step_ = -100;
  std::int32_t strongest_strength_ = -1;
  std::uint32_t session_ = 0;
  bool lockstep_ = false, supervisor_clamped_ = false, have_command_ = false;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  CLI::App app{"rmc-bridge: hardware bridge (driver plugin + safety supervisor) that clocks the control loop"};
  CommonOptions options;
  BridgeOptions bridge;
  addCommonOptions(app, options);
  app.add_option("--driver", bridge.driver, "Driver plugin: a name (librmc_driver_NAME.so in build/lib) or a path "
                                            "to a .so (default: config bridge.driver, sim)");
  app.add_option("--latency-out", bridge.latency_out, "Real time: write per-step state->command latency (CSV)");
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  try {
    rmc::bridge::SupervisorConfig supervisor;
    std::string driver = bridge.driver;
    ServiceSetup setup = makeServiceSetup(options, rmc::transport::role::kBridge,
                                          [&](const ServiceSetup& s, std::vector<std::string>& errors) {
                                            supervisor = supervisorConfig(s, driver, errors);
                                          });
    if (driver.empty()) driver = "sim";
    makeLogger(setup.instance, options.log_level);
    BridgeService service(setup, options, bridge, supervisor, driver);
    const int code = service.run();
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc-bridge: error: %s\n", e.what());
    return 1;
  }
}
