// rmc-controller: the torque controller. Runs the control law of the scenario's scheme on every joint_state.
//
// @system rmc-controller
//   in   rmc/<robot>/joint_state     JointState     real time: BE, keep last 1, deadline 2 T, lease 50 ms
//   in   rmc/<robot>/setpoint        Setpoint       real time: BE, keep last 1, deadline 2 T
//   in   rmc/<robot>/estimate        Estimate       real time: BE, keep last 1, deadline N T (N = 10)
//   out  rmc/<robot>/torque_command  TorqueCommand  real time: BE, keep last 1, deadline 2 T, lease 50 ms,
//                                                   EXCLUSIVE ownership, strength --strength (hot standby)
//   out  rmc/<robot>/diagnostics     Diagnostics    BE, keep last 10
//   out  rmc/<robot>/status          ServiceStatus  reliable, transient local, lease 1 s
//   Lockstep: the control-loop topics are reliable keep-all; step k runs on joint_state k, setpoint k and
//   estimate k-1 exactly (scheme.hpp's timing contract), so the run equals `rmc sim`.
//
// Real time: a missing or stale estimate (none of the last N bridge steps, and none in our last N control steps:
// an outage of joint_state itself does not age it) -> the nominal model's estimate and status DEGRADED; setpoints stop -> hold the last setpoint with zero velocity and acceleration (the measured position
// while the bridge is not ACTIVE: it holds the robot there, and may re-arm on the next command). No joint_state for
// joint_state's liveliness lease (50 ms; the bridge died, restarts, or the link is down) -> status DEGRADED
// "no joint_state from the bridge" and no commands (they are clocked by joint_state); a joint_state again (the
// same session after a link outage, or a restarted bridge's new session) -> RUNNING, commanding again.
#include <spdlog/spdlog.h>

#include <cmath>
#include <limits>
#include <thread>

#include "../common/service.hpp"
#include "../common/step_buffer.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/data.hpp"

namespace rmc::services {
namespace {

namespace ctl = rmc::control;

struct ControllerOptions {
  int strength = -1;   // --strength (config controller.strength, default 100)
};

class ControllerService {
 public:
  ControllerService(const ServiceSetup& setup, int strength)
      : setup_(setup),
        participant_(tr::makeParticipant(setup.participant)),
        status_(*participant_, setup),
        state_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kJointState]),
        setpoint_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kSetpoint]),
        estimate_sub_(*participant_, setup.robot, setup.qos[tr::TopicId::kEstimate]),
        command_pub_(*participant_, setup.robot, [&] {
          tr::QosProfile q = setup.qos[tr::TopicId::kTorqueCommand];
          q.ownership_strength = strength;
          return q;
        }()),
        diagnostics_pub_(*participant_, setup.robot, setup.qos[tr::TopicId::kDiagnostics]),
        board_(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus]),
        strength_(strength),
        n_(setup.scenario.controller_model.dof()),
        truth_data_(setup.scenario.plant_model),
        phi_true_(rmc::sim::truePlantParameters(setup.scenario)) {
    const auto& scenario = setup.scenario;
    law_ = scenario.scheme->make_control_law(scenario.controller_model, scenario.gains);
    if (scenario.scheme->make_estimation_law) {
      has_estimator_ = true;
      // The estimate the law uses at step 0 (and the real-time fallback): the estimation law's initial one.
      auto estimation = scenario.scheme->make_estimation_law(scenario.controller_model, scenario.gains);
      estimation->initialize(scenario.initial_estimate, initial_estimate_);
      nominal_estimate_ = initial_estimate_;
      if (scenario.initial_estimate != ctl::InitialEstimate::kNominal)
        estimation->initialize(ctl::InitialEstimate::kNominal, nominal_estimate_);
    }
    estimate_ = initial_estimate_;
    q_ = Eigen::VectorXd::Zero(n_);
    qd_ = q_;
    q_d_ = q_;
    qd_d_ = q_;
    qdd_d_ = q_;
    output_.tau = Eigen::VectorXd::Zero(n_);
    command_.robot.assign(setup.robot);
    command_.controller_id.assign(setup.instance);
    command_.strength = strength;
    diagnostics_.robot.assign(setup.robot);
    diagnostics_.service.assign(setup.instance);
    lockstep_ = setup.mode == tr::Mode::kLockstep;
    const std::int64_t lease = setup.qos[tr::TopicId::kJointState].liveliness_lease.count();
    bridge_timeout_ns_ = lease > 0 ? lease : 50'000'000;
  }

  int run() {
    status_.setState(tr::service_state::kWaiting, "waiting for the bridge");
    if (lockstep_ && !waitForLockstepPeers()) return shutdown(0);
    status_.setState(tr::service_state::kRunning, std::string("running ") + setup_.scenario.scheme->id +
                                                      (lockstep_ ? " (lockstep)" : "") + ", strength " +
                                                      std::to_string(strength_));
    while (!stopRequested()) {
      drainInputs();
      if (!pending_) {
        if (!takeState()) {
          state_sub_.waitForData(std::chrono::milliseconds(lockstep_ ? 5 : 20));
          housekeeping();
          if (lockstep_ && bridgeExited()) break;
          continue;
        }
      }
      if (lockstep_) {
        if (!lockstepInputsReady()) {
          waitForMissingInput();
          housekeeping();
          if (bridgeExited()) break;
          continue;
        }
      }
      step();
      pending_ = false;
      housekeeping();
    }
    return shutdown(0);
  }

 private:
  bool waitForLockstepPeers() {
    // Samples written before a reader matched are lost: wait until the bridge (and the recorder) read us.
    const int expected = 1 + (setup_.with_recorder ? 1 : 0);
    while (!stopRequested()) {
      if (command_pub_.matched() >= expected && diagnostics_pub_.matched() >= (setup_.with_recorder ? 1 : 0) &&
          state_sub_.matched() >= 1 && setpoint_sub_.matched() >= 1 && (!has_estimator_ || estimate_sub_.matched() >= 1))
        return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      status_.publish();
    }
    return false;
  }

  bool bridgeExited() { return lockstep_end_.reached(board_, session_, command_.step, setup_.steps); }


  void drainInputs() {
    while (setpoint_sub_.take(setpoint_in_)) {
      status_.countReceived();
      if (!accept(setpoint_in_.robot, setpoint_in_.session, "setpoint")) continue;
      if (!tr::validate(setpoint_in_, n_, &why_)) {
        reject("setpoint: " + why_);
        continue;
      }
      setpoints_.put(setpoint_in_);
    }
    while (estimate_sub_.take(estimate_in_)) {
      status_.countReceived();
      if (!accept(estimate_in_.robot, estimate_in_.session, "estimate")) continue;
      if (estimate_in_.scheme.view() != setup_.scenario.scheme->id) {
        reject("estimate: scheme \"" + estimate_in_.scheme.str() + "\", expected \"" + setup_.scenario.scheme->id + "\"");
        continue;
      }
      if (!tr::validate(estimate_in_, static_cast<std::size_t>(n_), &why_) ||
          estimate_in_.phi_hat.size() != static_cast<std::size_t>(initial_estimate_.phi_hat.size()) ||
          estimate_in_.delta_hat.size() != static_cast<std::size_t>(initial_estimate_.delta_hat.size()) ||
          estimate_in_.d_hat.size() != static_cast<std::size_t>(initial_estimate_.d_hat.size())) {
        reject("estimate: " + (why_.empty() ? std::string("sizes differ from the scheme's estimate") : why_));
        continue;
      }
      estimates_.put(estimate_in_);
    }
  }

  // Robot name of an input; sessions are checked at lookup (inputs of a new session may arrive before the
  // joint_state that starts it).
  bool accept(const tr::Name& robot, std::uint32_t /*session*/, const char* topic) {
    if (robot.view() != setup_.robot) {
      reject(std::string(topic) + ": robot \"" + robot.str() + "\", expected \"" + setup_.robot + "\"");
      return false;
    }
    return true;
  }
  template <class Message>
  const Message* ofSession(const Message* m) const {
    return m && m->session == session_ ? m : nullptr;
  }

  bool takeState() {
    const bool got = takeJointState(state_sub_, setup_, status_, state_in_, state_, lockstep_);
    if (!got) return false;
    if (state_.session != session_) startSession(state_.session);
    pending_ = true;
    return true;
  }

  void startSession(std::uint32_t session) {
    spdlog::info("following bridge session {:08x}", session);
    session_ = session;
    status_.setSession(session);
    reset_done_ = false;
    estimate_ = initial_estimate_;
    applied_estimate_step_ = -2;
    last_state_step_ = -1;
    rest_valid_ = false;
  }

  bool lockstepInputsReady() const {
    if (!ofSession(setpoints_.find(state_.step))) return false;
    return !has_estimator_ || state_.step == 0 || ofSession(estimates_.find(state_.step - 1));
  }

  void waitForMissingInput() {
    if (!ofSession(setpoints_.find(state_.step)))
      setpoint_sub_.waitForData(std::chrono::milliseconds(5));
    else
      estimate_sub_.waitForData(std::chrono::milliseconds(5));
  }

  void step() {
    const std::int64_t start_ns = tr::monotonicNs();
    const std::int64_t k = state_.step;
    state_.q.copyTo(q_);
    state_.qd.copyTo(qd_);
    // Real time: while the supervisor does not apply our torques (HOLD, STOPPING), controller-owned states
    // (integrators, filters) restart from the measured state, so nothing winds up before ACTIVE resumes.
    if (!lockstep_ && reset_done_ && state_.supervisor_state != tr::supervisor::kActive) law_->reset(q_);
    if (!reset_done_) {
      law_->reset(q_);    // as runClosedLoop does before its loop
      reset_done_ = true;
      q_d_ = q_;
      qd_d_.setZero();
      qdd_d_.setZero();
    }
    // The robot at rest after a stop or an outage: remember where (see the stale setpoint below).
    if (!lockstep_ && !rest_valid_ &&
        (state_.supervisor_state != tr::supervisor::kActive || (last_state_step_ >= 0 && k - last_state_step_ > 20))) {
      q_rest_ = q_;
      rest_valid_ = true;
    }
    last_state_step_ = k;
    // Setpoint k (real time: the newest; stale -> hold its position with zero velocity).
    std::int64_t setpoint_step = -1;
    if (const tr::Setpoint* sp = ofSession(lockstep_ ? setpoints_.find(k) : setpoints_.newest())) {
      setpoint_step = sp->step;
      const bool stale = !lockstep_ && (k - sp->step) > 2;
      sp->q_d.copyTo(q_d_);
      if (stale) {
        // After a stop or a joint_state gap (link outage), a stale setpoint is where the trajectory was when the
        // stream stopped, not where the robot came to rest; the bridge may re-arm on this very command (its
        // reactivate delay has passed during the outage), so until a fresh setpoint arrives aim at the
        // position measured then, as the trajectory generator's protective-stop hold will, instead of jumping.
        if (rest_valid_) q_d_ = q_rest_;
        qd_d_.setZero();
        qdd_d_.setZero();
        if (!holding_) spdlog::warn("setpoints stopped at step {}: holding q_d with zero velocity", sp->step);
        holding_ = true;
      } else {
        sp->qd_d.copyTo(qd_d_);
        sp->qdd_d.copyTo(qdd_d_);
        holding_ = false;
        rest_valid_ = false;
      }
    }
    // Estimate k-1 (real time: the newest not newer than k-1; too old or none -> nominal model, DEGRADED).
    std::int64_t estimate_step = -1;
    bool degraded = false;
    if (has_estimator_) {
      if (lockstep_) {
        if (k > 0) copyEstimate(*estimates_.find(k - 1), estimate_);
        estimate_step = k - 1;
      } else {
        // The newest estimate of step k-1 or older, at most N periods old (the estimator may already have
        // published estimate k: the contract says k-1).
        const std::int64_t allowed = setup_.qos_settings.estimate_deadline_periods;
        const tr::Estimate* e = nullptr;
        for (std::int64_t s = k - 1; s >= k - 1 - allowed && s >= 0 && !e; --s) e = ofSession(estimates_.find(s));
        if (e) {
          if (e->step != applied_estimate_step_) copyEstimate(*e, estimate_);
          applied_estimate_step_ = e->step;
          estimate_step = e->step;
          steps_without_estimate_ = 0;
        } else if (applied_estimate_step_ >= 0 && ++steps_without_estimate_ <= allowed) {
          // None of the last N bridge steps, but the last one is at most N of our steps old: the joint_state
          // stream itself was interrupted (link outage; the estimator does not adapt while the bridge is not
          // ACTIVE either), so it is still the newest knowledge. Falling back to the nominal model here made
          // the first commands after an outage jump (8.5 N m on panda with a payload, tests/netns).
          estimate_step = applied_estimate_step_;
        } else if (k > allowed) {
          degraded = true;
          if (applied_estimate_step_ != kNominalStep) estimate_ = nominal_estimate_;
          applied_estimate_step_ = kNominalStep;
        } else {
          estimate_step = -1;   // start-up: the initial estimate
        }
      }
    }
    const ctl::ControlInput input{static_cast<long>(k), state_.t, state_.period, q_, qd_, q_d_, qd_d_, qdd_d_, estimate_};
    double v = std::numeric_limits<double>::quiet_NaN();
    if (phi_true_.size() == 10 * n_) {
      const ctl::LyapunovInput lyapunov_input{input, setup_.scenario.plant_model, truth_data_, phi_true_};
      v = law_->lyapunov(lyapunov_input);
    }
    law_->compute(input, output_);
    const std::int64_t compute_ns = tr::monotonicNs() - start_ns;

    command_.session = session_;
    command_.step = k;
    command_.stamp_ns = tr::wallClockNs();
    command_.state_stamp_ns = state_.stamp_ns;
    command_.setpoint_step = setpoint_step;
    command_.estimate_step = estimate_step;
    command_.tau.assign(output_.tau);
    command_.saturated = output_.saturated;
    if (command_pub_.write(command_)) status_.countPublished();

    diagnostics_.session = session_;
    diagnostics_.step = k;
    diagnostics_.stamp_ns = command_.stamp_ns;
    double norm2 = 0.0;
    diagnostics_.tracking_error.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) {
      const double e = q_d_[i] - q_[i];
      diagnostics_.tracking_error[static_cast<std::size_t>(i)] = e;
      norm2 += e * e;
    }
    diagnostics_.tracking_error_norm = std::sqrt(norm2);
    diagnostics_.lyapunov = v;
    diagnostics_.saturated = output_.saturated;
    diagnostics_.compute_ns = compute_ns;
    diagnostics_.input_latency_ns = command_.stamp_ns - state_.stamp_ns;
    diagnostics_.estimate_age_steps = has_estimator_ ? k - estimate_step : 0;
    diagnostics_.deadline_misses = static_cast<std::uint32_t>(state_sub_.status().deadline_missed);
    diagnostics_.watchdog_trips = static_cast<std::uint32_t>(state_sub_.watchdogTrips());
    diagnostics_.samples_dropped = static_cast<std::uint32_t>(dropped_ + status_.rejected());
    if (diagnostics_pub_.write(diagnostics_)) status_.countPublished();
    status_.setLastStep(k);

    if (degraded != degraded_ || bridge_lost_) {
      degraded_ = degraded;
      bridge_lost_ = false;
      updateState();
    }
  }

  // RUNNING, or DEGRADED with the reason (the bridge's stream first: without it nothing is commanded).
  void updateState() {
    if (bridge_lost_) {
      status_.setState(tr::service_state::kDegraded,
                       "no joint_state from the bridge for " + std::to_string(bridge_timeout_ns_ / 1'000'000) +
                           " ms (session " + hex(session_) + ", last step " + std::to_string(state_.step) +
                           "): not commanding");
    } else if (degraded_) {
      status_.setState(tr::service_state::kDegraded, "estimate missing or older than its deadline: using the nominal model");
    } else {
      status_.setState(tr::service_state::kRunning, "running, following bridge session " + hex(session_));
    }
  }

  static std::string hex(std::uint32_t v) {
    char text[16];
    std::snprintf(text, sizeof text, "%08x", v);
    return text;
  }

  void housekeeping() {
    if (!lockstep_) {
      const std::int64_t now = tr::monotonicNs();
      state_sub_.watchdogExpired(now);
      // The bridge's stream stopped (it died, restarts, or the link is down): say so; step() clears it.
      if (!bridge_lost_ && session_ != 0 && state_sub_.sinceLastSampleNs(now) > bridge_timeout_ns_) {
        bridge_lost_ = true;
        spdlog::warn("no joint_state from the bridge for {} ms (session {:08x}, last step {}): not commanding",
                     bridge_timeout_ns_ / 1'000'000, session_, state_.step);
        updateState();
      }
    }
    status_.setDeadlineMisses(static_cast<std::uint32_t>(state_sub_.status().deadline_missed +
                                                         setpoint_sub_.status().deadline_missed +
                                                         estimate_sub_.status().deadline_missed));
    status_.setWatchdogTrips(static_cast<std::uint32_t>(state_sub_.watchdogTrips()));
    status_.publish();
  }

  void reject(const std::string& why) { status_.reject(why); }

  int shutdown(int code) {
    if (lockstep_) {   // the recorder's last rows: a reliable writer that exits drops unacknowledged samples
      command_pub_.waitForAcknowledgments(std::chrono::seconds(2));
      diagnostics_pub_.waitForAcknowledgments(std::chrono::seconds(2));
    }
    status_.setState(tr::service_state::kExited, "exited");
    status_.flush();
    return code;
  }

  static constexpr std::int64_t kNominalStep = std::numeric_limits<std::int64_t>::min();

  LockstepEnd lockstep_end_;
  const ServiceSetup& setup_;
  std::unique_ptr<tr::Participant> participant_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kSetpoint> setpoint_sub_;
  tr::Subscriber<tr::TopicId::kEstimate> estimate_sub_;
  tr::Publisher<tr::TopicId::kTorqueCommand> command_pub_;
  tr::Publisher<tr::TopicId::kDiagnostics> diagnostics_pub_;
  StatusBoard board_;
  int strength_;
  int n_;
  rmc::dynamics::Data truth_data_;
  Eigen::VectorXd phi_true_;
  std::unique_ptr<ctl::ControlLaw> law_;
  bool has_estimator_ = false;
  ctl::Estimate initial_estimate_, nominal_estimate_, estimate_;
  Eigen::VectorXd q_, qd_, q_d_, qd_d_, qdd_d_;
  ctl::ControlOutput output_;
  tr::JointState state_in_, state_;
  tr::Setpoint setpoint_in_;
  tr::Estimate estimate_in_;
  std::unique_ptr<StepBuffer<tr::Setpoint>> setpoints_holder_ = std::make_unique<StepBuffer<tr::Setpoint>>();
  std::unique_ptr<StepBuffer<tr::Estimate>> estimates_holder_ = std::make_unique<StepBuffer<tr::Estimate>>();
  StepBuffer<tr::Setpoint>& setpoints_ = *setpoints_holder_;
  StepBuffer<tr::Estimate>& estimates_ = *estimates_holder_;
  tr::TorqueCommand command_;
  tr::Diagnostics diagnostics_;
  std::string why_;
  std::uint32_t session_ = 0;
  std::int64_t applied_estimate_step_ = -2;
  std::int64_t dropped_ = 0;
  Eigen::VectorXd q_rest_;                        // real time: measured after a stop / joint_state gap
  bool rest_valid_ = false;
  std::int64_t last_state_step_ = -1;
  std::int64_t steps_without_estimate_ = 0;         // real time: our steps since the last new estimate
  std::int64_t bridge_timeout_ns_ = 50'000'000;   // joint_state's liveliness lease
  bool bridge_lost_ = false;
  bool lockstep_ = false, pending_ = false, reset_done_ = false, holding_ = false,
       degraded_ = false;
};

}  // namespace
}  // namespace rmc::services

int main(int argc, char** argv) {
  using namespace rmc::services;
  CLI::App app{"rmc-controller: the torque controller (control law of the scenario's scheme)"};
  CommonOptions options;
  int strength = -1;
  addCommonOptions(app, options);
  app.add_option("--strength", strength, "Ownership strength of torque_command (hot standby: the strongest live "
                                         "controller drives; default: config controller.strength, 100)");
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  try {
    ServiceSetup setup = makeServiceSetup(options, rmc::transport::role::kController);
    makeLogger(setup.instance, options.log_level);
    if (strength < 0) strength = setup.section && setup.section["strength"] ? setup.section["strength"].as<int>() : 100;
    ControllerService service(setup, strength);
    const int code = service.run();
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc-controller: error: %s\n", e.what());
    return 1;
  }
}
