#include "rmc/core/estimator_core.hpp"

#include "rmc/core/live_parameters.hpp"

#include <cstdio>
#include <stdexcept>

namespace rmc::core {

namespace ctl = rmc::control;

EstimatorCore::EstimatorCore(EstimatorCoreConfig config)
    : config_(std::move(config)),
      setpoints_(std::make_unique<StepBuffer<tr::Setpoint>>()),
      states_(std::make_unique<StepBuffer<tr::JointState>>()),
      bridge_(config_.bridge_timeout_ns),
      trajectory_(config_.bridge_timeout_ns) {
  if (!config_.model || !config_.scheme) throw std::invalid_argument("EstimatorCore: model and scheme are required");
  if (!config_.scheme->make_estimation_law)
    throw std::invalid_argument("scheme " + config_.scheme->id +
                                " has no estimation law: run no estimator for it (rmc launch does not start one)");
  n_ = config_.model->dof();
  scheme_ = config_.scheme;
  gains_ = config_.gains;
  model_ = config_.model;
  law_ = config_.scheme->make_estimation_law(*config_.model, config_.gains);
  law_->initialize(config_.initial_estimate, estimate_);
  q_ = Eigen::VectorXd::Zero(n_);
  qd_ = q_;
  q_d_ = q_;
  qd_d_ = q_;
  qdd_d_ = q_;
  tau_ = q_;
  state_ = tr::service_state::kRunning;   // ready: the bridge waits for RUNNING peers
  formatText(detail_, "ready: waiting for joint_state and setpoint");
}

EstimatorCore::~EstimatorCore() = default;

void EstimatorCore::setState(std::uint8_t state) {
  state_ = state;
  ++status_version_;
}

void EstimatorCore::setDetailState(std::uint8_t state) {
  second_writer_topic_ = nullptr;   // the detail no longer names a second writer (tick names it again)
  second_writer_shown_ = 0;
  setState(state);
}

void EstimatorCore::freeze(const char* reason) {
  if (frozen_) return;
  frozen_ = true;
  formatText(detail_, "frozen: %s", reason);
  setDetailState(tr::service_state::kDegraded);
}

InputResult EstimatorCore::onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns) {
  InputResult check = checkJointState(m, config_.robot.c_str(), static_cast<std::size_t>(n_), config_.period_s,
                                      config_.lockstep);
  if (!check.accepted()) return check;
  if (bridge_.offer(writer, now_ns) == WriterFollower::Decision::kSecondWriter)
    return InputResult::make(Verdict::kSecondWriter,
                             "joint_state: a second writer (session %08x) while following the bridge of session %08x: "
                             "refused",
                             m.session, session_);
  if (m.session != session_) {
    session_ = m.session;
    if (law_) law_->initialize(config_.initial_estimate, estimate_);   // a new bridge session: start again
    last_step_ = -1;
    if (law_)
      formatText(detail_, "running %s estimation law, following bridge session %08x", scheme_->id.c_str(), session_);
    else
      formatText(detail_, "idle: scheme %s has no estimation law (bridge session %08x)", scheme_->id.c_str(), session_);
    frozen_ = false;
    setDetailState(tr::service_state::kRunning);
  } else if (m.step <= last_step_) {
    return InputResult::make(Verdict::kIgnored, "joint_state: step %lld already estimated",
                             static_cast<long long>(m.step));
  }
  if (config_.lockstep) states_->put(m);   // processed in order, each once its setpoint is there
  state_in_ = m;
  pending_ = true;
  return InputResult::accept();
}

InputResult EstimatorCore::onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns) {
  InputResult check = checkSetpoint(m, config_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return check;
  if (trajectory_.offer(writer, now_ns) == WriterFollower::Decision::kSecondWriter)
    return InputResult::make(Verdict::kSecondWriter,
                             "setpoint: a second writer (step %lld) while following another trajectory generator: "
                             "refused",
                             static_cast<long long>(m.step));
  setpoints_->put(m);
  last_setpoint_ns_ = now_ns;
  return InputResult::accept();
}

bool EstimatorCore::step(std::int64_t /*now_ns*/, tr::Estimate& out) {
  if (config_.lockstep) {
    const tr::JointState* next = states_->find(last_step_ + 1);
    if (!next || next->session != session_) return false;
    state_in_ = *next;
    pending_ = true;
  }
  if (!pending_) return false;
  if (pending_change_ && (pending_change_->at_step < 0 || state_in_.step >= pending_change_->at_step))
    installChange(state_in_.step);
  if (!law_) {   // idle: the scheme has no estimation law; the steps still count (lockstep's end)
    pending_ = false;
    last_step_ = state_in_.step;
    return false;
  }
  const tr::Setpoint* sp = setpoints_->find(state_in_.step);
  if (sp && sp->session != session_) sp = nullptr;
  if (!sp) {
    if (config_.lockstep) return false;   // it will come
    pending_ = false;                     // real time: setpoint k is published a step ahead; freeze this step
    char reason[64];
    std::snprintf(reason, sizeof reason, "setpoint missing for step %lld", static_cast<long long>(state_in_.step));
    freeze(reason);
    return false;
  }
  if (!config_.lockstep && state_in_.supervisor_state != tr::supervisor::kActive) {
    pending_ = false;
    char reason[96];
    std::snprintf(reason, sizeof reason, "bridge supervisor %s (the torques are not the scheme's)",
                  tr::supervisor::name(state_in_.supervisor_state));
    freeze(reason);
    return false;
  }
  pending_ = false;
  state_in_.q.copyTo(q_);
  state_in_.qd.copyTo(qd_);
  state_in_.tau_measured.copyTo(tau_);
  sp->q_d.copyTo(q_d_);
  sp->qd_d.copyTo(qd_d_);
  sp->qdd_d.copyTo(qdd_d_);
  const ctl::EstimationInput input{static_cast<long>(state_in_.step), state_in_.t, state_in_.period, q_, qd_, q_d_,
                                   qd_d_, qdd_d_, tau_};
  law_->update(input, estimate_);
  out.robot.assign(config_.robot);
  out.scheme.assign(scheme_->id);
  out.session = session_;
  out.step = state_in_.step;
  out.phi_hat.assign(estimate_.phi_hat);
  out.delta_hat.assign(estimate_.delta_hat);
  out.epsilon = estimate_.epsilon;
  out.d_hat.assign(estimate_.d_hat);
  last_step_ = state_in_.step;
  if (frozen_) {
    frozen_ = false;
    formatText(detail_, "inputs back: estimating (bridge session %08x)", session_);
    setDetailState(tr::service_state::kRunning);
  }
  return true;
}

std::unique_ptr<EstimationChange> EstimatorCore::prepareChange(const ctl::SchemeDefinition& scheme,
                                                              ctl::ParameterValues gains,
                                                              std::shared_ptr<const rmc::dynamics::Model> model,
                                                              std::int64_t at_step, std::uint64_t tag,
                                                              std::string& error) const {
  auto change = std::make_unique<EstimationChange>();
  change->scheme = &scheme;
  change->gains = std::move(gains);
  change->model = model ? std::move(model) : owned_model_;
  const rmc::dynamics::Model& m = change->model ? *change->model : *model_;
  change->at_step = at_step;
  change->tag = tag;
  if (!scheme.make_estimation_law) return change;   // idle
  try {
    change->law = scheme.make_estimation_law(m, change->gains);
    change->law->initialize(config_.initial_estimate, change->start_estimate);
  } catch (const std::exception& e) {
    error = std::string("the ") + scheme.id + " estimation law refused its parameters: " + e.what();
    return nullptr;
  }
  return change;
}

bool EstimatorCore::scheduleChange(std::unique_ptr<EstimationChange> change) {
  if (pending_change_ || !change) return false;
  pending_change_ = std::move(change);
  if (session_ == 0) installChange(-1);
  return true;
}

void EstimatorCore::installChange(std::int64_t k) {
  EstimationChange& c = *pending_change_;
  if (c.law) {
    if (law_) carryOverEstimate(estimate_, c.start_estimate);
    std::swap(estimate_, c.start_estimate);
  }
  law_.swap(c.law);
  std::swap(gains_, c.gains);
  scheme_ = c.scheme;
  if (c.model) {
    owned_model_.swap(c.model);
    model_ = owned_model_.get();
  }
  if (law_)
    formatText(detail_, "running %s estimation law (changed at step %lld), bridge session %08x", scheme_->id.c_str(),
               static_cast<long long>(k), session_);
  else
    formatText(detail_, "idle: scheme %s has no estimation law (since step %lld)", scheme_->id.c_str(),
               static_cast<long long>(k));
  frozen_ = false;
  setDetailState(tr::service_state::kRunning);
  retired_change_ = std::move(pending_change_);
  applied_tag_ = retired_change_->tag;
  applied_step_ = k;
  applied_ = true;
}

bool EstimatorCore::takeApplied(std::uint64_t& tag, std::int64_t& step) {
  if (!applied_) return false;
  applied_ = false;
  tag = applied_tag_;
  step = applied_step_;
  retired_change_.reset();
  return true;
}

void EstimatorCore::tick(std::int64_t now_ns) {
  if (config_.lockstep || session_ == 0 || !law_) return;
  if (now_ns - bridge_.lastSampleNs() > config_.input_timeout_ns) freeze("joint_state missing past its deadline");
  else if (now_ns - last_setpoint_ns_ > config_.input_timeout_ns) freeze("setpoint missing past its deadline");
  noteSecondWriters(now_ns);
}

void EstimatorCore::noteSecondWriters(std::int64_t now_ns) {
  // A second writer of an input (refused and counted per sample): DEGRADED, naming the topic and the writer,
  // while it was heard within the last second. The writer named changes at most once a second
  // (reportedSecondWriter), so the status does not change per sample. A frozen estimator's reason comes first.
  const char* topic = nullptr;
  std::uint64_t writer = 0, followed = 0;
  if (bridge_.secondWriterActive(now_ns)) {
    topic = "joint_state";
    writer = bridge_.reportedSecondWriter(now_ns);
    followed = bridge_.writer();
  } else if (trajectory_.secondWriterActive(now_ns)) {
    topic = "setpoint";
    writer = trajectory_.reportedSecondWriter(now_ns);
    followed = trajectory_.writer();
  }
  if (frozen_ || (topic == second_writer_topic_ && writer == second_writer_shown_)) return;
  second_writer_topic_ = topic;
  second_writer_shown_ = writer;
  if (topic) {
    formatText(detail_, "a second %s writer (writer %016llx) is refused: a rogue or misconfigured participant on "
                        "the domain (counted in samples_rejected); following writer %016llx, bridge session %08x",
               topic, static_cast<unsigned long long>(writer), static_cast<unsigned long long>(followed), session_);
    setState(tr::service_state::kDegraded);
  } else {
    formatText(detail_, "running %s estimation law, following bridge session %08x", scheme_->id.c_str(), session_);
    setState(tr::service_state::kRunning);
  }
}

}  // namespace rmc::core
