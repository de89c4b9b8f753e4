// rmc-bridge: the hardware bridge. Owns the clock (real time) or the step (lockstep), the driver (a plugin:
// the `sim` driver is the plant of `rmc sim`) and the safety supervisor, the last thing before the driver.
//
// @system rmc-bridge
//   out  rmc/<robot>/joint_state     JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/torque_command  TorqueCommand  real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/estimate        Estimate       as the controller reads it (schemes with an estimator: the
//                                                    supervisor's collision observer uses phi_hat)
//   in   rmc/<robot>/safety_request  SafetyRequest  reliable, keep all
//   out  rmc/<robot>/safety_event    SafetyEvent    reliable, transient local, keep last 50
//   out  rmc/<robot>/status          ServiceStatus  reliable, transient local, lease 1 s
//   in   rmc/<robot>/parameter_request  ParameterRequest  reliable, keep all (safety.* thresholds, payload)
//   out  rmc/<robot>/parameter_reply    ParameterReply    reliable, keep all (bridge_parameters.hpp)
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
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "../common/deployment_config.hpp"
#include "../kit/kit.hpp"
#include "bridge_parameters.hpp"
#include "rmc/bridge/bridge_core.hpp"
#include "rmc/bridge/driver.hpp"
#include "rmc/bridge/driver_loader.hpp"
#include "rmc/bridge/safety_supervisor.hpp"
#include "rmc/safety/black_box.hpp"
#include "rmc/bridge/sim_driver_options.hpp"
#include "rmc/robot/robot_config.hpp"

namespace rmc::services {
namespace {

namespace br = rmc::bridge;

struct BridgeOptions {
  std::string driver;        // --driver (config bridge.driver, default sim)
  std::string latency_out;   // --latency-out CSV of per-step state -> command latency
  std::vector<std::string> controllers;         // --controllers (config bridge.controllers, default "controller")
  std::vector<std::string> safety_requesters;   // --safety-requesters (config bridge.safety_requesters)
  std::vector<std::string> wait_for;            // --wait-for: lockstep also waits for these services (rmc-ros2)
  std::string black_box_dir;   // --black-box-dir (config bridge.black_box_dir): CSV of the last 2 s per stop
};

// A list of names from the config (bridge.controllers, bridge.safety_requesters).
void nameList(const YAML::Node& value, const std::string& where, std::vector<std::string>& out,
              std::vector<std::string>& errors) {
  try {
    if (value.IsScalar()) {
      out.push_back(value.as<std::string>());
    } else if (value.IsSequence()) {
      for (const auto& item : value) out.push_back(item.as<std::string>());
    } else {
      throw YAML::Exception({}, "type");
    }
    for (const std::string& name : out)
      if (std::string e = tr::checkName(where, name.back() == '*' ? name.substr(0, name.size() - 1) : name); !e.empty())
        errors.push_back(e);
  } catch (const YAML::Exception&) {
    errors.push_back(where + ": expected a name or a list of names");
  }
}

br::SupervisorConfig supervisorConfig(const ServiceSetup& setup, std::string& driver, BridgeOptions& options,
                                      std::vector<std::string>& errors) {
  // The bridge's defaults (rmc::safety::bridgeSupervisorDefaults: a controlled stop after 20 periods without
  // a valid command, 1000 N m where the URDF has no effort limit, torque rate limited to 5 N m per ms in real
  // time, not in lockstep) with the scenario's `safety:` settings, exactly as `rmc sim` builds them
  // (lockstep must equal it); then bridge.supervisor of the deployment config.
  br::SupervisorConfig c = rmc::robot::makeSupervisorConfig(setup.robot_config, setup.mode == tr::Mode::kLockstep);
  const int n = setup.robot_config.controller_model.dof();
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
    if (key == "black_box_dir") {   // relative to the config file, as its other paths
      try {
        if (options.black_box_dir.empty() && !entry.second.IsNull() && !entry.second.as<std::string>().empty()) {
          // ("" is the reference config's default: no black box)
          std::filesystem::path dir = entry.second.as<std::string>();
          if (dir.is_relative() && !setup.config_name.empty())
            dir = std::filesystem::path(setup.config_name).parent_path() / dir;
          options.black_box_dir = dir.string();
        }
      } catch (const YAML::Exception&) {
        errors.push_back(setup.config_name + ": bridge.black_box_dir: expected a directory path");
      }
      continue;
    }
    if (key == "controllers" || key == "safety_requesters") {
      std::vector<std::string>& list = key == "controllers" ? options.controllers : options.safety_requesters;
      if (list.empty()) nameList(entry.second, setup.config_name + ": bridge." + key, list, errors);
      continue;
    }
    if (key != "supervisor") {
      errors.push_back(setup.config_name + ": bridge." + key + ": unknown key, expected " + deploymentKeyList("bridge"));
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
      else if (name == "effort_limits") {
        if (!(v.IsSequence() && v.size() == 0)) perJoint(c.effort_limits);   // []: the URDF's (the default)
      }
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
        errors.push_back(where + ": unknown key, expected " + deploymentKeyList("bridge.supervisor"));
    }
  }
  return c;
}

std::uint32_t newSession() {
  std::random_device random;
  std::uint32_t session = 0;
  do session = static_cast<std::uint32_t>(random()); while (session == 0);
  return session;
}

br::BridgeCoreConfig coreConfig(const ServiceSetup& setup, const BridgeOptions& options) {
  br::BridgeCoreConfig c;
  c.robot = setup.robot;
  c.period_s = setup.period_s;
  c.lockstep = setup.mode == tr::Mode::kLockstep;
  c.controllers = options.controllers;
  if (c.controllers.empty()) c.controllers = {"controller"};
  if (c.controllers.size() == 1 && c.controllers[0] == "*") c.controllers.clear();
  c.with_estimate = static_cast<bool>(setup.robot_config.scheme->make_estimation_law);
  c.safety_requesters = options.safety_requesters;
  if (c.safety_requesters.empty()) c.safety_requesters = {"operator", "rmc-safety-*"};
  if (c.safety_requesters.size() == 1 && c.safety_requesters[0] == "*") c.safety_requesters.clear();
  return c;
}

class BridgeService {
 public:
  BridgeService(const ServiceSetup& setup, const CommonOptions& common, const BridgeOptions& options,
                const br::SupervisorConfig& config, const std::string& driver_name)
      : kit_(setup),
        options_(options),
        model_(setup.robot_config.controller_model),
        n_(model_.dof()),
        events_(kit_.participant(), setup),
        state_pub_(kit_.participant(), setup.robot, setup.qos[tr::TopicId::kJointState]),
        core_(model_, coreConfig(setup, options), config, newSession()) {
    if (config.effort_limits.size() == 0) {
      for (int i = 0; i < n_; ++i)
        if (!model_.limits[static_cast<std::size_t>(i)].effortKnown())
          spdlog::warn("joint {} has no effort limit in the URDF: the supervisor limits it to {} N m "
                       "(bridge.supervisor.fallback_effort / effort_limits)",
                       model_.joint_names[static_cast<std::size_t>(i)], config.fallback_effort);
    }
    if (!options.black_box_dir.empty()) {
      // The black box (rmc/safety/black_box.hpp): the supervisor records every cycle into a preallocated ring and
      // every protective stop and fault writes the last 2 s as CSV from the box's own thread (the event names
      // the file).
      rmc::safety::BlackBoxConfig box;
      box.directory = options.black_box_dir;
      box.prefix = "blackbox_" + setup.robot + "_" + hex(core_.session());
      box.period_s = setup.period_s;
      black_box_ = std::make_unique<rmc::safety::BlackBox>(n_, box);   // throws naming the directory
      core_.supervisor().attachBlackBox(black_box_.get());
      black_box_->startWriter();
      spdlog::info("black box: the last {} s before every protective stop and fault into {}", box.pre_s, box.directory);
    }
    const br::BridgeCoreConfig c = coreConfig(setup, options);
    spdlog::info("commands accepted from {}; safety requests from {}", c.controllers.empty() ? "any controller id" : joined(c.controllers),
                 c.safety_requesters.empty() ? "any issuer" : joined(c.safety_requesters));
    driver_ = std::make_unique<br::LoadedDriver>(br::loadDriver(driver_name));
    driver_config_.model = &model_;
    driver_config_.period_s = setup.period_s;
    // The driver's options: bridge.driver_options of the config, else the robot file's driver.options; the sim
    // driver started with a scenario gets that scenario (its plant) and the --set overrides.
    driver_config_.config_directory = setup.robot_config.directory;
    if (setup.section && setup.section["driver_options"] &&
        !(setup.section["driver_options"].IsMap() && setup.section["driver_options"].size() == 0)) {   // {}: none
      driver_config_.options_yaml = YAML::Dump(setup.section["driver_options"]);
    } else if (setup.robot_config.driver.given && !setup.robot_config.driver.options_yaml.empty()) {
      driver_config_.options_yaml = setup.robot_config.driver.options_yaml;
    } else if (setup.from_scenario && driver_name == "sim") {
      driver_config_.options_yaml = br::simDriverOptions(std::filesystem::absolute(setup.config_file).string(), common.sets);
    }
    measured_.q = Eigen::VectorXd::Zero(n_);
    measured_.qd = measured_.q;
    measured_.tau_measured = measured_.q;
    tau_out_ = measured_.q;
    lockstep_ = setup.mode == tr::Mode::kLockstep;
    kit_.status().setSession(core_.session());
    latency_ns_.assign(static_cast<std::size_t>(std::max<long>(setup.steps, 0)), -1);
    command_sub_ = kit_.subscribe<tr::TopicId::kTorqueCommand>(setup.qos[tr::TopicId::kTorqueCommand], [this] { onCommands(); });
    if (setup.robot_config.scheme->make_estimation_law)   // the supervisor's collision observer uses the estimate
      estimate_sub_ = kit_.subscribe<tr::TopicId::kEstimate>(setup.qos[tr::TopicId::kEstimate], [this] { onEstimates(); });
    request_sub_ = std::make_unique<tr::Subscriber<tr::TopicId::kSafetyRequest>>(
        kit_.participant(), setup.robot, setup.qos[tr::TopicId::kSafetyRequest]);
    liveliness_sub_events_ = 0;
    parameters_ = std::make_unique<BridgeParameters>(kit_, core_, model_, last_step_);
  }

  int run() {
    if (!configureDriver()) return finish(3);
    kit_.status().setState(tr::service_state::kWaiting, "session " + hex(core_.session()) + ": waiting for the services");
    if (lockstep_ && !waitForLockstepPeers()) return finish(stopRequested() ? 0 : 4);
    {
      const std::lock_guard lock(kit_.mutex());
      core_.start(measured_.q, 0);
      publishEvents();
    }
    kit_.status().setState(tr::service_state::kRunning, std::string(lockstep_ ? "lockstep" : "real time") + ", session " +
                                                            hex(core_.session()) + ", driver " + (*driver_)->name());
    {
      const std::lock_guard lock(kit_.mutex());
      running_ = true;
    }
    kit_.enableCallbacks();
    parameters_->start();
    const int code = lockstep_ ? runLockstep() : runRealTime();
    parameters_->stop();
    {
      const std::lock_guard lock(kit_.mutex());
      running_ = false;
    }
    return finish(code);
  }

 private:
  static std::string hex(std::uint32_t v) {
    char text[16];
    std::snprintf(text, sizeof text, "%08x", v);
    return text;
  }
  static std::string joined(const std::vector<std::string>& names) {
    std::string text;
    for (const std::string& n : names) text += (text.empty() ? "" : ", ") + n;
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
    const ServiceSetup& setup = kit_.setup();
    const bool with_estimator = static_cast<bool>(setup.robot_config.scheme->make_estimation_law);
    const int expected = 2 + (with_estimator ? 1 : 0) + (setup.with_recorder ? 1 : 0);
    std::vector<std::string> peers = {"trajectory", "controller"};
    if (with_estimator) peers.emplace_back("estimator");
    if (setup.with_recorder) peers.emplace_back("recorder");
    for (const std::string& extra : options_.wait_for) peers.push_back(extra);   // each reads joint_state too
    const int expected_readers = expected + static_cast<int>(options_.wait_for.size());
    bool mismatch = false;
    const bool ok = kit_.waitUntil(
        [&] {
          kit_.board().poll();
          bool ready = state_pub_.matched() >= expected_readers && command_sub_->matched() >= 1;
          for (const std::string& peer : peers) {
            const tr::ServiceStatus* s = kit_.board().find(peer);
            if (!s || (s->state != tr::service_state::kRunning && s->state != tr::service_state::kDegraded)) {
              ready = false;
              continue;
            }
            if (s->config_hash != setup.config_hash) {
              fail("lockstep: service \"" + peer + "\" runs a different scenario or overrides (config hash " +
                   std::to_string(s->config_hash) + ", ours " + std::to_string(setup.config_hash) + ")");
              mismatch = true;
              return true;
            }
          }
          return ready;
        },
        ("session " + hex(core_.session()) + ": waiting for the services").c_str());
    return ok && !mismatch;
  }

  // ---- lockstep: the cycle is driven from the command callback (state k+1 goes out as soon as command k is
  // applied); the main thread only watches for the end, the step timeout and a stop request.
  int runLockstep() {
    const ServiceSetup& setup = kit_.setup();
    const std::int64_t timeout_ns = static_cast<std::int64_t>(setup.qos_settings.lockstep_step_timeout_s * 1e9);
    {
      const std::lock_guard lock(kit_.mutex());
      beginStep(0);
    }
    std::int64_t last_progress_step = -1, last_progress_ns = tr::monotonicNs();
    while (!stopRequested()) {
      std::int64_t step = 0;
      {
        std::unique_lock lock(kit_.mutex());
        lockstep_changed_.wait_for(lock, std::chrono::milliseconds(20), [&] { return lockstep_done_ || lockstep_failed_ != 0; });
        if (lockstep_failed_ != 0) return lockstep_failed_;
        if (lockstep_done_) break;
        step = cycle_;
        kit_.status().setLastStep(last_step_);
      }
      kit_.status().publish();
      kit_.drainMissed();
      const std::int64_t now = tr::monotonicNs();
      if (step != last_progress_step) {
        last_progress_step = step;
        last_progress_ns = now;
      } else if (now - last_progress_ns > timeout_ns) {
        fail("lockstep: no torque_command for step " + std::to_string(step) + " within " +
             std::to_string(setup.qos_settings.lockstep_step_timeout_s) + " s");
        return 6;
      }
    }
    return 0;
  }

  // Reads the driver (k > 0), publishes state k. Kit mutex held.
  bool beginStep(std::int64_t k) {
    decide_pending_ = false;
    cycle_ = k;
    if (k > 0 && !readDriver(k)) return false;
    core_.beginCycle(k, static_cast<double>(k) * kit_.setup().period_s, measured_.q, measured_.qd, measured_.tau_measured,
                     measured_.tau_clamped, state_);
    state_.stamp_ns = tr::wallClockNs();
    published_ns_ = tr::monotonicNs();
    if (state_pub_.write(state_)) kit_.status().countPublished();
    return true;
  }

  // Estimate callback (vendor thread, kit mutex held): for the supervisor's collision observer.
  void onEstimates() {
    while (estimate_sub_->take(estimate_in_)) {
      if (estimate_in_.robot.view() != kit_.setup().robot || estimate_in_.session != core_.session()) continue;
      core_.onEstimate(estimate_in_.step, estimate_in_.phi_hat.data(), estimate_in_.phi_hat.size());
    }
    tryDecide();   // lockstep: a command may have been waiting for this estimate
  }

  // Command callback (vendor thread, kit mutex held).
  void onCommands() {
    std::uint64_t writer = 0;
    while (command_sub_->take(command_in_, &writer)) {
      const std::int64_t now = tr::monotonicNs();
      bool decided = false;
      kit_.countInput(core_.onCommand(command_in_, writer, now, decided), now);
      decide_pending_ |= decided;
    }
    publishEvents();
    tryDecide();
  }

  void tryDecide() {
    // Nothing is applied once the run is over (the last state of lockstep carries the last step's torque; a
    // command answering it must not start another step) or before it began.
    if (!decide_pending_ || core_.decided() || !running_ || lockstep_done_ || lockstep_failed_ != 0) return;
    if (!core_.estimateReady()) return;   // lockstep: the estimate the command used is still on its way
    decide_pending_ = false;
    const std::int64_t k = cycle_;
    if (k >= 0 && static_cast<std::size_t>(k) < latency_ns_.size())
      latency_ns_[static_cast<std::size_t>(k)] = core_.commandArrivalNs() - published_ns_;
    if (!applyCycle(k)) {
      lockstep_failed_ = 5;
      lockstep_changed_.notify_all();
      return;
    }
    if (!lockstep_) return;
    // Lockstep goes on through protective stops: rmc sim runs the same supervisor (runSupervisedLoop).
    last_step_ = k;
    const long steps = kit_.setup().steps;
    if (!beginStep(k + 1)) {
      lockstep_failed_ = 5;
    } else if (k + 1 >= steps) {
      lockstep_done_ = true;   // the last state carries the torque applied over the last step
    }
    lockstep_changed_.notify_all();
  }

  // ---- real time: the bridge clocks the loop (absolute-time sleeps); a command decides its cycle in the
  // callback the moment it arrives; the main thread closes the answer window of a cycle without one.
  int runRealTime() {
    const ServiceSetup& setup = kit_.setup();
    const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(setup.period_s * 1e9));
    const std::int64_t answer_window_ns = period_ns * 9 / 10;
    const std::int64_t start_ns = tr::monotonicNs() + period_ns;
    for (std::int64_t k = 0; k < setup.steps && !stopRequested(); ++k) {
      const std::int64_t cycle_ns = start_ns + k * period_ns;
      sleepUntilNs(cycle_ns);
      {
        const std::lock_guard lock(kit_.mutex());
        if (!beginStep(k)) return 5;
      }
      sleepUntilNs(cycle_ns + answer_window_ns);
      {
        const std::lock_guard lock(kit_.mutex());
        if (!core_.decided()) {
          if (core_.supervisor().state() == tr::supervisor::kActive) ++missed_cycles_;
          if (!applyCycle(k)) return 5;
        }
        takeRequests(k);
        checkCommandStreamEvents(k);
        last_step_ = k;
        kit_.status().setLastStep(k);
        // DDS requested-deadline misses (2 T) of torque_command; cycles without a command are the local watchdog.
        kit_.status().setDeadlineMisses(static_cast<std::uint32_t>(command_sub_->status().deadline_missed));
        kit_.status().setWatchdogTrips(static_cast<std::uint32_t>(missed_cycles_));
      }
      kit_.status().publish();
      kit_.drainMissed();
    }
    return 0;
  }

  bool readDriver(std::int64_t k) {
    if (br::DriverStatus s = (*driver_)->read(measured_); s != br::DriverStatus::kOk) {
      core_.driverError(k, (*driver_)->lastError().c_str());
      publishEvents();
      fail("driver read: " + std::string(br::toString(s)) + ": " + (*driver_)->lastError());
      return false;
    }
    return true;
  }

  bool applyCycle(std::int64_t k) {
    if (!core_.decide(k, static_cast<double>(k) * kit_.setup().period_s, tau_out_)) return true;
    publishEvents();
    if (br::DriverStatus s = (*driver_)->write(tau_out_); s != br::DriverStatus::kOk) {
      core_.driverError(k, (*driver_)->lastError().c_str());
      publishEvents();
      fail("driver write: " + std::string(br::toString(s)) + ": " + (*driver_)->lastError());
      return false;
    }
    return true;
  }

  // At most kRequestsPerCycle requests per cycle (a flood waits in the reader instead of stalling the loop; an
  // operator's request behind 10 000 of them waits 0.3 s). A refused one beyond the first few costs a count
  // (BridgeCore::onSafetyRequest): no event, no safety_event write, no log line; one summary per second.
  static constexpr int kRequestsPerCycle = 32;
  void takeRequests(std::int64_t k) {
    const std::int64_t now = tr::monotonicNs();
    for (int taken = 0; taken < kRequestsPerCycle && request_sub_->take(request_); ++taken) {
      const rmc::core::InputResult result = core_.onSafetyRequest(request_, k, now);
      kit_.countInput(result, now);
      if (result.accepted())
        spdlog::info("safety request {} from \"{}\": {}", static_cast<int>(request_.request), request_.issuer.str(),
                     request_.detail.str());
    }
    core_.flushRefusals(k, now);
    publishEvents();
  }

  void checkCommandStreamEvents(std::int64_t k) {
    const tr::ReaderStatus status = command_sub_->status();
    if (status.not_alive_writers != seen_not_alive_ || status.alive_writers != seen_alive_) {
      seen_not_alive_ = status.not_alive_writers;
      seen_alive_ = status.alive_writers;
      if (status.alive_writers == 0 && status.matched >= 0) core_.livelinessLost(k);
      publishEvents();
    }
  }

  void publishEvents() {
    br::SupervisorEvent e;
    while (core_.popEvent(e)) {
      event_.session = core_.session();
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
      const auto level = e.to_state == tr::supervisor::kFault || e.to_state == tr::supervisor::kStopping ||
                                 e.reason == tr::reason::kRejectedPeer
                             ? spdlog::level::warn
                             : spdlog::level::info;
      spdlog::log(level, "supervisor {} -> {} at step {}: {} ({})", tr::supervisor::name(e.from_state),
                  tr::supervisor::name(e.to_state), e.step, tr::reason::name(e.reason), e.detail.data());
    }
  }

  void fail(const std::string& why) {
    spdlog::error("{}", why);
    kit_.status().setError(why);
    kit_.status().setState(tr::service_state::kFault, why);
  }

  int finish(int code) {
    {
      const std::lock_guard lock(kit_.mutex());
      (*driver_)->deactivate();
      if (black_box_) {   // a stop in progress at the end of the run is written too
        black_box_->complete();
        core_.supervisor().attachBlackBox(nullptr);
      }
    }
    if (black_box_) {
      black_box_->stopWriter();   // writes what is pending
      if (black_box_->dumpsFailed() > 0) spdlog::error("black box: {}", black_box_->lastError());
      else if (black_box_->dumpsWritten() > 0)
        spdlog::info("black box: {} file(s), the last {}", black_box_->dumpsWritten(), black_box_->lastFile());
    }
    writeLatency();
    const char* verdict = code == 0 ? "exited" : "exited with an error";
    // The services that follow the bridge (and the recorder) end on this EXITED status, so every status reader
    // must get it. A reader that lacks an earlier status sample gets it only once the writer's next heartbeat
    // has repaired the gap: wait for the acknowledgments for up to 4 s (tests/netns: a Fast DDS bridge's EXITED
    // reached Cyclone readers on another host only after 3 s), or until every other service has exited.
    kit_.status().setState(tr::service_state::kExited, std::string(verdict) + ": " + latencySummary());
    const std::int64_t give_up_ns = tr::monotonicNs() + 4'000'000'000;
    while (true) {
      const std::int64_t begin_ns = tr::monotonicNs();
      kit_.status().flush();
      if (tr::monotonicNs() - begin_ns < 400'000'000) break;   // acknowledged (flush waits 500 ms otherwise)
      kit_.board().poll();
      bool followers_running = false;
      for (const tr::ServiceStatus& s : kit_.board().all())
        followers_running |= s.service.view() != kit_.setup().instance && s.state != tr::service_state::kExited;
      if (!followers_running || tr::monotonicNs() > give_up_ns) break;
    }
    events_.write(shutdownEvent());
    return code;
  }

  tr::SafetyEvent& shutdownEvent() {
    event_.session = core_.session();
    event_.step = last_step_;
    event_.from_state = core_.supervisor().state();
    event_.to_state = core_.supervisor().state();
    event_.reason = tr::reason::kShutdown;
    event_.joint = -1;
    event_.value = std::nan("");
    event_.limit = std::nan("");
    event_.detail.assignTruncated("bridge shut down: driver deactivated (zero torque)");
    return event_;
  }

  std::string latencySummary() {
    std::vector<std::int64_t> v;
    for (std::int64_t x : latency_ns_)
      if (x >= 0) v.push_back(x);
    if (v.empty()) return "no latency samples";
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) { return static_cast<double>(v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))]) * 1e-3; };
    char text[200];
    std::snprintf(text, sizeof text, "latency us median %.1f p99 %.1f p99.9 %.1f max %.1f, missed cycles %lld, rejected %u",
                  pct(0.5), pct(0.99), pct(0.999), static_cast<double>(v.back()) * 1e-3,
                  static_cast<long long>(missed_cycles_), kit_.status().rejected());
    return text;
  }

  void writeLatency() {
    if (options_.latency_out.empty() || lockstep_) return;
    std::ofstream out(options_.latency_out);
    out << "step,latency_ns\n";
    for (std::size_t k = 0; k < latency_ns_.size(); ++k) out << k << "," << latency_ns_[k] << "\n";
    spdlog::info("latency per step written to {}", options_.latency_out);
  }

  ServiceKit kit_;
  BridgeOptions options_;
  const rmc::dynamics::Model& model_;
  int n_;
  SafetyEventWriter events_;
  tr::Publisher<tr::TopicId::kJointState> state_pub_;
  br::BridgeCore core_;
  std::unique_ptr<rmc::safety::BlackBox> black_box_;   // attached to core_'s supervisor (detached in finish)
  std::unique_ptr<tr::Subscriber<tr::TopicId::kTorqueCommand>> command_sub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kEstimate>> estimate_sub_;
  tr::Estimate estimate_in_{};
  bool decide_pending_ = false;   // a command decided the cycle; applied once its estimate is there (lockstep)
  std::unique_ptr<tr::Subscriber<tr::TopicId::kSafetyRequest>> request_sub_;
  std::unique_ptr<br::LoadedDriver> driver_;
  br::DriverConfig driver_config_;
  br::DriverState measured_;
  Eigen::VectorXd tau_out_;
  tr::JointState state_;
  tr::TorqueCommand command_in_;
  tr::SafetyRequest request_;
  tr::SafetyEvent event_;
  std::string last_event_detail_;
  std::vector<std::int64_t> latency_ns_;
  std::condition_variable_any lockstep_changed_;   // waits on the kit's timed mutex
  bool running_ = false, lockstep_done_ = false;   // kit mutex
  int lockstep_failed_ = 0;
  std::int64_t cycle_ = -1, published_ns_ = 0;
  std::int64_t missed_cycles_ = 0, last_step_ = -1;
  std::int32_t seen_alive_ = -1, seen_not_alive_ = 0;
  std::int64_t liveliness_sub_events_ = 0;
  bool lockstep_ = false;
  std::unique_ptr<BridgeParameters> parameters_;   // last: stopped and destroyed first
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  BridgeOptions bridge;
  rmc::bridge::SupervisorConfig supervisor;
  std::string driver;
  return serviceMain(
      argc, argv, rmc::transport::role::kBridge,
      "rmc-bridge: hardware bridge (driver plugin + safety supervisor) that clocks the control loop",
      [&](CLI::App& app) {
        app.add_option("--driver", bridge.driver, "Driver plugin: a name (librmc_driver_NAME.so in ../lib beside "
                                                  "this bin/) or a path to a .so (default: config bridge.driver, sim)");
        app.add_option("--latency-out", bridge.latency_out, "Real time: write per-step state->command latency (CSV)");
        app.add_option("--controllers", bridge.controllers,
                       "Controller ids whose commands are applied (default: config bridge.controllers, "
                       "\"controller\"; \"*\" = any)")
            ->delimiter(',');
        app.add_option("--black-box-dir", bridge.black_box_dir,
                       "Write the last 2 s of state, command and supervisor state as CSV on every protective stop "
                       "and fault into this directory (default: config bridge.black_box_dir; none)");
        app.add_option("--wait-for", bridge.wait_for,
                       "Lockstep: also wait for these services (their RUNNING status and a joint_state reader each) "
                       "before the first step, e.g. ros2 (rmc launch --ros2 passes it)")
            ->delimiter(',');
        app.add_option("--safety-requesters", bridge.safety_requesters,
                       "Issuers whose safety requests are accepted (default: config bridge.safety_requesters, "
                       "\"operator,rmc-safety-*\"; a trailing * is a prefix; \"*\" = any)")
            ->delimiter(',');
      },
      [&](const ServiceSetup& setup, const CommonOptions& common) {
        // --driver, else config bridge.driver, else the robot file's driver.name, else sim.
        if (driver.empty()) driver = setup.robot_config.driver.given ? setup.robot_config.driver.name : "sim";
        BridgeService service(setup, common, bridge, supervisor, driver);
        return service.run();
      },
      [&](const ServiceSetup& s, std::vector<std::string>& errors) {
        driver = bridge.driver;
        supervisor = supervisorConfig(s, driver, bridge, errors);
      });
}
