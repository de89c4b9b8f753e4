#include "rmc/core/controller_core.hpp"

#include "rmc/core/live_parameters.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rmc::core {

namespace ctl = rmc::control;

namespace {

constexpr std::int64_t kNominalStep = std::numeric_limits<std::int64_t>::min();

void copyEstimate(const tr::Estimate& in, ctl::Estimate& out) {
  out.step = static_cast<long>(in.step);
  in.phi_hat.copyTo(out.phi_hat);
  in.delta_hat.copyTo(out.delta_hat);
  out.epsilon = in.epsilon;
  in.d_hat.copyTo(out.d_hat);
}

}  // namespace

ControllerCore::ControllerCore(ControllerCoreConfig config, LyapunovTruth truth)
    : config_(std::move(config)),
      truth_(truth),
      setpoints_(std::make_unique<StepBuffer<tr::Setpoint>>()),
      estimates_(std::make_unique<StepBuffer<tr::Estimate>>()),
      bridge_(config_.bridge_timeout_ns),
      trajectory_(config_.bridge_timeout_ns),
      estimator_(config_.bridge_timeout_ns) {
  if (!config_.model || !config_.scheme) throw std::invalid_argument("ControllerCore: model and scheme are required");
  const auto& model = *config_.model;
  n_ = model.dof();
  scheme_ = config_.scheme;
  previous_scheme_ = scheme_;
  gains_ = config_.gains;
  model_ = config_.model;
  law_ = config_.scheme->make_control_law(model, config_.gains);
  blend_offset_ = Eigen::VectorXd::Zero(model.dof());
  if (config_.scheme->make_estimation_law) {
    has_estimator_ = true;
    // The estimate the law uses at step 0 (and the real-time fallback): the estimation law's initial one.
    auto estimation = config_.scheme->make_estimation_law(model, config_.gains);
    estimation->initialize(config_.initial_estimate, initial_estimate_);
    nominal_estimate_ = initial_estimate_;
    if (config_.initial_estimate != ctl::InitialEstimate::kNominal)
      estimation->initialize(ctl::InitialEstimate::kNominal, nominal_estimate_);
  }
  estimate_ = initial_estimate_;
  q_ = Eigen::VectorXd::Zero(n_);
  qd_ = q_;
  q_d_ = q_;
  qd_d_ = q_;
  qdd_d_ = q_;
  q_rest_ = q_;
  output_.tau = Eigen::VectorXd::Zero(n_);
  service_state_ = tr::service_state::kRunning;   // ready: the bridge waits for RUNNING peers
  formatText(detail_, "ready: waiting for the bridge's joint_state");
}

ControllerCore::~ControllerCore() = default;

InputResult ControllerCore::onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns) {
  now_ns_ = now_ns;
  InputResult check = checkJointState(m, config_.robot.c_str(), static_cast<std::size_t>(n_), config_.period_s,
                                      config_.lockstep);
  if (!check.accepted()) return check;
  switch (bridge_.offer(writer, now_ns)) {
    case WriterFollower::Decision::kSecondWriter:
      // Shown in the status at once when it begins (then by tick(): no status work per refused sample).
      if (service_state_ != tr::service_state::kDegraded) updateStatus(now_ns);
      return InputResult::make(Verdict::kSecondWriter,
                               "joint_state: a second writer (session %08x, step %lld) while following the bridge "
                               "of session %08x: refused",
                               m.session, static_cast<long long>(m.step), session_);
    case WriterFollower::Decision::kAdopted:
    case WriterFollower::Decision::kFollowed:
      break;
  }
  if (m.session != session_) {
    startSession(m.session);
  } else if (m.step <= state_.step && !config_.lockstep) {
    return InputResult::make(Verdict::kIgnored, "joint_state: step %lld not after %lld", static_cast<long long>(m.step),
                             static_cast<long long>(state_.step));
  }
  state_ = m;
  pending_ = true;
  if (bridge_lost_) {
    bridge_lost_ = false;
    updateStatus(now_ns);
  }
  return InputResult::accept();
}

InputResult ControllerCore::onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns) {
  InputResult check = checkSetpoint(m, config_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return check;
  if (trajectory_.offer(writer, now_ns) == WriterFollower::Decision::kSecondWriter)
    return InputResult::make(Verdict::kSecondWriter,
                             "setpoint: a second writer (session %08x, step %lld) while following another "
                             "trajectory generator: refused",
                             m.session, static_cast<long long>(m.step));
  // Sessions are checked at lookup: setpoints of a new session may arrive before its first joint_state.
  setpoints_->put(m);
  return InputResult::accept();
}

InputResult ControllerCore::onEstimate(const tr::Estimate& m, std::uint64_t writer, std::int64_t now_ns) {
  if (!has_estimator_)
    return InputResult::make(Verdict::kIgnored, "estimate: scheme %s has no estimation law", scheme_->id.c_str());
  InputResult check = checkEstimate(m, config_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return check;
  // After a switch the estimator may still publish a few estimates of the previous scheme: taken when their
  // sizes are the new scheme's (the parameter vector is the same), ignored otherwise.
  const bool previous = previous_scheme_ != scheme_ && m.scheme.view() == previous_scheme_->id;
  if (m.scheme.view() != scheme_->id && !previous)
    return InputResult::make(Verdict::kRejected, "estimate: scheme \"%s\", expected \"%s\"", m.scheme.c_str(),
                             scheme_->id.c_str());
  if (previous && (m.phi_hat.size() != static_cast<std::size_t>(initial_estimate_.phi_hat.size()) ||
                   m.delta_hat.size() != static_cast<std::size_t>(initial_estimate_.delta_hat.size()) ||
                   m.d_hat.size() != static_cast<std::size_t>(initial_estimate_.d_hat.size())))
    return InputResult::make(Verdict::kIgnored, "estimate: of the previous scheme %s (switch in progress)",
                             previous_scheme_->id.c_str());
  if (m.phi_hat.size() != static_cast<std::size_t>(initial_estimate_.phi_hat.size()) ||
      m.delta_hat.size() != static_cast<std::size_t>(initial_estimate_.delta_hat.size()) ||
      m.d_hat.size() != static_cast<std::size_t>(initial_estimate_.d_hat.size()))
    return InputResult::make(Verdict::kRejected,
                             "estimate: sizes phi_hat %zu, delta_hat %zu, d_hat %zu; the scheme's are %lld, %lld, %lld",
                             m.phi_hat.size(), m.delta_hat.size(), m.d_hat.size(),
                             static_cast<long long>(initial_estimate_.phi_hat.size()),
                             static_cast<long long>(initial_estimate_.delta_hat.size()),
                             static_cast<long long>(initial_estimate_.d_hat.size()));
  if (estimator_.offer(writer, now_ns) == WriterFollower::Decision::kSecondWriter)
    return InputResult::make(Verdict::kSecondWriter,
                             "estimate: a second writer (step %lld) while following another estimator: refused",
                             static_cast<long long>(m.step));
  estimates_->put(m);
  return InputResult::accept();
}

void ControllerCore::startSession(std::uint32_t session) {
  session_ = session;
  reset_done_ = false;
  estimate_ = initial_estimate_;
  applied_estimate_step_ = -2;
  steps_without_estimate_ = 0;
  last_state_step_ = -1;
  rest_valid_ = false;
  holding_ = false;
  protective_stops_ = 0;
  state_ = tr::JointState{};
  state_.step = -1;
  status_version_++;
}

bool ControllerCore::lockstepInputsReady() const {
  if (!ofSession(setpoints_->find(state_.step))) return false;
  return !has_estimator_ || state_.step == 0 || state_.step <= estimator_from_step_ ||
         ofSession(estimates_->find(state_.step - 1));
}

void ControllerCore::selectSetpoint(std::int64_t k, std::int64_t& setpoint_step) {
  const tr::Setpoint* sp = ofSession(config_.lockstep ? setpoints_->find(k) : setpoints_->newest());
  if (!sp) return;   // none yet in this session: keep q_d (the measured position after a reset)
  setpoint_step = sp->step;
  const std::int64_t age = config_.lockstep ? 0 : k - sp->step;
  const bool stale = age > config_.stale_setpoint_steps;
  sp->q_d.copyTo(q_d_);
  if (age > 0 && age <= config_.extrapolate_setpoint_steps && !rest_valid_) {
    // Late by a few periods (the trajectory generator was not scheduled in time, or setpoint k is still on its
    // way): the trajectory is smooth, so continue it along its own velocity and acceleration instead of
    // dropping the feed-forward (holding it with zero velocity stepped the torque by kv qd: 2.9 N m on panda
    // after a 3 ms stall).
    const double tau = static_cast<double>(age) * config_.period_s;
    sp->qd_d.copyTo(qd_d_);
    sp->qdd_d.copyTo(qdd_d_);
    q_d_ += tau * qd_d_ + (0.5 * tau * tau) * qdd_d_;
    qd_d_ += tau * qdd_d_;
    holding_ = false;
  } else if (stale) {
    // After a stop or an outage a stale setpoint is where the trajectory was when its stream stopped, not where
    // the robot came to rest; the bridge may re-arm on this very command, so aim at the rest position.
    if (rest_valid_) q_d_ = q_rest_;
    qd_d_.setZero();
    qdd_d_.setZero();
    holding_ = true;
  } else {
    sp->qd_d.copyTo(qd_d_);
    sp->qdd_d.copyTo(qdd_d_);
    holding_ = false;
    rest_valid_ = false;
  }
}

void ControllerCore::selectEstimate(std::int64_t k, std::int64_t& estimate_step, bool& degraded) {
  if (!has_estimator_) return;
  if (config_.lockstep) {
    if (k > 0 && k > estimator_from_step_) copyEstimate(*estimates_->find(k - 1), estimate_);
    estimate_step = k - 1;
    return;
  }
  // The newest estimate of step k-1 or older, at most N periods old (the estimator may already have published
  // estimate k: the contract says k-1).
  const std::int64_t allowed = config_.estimate_deadline_periods;
  const tr::Estimate* e = nullptr;
  for (std::int64_t s = k - 1; s >= k - 1 - allowed && s >= 0 && !e; --s) e = ofSession(estimates_->find(s));
  if (e) {
    if (e->step != applied_estimate_step_) copyEstimate(*e, estimate_);
    applied_estimate_step_ = e->step;
    estimate_step = e->step;
    steps_without_estimate_ = 0;
  } else if (applied_estimate_step_ >= 0 && ++steps_without_estimate_ <= allowed) {
    // None of the last N bridge steps, but the last one is at most N of our steps old: the joint_state stream
    // itself was interrupted (an outage; the estimator does not adapt while the bridge is not ACTIVE either),
    // so it is still the newest knowledge (falling back to the nominal model made the first commands after an
    // outage jump by 8.5 N m on panda with a payload, tests/netns).
    estimate_step = applied_estimate_step_;
  } else if (k > allowed) {
    degraded = true;
    if (applied_estimate_step_ != kNominalStep) estimate_ = nominal_estimate_;
    applied_estimate_step_ = kNominalStep;
  } else {
    estimate_step = -1;   // start-up: the initial estimate
  }
}

bool ControllerCore::step(std::int64_t now_ns, tr::TorqueCommand& command, tr::Diagnostics& diagnostics) {
  if (!pending_ || session_ == 0) return false;
  if (config_.lockstep && !lockstepInputsReady()) return false;
  pending_ = false;
  const std::int64_t k = state_.step;
  state_.q.copyTo(q_);
  state_.qd.copyTo(qd_);
  const bool active = state_.supervisor_state == tr::supervisor::kActive;
  // Real time: while the supervisor does not apply our torques, controller-owned states restart from the
  // measured state, so nothing winds up before ACTIVE resumes.
  if (!config_.lockstep && reset_done_ && !active) law_->reset(q_);
  if (!reset_done_) {
    law_->reset(q_);   // as runClosedLoop does before its loop
    reset_done_ = true;
    q_d_ = q_;
    qd_d_.setZero();
    qdd_d_.setZero();
  }
  // The robot at rest after a protective stop (the bridge counts them) or a gap in joint_state (an outage):
  // remember where, for a stale setpoint below.
  const bool stopped = state_.protective_stops != protective_stops_;
  protective_stops_ = state_.protective_stops;
  if (!config_.lockstep && !rest_valid_ &&
      (!active || stopped || (last_state_step_ >= 0 && k - last_state_step_ > config_.extrapolate_setpoint_steps))) {
    q_rest_ = q_;
    rest_valid_ = true;
  }
  last_state_step_ = k;
  std::int64_t setpoint_step = -1, estimate_step = -1;
  bool degraded = false;
  selectSetpoint(k, setpoint_step);
  selectEstimate(k, estimate_step, degraded);
  if (pending_change_ && (pending_change_->at_step < 0 || k >= pending_change_->at_step)) installChange(k);

  const ctl::ControlInput input{static_cast<long>(k), state_.t, state_.period, q_, qd_, q_d_, qd_d_, qdd_d_,
                                estimate_};
  double v = std::numeric_limits<double>::quiet_NaN();
  if (truth_.model && truth_.phi && truth_.phi->size() == 10 * n_) {
    const ctl::LyapunovInput lyapunov_input{input, *truth_.model, *truth_.data, *truth_.phi};
    v = law_->lyapunov(lyapunov_input);
  }
  law_->compute(input, output_);
  if (blend_left_ > 0) {
    // Bumpless: the torque goes from the last applied one to the new law's along a linear ramp of the offset.
    const double weight = static_cast<double>(blend_left_) / static_cast<double>(blend_total_);
    output_.tau += weight * blend_offset_;
    --blend_left_;
  }
  const bool finite = output_.tau.allFinite();

  command.robot.assign(config_.robot);
  command.controller_id.assign(config_.instance);
  command.strength = config_.strength;
  command.session = session_;
  command.step = k;
  command.state_stamp_ns = state_.stamp_ns;
  command.setpoint_step = setpoint_step;
  command.estimate_step = estimate_step;
  command.q_d.assign(q_d_);
  if (finite) {
    command.tau.assign(output_.tau);
    command.fault = tr::reason::kNone;
  } else {
    // Never a made-up torque: the bridge stops the robot on this fault.
    command.tau.resize(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) command.tau[static_cast<std::size_t>(i)] = 0.0;
    command.fault = tr::reason::kControllerFault;
  }
  command.saturated = output_.saturated;

  diagnostics.robot.assign(config_.robot);
  diagnostics.service.assign(config_.instance);
  diagnostics.session = session_;
  diagnostics.step = k;
  double norm2 = 0.0;
  diagnostics.tracking_error.resize(static_cast<std::size_t>(n_));
  for (int i = 0; i < n_; ++i) {
    const double e = q_d_[i] - q_[i];
    diagnostics.tracking_error[static_cast<std::size_t>(i)] = e;
    norm2 += e * e;
  }
  diagnostics.tracking_error_norm = std::sqrt(norm2);
  diagnostics.lyapunov = v;
  diagnostics.saturated = output_.saturated;
  diagnostics.estimate_age_steps = has_estimator_ ? k - estimate_step : 0;
  last_step_ = k;
  if (degraded != degraded_estimate_ || finite == law_fault_) {
    degraded_estimate_ = degraded;
    law_fault_ = !finite;
    updateStatus(now_ns);
  }
  return true;
}

std::unique_ptr<LawChange> ControllerCore::prepareChange(const ctl::SchemeDefinition& scheme, ctl::ParameterValues gains,
                                                         std::shared_ptr<const rmc::dynamics::Model> model,
                                                         std::int64_t at_step, std::uint64_t tag, std::string what,
                                                         std::string& error) const {
  auto change = std::make_unique<LawChange>();
  change->scheme = &scheme;
  change->gains = std::move(gains);
  change->model = model ? std::move(model) : owned_model_;
  const rmc::dynamics::Model& m = change->model ? *change->model : *model_;
  if (m.dof() != n_) {
    error = "the model has " + std::to_string(m.dof()) + " joints, the controller's " + std::to_string(n_);
    return nullptr;
  }
  change->at_step = at_step;
  change->tag = tag;
  change->what = std::move(what);
  try {
    change->law = scheme.make_control_law(m, change->gains);
    if (scheme.make_estimation_law) {
      change->has_estimator = true;
      auto estimation = scheme.make_estimation_law(m, change->gains);
      estimation->initialize(config_.initial_estimate, change->initial_estimate);
      change->nominal_estimate = change->initial_estimate;
      if (config_.initial_estimate != ctl::InitialEstimate::kNominal)
        estimation->initialize(ctl::InitialEstimate::kNominal, change->nominal_estimate);
    }
  } catch (const std::exception& e) {
    error = std::string("the ") + scheme.id + " law refused its parameters: " + e.what();
    return nullptr;
  }
  change->start_estimate = change->initial_estimate;
  return change;
}

bool ControllerCore::scheduleChange(std::unique_ptr<LawChange> change) {
  if (pending_change_ || !change) return false;
  pending_change_ = std::move(change);
  if (session_ == 0 || state_.step < 0) installChange(-1);
  return true;
}

void ControllerCore::installChange(std::int64_t k) {
  LawChange& c = *pending_change_;
  // The estimate in use, carried over to the new scheme where the members match (no allocation: same sizes).
  carryOverEstimate(estimate_, c.start_estimate);
  std::swap(estimate_, c.start_estimate);
  std::swap(initial_estimate_, c.initial_estimate);
  std::swap(nominal_estimate_, c.nominal_estimate);
  law_.swap(c.law);
  std::swap(gains_, c.gains);
  previous_scheme_ = scheme_;
  scheme_ = c.scheme;
  const bool had_estimator = has_estimator_;
  has_estimator_ = c.has_estimator;
  if (has_estimator_ && !had_estimator) estimator_from_step_ = k;
  if (c.model) {
    owned_model_.swap(c.model);
    model_ = owned_model_.get();
  }
  // The new law starts from the measured state; the torque blends from the last one applied (the bridge's
  // tau_measured of this joint_state: the torque over [t_{k-1}, t_k)), when our torques were being applied.
  if (k >= 0) law_->reset(q_);
  blend_left_ = 0;
  if (k >= 0 && state_.supervisor_state == tr::supervisor::kActive &&
      state_.tau_measured.size() == static_cast<std::size_t>(n_)) {
    const ctl::ControlInput input{static_cast<long>(k), state_.t, state_.period, q_, qd_, q_d_, qd_d_, qdd_d_,
                                  estimate_};
    // The offset is measured on the new law's torque at this step, with this step's setpoint and estimate.
    law_->compute(input, output_);
    law_->reset(q_);
    for (int i = 0; i < n_; ++i)
      blend_offset_[i] = state_.tau_measured[static_cast<std::size_t>(i)] - output_.tau[i];
    blend_total_ = std::max<std::int64_t>(1, std::llround(config_.blend_s / std::max(1e-6, state_.period)));
    blend_left_ = blend_offset_.allFinite() ? blend_total_ : 0;
  }
  retired_change_ = std::move(pending_change_);
  applied_tag_ = retired_change_->tag;
  applied_step_ = k;
  applied_ = true;
  status_version_++;
  updateStatus(now_ns_);
}

bool ControllerCore::takeApplied(std::uint64_t& tag, std::int64_t& step) {
  if (!applied_) return false;
  applied_ = false;
  tag = applied_tag_;
  step = applied_step_;
  if (retired_change_) last_change_ = retired_change_->what;
  retired_change_.reset();
  return true;
}

void ControllerCore::tick(std::int64_t now_ns) {
  now_ns_ = now_ns;
  if (config_.lockstep || session_ == 0) return;
  if (!bridge_lost_ && now_ns - bridge_.lastSampleNs() > config_.bridge_timeout_ns) {
    bridge_lost_ = true;
    pending_ = false;
  }
  updateStatus(now_ns);   // also clears the second-writer warning once it has gone quiet
}

void ControllerCore::updateStatus(std::int64_t now_ns) {
  const std::uint8_t before = service_state_;
  const tr::Text previous = detail_;
  if (bridge_lost_) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "no joint_state from the bridge for %lld ms (session %08x, last step %lld): not commanding",
               static_cast<long long>(config_.bridge_timeout_ns / 1'000'000), session_,
               static_cast<long long>(state_.step));
  } else if (law_fault_) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "the %s law's torque is not finite at step %lld: commanding a stop (controller fault)",
               scheme_->id.c_str(), static_cast<long long>(last_step_));
  } else if (degraded_estimate_) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "estimate missing or older than its deadline: using the nominal model");
  } else if (bridge_.secondWriterActive(now_ns)) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "a second joint_state writer (writer %016llx) is refused: another bridge or a rogue "
                        "participant on the domain (counted in samples_rejected); following session %08x",
               static_cast<unsigned long long>(bridge_.reportedSecondWriter(now_ns)), session_);
  } else if (trajectory_.secondWriterActive(now_ns)) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "a second setpoint writer (writer %016llx) is refused: another trajectory generator or a "
                        "rogue participant on the domain (counted in samples_rejected); following writer %016llx",
               static_cast<unsigned long long>(trajectory_.reportedSecondWriter(now_ns)),
               static_cast<unsigned long long>(trajectory_.writer()));
  } else if (estimator_.secondWriterActive(now_ns)) {
    service_state_ = tr::service_state::kDegraded;
    formatText(detail_, "a second estimate writer (writer %016llx) is refused: another estimator or a rogue "
                        "participant on the domain (counted in samples_rejected); following writer %016llx",
               static_cast<unsigned long long>(estimator_.reportedSecondWriter(now_ns)),
               static_cast<unsigned long long>(estimator_.writer()));
  } else {
    service_state_ = tr::service_state::kRunning;
    if (applied_step_ >= 0 || !last_change_.empty())
      formatText(detail_, "running %s, strength %d, following bridge session %08x; last change at step %lld",
                 scheme_->id.c_str(), config_.strength, session_, static_cast<long long>(applied_step_));
    else
      formatText(detail_, "running %s, strength %d, following bridge session %08x", scheme_->id.c_str(),
                 config_.strength, session_);
  }
  if (service_state_ != before || !(detail_ == previous)) ++status_version_;
}

}  // namespace rmc::core
