// rmc-trajectory: the trajectory generator. Setpoint k is a pure function of t_k and the goals (the configured
// trajectory, then goals from the `goal` topic), within the URDF's limits.
//
// @system rmc-trajectory
//   in   rmc/<robot>/joint_state  JointState     real time: BE, keep last 1, deadline 2 T (the clock)
//   in   rmc/<robot>/goal         Goal           reliable, keep all (64)
//   out  rmc/<robot>/setpoint     Setpoint       real time: BE, keep last 1, deadline 2 T
//   out  rmc/<robot>/status       ServiceStatus  reliable, transient local, lease 1 s
//   On joint_state k it publishes setpoint k + 1 (one step of look-ahead, so the controller never waits for
//   it); on the first joint_state of a bridge session also setpoint k itself.
//
// The logic is rmc::core::TrajectoryCore (services/core/): goals refused with the reason, the start at ACTIVE,
// the hold after a protective stop or a bridge restart. Fed from the data callbacks.
#include "../kit/kit.hpp"
#include "trajectory_parameters.hpp"
#include "rmc/core/trajectory_core.hpp"

namespace rmc::services {
namespace {

class TrajectoryService {
 public:
  explicit TrajectoryService(const ServiceSetup& setup)
      : kit_(setup),
        core_(coreConfig(setup)),
        setpoint_pub_(kit_.participant(), setup.robot, setup.qos[tr::TopicId::kSetpoint]) {
    // setpoint readers: controller, estimator (if the scheme has one), recorder (rmc launch)
    expected_readers_ = 1 + (setup.robot_config.scheme->make_estimation_law ? 1 : 0) + (setup.with_recorder ? 1 : 0);
    state_sub_ = kit_.subscribe<tr::TopicId::kJointState>(setup.qos[tr::TopicId::kJointState], [this] { onState(); });
    goal_sub_ = kit_.subscribe<tr::TopicId::kGoal>(setup.qos[tr::TopicId::kGoal], [this] { onGoals(); });
    parameters_ = std::make_unique<TrajectoryParameters>(kit_, core_);
  }

  int run() {
    if (kit_.lockstep() &&
        !kit_.waitUntil([&] { return setpoint_pub_.matched() >= expected_readers_ && state_sub_->matched() >= 1; },
                        "waiting for the bridge and the setpoint readers"))
      return kit_.shutdown(0);
    kit_.status().setState(tr::service_state::kRunning, "running");
    kit_.enableCallbacks();
    {
      const std::lock_guard lock(kit_.mutex());
      onGoals();
      onState();
    }
    kit_.run(std::chrono::milliseconds(kit_.lockstep() ? 5 : 10), [this](std::int64_t now) { return housekeeping(now); });
    if (kit_.lockstep()) setpoint_pub_.waitForAcknowledgments(std::chrono::seconds(2));   // the recorder's last rows
    return kit_.shutdown(0);
  }

 private:
  static rmc::core::TrajectoryCoreConfig coreConfig(const ServiceSetup& setup) {
    const auto& scenario = setup.robot_config;
    rmc::core::TrajectoryCoreConfig c;
    c.model = &scenario.controller_model;
    // The configured trajectory starts at the position of the bridge's first joint_state (in lockstep the sim
    // driver's plant.initial_q, bit for bit: the run equals rmc sim's); without one the robot is held there.
    c.has_initial = scenario.has_trajectory;
    c.initial = scenario.trajectory;
    // Goals respect the limits of the trajectory section (URDF velocities, trajectory.max_acceleration).
    c.limits = scenario.trajectory.limits.velocity.size() ? scenario.trajectory.limits
                                                          : rmc::trajectory::trajectoryLimits(scenario.controller_model);
    c.lockstep = setup.mode == tr::Mode::kLockstep;
    c.robot = setup.robot;
    c.period_s = setup.period_s;
    const std::int64_t lease = setup.qos[tr::TopicId::kJointState].liveliness_lease.count();
    c.bridge_timeout_ns = lease > 0 ? lease : 50'000'000;
    return c;
  }

  // Callbacks (vendor thread, kit mutex held).
  void onState() {
    std::uint64_t writer = 0;
    while (state_sub_->take(state_in_, &writer)) {
      const std::int64_t now = tr::monotonicNs();
      kit_.countInput(core_.onJointState(state_in_, writer, now), now);
      const std::size_t count = core_.takeSetpoints(out_);
      for (std::size_t i = 0; i < count; ++i) {
        out_[i].stamp_ns = tr::wallClockNs();
        if (setpoint_pub_.write(out_[i])) kit_.status().countPublished();
      }
      if (count) kit_.status().setLastStep(core_.lastStep());
    }
  }
  void onGoals() {
    while (goal_sub_->take(goal_)) {
      const std::int64_t now = tr::monotonicNs();
      const rmc::core::InputResult result = core_.onGoal(goal_, now);
      kit_.countInput(result, now);
      // The answer `rmc goal` waits for: the status detail ("following goal N" / "goal N refused: ...").
      kit_.syncStatus(core_.state(), core_.detail(), core_.statusVersion());
    }
  }

  bool housekeeping(std::int64_t now) {
    parameters_->poll();
    {
      const std::lock_guard lock(kit_.mutex());
      core_.tick(now);   // a goal answer held back (rate-limited), a second joint_state writer
      state_sub_->watchdogExpired(now);
      kit_.status().setSession(core_.session());
      kit_.status().setDeadlineMisses(static_cast<std::uint32_t>(state_sub_->status().deadline_missed));
      kit_.status().setWatchdogTrips(static_cast<std::uint32_t>(state_sub_->watchdogTrips()));
      kit_.syncStatus(core_.state(), core_.detail(), core_.statusVersion());
    }
    if (kit_.lockstep())
      return !lockstep_end_.reached(kit_.board(), core_.session(), core_.lastStep(), kit_.setup().steps);
    return true;
  }

  ServiceKit kit_;
  rmc::core::TrajectoryCore core_;
  tr::Publisher<tr::TopicId::kSetpoint> setpoint_pub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kJointState>> state_sub_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kGoal>> goal_sub_;
  std::unique_ptr<TrajectoryParameters> parameters_;
  tr::JointState state_in_;
  tr::Goal goal_;
  std::array<tr::Setpoint, 2> out_{};
  int expected_readers_ = 1;
  LockstepEnd lockstep_end_;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  return serviceMain(argc, argv, rmc::transport::role::kTrajectory,
                     "rmc-trajectory: the trajectory generator (setpoints from the trajectory and goals)", {},
                     [](const ServiceSetup& setup, const CommonOptions&) {
                       TrajectoryService service(setup);
                       return service.run();
                     });
}
