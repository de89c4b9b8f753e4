// rmc-estimator: the dynamics estimator. Runs the estimation law of the scheme (parameter adaptation phi_hat,
// bound estimates delta_hat / epsilon, disturbance estimate d_hat).
//
// @system rmc-estimator
//   in   rmc/<robot>/joint_state  JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/setpoint     Setpoint       real time: BE, keep last 1, deadline 2 T
//   out  rmc/<robot>/estimate     Estimate       real time: BE, keep last 1, deadline N T, lease 50 ms
//   out  rmc/<robot>/status       ServiceStatus  reliable, transient local, lease 1 s
//   in   rmc/<robot>/parameter_request  ParameterRequest  reliable, keep all (rmc param / switch / payload)
//   out  rmc/<robot>/parameter_reply    ParameterReply    reliable, keep all
//   Lockstep: reliable keep-all; estimate_k = update(estimate_{k-1}, joint_state k, setpoint k,
//   tau_measured of joint_state k = the torque applied over [t_{k-1}, t_k)).
//
// The logic is rmc::core::EstimatorCore (services/core/), fed from the data callbacks: estimate k is computed
// and written on the vendor's receive thread as soon as joint_state k (and setpoint k) are there.
#include "../kit/kit.hpp"
#include "../kit/live_parameters.hpp"
#include "rmc/core/estimator_core.hpp"

namespace rmc::services {
namespace {

class EstimatorService {
 public:
  explicit EstimatorService(const ServiceSetup& setup)
      : kit_(setup),
        core_(coreConfig(setup)),
        estimate_pub_(kit_.participant(), setup.robot, setup.qos[tr::TopicId::kEstimate]) {
    state_sub_ = kit_.subscribe<tr::TopicId::kJointState>(setup.qos[tr::TopicId::kJointState], [this] { onState(); });
    setpoint_sub_ = kit_.subscribe<tr::TopicId::kSetpoint>(setup.qos[tr::TopicId::kSetpoint], [this] { onSetpoint(); });
    parameters_ = std::make_unique<LiveParameterEndpoint>(
        kit_, setup.robot_config.controller_model,
        LiveParameterEndpoint::Core{
            [this]() -> const rmc::control::SchemeDefinition& { return core_.scheme(); },
            [this]() -> const rmc::control::ParameterValues& { return core_.gains(); },
            [this](const rmc::control::SchemeDefinition& scheme, rmc::control::ParameterValues gains,
                   std::shared_ptr<const rmc::dynamics::Model> model, std::int64_t at_step, std::uint64_t tag,
                   const std::string&) {
              std::string error;
              auto change = core_.prepareChange(scheme, std::move(gains), std::move(model), at_step, tag, error);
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
      // The controller, the bridge (its supervisor's collision observer) and the recorder.
      const int expected = 2 + (setup.with_recorder ? 1 : 0);
      if (!kit_.waitUntil(
              [&] {
                return estimate_pub_.matched() >= expected && state_sub_->matched() >= 1 && setpoint_sub_->matched() >= 1;
              },
              "waiting for joint_state, setpoint and the estimate's readers"))
        return kit_.shutdown(0);
    }
    kit_.status().setState(tr::service_state::kRunning, "running " + setup.robot_config.scheme->id + " estimation law");
    kit_.enableCallbacks();
    {
      const std::lock_guard lock(kit_.mutex());
      onSetpoint();
      onState();
    }
    kit_.run(std::chrono::milliseconds(kit_.lockstep() ? 5 : 10), [this](std::int64_t now) { return housekeeping(now); });
    // Lockstep: the recorder must still get our last samples (a reliable writer that exits drops unacked ones).
    if (kit_.lockstep()) estimate_pub_.waitForAcknowledgments(std::chrono::seconds(2));
    return kit_.shutdown(0);
  }

 private:
  static rmc::core::EstimatorCoreConfig coreConfig(const ServiceSetup& setup) {
    rmc::core::EstimatorCoreConfig c;
    c.model = &setup.robot_config.controller_model;
    c.scheme = setup.robot_config.scheme;
    c.gains = setup.robot_config.gains;
    c.initial_estimate = setup.robot_config.initial_estimate;
    c.lockstep = setup.mode == tr::Mode::kLockstep;
    c.robot = setup.robot;
    c.period_s = setup.period_s;
    const tr::QosProfile& q = setup.qos[tr::TopicId::kJointState];
    c.input_timeout_ns = (q.watchdog.count() ? q.watchdog : q.deadline).count();
    if (c.input_timeout_ns <= 0) c.input_timeout_ns = static_cast<std::int64_t>(2e9 * setup.period_s);
    const std::int64_t lease = q.liveliness_lease.count();
    c.bridge_timeout_ns = lease > 0 ? lease : 50'000'000;
    return c;
  }

  // Callbacks (vendor thread, kit mutex held).
  void onState() {
    std::uint64_t writer = 0;
    while (state_sub_->take(state_in_, &writer)) {
      const std::int64_t now = tr::monotonicNs();
      kit_.countInput(core_.onJointState(state_in_, writer, now), now);
    }
    stepIfReady(tr::monotonicNs());
  }
  void onSetpoint() {
    std::uint64_t writer = 0;
    while (setpoint_sub_->take(setpoint_in_, &writer)) {
      const std::int64_t now = tr::monotonicNs();
      kit_.countInput(core_.onSetpoint(setpoint_in_, writer, now), now);
    }
    if (kit_.lockstep()) stepIfReady(tr::monotonicNs());
  }
  void stepIfReady(std::int64_t now) {
    while (core_.step(now, message_)) {
      message_.stamp_ns = tr::wallClockNs();
      if (estimate_pub_.write(message_)) kit_.status().countPublished();
      kit_.status().setLastStep(message_.step);
    }
  }

  bool housekeeping(std::int64_t now) {
    parameters_->poll();
    {
      const std::lock_guard lock(kit_.mutex());
      core_.tick(now);
      state_sub_->watchdogExpired(now);
      setpoint_sub_->watchdogExpired(now);
      kit_.status().setSession(core_.session());
      kit_.status().setDeadlineMisses(static_cast<std::uint32_t>(state_sub_->status().deadline_missed +
                                                                 setpoint_sub_->status().deadline_missed));
      kit_.status().setWatchdogTrips(
          static_cast<std::uint32_t>(state_sub_->watchdogTrips() + setpoint_sub_->watchdogTrips()));
      kit_.syncStatus(core_.state(), core_.detail(), core_.statusVersion());
    }
    if (kit_.lockstep())
      return !lockstep_end_.reached(kit_.board(), core_.session(), core_.lastStep(), kit_.setup().steps);
    return true;
  }

  ServiceKit kit_;
  rmc::core::EstimatorCore core_;
  tr::Publisher<tr::TopicId::kEstimate> estimate_pub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kJointState>> state_sub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kSetpoint>> setpoint_sub_;
  std::unique_ptr<LiveParameterEndpoint> parameters_;
  tr::JointState state_in_;
  tr::Setpoint setpoint_in_;
  tr::Estimate message_;
  LockstepEnd lockstep_end_;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  return serviceMain(argc, argv, rmc::transport::role::kEstimator,
                     "rmc-estimator: the dynamics estimator (estimation law of the scheme)", {},
                     [](const ServiceSetup& setup, const CommonOptions&) {
                       EstimatorService service(setup);
                       return service.run();
                     });
}
