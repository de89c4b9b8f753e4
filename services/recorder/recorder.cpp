#include "recorder/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "rmc/core/controller_core.hpp"
#include "rmc/dynamics/data.hpp"

namespace rmc::services {

struct Recorder::Storage {
  std::vector<tr::JointState> states;
  std::vector<tr::Setpoint> setpoints;
  std::vector<tr::Estimate> estimates;
  std::vector<tr::TorqueCommand> commands;
  std::vector<char> have_state, have_setpoint, have_estimate, have_command;
  tr::JointState state;
  tr::Setpoint setpoint;
  tr::Estimate estimate;
  tr::TorqueCommand command;
};

namespace {
// The recorder polls every few milliseconds: in real time its readers keep a deep history (best effort, keep
// last 4096) instead of the control loop's keep-last-1, and no deadline (it does not act on gaps).
tr::QosProfile recorderQos(const ServiceSetup& setup, tr::TopicId topic) {
  tr::QosProfile q = setup.qos[topic];
  if (q.history == tr::History::kKeepLast) q.depth = std::max(q.depth, 4096);
  q.deadline = tr::Nanoseconds(0);
  q.watchdog = tr::Nanoseconds(0);
  return q;
}
}  // namespace

Recorder::Recorder(tr::Participant& participant, const ServiceSetup& setup)
    : setup_(setup),
      status_(participant, setup),
      state_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kJointState)),
      setpoint_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kSetpoint)),
      estimate_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kEstimate)),
      command_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kTorqueCommand)),
      storage_(std::make_unique<Storage>()),
      has_estimator_(static_cast<bool>(setup.scenario.scheme->make_estimation_law)) {
  const std::size_t n = static_cast<std::size_t>(setup.steps) + 1;
  Storage& s = *storage_;
  s.states.resize(n);
  s.setpoints.resize(n);
  s.estimates.resize(n);
  s.commands.resize(n);
  s.have_state.assign(n, 0);
  s.have_setpoint.assign(n, 0);
  s.have_estimate.assign(n, 0);
  s.have_command.assign(n, 0);
}

Recorder::~Recorder() = default;

bool Recorder::inputsMatched() const {
  return state_sub_.matched() >= 1 && setpoint_sub_.matched() >= 1 && command_sub_.matched() >= 1 &&
         (!has_estimator_ || estimate_sub_.matched() >= 1);
}

void Recorder::announce() { status_.setState(tr::service_state::kRunning, "recording"); }

void Recorder::finish() {
  status_.setState(tr::service_state::kExited, "recorded " + std::to_string(rows()) + " rows");
  status_.flush();
}

namespace {
// Index of a sample's step in the storage, or -1 when out of range / of another robot or session.
template <class Message>
long slot(const Message& m, const std::string& robot, std::uint32_t session, std::size_t size) {
  if (m.robot.view() != robot || m.session != session) return -1;
  if (m.step < 0 || static_cast<std::size_t>(m.step) >= size) return -1;
  return static_cast<long>(m.step);
}
}  // namespace

void Recorder::poll() {
  Storage& s = *storage_;
  const std::size_t n = s.states.size();
  while (state_sub_.take(s.state)) {
    if (s.state.robot.view() != setup_.robot) continue;
    if (session_ == 0) session_ = s.state.session;   // the first bridge session seen is the run
    const long k = slot(s.state, setup_.robot, session_, n);
    if (k < 0) continue;
    s.states[static_cast<std::size_t>(k)] = s.state;
    s.have_state[static_cast<std::size_t>(k)] = 1;
  }
  // Inputs can arrive before the first joint_state reaches us: keep them by session once it is known.
  auto drain = [&](auto& subscriber, auto& scratch, auto& store, auto& have) {
    while (subscriber.take(scratch)) {
      if (session_ == 0) session_ = scratch.session;
      const long k = slot(scratch, setup_.robot, session_, n);
      if (k < 0) continue;
      store[static_cast<std::size_t>(k)] = scratch;
      have[static_cast<std::size_t>(k)] = 1;
    }
  };
  drain(setpoint_sub_, s.setpoint, s.setpoints, s.have_setpoint);
  drain(estimate_sub_, s.estimate, s.estimates, s.have_estimate);
  drain(command_sub_, s.command, s.commands, s.have_command);
  status_.publish();
}

std::size_t Recorder::rows() const {
  const Storage& s = *storage_;
  std::size_t k = 0;
  const std::size_t steps = static_cast<std::size_t>(setup_.steps);
  while (k < steps && s.have_state[k] && s.have_state[k + 1] && s.have_setpoint[k] && s.have_command[k] &&
         (!has_estimator_ || s.have_estimate[k]))
    ++k;
  return k;
}

bool Recorder::complete() const { return rows() == static_cast<std::size_t>(setup_.steps); }

rmc::sim::RunRecord Recorder::record() const {
  const Storage& s = *storage_;
  const bool lockstep = setup_.mode == tr::Mode::kLockstep;
  if (lockstep && !complete()) {
    const std::size_t k = rows();
    std::string missing;
    if (!s.have_state[k]) missing = "joint_state " + std::to_string(k);
    else if (!s.have_state[k + 1]) missing = "joint_state " + std::to_string(k + 1);
    else if (!s.have_setpoint[k]) missing = "setpoint " + std::to_string(k);
    else if (!s.have_command[k]) missing = "torque_command " + std::to_string(k);
    else missing = "estimate " + std::to_string(k);
    throw std::runtime_error("recorder: the run is incomplete: " + std::to_string(k) + " of " +
                             std::to_string(setup_.steps) + " rows, first missing sample: " + missing);
  }
  rmc::sim::RunRecord r;
  const int dof = setup_.scenario.controller_model.dof();
  r.dof = dof;
  Eigen::VectorXd v;
  rmc::control::Estimate estimate;
  const tr::Estimate* last_estimate = nullptr;
  // V against the plant's truth is computed here, where the truth is (the controller never has it): a shadow of
  // the controller's core, fed the samples the controller used in the order it used them (setpoint k, estimate
  // k-1, joint_state k), evaluates the scheme's Lyapunov function before each step exactly as `rmc sim` does.
  // Lockstep: bit for bit the controller's law; real time: from the recorded samples.
  const Eigen::VectorXd phi_true = rmc::sim::truePlantParameters(setup_.scenario);
  rmc::dynamics::Data truth_data(setup_.scenario.plant_model);
  rmc::core::ControllerCoreConfig shadow_config;
  shadow_config.model = &setup_.scenario.controller_model;
  shadow_config.scheme = setup_.scenario.scheme;
  shadow_config.gains = setup_.scenario.gains;
  shadow_config.initial_estimate = setup_.scenario.initial_estimate;
  shadow_config.lockstep = lockstep;
  shadow_config.robot = setup_.robot;
  shadow_config.period_s = setup_.period_s;
  shadow_config.estimate_deadline_periods = setup_.qos_settings.estimate_deadline_periods;
  shadow_config.bridge_timeout_ns = std::numeric_limits<std::int64_t>::max() / 4;   // no loss in replay
  rmc::core::ControllerCore shadow(shadow_config,
                                   rmc::core::LyapunovTruth{&setup_.scenario.plant_model, &truth_data, &phi_true});
  tr::TorqueCommand shadow_command;
  tr::Diagnostics shadow_diagnostics;
  std::int64_t replay_ns = 0;
  for (std::size_t k = 0; k < static_cast<std::size_t>(setup_.steps); ++k) {
    if (has_estimator_ && s.have_estimate[k]) last_estimate = &s.estimates[k];
    double lyapunov = std::numeric_limits<double>::quiet_NaN();
    if (s.have_state[k]) {
      replay_ns += static_cast<std::int64_t>(setup_.period_s * 1e9);
      if (s.have_setpoint[k]) shadow.onSetpoint(s.setpoints[k], 1, replay_ns);
      if (has_estimator_ && k > 0 && s.have_estimate[k - 1]) shadow.onEstimate(s.estimates[k - 1], 1, replay_ns);
      shadow.onJointState(s.states[k], 1, replay_ns);
      if (shadow.step(replay_ns, shadow_command, shadow_diagnostics)) lyapunov = shadow_diagnostics.lyapunov;
    }
    if (!(s.have_state[k] && s.have_state[k + 1] && s.have_setpoint[k] && s.have_command[k])) continue;
    const tr::JointState& state = s.states[k];
    const tr::JointState& next = s.states[k + 1];
    const tr::Setpoint& sp = s.setpoints[k];
    r.t.push_back(state.t);
    state.q.copyTo(v);
    r.q.push_back(v);
    state.qd.copyTo(v);
    r.qd.push_back(v);
    sp.q_d.copyTo(v);
    r.q_d.push_back(v);
    sp.qd_d.copyTo(v);
    r.qd_d.push_back(v);
    sp.qdd_d.copyTo(v);
    r.qdd_d.push_back(v);
    next.tau_measured.copyTo(v);
    r.tau.push_back(v);
    r.lyapunov.push_back(lyapunov);
    estimate = rmc::control::Estimate{};
    if (last_estimate) copyEstimate(*last_estimate, estimate);
    r.phi_hat.push_back(estimate.phi_hat);
    r.delta_hat.push_back(estimate.delta_hat);
    r.d_hat.push_back(estimate.d_hat);
    r.epsilon.push_back(estimate.delta_hat.size() ? estimate.epsilon : std::numeric_limits<double>::quiet_NaN());
    r.saturated.push_back(s.commands[k].saturated || next.tau_clamped ? 1 : 0);
  }
  return r;
}

}  // namespace rmc::services
