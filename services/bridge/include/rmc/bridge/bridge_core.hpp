// The bridge's logic without transport or driver: the session, the commanding controller (hot-standby
// arbitration, the configured controller ids, one writer per id), the safety requesters, and the safety
// supervisor, the last thing before the driver. Time is injected. rmc-bridge calls it from its clock (begin a
// cycle, decide it when the answer window closes) and from the torque_command callback (a command may decide
// the cycle the moment it arrives); tests call it directly.
//
// Per cycle k: beginCycle(k) -> the joint_state to publish -> onCommand()* -> decided? -> torque for the driver.
// A cycle is decided by the first command of the strongest controller heard recently (a weaker standby's command
// decides it only once the stronger one has been silent for two cycles, or when the window closes).
//
// Hostile or broken peers: commands of an unknown controller id, of a second writer claiming a known id, of
// another robot or session are refused and counted without touching the supervisor; an invalid command (size,
// non-finite, out of range, a controller fault) stops the robot only when it comes from the commanding
// controller. Every change of the commanding controller is a safety event (REASON_CONTROLLER_CHANGED).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "rmc/bridge/safety_supervisor.hpp"
#include "rmc/core/input_check.hpp"
#include "rmc/core/rate_limited_log.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::bridge {

namespace tr = rmc::transport;

struct BridgeCoreConfig {
  std::string robot;
  double period_s = 1e-3;
  bool lockstep = false;
  // Controller ids whose commands are accepted; empty = any id (a warning at start: not for a real robot).
  std::vector<std::string> controllers;
  // Issuers whose safety requests are accepted; empty = any issuer. An entry ending in '*' is a prefix.
  std::vector<std::string> safety_requesters;
  // The scheme has an estimator: the supervisor's observer uses its estimate (onEstimate), and in lockstep a
  // cycle waits for the estimate of the step before (estimateReady).
  bool with_estimate = false;
};

class BridgeCore {
 public:
  BridgeCore(const rmc::dynamics::Model& model, BridgeCoreConfig config, SupervisorConfig supervisor,
             std::uint32_t session);

  SafetySupervisor& supervisor() { return *supervisor_; }
  std::uint32_t session() const { return session_; }
  int dof() const { return n_; }

  // INIT -> HOLD at the first measurement.
  void start(const Eigen::VectorXd& q, std::int64_t step);

  // Cycle k begins with measurement (q, qd, tau_measured): fills `state` (everything but the stamp).
  void beginCycle(std::int64_t k, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                  const Eigen::VectorXd& tau_measured, bool tau_clamped, tr::JointState& state);

  // A torque_command arrived at now_ns from `writer`. Returns the verdict (for counting and the log); `decided`
  // becomes true when cycle k can be decided now (lockstep: the command of step k arrived; real time: the
  // strongest controller's command arrived).
  rmc::core::InputResult onCommand(const tr::TorqueCommand& command, std::uint64_t writer, std::int64_t now_ns,
                                   bool& decided);

  // Decides cycle k (with the chosen command, or none): runs the supervisor. `tau_out` is for the driver.
  // Idempotent per cycle: true the first time, false if it was already decided.
  bool decide(std::int64_t k, double t, Eigen::VectorXd& tau_out);
  // The scheme's parameter estimate of step `step` (10 n values; the estimate topic): the supervisor's collision
  // observer runs on the estimate the command was computed with (torque_command.estimate_step; without one the
  // newest of step <= k - 1), as rmc sim does. Other sizes or non-finite values are ignored (the observer keeps
  // the parameters it has).
  void onEstimate(std::int64_t step, const double* phi, std::size_t size);
  // A payload the operator told about (`rmc payload set`): the parameters (10 n) of the model with it, used by
  // the collision observer when no estimate is there (a scheme without an estimation law); empty: none.
  // Call between cycles; sizes other than 10 n are ignored.
  void setPayloadParameters(const Eigen::VectorXd& phi);
  // Lockstep: the cycle's command may overtake the estimate it was computed with (another topic); the cycle is
  // decided once that estimate arrived. Always true in real time and without a command.
  bool estimateReady() const {
    return !config_.lockstep || !config_.with_estimate || !have_command_ || command_.estimate_step < 0 ||
           phi_step_ >= command_.estimate_step;
  }
  bool decided() const { return decided_step_ == cycle_step_; }
  bool haveCommand() const { return have_command_; }
  std::int64_t commandArrivalNs() const { return command_arrival_ns_; }
  bool lastCycleClamped() const { return clamped_; }

  // A safety request (real time: taken in the loop). One from an issuer not in safety_requesters is refused: the
  // first kRefusedRequestBurst of them each with a safety event (REJECTED_PEER), then one event per second
  // summarising how many (flushRefusals); a refused request beyond those costs a comparison and a count, and its
  // verdict carries the text of the last reported refusal (no formatting). `now_ns`: the bridge's clock
  // (without it, step * period).
  rmc::core::InputResult onSafetyRequest(const tr::SafetyRequest& request, std::int64_t step, std::int64_t now_ns);
  rmc::core::InputResult onSafetyRequest(const tr::SafetyRequest& request, std::int64_t step) {
    return onSafetyRequest(request, step, static_cast<std::int64_t>(static_cast<double>(step) * config_.period_s * 1e9));
  }
  // Once per cycle: the summary event of the refused requests not reported one by one, at most one per second.
  void flushRefusals(std::int64_t step, std::int64_t now_ns);
  static constexpr int kRefusedRequestBurst = 5;
  std::int64_t refusedRequests() const { return refused_requests_.total(); }
  void livelinessLost(std::int64_t step);   // the commanding controllers' writers lost liveliness
  void driverError(std::int64_t step, const char* what);

  // Supervisor transitions and the bridge's own warnings, oldest first.
  bool popEvent(SupervisorEvent& event);
  std::uint32_t protectiveStops() const { return protective_stops_; }
  // The cause of the current state (joint_state.safety_reason): the supervisor's stop reason, NONE while ACTIVE.
  std::uint16_t lastReason() const { return supervisor_->stopReason(); }
  const tr::Name& commandingController() const { return commanding_; }

 private:
  bool controllerAllowed(const tr::Name& id) const;
  bool requesterAllowed(const tr::Name& issuer) const;
  void noteController(std::int32_t strength, std::int64_t step);
  void drainSupervisor();
  void pushEvent(const SupervisorEvent& event);
  void warn(std::uint16_t reason, std::int64_t step, const char* detail);

  const rmc::dynamics::Model& model_;
  BridgeCoreConfig config_;
  int n_;
  std::unique_ptr<SafetySupervisor> supervisor_;
  std::uint32_t session_;
  // The cycle being decided.
  std::int64_t cycle_step_ = -1, decided_step_ = -2;
  bool have_command_ = false, clamped_ = false;
  tr::TorqueCommand command_{};
  Eigen::VectorXd command_tau_, q_, qd_, tau_measured_, command_q_d_;   // the cycle's command and measurement
  // Estimates by step (a short ring: the cycle uses the newest of step <= k - 1, which may not be the newest).
  struct EstimateSlot {
    std::int64_t step = -1;
    Eigen::VectorXd phi;
  };
  std::array<EstimateSlot, 4> estimates_{};
  std::int64_t phi_step_ = -1;   // the newest estimate's step
  Eigen::VectorXd payload_phi_;  // the model with the operator's payload (empty: none)
  std::int64_t command_arrival_ns_ = 0;
  // Arbitration between controllers.
  std::int32_t strongest_strength_ = -1;
  std::int64_t strongest_seen_step_ = -100;
  tr::Name commanding_;
  // One writer per controller id (ids are not authenticated; binding them to the first writer heard stops a
  // second participant from using a running controller's id).
  struct Binding {
    tr::Name id;
    std::uint64_t writer = 0;
    std::int64_t last_ns = 0;
  };
  std::array<Binding, 16> bindings_{};
  std::size_t binding_count_ = 0;
  std::int64_t binding_takeover_ns_ = 50'000'000;
  // Events.
  std::array<SupervisorEvent, 64> events_{};
  std::size_t event_head_ = 0, event_count_ = 0;
  std::uint32_t protective_stops_ = 0;
  // Refused safety requests (rate-limited events).
  rmc::core::RateLimitedLog refused_requests_{kRefusedRequestBurst, 1'000'000'000};
  tr::Text last_refusal_;          // the last reported refusal (the verdict of the ones not reported)
  tr::Name last_refused_issuer_;   // the last refused issuer (the summary names it)
  std::string requesters_text_;    // "operator, rmc-safety-*" (formatted once)
};

}  // namespace rmc::bridge
