// The torque controller's logic, without transport: inputs are the vendor-neutral messages, time is injected
// (`now_ns`, CLOCK_MONOTONIC in the service, anything in a test), outputs are filled messages. rmc-controller
// feeds it from its DDS callbacks and publishes what it returns; tests drive it directly, deterministically.
//
// Per joint_state k (of the followed bridge writer and session):
//   lockstep:  tau_k = law(state k, setpoint k, estimate k-1), computed once both are there (scheme.hpp);
//   real time: at once, with the newest setpoint (older than `stale_setpoint_steps`: hold its position with zero
//              velocity; after a protective stop or a joint_state gap: hold the measured rest position) and the
//              newest estimate of step k-1 or older, at most `estimate_deadline_periods` old (else the nominal
//              model's estimate and status DEGRADED).
// While the bridge does not apply our torques (HOLD, STOPPING, FAULT) the law's own states restart from the
// measured state, so nothing winds up. A law output that is not finite is never sent as torque: the command
// carries `fault` = REASON_CONTROLLER_FAULT, and the bridge stops the robot.
// A second joint_state writer (another bridge, a rogue participant) is refused while the followed one is alive;
// a new one is followed once the old one has been silent for `bridge_timeout_ns` (a bridge restart).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "rmc/control/scheme.hpp"
#include "rmc/core/input_check.hpp"
#include "rmc/core/step_buffer.hpp"
#include "rmc/core/writer_follower.hpp"
#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::core {

struct ControllerCoreConfig {
  const rmc::dynamics::Model* model = nullptr;                  // the controller's model (outlives the core)
  const rmc::control::SchemeDefinition* scheme = nullptr;
  rmc::control::ParameterValues gains;                          // the scheme's parameters, resolved
  rmc::control::InitialEstimate initial_estimate = rmc::control::InitialEstimate::kNominal;
  bool lockstep = false;
  std::string robot;                                            // expected in every input
  std::string instance = "controller";                          // controller_id of the commands
  std::int32_t strength = 100;
  double period_s = 1e-3;
  std::int64_t estimate_deadline_periods = 10;                  // N
  std::int64_t stale_setpoint_steps = 2;
  std::int64_t bridge_timeout_ns = 50'000'000;                  // joint_state's liveliness lease
};

// Truth for the Lyapunov function (simulation only: the recorder of `rmc launch` and `rmc sim` give it; the
// controller process never has it).
struct LyapunovTruth {
  const rmc::dynamics::Model* model = nullptr;
  rmc::dynamics::Data* data = nullptr;
  const Eigen::VectorXd* phi = nullptr;
};

class ControllerCore {
 public:
  // Throws std::invalid_argument (missing model/scheme) or what the scheme's factories throw.
  explicit ControllerCore(ControllerCoreConfig config, LyapunovTruth truth = {});
  ~ControllerCore();
  ControllerCore(const ControllerCore&) = delete;
  ControllerCore& operator=(const ControllerCore&) = delete;

  // Inputs (each validated; a rejected one leaves the core unchanged).
  InputResult onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns);
  InputResult onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns);
  InputResult onEstimate(const tr::Estimate& m, std::uint64_t writer, std::int64_t now_ns);

  // The command of the pending joint_state, once its inputs are there. True when `command` and `diagnostics`
  // were filled (publish them); false when nothing is pending or lockstep inputs are missing. No allocation.
  bool step(std::int64_t now_ns, tr::TorqueCommand& command, tr::Diagnostics& diagnostics);

  // Housekeeping (a few times per second or more): detects the loss of the bridge's stream.
  void tick(std::int64_t now_ns);

  // Status: RUNNING or DEGRADED (service_state), the reason, and a counter that changes with either.
  std::uint8_t state() const { return service_state_; }
  const tr::Text& detail() const { return detail_; }
  std::uint64_t statusVersion() const { return status_version_; }
  std::uint32_t session() const { return session_; }
  std::int64_t lastStep() const { return last_step_; }
  bool commanding() const { return !bridge_lost_ && session_ != 0; }
  bool hasEstimator() const { return has_estimator_; }
  std::int64_t secondWriterSamples() const { return bridge_.secondWriterSamples(); }

 private:
  void startSession(std::uint32_t session);
  bool lockstepInputsReady() const;
  void selectSetpoint(std::int64_t k, std::int64_t& setpoint_step);
  void selectEstimate(std::int64_t k, std::int64_t& estimate_step, bool& degraded);
  void updateStatus(std::int64_t now_ns);
  template <class Message>
  const Message* ofSession(const Message* m) const {
    return m && m->session == session_ ? m : nullptr;
  }

  ControllerCoreConfig config_;
  LyapunovTruth truth_;
  int n_;
  std::unique_ptr<rmc::control::ControlLaw> law_;
  bool has_estimator_ = false;
  rmc::control::Estimate initial_estimate_, nominal_estimate_, estimate_;
  Eigen::VectorXd q_, qd_, q_d_, qd_d_, qdd_d_, q_rest_;
  rmc::control::ControlOutput output_;
  tr::JointState state_{};
  std::unique_ptr<StepBuffer<tr::Setpoint>> setpoints_;
  std::unique_ptr<StepBuffer<tr::Estimate>> estimates_;
  WriterFollower bridge_, trajectory_, estimator_;
  std::uint32_t session_ = 0;
  std::uint32_t protective_stops_ = 0;
  std::int64_t last_step_ = -1, last_state_step_ = -1;
  std::int64_t applied_estimate_step_ = -2, steps_without_estimate_ = 0;
  bool pending_ = false, reset_done_ = false, holding_ = false, rest_valid_ = false;
  bool degraded_estimate_ = false, bridge_lost_ = false, law_fault_ = false;
  std::uint8_t service_state_ = 0;
  tr::Text detail_;
  std::uint64_t status_version_ = 0;
  std::int64_t now_ns_ = 0;
};

}  // namespace rmc::core
