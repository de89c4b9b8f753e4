// rmc-estimator: the dynamics estimator. Runs the estimation law of the scenario's scheme (parameter
// adaptation phi_hat, bound estimates delta_hat / epsilon, disturbance estimate d_hat).
//
// @system rmc-estimator
//   in   rmc/<robot>/joint_state  JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/setpoint     Setpoint       real time: BE, keep last 1, deadline 2 T
//   out  rmc/<robot>/estimate     Estimate       real time: BE, keep last 1, deadline N T, lease 50 ms
//   out  rmc/<robot>/status       ServiceStatus  reliable, transient local, lease 1 s
//   Lockstep: reliable keep-all; estimate_k = update(estimate_{k-1}, joint_state k, setpoint k,
//   tau_measured of joint_state k = the torque applied over [t_{k-1}, t_k)).
//
// If joint_state or setpoint is missing past its deadline the estimate freezes (no update, nothing
// published) and the status says DEGRADED with the reason; it resumes when both are back.
#include <spdlog/spdlog.h>

#include <thread>

#include "../common/service.hpp"
#include "../common/step_buffer.hpp"
#include "rmc/control/scheme.hpp"

namespace rmc::services {
namespace {

namespace ctl = rmc::control;

class EstimatorService {
 public:
  explicit EstimatorService(const ServiceSetup& setup)
      : setup_(setup),
        participant_(tr::makeParticipant(setup.participant)),
        status_(*participant_, setup),
        state_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kJointState]),
        setpoint_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kSetpoint]),
        estimate_pub_(*participant_, setup.robot, setup.qos[tr::TopicId::kEstimate]),
        board_(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus]),
        n_(setup.scenario.controller_model.dof()) {
    const auto& scenario = setup.scenario;
    if (!scenario.scheme->make_estimation_law)
      throw std::runtime_error("scheme " + scenario.scheme->id +
                               " has no estimation law: run no estimator for it (rmc launch does not start one)");
    law_ = scenario.scheme->make_estimation_law(scenario.controller_model, scenario.gains);
    law_->initialize(scenario.initial_estimate, estimate_);
    q_ = Eigen::VectorXd::Zero(n_);
    qd_ = q_;
    q_d_ = q_;
    qd_d_ = q_;
    qdd_d_ = q_;
    tau_ = q_;
    message_.robot.assign(setup.robot);
    message_.scheme.assign(scenario.scheme->id);
    lockstep_ = setup.mode == tr::Mode::kLockstep;
  }

  int run() {
    status_.setState(tr::service_state::kWaiting, "waiting for joint_state and setpoint");
    if (lockstep_) {
      const int expected = 1 + (setup_.with_recorder ? 1 : 0);
      while (!stopRequested() && !(estimate_pub_.matched() >= expected && state_sub_.matched() >= 1 &&
                                   setpoint_sub_.matched() >= 1)) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        status_.publish();
      }
    }
    status_.setState(tr::service_state::kRunning, "running " + setup_.scenario.scheme->id + " estimation law");
    while (!stopRequested()) {
      drainSetpoints();
      if (!pending_ && !takeState()) {
        state_sub_.waitForData(std::chrono::milliseconds(lockstep_ ? 5 : 20));
        housekeeping();
        if (lockstep_ && bridgeExited()) break;
        continue;
      }
      const tr::Setpoint* sp = setpoints_.find(state_.step);
      if (sp && sp->session != session_) sp = nullptr;
      if (!sp) {
        if (lockstep_) {
          setpoint_sub_.waitForData(std::chrono::milliseconds(5));
          if (bridgeExited()) break;
          continue;
        }
        // Real time: setpoint k is published a step ahead; without it, freeze this step.
        freeze("setpoint missing for step " + std::to_string(state_.step));
        pending_ = false;
        housekeeping();
        continue;
      }
      // Real time: the torques of HOLD / STOPPING are the supervisor's, not the scheme's: adapting on them
      // would corrupt the estimate. Freeze until the bridge is ACTIVE again.
      if (!lockstep_ && state_.supervisor_state != tr::supervisor::kActive) {
        freeze(std::string("bridge supervisor ") + tr::supervisor::name(state_.supervisor_state));
        pending_ = false;
        housekeeping();
        continue;
      }
      update(*sp);
      pending_ = false;
      housekeeping();
    }
    // Lockstep: the recorder must still get our last samples (a reliable writer that exits drops unacked ones).
    if (lockstep_) estimate_pub_.waitForAcknowledgments(std::chrono::seconds(2));
    status_.setState(tr::service_state::kExited, "exited");
    status_.flush();
    return 0;
  }

 private:
  bool bridgeExited() { return lockstep_end_.reached(board_, session_, last_step_, setup_.steps); }


  void drainSetpoints() {
    while (setpoint_sub_.take(setpoint_in_)) {
      status_.countReceived();
      if (setpoint_in_.robot.view() != setup_.robot) {
        reject("setpoint: robot \"" + setpoint_in_.robot.str() + "\", expected \"" + setup_.robot + "\"");
        continue;
      }
      if (!tr::validate(setpoint_in_, n_, &why_)) {
        reject("setpoint: " + why_);
        continue;
      }
      setpoints_.put(setpoint_in_);
    }
  }

  bool takeState() {
    const bool got = takeJointState(state_sub_, setup_, status_, state_in_, state_, lockstep_);
    if (!got) return false;
    if (state_.session != session_) {
      spdlog::info("following bridge session {:08x}: estimate restarts from its initial value", state_.session);
      session_ = state_.session;
      status_.setSession(session_);
      law_->initialize(setup_.scenario.initial_estimate, estimate_);
      last_step_ = -1;
    }
    pending_ = true;
    return true;
  }

  void update(const tr::Setpoint& sp) {
    if (state_.step <= last_step_) return;   // already done (duplicate)
    state_.q.copyTo(q_);
    state_.qd.copyTo(qd_);
    state_.tau_measured.copyTo(tau_);
    sp.q_d.copyTo(q_d_);
    sp.qd_d.copyTo(qd_d_);
    sp.qdd_d.copyTo(qdd_d_);
    const ctl::EstimationInput input{static_cast<long>(state_.step), state_.t, state_.period, q_, qd_, q_d_, qd_d_,
                                     qdd_d_, tau_};
    law_->update(input, estimate_);
    message_.session = session_;
    message_.stamp_ns = tr::wallClockNs();
    fillEstimate(estimate_, message_);
    message_.step = state_.step;
    if (estimate_pub_.write(message_)) status_.countPublished();
    last_step_ = state_.step;
    status_.setLastStep(last_step_);
    if (frozen_) {
      frozen_ = false;
      status_.setState(tr::service_state::kRunning, "inputs back: estimating");
    }
  }

  void freeze(const std::string& why) {
    if (!frozen_) {
      frozen_ = true;
      status_.setState(tr::service_state::kDegraded, "frozen: " + why);
    }
  }

  void housekeeping() {
    if (!lockstep_) {
      const std::int64_t now = tr::monotonicNs();
      if (state_sub_.watchdogExpired(now) && session_ != 0) freeze("joint_state missing past its deadline");
      if (setpoint_sub_.watchdogExpired(now) && session_ != 0) freeze("setpoint missing past its deadline");
    }
    status_.setDeadlineMisses(
        static_cast<std::uint32_t>(state_sub_.status().deadline_missed + setpoint_sub_.status().deadline_missed));
    status_.setWatchdogTrips(static_cast<std::uint32_t>(state_sub_.watchdogTrips() + setpoint_sub_.watchdogTrips()));
    status_.publish();
  }

  void reject(const std::string& why) { status_.reject(why); }

  LockstepEnd lockstep_end_;
  const ServiceSetup& setup_;
  std::unique_ptr<tr::Participant> participant_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kSetpoint> setpoint_sub_;
  tr::Publisher<tr::TopicId::kEstimate> estimate_pub_;
  StatusBoard board_;
  int n_;
  std::unique_ptr<ctl::EstimationLaw> law_;
  ctl::Estimate estimate_;
  Eigen::VectorXd q_, qd_, q_d_, qd_d_, qdd_d_, tau_;
  tr::JointState state_in_, state_;
  tr::Setpoint setpoint_in_;
  std::unique_ptr<StepBuffer<tr::Setpoint>> setpoints_holder_ = std::make_unique<StepBuffer<tr::Setpoint>>();
  StepBuffer<tr::Setpoint>& setpoints_ = *setpoints_holder_;
  tr::Estimate message_;
  std::string why_;
  std::uint32_t session_ = 0;
  std::int64_t last_step_ = -1;
  bool lockstep_ = false, pending_ = false, frozen_ = false;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  CLI::App app{"rmc-estimator: the dynamics estimator (estimation law of the scenario's scheme)"};
  CommonOptions options;
  addCommonOptions(app, options);
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  try {
    ServiceSetup setup = makeServiceSetup(options, rmc::transport::role::kEstimator);
    makeLogger(setup.instance, options.log_level);
    EstimatorService service(setup);
    const int code = service.run();
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc-estimator: error: %s\n", e.what());
    return 1;
  }
}
