// rmc-controller: the torque controller. Runs the control law of the configured scheme on every joint_state.
//
// @system rmc-controller
//   in   rmc/<robot>/joint_state     JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/setpoint        Setpoint       real time: BE, keep last 1, deadline 2 T
//   in   rmc/<robot>/estimate        Estimate       real time: BE, keep last 1, deadline N T (N = 10)
//   out  rmc/<robot>/torque_command  TorqueCommand  real time: BE, keep last 8, deadline 2 T, lease 50 ms;
//                                                   the strength (--strength) in every command (hot standby)
//   out  rmc/<robot>/diagnostics     Diagnostics    BE, keep last 10
//   out  rmc/<robot>/status          ServiceStatus  reliable, transient local, lease 1 s
//   in   rmc/<robot>/parameter_request  ParameterRequest  reliable, keep all (rmc param / switch / payload)
//   out  rmc/<robot>/parameter_reply    ParameterReply    reliable, keep all
//   Lockstep: the control-loop topics are reliable keep-all; step k runs on joint_state k, setpoint k and
//   estimate k-1 exactly (scheme.hpp's timing contract), so the run equals `rmc sim`.
//
// The logic is rmc::core::ControllerCore (services/core/): session following, stale inputs, the nominal fallback,
// the bridge's loss, a non-finite law output. Here it is fed from the data callbacks: the command of joint_state
// k is computed and written on the vendor's receive thread as soon as the state arrives (one thread wake-up per
// hop, as ddsperf's pong answers).
#include "../common/deployment_config.hpp"
#include "../kit/kit.hpp"
#include "../kit/live_parameters.hpp"
#include "rmc/core/controller_core.hpp"

namespace rmc::services {
namespace {

class ControllerService {
 public:
  ControllerService(const ServiceSetup& setup, int strength, const rmc::control::SchemeDefinition* scheme)
      : kit_(setup),
        core_(coreConfig(setup, strength, scheme)),
        command_pub_(kit_.participant(), setup.robot, setup.qos[tr::TopicId::kTorqueCommand]),
        diagnostics_pub_(kit_.participant(), setup.robot, setup.qos[tr::TopicId::kDiagnostics]) {
    // Diagnostics are for people and tools, not for the loop (the recorder does not need them): decimated to
    // 100 Hz of control time, so the hot path writes one sample per step.
    diagnostics_every_ = diagnosticsEvery(setup);
    state_sub_ = kit_.subscribe<tr::TopicId::kJointState>(setup.qos[tr::TopicId::kJointState], [this] { onState(); });
    setpoint_sub_ = kit_.subscribe<tr::TopicId::kSetpoint>(setup.qos[tr::TopicId::kSetpoint], [this] { onSetpoint(); });
    estimate_sub_ = kit_.subscribe<tr::TopicId::kEstimate>(setup.qos[tr::TopicId::kEstimate], [this] { onEstimate(); });
    parameters_ = std::make_unique<LiveParameterEndpoint>(
        kit_, setup.robot_config.controller_model,
        LiveParameterEndpoint::Core{
            [this]() -> const rmc::control::SchemeDefinition& { return core_.scheme(); },
            [this]() -> const rmc::control::ParameterValues& { return core_.gains(); },
            [this](const rmc::control::SchemeDefinition& scheme, rmc::control::ParameterValues gains,
                   std::shared_ptr<const rmc::dynamics::Model> model, std::int64_t at_step, std::uint64_t tag,
                   const std::string& what) {
              std::string error;
              auto change = core_.prepareChange(scheme, std::move(gains), std::move(model), at_step, tag, what, error);
              if (!change) return error;
              if (!core_.scheduleChange(std::move(change))) return std::string("another change is pending");
              return std::string();
            },
            [this](std::uint64_t& tag, std::int64_t& step) { return core_.takeApplied(tag, step); },
            [this] { return core_.changePending(); }});
  }

  int run() {
    const ServiceSetup& setup = kit_.setup();
    if (kit_.lockstep()) {
      // Samples written before a reader matched are lost: wait until the bridge (and the recorder) read us.
      const int expected = 1 + (setup.with_recorder ? 1 : 0);
      const bool ok = kit_.waitUntil(
          [&] {
            return command_pub_.matched() >= expected && state_sub_->matched() >= 1 && setpoint_sub_->matched() >= 1 &&
                   (!core_.hasEstimator() || estimate_sub_->matched() >= 1);
          },
          "waiting for the bridge, the trajectory generator and the estimator");
      if (!ok) return kit_.shutdown(0);
    }
    kit_.enableCallbacks();
    {
      const std::lock_guard lock(kit_.mutex());
      onState();   // samples that arrived before the callbacks were enabled
    }
    kit_.run(std::chrono::milliseconds(kit_.lockstep() ? 5 : 10), [this](std::int64_t now) { return housekeeping(now); });
    if (kit_.lockstep()) {   // the recorder's last rows: a reliable writer that exits drops unacknowledged samples
      command_pub_.waitForAcknowledgments(std::chrono::seconds(2));
    }
    return kit_.shutdown(0);
  }

 private:
  static rmc::core::ControllerCoreConfig coreConfig(const ServiceSetup& setup, int strength,
                                                    const rmc::control::SchemeDefinition* scheme) {
    rmc::core::ControllerCoreConfig c;
    c.model = &setup.robot_config.controller_model;
    c.scheme = setup.robot_config.scheme;
    c.gains = setup.robot_config.gains;
    if (scheme && scheme != setup.robot_config.scheme) {
      // Another scheme than the scenario's (a hot standby behind the primary): its default gains.
      std::vector<std::string> errors;
      c.scheme = scheme;
      c.gains = rmc::control::resolveParameters(scheme->parameters, {}, setup.robot_config.controller_model, "controller",
                                                errors);
      if (!errors.empty()) throw std::runtime_error("--scheme " + scheme->id + ": " + errors.front());
    }
    c.initial_estimate = setup.robot_config.initial_estimate;
    c.lockstep = setup.mode == tr::Mode::kLockstep;
    c.robot = setup.robot;
    c.instance = setup.instance;
    c.strength = strength;
    c.period_s = setup.period_s;
    c.estimate_deadline_periods = setup.qos_settings.estimate_deadline_periods;
    const std::int64_t lease = setup.qos[tr::TopicId::kJointState].liveliness_lease.count();
    c.bridge_timeout_ns = lease > 0 ? lease : 50'000'000;
    return c;
  }

  static std::int64_t diagnosticsEvery(const ServiceSetup& setup) {
    if (const char* env = std::getenv("RMC_DIAGNOSTICS_EVERY"); env && *env) return std::max(1, std::atoi(env));
    return std::max<std::int64_t>(1, std::llround(0.01 / setup.period_s));
  }

  // Callbacks (vendor thread, kit mutex held).
  void onState() {
    std::uint64_t writer = 0;
    while (state_sub_->take(state_in_, &writer)) {
      const std::int64_t now = tr::monotonicNs();
      kit_.countInput(core_.onJointState(state_in_, writer, now), now);
    }
    stepIfReady();
  }
  void onSetpoint() {
    std::uint64_t writer = 0;
    while (setpoint_sub_->take(setpoint_in_, &writer))
      kit_.countInput(core_.onSetpoint(setpoint_in_, writer, tr::monotonicNs()), tr::monotonicNs());
    if (kit_.lockstep()) stepIfReady();
  }
  void onEstimate() {
    std::uint64_t writer = 0;
    while (estimate_sub_->take(estimate_in_, &writer))
      kit_.countInput(core_.onEstimate(estimate_in_, writer, tr::monotonicNs()), tr::monotonicNs());
    if (kit_.lockstep()) stepIfReady();
  }

  void stepIfReady() {
    const std::int64_t start_ns = tr::monotonicNs();
    if (!core_.step(start_ns, command_, diagnostics_)) return;
    command_.stamp_ns = tr::wallClockNs();
    if (command_pub_.write(command_)) kit_.status().countPublished();
    const std::int64_t done_ns = tr::monotonicNs();
    if (diagnostics_.step % diagnostics_every_ == 0) {
      diagnostics_.stamp_ns = command_.stamp_ns;
      diagnostics_.compute_ns = done_ns - start_ns;
      diagnostics_.input_latency_ns = command_.stamp_ns - command_.state_stamp_ns;
      diagnostics_.deadline_misses = static_cast<std::uint32_t>(state_sub_->status().deadline_missed);
      diagnostics_.watchdog_trips = static_cast<std::uint32_t>(state_sub_->watchdogTrips());
      diagnostics_.samples_dropped = kit_.status().rejected();
      if (diagnostics_pub_.write(diagnostics_)) kit_.status().countPublished();
    }
    kit_.status().setLastStep(diagnostics_.step);
  }

  bool housekeeping(std::int64_t now) {
    parameters_->poll();
    {
      const std::lock_guard lock(kit_.mutex());
      core_.tick(now);
      state_sub_->watchdogExpired(now);
      kit_.status().setSession(core_.session());
      kit_.status().setDeadlineMisses(static_cast<std::uint32_t>(state_sub_->status().deadline_missed +
                                                                 setpoint_sub_->status().deadline_missed +
                                                                 estimate_sub_->status().deadline_missed));
      kit_.status().setWatchdogTrips(static_cast<std::uint32_t>(state_sub_->watchdogTrips()));
      kit_.syncStatus(core_.state(), core_.detail(), core_.statusVersion());
    }
    if (kit_.lockstep())
      return !lockstep_end_.reached(kit_.board(), core_.session(), core_.lastStep(), kit_.setup().steps);
    return true;
  }

  ServiceKit kit_;
  rmc::core::ControllerCore core_;
  tr::Publisher<tr::TopicId::kTorqueCommand> command_pub_;
  tr::Publisher<tr::TopicId::kDiagnostics> diagnostics_pub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kJointState>> state_sub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kSetpoint>> setpoint_sub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kEstimate>> estimate_sub_;
  std::unique_ptr<LiveParameterEndpoint> parameters_;
  tr::JointState state_in_;
  tr::Setpoint setpoint_in_;
  tr::Estimate estimate_in_;
  tr::TorqueCommand command_;
  tr::Diagnostics diagnostics_;
  std::int64_t diagnostics_every_ = 1;
  LockstepEnd lockstep_end_;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  int strength = -1;
  std::string scheme_id;
  return serviceMain(
      argc, argv, rmc::transport::role::kController, "rmc-controller: the torque controller (control law of the scheme)",
      [&](CLI::App& app) {
        app.add_option("--strength", strength, "Strength of this controller's commands (hot standby: the bridge "
                                               "applies the strongest live controller; default: config "
                                               "controller.strength, 100)")
            ->check(CLI::Range(0, 1'000'000));
        app.add_option("--scheme", scheme_id,
                       "Run this scheme (its default gains) instead of the scenario's: a hot standby with another "
                       "law, e.g. pd_gravity behind an adaptive primary (a scheme with an estimation law needs an "
                       "estimator of that scheme)");
      },
      [&](const ServiceSetup& setup, const CommonOptions&) {
        if (strength < 0)
          strength = setup.section && setup.section["strength"] ? setup.section["strength"].as<int>()
                                                                 : deploymentDefault("controller.strength").as<int>();
        const rmc::control::SchemeDefinition* scheme = nullptr;
        if (!scheme_id.empty() && !(scheme = rmc::control::findScheme(scheme_id))) {
          spdlog::error("--scheme: unknown scheme \"{}\" (rmc sim --list-schemes lists them)", scheme_id);
          return 1;
        }
        ControllerService service(setup, strength, scheme);
        return service.run();
      });
}
