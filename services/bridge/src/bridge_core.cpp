#include "rmc/bridge/bridge_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace rmc::bridge {

namespace {
constexpr double kNotApplicable = std::numeric_limits<double>::quiet_NaN();
}

BridgeCore::BridgeCore(const rmc::dynamics::Model& model, BridgeCoreConfig config, SupervisorConfig supervisor,
                       std::uint32_t session)
    : model_(model),
      config_(std::move(config)),
      n_(model.dof()),
      supervisor_(std::make_unique<SafetySupervisor>(model, std::move(supervisor))),
      session_(session) {
  command_tau_ = Eigen::VectorXd::Zero(n_);
  q_ = command_tau_;
  qd_ = command_tau_;
  tau_measured_ = command_tau_;
  command_q_d_ = command_tau_;
  for (EstimateSlot& slot : estimates_) slot.phi = Eigen::VectorXd::Zero(10 * n_);
  for (const std::string& name : config_.safety_requesters)
    requesters_text_ += (requesters_text_.empty() ? "" : ", ") + name;
}

void BridgeCore::onEstimate(std::int64_t step, const double* phi, std::size_t size) {
  if (step < 0) return;
  phi_step_ = std::max(phi_step_, step);   // arrived (lockstep waits for it), whatever it holds
  // Schemes without a parameter estimate (robust bounds, disturbance observers) send none: the observer keeps
  // the nominal model's parameters.
  bool usable = phi && size == static_cast<std::size_t>(10 * n_);
  for (std::size_t i = 0; usable && i < size; ++i) usable = std::isfinite(phi[i]);
  if (!usable) return;
  EstimateSlot& slot = estimates_[static_cast<std::size_t>(step) % estimates_.size()];
  slot.step = step;
  slot.phi = Eigen::Map<const Eigen::VectorXd>(phi, static_cast<Eigen::Index>(size));   // sized: no allocation
}

void BridgeCore::start(const Eigen::VectorXd& q, std::int64_t step) {
  supervisor_->start(q, step);
  drainSupervisor();
}

void BridgeCore::beginCycle(std::int64_t k, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            const Eigen::VectorXd& tau_measured, bool tau_clamped, tr::JointState& state) {
  cycle_step_ = k;
  have_command_ = false;
  q_ = q;   // sized once: no allocation
  qd_ = qd;
  if (tau_measured.size() == n_) tau_measured_ = tau_measured;
  state.robot.assign(config_.robot);
  state.session = session_;
  state.step = k;
  state.t = t;
  state.period = config_.period_s;
  state.q.assign(q);
  state.qd.assign(qd);
  state.qdd.clear();
  state.tau_measured.assign(tau_measured);
  state.tau_clamped = tau_clamped || clamped_;
  state.supervisor_state = supervisor_->state();
  state.lockstep = config_.lockstep;
  state.protective_stops = protective_stops_;
  // After cycle k-1 (the run record's row k-1): why the supervisor is not ACTIVE, and the collision observer's
  // estimate of the external torques.
  state.safety_reason = lastReason();
  state.tau_ext.assign(supervisor_->externalTorque());
}

bool BridgeCore::controllerAllowed(const tr::Name& id) const {
  if (config_.controllers.empty()) return true;
  for (const std::string& allowed : config_.controllers)
    if (id.view() == allowed) return true;
  return false;
}

bool BridgeCore::requesterAllowed(const tr::Name& issuer) const {
  if (config_.safety_requesters.empty()) return true;
  for (const std::string& allowed : config_.safety_requesters) {
    if (!allowed.empty() && allowed.back() == '*') {
      if (issuer.view().substr(0, allowed.size() - 1) == std::string_view(allowed).substr(0, allowed.size() - 1))
        return true;
    } else if (issuer.view() == allowed) {
      return true;
    }
  }
  return false;
}

void BridgeCore::noteController(std::int32_t strength, std::int64_t step) {
  if (strength > strongest_strength_ || strongest_seen_step_ < step - 2) strongest_strength_ = strength;
  if (strength == strongest_strength_) strongest_seen_step_ = std::max(strongest_seen_step_, step);
}

rmc::core::InputResult BridgeCore::onCommand(const tr::TorqueCommand& command, std::uint64_t writer,
                                             std::int64_t now_ns, bool& decided) {
  using rmc::core::InputResult;
  using rmc::core::Verdict;
  decided = false;
  if (command.robot.view() != config_.robot)
    return InputResult::make(Verdict::kRejected, "torque_command: robot \"%s\", expected \"%s\"", command.robot.c_str(),
                             config_.robot.c_str());
  if (!controllerAllowed(command.controller_id))
    return InputResult::make(Verdict::kRejected,
                             "torque_command from \"%s\": not a controller of this bridge (bridge.controllers); refused",
                             command.controller_id.c_str());
  // One writer per id: a second participant using a running controller's id is refused.
  Binding* binding = nullptr;
  for (std::size_t i = 0; i < binding_count_; ++i)
    if (bindings_[i].id == command.controller_id) binding = &bindings_[i];
  if (!binding) {
    if (binding_count_ == bindings_.size()) {
      // Full (only with an open controller list): reuse the stalest binding.
      std::size_t oldest = 0;
      for (std::size_t i = 1; i < binding_count_; ++i)
        if (bindings_[i].last_ns < bindings_[oldest].last_ns) oldest = i;
      binding = &bindings_[oldest];
    } else {
      binding = &bindings_[binding_count_++];
    }
    binding->id = command.controller_id;
    binding->writer = writer;
  } else if (binding->writer != writer) {
    if (now_ns - binding->last_ns <= binding_takeover_ns_)
      return InputResult::make(Verdict::kSecondWriter,
                               "torque_command: a second writer uses the id \"%s\" of a running controller: refused",
                               command.controller_id.c_str());
    binding->writer = writer;   // the controller restarted
  }
  binding->last_ns = now_ns;
  if (command.session != session_ || command.step > cycle_step_ || command.step < 0)
    return InputResult::make(Verdict::kIgnored, "torque_command from \"%s\": session %08x step %lld, expected %08x step %lld",
                             command.controller_id.c_str(), command.session, static_cast<long long>(command.step),
                             session_, static_cast<long long>(cycle_step_));
  if (rmc::core::InputResult check = rmc::core::checkTorqueCommand(command, config_.robot.c_str(),
                                                                   static_cast<std::size_t>(n_));
      !check.accepted())
    return check;
  noteController(command.strength, command.step);
  if (command.step < cycle_step_ || decided_step_ == cycle_step_)
    return InputResult::make(Verdict::kIgnored, "torque_command from \"%s\" for step %lld: late",
                             command.controller_id.c_str(), static_cast<long long>(command.step));
  // Which controller commands this cycle: the strongest heard recently.
  const bool strongest = command.strength >= strongest_strength_;
  CommandCheck check = supervisor_->checkCommand(command.tau.data(), command.tau.size());
  if (command.fault != tr::reason::kNone) {
    check.reason = tr::reason::kControllerFault;
    check.joint = -1;
    check.value = kNotApplicable;
    check.limit = kNotApplicable;
  }
  if (check.reason != tr::reason::kNone) {
    if (strongest && supervisor_->state() == tr::supervisor::kActive && commanding_ == command.controller_id) {
      // The commanding controller sent garbage (or says it cannot command): stop the robot.
      supervisor_->reject(check, cycle_step_);
      drainSupervisor();
    }
    // Lockstep: the cycle is decided without a command (the supervisor stops, as rmc sim does).
    if (config_.lockstep && command.step == cycle_step_ && decided_step_ != cycle_step_) {
      have_command_ = false;
      decided = true;
    }
    return InputResult::make(Verdict::kRejected, "torque_command from \"%s\" step %lld: %s", command.controller_id.c_str(),
                             static_cast<long long>(command.step), tr::reason::name(check.reason));
  }
  if (!have_command_ || command.strength > command_.strength) {
    command_ = command;
    have_command_ = true;
    command_arrival_ns_ = now_ns;
  }
  decided = config_.lockstep || command_.strength >= strongest_strength_ || strongest_seen_step_ < cycle_step_ - 1;
  return InputResult::accept();
}

bool BridgeCore::decide(std::int64_t k, double t, Eigen::VectorXd& tau_out) {
  if (decided_step_ == k || cycle_step_ != k) return false;
  decided_step_ = k;
  const Eigen::VectorXd* command = nullptr;
  if (have_command_) {
    command_.tau.copyTo(command_tau_);
    command = &command_tau_;
    if (!(commanding_ == command_.controller_id)) {
      char detail[200];
      std::snprintf(detail, sizeof detail, "controller \"%s\" (strength %d) now commands%s%s%s",
                    command_.controller_id.c_str(), command_.strength, commanding_.view().empty() ? "" : ", was \"",
                    commanding_.c_str(), commanding_.view().empty() ? "" : "\"");
      commanding_ = command_.controller_id;
      warn(tr::reason::kControllerChanged, k, detail);
    }
  }
  SupervisorInput in;
  in.t = t;
  in.step = k;
  in.q = &q_;
  in.qd = &qd_;
  in.command = command;
  in.tau_measured = &tau_measured_;
  if (command && command_.q_d.size() == static_cast<std::size_t>(n_)) {
    command_.q_d.copyTo(command_q_d_);
    in.q_d = &command_q_d_;   // the setpoint the command answers (tracking-error check)
  }
  // The estimate the command was computed with; without a command, the newest of step <= k - 1.
  const std::int64_t wanted = command && command_.estimate_step >= 0 ? command_.estimate_step : k - 1;
  const EstimateSlot* used = nullptr;
  for (const EstimateSlot& slot : estimates_)
    if (slot.step >= 0 && slot.step <= wanted && (!used || slot.step > used->step)) used = &slot;
  if (used) in.phi_hat = &used->phi;
  else if (payload_phi_.size() == 10 * n_) in.phi_hat = &payload_phi_;
  supervisor_->cycle(in, tau_out);
  clamped_ = supervisor_->lastCycleClamped();
  drainSupervisor();
  return true;
}

rmc::core::InputResult BridgeCore::onSafetyRequest(const tr::SafetyRequest& request, std::int64_t step,
                                                   std::int64_t now_ns) {
  using rmc::core::InputResult;
  using rmc::core::Verdict;
  if (request.robot.view() != config_.robot)
    return InputResult::make(Verdict::kRejected, "safety_request: robot \"%s\", expected \"%s\"", request.robot.c_str(),
                             config_.robot.c_str());
  if (!requesterAllowed(request.issuer)) {
    last_refused_issuer_ = request.issuer;
    std::int64_t suppressed = 0;
    if (!refused_requests_.allow(now_ns, suppressed)) {
      InputResult counted;   // counted only: no event, no formatting (a flood costs the loop nothing more)
      counted.verdict = Verdict::kRejected;
      counted.why = last_refusal_;
      return counted;
    }
    char detail[tr::Text::kCapacity + 1];
    std::snprintf(detail, sizeof detail,
                  "safety_request.issuer: \"%s\" (request %u) refused: expected one of bridge.safety_requesters (%s)%s",
                  request.issuer.c_str(), static_cast<unsigned>(request.request), requesters_text_.c_str(),
                  suppressed > 0 ? "; more refused since the last event" : "");
    warn(tr::reason::kRejectedPeer, step, detail);
    InputResult result = InputResult::make(Verdict::kRejected, "%s", detail);
    last_refusal_ = result.why;
    return result;
  }
  switch (request.request) {
    case tr::request::kEstop: supervisor_->requestEstop(step); break;
    case tr::request::kStop: supervisor_->requestStop(step); break;
    case tr::request::kReset: supervisor_->requestReset(step); break;
    case tr::request::kEnable: supervisor_->requestEnable(step); break;
    default:
      return InputResult::make(Verdict::kRejected, "safety_request from \"%s\": unknown request %u, expected 1..4",
                               request.issuer.c_str(), static_cast<unsigned>(request.request));
  }
  drainSupervisor();
  return InputResult::accept();
}

void BridgeCore::flushRefusals(std::int64_t step, std::int64_t now_ns) {
  std::int64_t suppressed = 0;
  if (!refused_requests_.summary(now_ns, suppressed)) return;
  char detail[tr::Text::kCapacity + 1];
  std::snprintf(detail, sizeof detail,
                "safety_request.issuer: %lld more requests refused since the last event (%lld in all, at most one "
                "event per %.0f s; the last from \"%s\"): expected one of bridge.safety_requesters (%s)",
                static_cast<long long>(suppressed), static_cast<long long>(refused_requests_.total()),
                static_cast<double>(refused_requests_.intervalNs()) * 1e-9, last_refused_issuer_.c_str(),
                requesters_text_.c_str());
  warn(tr::reason::kRejectedPeer, step, detail);
}

void BridgeCore::livelinessLost(std::int64_t step) {
  if (supervisor_->state() != tr::supervisor::kActive) return;
  supervisor_->livelinessLost(step);
  drainSupervisor();
}

void BridgeCore::driverError(std::int64_t step, const char* what) {
  supervisor_->driverError(step, what);
  drainSupervisor();
}

void BridgeCore::drainSupervisor() {
  SupervisorEvent e;
  while (supervisor_->popEvent(e)) {
    if (e.to_state != e.from_state &&
        (e.to_state == tr::supervisor::kStopping || e.to_state == tr::supervisor::kFault))
      ++protective_stops_;
    pushEvent(e);
  }
}

void BridgeCore::warn(std::uint16_t reason, std::int64_t step, const char* detail) {
  SupervisorEvent e;
  e.from_state = supervisor_->state();
  e.to_state = supervisor_->state();
  e.reason = reason;
  e.step = step;
  e.value = kNotApplicable;
  e.limit = kNotApplicable;
  std::snprintf(e.detail.data(), e.detail.size(), "%s", detail);
  pushEvent(e);
}

void BridgeCore::pushEvent(const SupervisorEvent& event) {
  if (event_count_ == events_.size()) {   // full: drop the oldest
    event_head_ = (event_head_ + 1) % events_.size();
    --event_count_;
  }
  events_[(event_head_ + event_count_) % events_.size()] = event;
  ++event_count_;
}

bool BridgeCore::popEvent(SupervisorEvent& event) {
  if (event_count_ == 0) return false;
  event = events_[event_head_];
  event_head_ = (event_head_ + 1) % events_.size();
  --event_count_;
  return true;
}

void BridgeCore::setPayloadParameters(const Eigen::VectorXd& phi) {
  if (phi.size() == 0 || phi.size() == 10 * n_) payload_phi_ = phi;
}

}  // namespace rmc::bridge
