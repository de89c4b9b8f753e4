#include "recorder/recorder.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "rmc/config/yaml_check.hpp"
#include "rmc/core/controller_core.hpp"
#include "rmc/core/input_check.hpp"
#include "rmc/core/writer_follower.hpp"
#include "rmc/dynamics/data.hpp"

namespace rmc::services {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaxChangesKept = 64;

std::string formatted(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string formatted(const char* format, ...) {
  char text[512];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof text, format, arguments);
  va_end(arguments);
  return text;
}

std::string numberText(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

// The supervisor columns of the run record (safety_state, safety_reason, tau_ext), where the record has them:
// rmc::sim::RunRecord gains them with the supervised `rmc sim` (safety branch); until then there is nothing
// to fill. Row k carries joint_state k+1's values: the state after cycle k, whose torque law made tau_k.
template <class Record>
void appendSupervisorColumns(Record& record, const tr::JointState& next, int n) {
  if constexpr (requires {
                  record.safety_state;
                  record.safety_reason;
                  record.tau_ext;
                }) {
    record.safety_state.push_back(next.supervisor_state);
    record.safety_reason.push_back(next.safety_reason);
    Eigen::VectorXd tau_ext = Eigen::VectorXd::Constant(n, kNaN);
    if (next.tau_ext.size() == static_cast<std::size_t>(n)) next.tau_ext.copyTo(tau_ext);
    record.tau_ext.push_back(tau_ext);
  } else {
    (void)record, (void)next, (void)n;
  }
}

}  // namespace

RecorderSetup makeRecorderSetup(const CommonOptions& options) {
  RecorderSetup setup;
  std::vector<std::string> errors;
  bool loaded = false;
  if (options.scenario.empty()) {
    errors.push_back("the recorder needs a scenario (its plant is the truth of the record's V column); --robot " +
                     options.robot_file + " is a robot file without a plant");
  } else {
    try {
      setup.scenario = rmc::sim::loadScenarioFile(options.scenario, rmc::sim::ScenarioOptions{options.sets, {}});
      loaded = true;
    } catch (const rmc::sim::ScenarioError& e) {
      for (const std::string& line : e.errors()) errors.push_back(options.scenario + ": " + line);
    } catch (const std::exception& e) {
      errors.push_back(options.scenario + ": " + e.what());
    }
  }
  try {
    static_cast<ServiceSetup&>(setup) =
        makeServiceSetup(options, tr::role::kRecorder, {}, loaded ? &setup.scenario : nullptr);
  } catch (const std::exception& e) {
    // Every problem once: the robot's are in both lists when the scenario did not load.
    std::istringstream lines(e.what());
    for (std::string line; std::getline(lines, line);)
      if (std::find(errors.begin(), errors.end(), line) == errors.end()) errors.push_back(line);
  }
  if (!errors.empty()) throw std::runtime_error(rmc::config::joined(errors, "\n"));
  return setup;
}

std::string checkRunBounds(const ServiceSetup& setup, const std::string& duration_source) {
  const double rate = setup.robot_config.rate_hz;
  const std::string run = "the run: " + duration_source + " at rate_hz " + numberText(rate) + " Hz is " +
                          std::to_string(setup.steps) + " steps";
  if (setup.steps < 1)
    return run + ": expected at least 1 step (a duration of at least one period, " + numberText(1.0 / rate) +
           " s)";
  if (setup.steps > kMaxRunSteps)
    return run + ": expected at most " + std::to_string(kMaxRunSteps) +
           " steps per run (rmc launch bounds the work of a run); shorten the duration or lower rate_hz";
  if (setup.mode == tr::Mode::kRealTime && rate > kMaxRealTimeRateHz)
    return "rate_hz: " + numberText(rate) + " Hz in real time: expected at most " +
           numberText(kMaxRealTimeRateHz) +
           " Hz (each step is a DDS round trip through three processes, 100 us or more); lower rate_hz, or "
           "run --lockstep";
  return {};
}

// ---- the window
// -------------------------------------------------------------------------------------------------

struct RecordAssembler::Slot {
  std::int64_t state_step = -1, setpoint_step = -1, estimate_step = -1, command_step = -1;
  std::int32_t command_strength = -1;
  tr::JointState state;
  tr::Setpoint setpoint;
  tr::Estimate estimate;
  tr::TorqueCommand command;
  void clear() { state_step = setpoint_step = estimate_step = command_step = -1; }
};

struct RecordAssembler::Window {
  std::vector<Slot> slots;
  Slot& at(std::int64_t step) { return slots[static_cast<std::size_t>(step) % slots.size()]; }
  std::int64_t size() const { return static_cast<std::int64_t>(slots.size()); }
  rmc::core::WriterFollower trajectory, estimator;  // one writer per topic (a restarted one is adopted)
  // One writer per controller id, as the bridge binds them: the first writer heard of an id; another writer
  // with that id is refused while the bound one commanded within the takeover time (in the bridge's steps).
  struct CommandBinding {
    tr::Name id;
    std::uint64_t writer = 0;
    std::int64_t last_step = 0;  // the newest joint_state step when it was last heard
  };
  std::array<CommandBinding, 16> bindings{};
  std::size_t binding_count = 0;
  std::int64_t newest_state = -1;  // the newest joint_state step of the followed bridge
};

// V against the plant's truth, computed here, where the truth is (the controller never has it): a shadow of
// the controller's core, fed the samples the controller used in the order it used them (setpoint k, estimate
// k-1, joint_state k), evaluates the scheme's Lyapunov function before each step exactly as `rmc sim` does.
// Lockstep: bit for bit the controller's law; real time: from the recorded samples.
struct RecordAssembler::Shadow {
  Eigen::VectorXd phi_true;
  rmc::dynamics::Data truth_data;
  std::unique_ptr<rmc::core::ControllerCore> core;
  tr::TorqueCommand command;
  tr::Diagnostics diagnostics;
  std::int64_t replay_ns = 0;
  tr::Estimate previous_estimate;  // the estimate of step head-1 (its slot may be reused already)
  std::int64_t previous_estimate_step = -2;
  rmc::control::Estimate last_estimate;  // the newest estimate up to the row's step (NaN before the first)
  explicit Shadow(const RecorderSetup& setup)
      : phi_true(rmc::sim::truePlantParameters(setup.scenario)), truth_data(setup.scenario.plant_model) {}
};

RecordAssembler::RecordAssembler(const RecorderSetup& setup, std::ostream* csv, RecorderOptions options)
    : setup_(setup),
      csv_(csv),
      options_(std::move(options)),
      n_(setup.scenario.controller_model.dof()),
      steps_(setup.steps),
      lockstep_(setup.mode == tr::Mode::kLockstep),
      has_estimator_(static_cast<bool>(setup.scenario.scheme->make_estimation_law)),
      window_(std::make_unique<Window>()),
      shadow_(std::make_unique<Shadow>(setup)),
      chunk_(std::make_unique<rmc::sim::RunRecord>()) {
  if (steps_ < 1 || steps_ > kMaxRunSteps)
    throw std::invalid_argument("recorder: " + std::to_string(steps_) + " steps: expected 1.." +
                                std::to_string(kMaxRunSteps));
  // Slots for a row k and its next state k+1, at least; no more than the run needs.
  const std::size_t window = std::max<std::size_t>(
      2, std::min<std::size_t>(options_.window_steps, static_cast<std::size_t>(steps_) + 2));
  window_->slots.resize(window);
  options_.chunk_rows = std::max<std::size_t>(1, options_.chunk_rows);
  command_takeover_steps_ = std::max<std::int64_t>(
      1, std::llround(std::max(0.0, options_.command_takeover_s) / std::max(1e-9, setup.period_s)));
  chunk_->dof = n_;

  rmc::core::ControllerCoreConfig config;
  config.model = &setup.scenario.controller_model;
  config.scheme = setup.scenario.scheme;
  config.gains = setup.scenario.gains;
  config.initial_estimate = setup.scenario.initial_estimate;
  config.lockstep = lockstep_;
  config.robot = setup.robot;
  config.period_s = setup.period_s;
  config.estimate_deadline_periods = setup.qos_settings.estimate_deadline_periods;
  config.bridge_timeout_ns = std::numeric_limits<std::int64_t>::max() / 4;  // no loss in replay
  shadow_->core = std::make_unique<rmc::core::ControllerCore>(
      config,
      rmc::core::LyapunovTruth{&setup.scenario.plant_model, &shadow_->truth_data, &shadow_->phi_true});
  if (has_estimator_) {
    // The estimate columns have the scheme's sizes from the first row on: NaN until an estimate arrives.
    auto estimation =
        setup.scenario.scheme->make_estimation_law(setup.scenario.controller_model, setup.scenario.gains);
    estimation->initialize(setup.scenario.initial_estimate, shadow_->last_estimate);
    shadow_->last_estimate.phi_hat.setConstant(kNaN);
    shadow_->last_estimate.delta_hat.setConstant(kNaN);
    shadow_->last_estimate.d_hat.setConstant(kNaN);
    shadow_->last_estimate.epsilon = kNaN;
  }
}

RecordAssembler::~RecordAssembler() = default;

void RecordAssembler::refuse(const std::string& why) {
  if (refused_++ == 0) first_refusal_ = why;
}

// The slot of `step` for a sample of `topic`, or null (ignored: already written, or no row's). A step beyond
// the window moves the window on: the oldest rows are written with what they have.
RecordAssembler::Slot* RecordAssembler::slotFor(std::int64_t step, const char* topic) {
  if (finished_ || step < head_) {
    ++late_;
    return nullptr;
  }
  // Beyond the last row's inputs (joint_state `steps` is the state after the last step): what the services
  // answer to the last state (setpoint steps+1, torque_command steps) is no row's; not an error.
  if (step > steps_ || (step == steps_ && std::string_view(topic) != "joint_state")) {
    ++late_;
    return nullptr;
  }
  if (step >= head_ + window_->size()) advance(step - window_->size() + 1, true);
  if (step > newest_) newest_ = step;
  return &window_->at(step);
}

void RecordAssembler::adoptSession(std::uint32_t session, std::uint64_t writer) {
  session_ = session;
  bridge_writer_ = writer;
  // Inputs that arrived before the first joint_state were kept by step: drop those of another session.
  for (Slot& s : window_->slots) {
    if (s.setpoint_step >= 0 && s.setpoint.session != session) s.setpoint_step = -1;
    if (s.estimate_step >= 0 && s.estimate.session != session) s.estimate_step = -1;
    if (s.command_step >= 0 && s.command.session != session) s.command_step = -1;
  }
}

void RecordAssembler::onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t /*now_ns*/) {
  const rmc::core::InputResult check =
      rmc::core::checkJointState(m, setup_.robot.c_str(), static_cast<std::size_t>(n_), setup_.period_s,
                                   lockstep_);
  if (!check.accepted()) return refuse(check.why.str());
  if (session_ == 0) {
    adoptSession(m.session, writer);
  } else if (writer != bridge_writer_ || m.session != session_) {
    return refuse(
        formatted("joint_state: session %08x, step %lld of %s while recording the bridge of session %08x",
                  m.session, static_cast<long long>(m.step),
                  writer != bridge_writer_ ? "a second writer" : "the followed writer", session_));
  }
  window_->newest_state = std::max(window_->newest_state, m.step);
  Slot* slot = slotFor(m.step, "joint_state");
  if (!slot) return;
  slot->state = m;
  slot->state_step = m.step;
  emitReady();
}

void RecordAssembler::onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns) {
  const rmc::core::InputResult check =
      rmc::core::checkSetpoint(m, setup_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return refuse(check.why.str());
  if (session_ != 0 && m.session != session_)
    return refuse(formatted("setpoint: session %08x, expected %08x", m.session, session_));
  if (window_->trajectory.offer(writer, now_ns) == rmc::core::WriterFollower::Decision::kSecondWriter)
    return refuse(
        formatted("setpoint: a second writer (step %lld) while following another trajectory generator",
                  static_cast<long long>(m.step)));
  Slot* slot = slotFor(m.step, "setpoint");
  if (!slot) return;
  slot->setpoint = m;
  slot->setpoint_step = m.step;
  emitReady();
}

void RecordAssembler::onEstimate(const tr::Estimate& m, std::uint64_t writer, std::int64_t now_ns) {
  if (!has_estimator_)
    return refuse("estimate: the scheme " + setup_.scenario.scheme->id + " has no estimation law");
  const rmc::core::InputResult check =
      rmc::core::checkEstimate(m, setup_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return refuse(check.why.str());
  const rmc::control::Estimate& sizes = shadow_->last_estimate;
  if (m.scheme.view() != setup_.scenario.scheme->id ||
      m.phi_hat.size() != static_cast<std::size_t>(sizes.phi_hat.size()) ||
      m.delta_hat.size() != static_cast<std::size_t>(sizes.delta_hat.size()) ||
      m.d_hat.size() != static_cast<std::size_t>(sizes.d_hat.size()))
    return refuse(formatted(
        "estimate: scheme \"%s\" with sizes phi_hat %zu, delta_hat %zu, d_hat %zu; expected \"%s\" "
        "with %lld, %lld, %lld",
        m.scheme.c_str(), m.phi_hat.size(), m.delta_hat.size(), m.d_hat.size(),
        setup_.scenario.scheme->id.c_str(), static_cast<long long>(sizes.phi_hat.size()),
        static_cast<long long>(sizes.delta_hat.size()), static_cast<long long>(sizes.d_hat.size())));
  if (m.step < 0)
    return refuse(formatted("estimate.step: %lld, expected >= 0", static_cast<long long>(m.step)));
  if (session_ != 0 && m.session != session_)
    return refuse(formatted("estimate: session %08x, expected %08x", m.session, session_));
  if (window_->estimator.offer(writer, now_ns) == rmc::core::WriterFollower::Decision::kSecondWriter)
    return refuse(formatted("estimate: a second writer (step %lld) while following another estimator",
                            static_cast<long long>(m.step)));
  Slot* slot = slotFor(m.step, "estimate");
  if (!slot) return;
  slot->estimate = m;
  slot->estimate_step = m.step;
  emitReady();
}

void RecordAssembler::onCommand(const tr::TorqueCommand& m,
                                std::uint64_t writer,
                                std::int64_t /*now_ns*/) {
  // The configured ids, one writer per id (as the bridge), and the strength say which command counts.
  const rmc::core::InputResult check =
      rmc::core::checkTorqueCommand(m, setup_.robot.c_str(), static_cast<std::size_t>(n_));
  if (!check.accepted()) return refuse(check.why.str());
  if (m.tau.size() != static_cast<std::size_t>(n_))
    return refuse(formatted("torque_command.tau: %zu values, expected %d", m.tau.size(), n_));
  for (std::size_t i = 0; i < m.tau.size(); ++i)
    if (!std::isfinite(m.tau[i])) return refuse(formatted("torque_command.tau[%zu]: not finite", i));
  if (!options_.controllers.empty() && std::find(options_.controllers.begin(), options_.controllers.end(),
                                                 m.controller_id.view()) == options_.controllers.end())
    return refuse(formatted("torque_command: controller id \"%s\" is not one of this launch's controllers",
                            m.controller_id.c_str()));
  if (m.step < 0)
    return refuse(formatted("torque_command.step: %lld, expected >= 0", static_cast<long long>(m.step)));
  if (session_ != 0 && m.session != session_)
    return refuse(formatted("torque_command: session %08x, expected %08x", m.session, session_));
  // The command the bridge applied: the bridge binds each controller id to the first writer it heard and
  // refuses a second writer with that id (a rogue claiming a configured id with a higher strength), so the
  // record does the same (joint_state does not say which writer commanded). Time is the bridge's steps (the
  // newest joint_state), not this process's clock: a recorder that polls late does not hand the id to a rogue.
  const std::int64_t clock = std::max<std::int64_t>(0, window_->newest_state);
  Window::CommandBinding* binding = nullptr;
  for (std::size_t i = 0; i < window_->binding_count; ++i)
    if (window_->bindings[i].id == m.controller_id) binding = &window_->bindings[i];
  if (!binding) {
    if (window_->binding_count == window_->bindings.size())
      return refuse(formatted("torque_command: controller id \"%s\": more than %zu controller ids in one run",
                              m.controller_id.c_str(), window_->bindings.size()));
    binding = &window_->bindings[window_->binding_count++];
    binding->id = m.controller_id;
    binding->writer = writer;
  } else if (binding->writer != writer) {
    if (clock - binding->last_step <= command_takeover_steps_)
      return refuse(formatted("torque_command: a second writer (writer %016llx) uses the controller id \"%s\" of "
                              "writer %016llx (refused, as the bridge refuses it)",
                              static_cast<unsigned long long>(writer), m.controller_id.c_str(),
                              static_cast<unsigned long long>(binding->writer)));
    binding->writer = writer;  // the controller restarted (its id silent for the takeover time)
  }
  binding->last_step = clock;
  Slot* slot = slotFor(m.step, "torque_command");
  if (!slot) return;
  // Hot standby: the bridge applies the strongest controller that answered a step.
  if (slot->command_step == m.step && slot->command_strength >= m.strength) return;
  slot->command = m;
  slot->command_step = m.step;
  slot->command_strength = m.strength;
  emitReady();
}

// Writes every row at the head of the window that is complete (in step order).
void RecordAssembler::emitReady() {
  advance(steps_, false);
}

// Moves the head up to `until` (exclusive), writing row by row. Without `force` it stops at the first row
// that is not complete; with it, rows are written with what they have (and a row without its two states is a
// gap).
void RecordAssembler::advance(std::int64_t until, bool force) {
  until = std::min<std::int64_t>(until, steps_);
  Shadow& shadow = *shadow_;
  while (head_ < until) {
    const std::int64_t k = head_;
    Slot& slot = window_->at(k);
    const Slot& next = window_->at(k + 1);
    const bool have_state = slot.state_step == k, have_next = next.state_step == k + 1;
    const bool have_setpoint = slot.setpoint_step == k, have_command = slot.command_step == k;
    const bool have_estimate = has_estimator_ && slot.estimate_step == k;
    const bool complete =
        have_state && have_next && have_setpoint && have_command && (!has_estimator_ || have_estimate);
    if (!complete && !force) return;
    if (!complete && lockstep_ && first_missing_.empty()) {
      first_missing_ = !have_state      ? "joint_state " + std::to_string(k)
                       : !have_next     ? "joint_state " + std::to_string(k + 1)
                       : !have_setpoint ? "setpoint " + std::to_string(k)
                       : !have_command  ? "torque_command " + std::to_string(k)
                                        : "estimate " + std::to_string(k);
    }
    if (have_estimate) copyEstimate(slot.estimate, shadow.last_estimate);
    double lyapunov = kNaN;
    if (have_state) {
      shadow.replay_ns += static_cast<std::int64_t>(setup_.period_s * 1e9);
      if (have_setpoint) shadow.core->onSetpoint(slot.setpoint, 1, shadow.replay_ns);
      if (has_estimator_ && k > 0 && shadow.previous_estimate_step == k - 1)
        shadow.core->onEstimate(shadow.previous_estimate, 1, shadow.replay_ns);
      shadow.core->onJointState(slot.state, 1, shadow.replay_ns);
      if (shadow.core->step(shadow.replay_ns, shadow.command, shadow.diagnostics))
        lyapunov = shadow.diagnostics.lyapunov;
    }
    if (have_estimate) {
      shadow.previous_estimate = slot.estimate;
      shadow.previous_estimate_step = k;
    }
    if (have_state && have_next) writeRow(k, slot, next, lyapunov);
    slot.clear();  // the next state (slot k+1) stays for its own row
    ++head_;
  }
}

void RecordAssembler::writeRow(std::int64_t k, const Slot& slot, const Slot& next, double lyapunov) {
  rmc::sim::RunRecord& r = *chunk_;
  const tr::JointState& state = slot.state;
  const bool have_setpoint = slot.setpoint_step == k, have_command = slot.command_step == k;
  Eigen::VectorXd v;
  r.t.push_back(state.t);
  state.q.copyTo(v);
  r.q.push_back(v);
  const Eigen::VectorXd q = v;
  state.qd.copyTo(v);
  r.qd.push_back(v);
  Eigen::VectorXd q_d = Eigen::VectorXd::Constant(n_, kNaN);
  if (have_setpoint) {
    slot.setpoint.q_d.copyTo(q_d);
    r.q_d.push_back(q_d);
    slot.setpoint.qd_d.copyTo(v);
    r.qd_d.push_back(v);
    slot.setpoint.qdd_d.copyTo(v);
    r.qdd_d.push_back(v);
  } else {
    r.q_d.push_back(q_d);
    r.qd_d.push_back(q_d);
    r.qdd_d.push_back(q_d);
  }
  next.state.tau_measured.copyTo(v);
  r.tau.push_back(v);
  const Eigen::VectorXd tau = v;
  r.lyapunov.push_back(lyapunov);
  const rmc::control::Estimate& e = shadow_->last_estimate;  // empty vectors for a scheme without estimator
  r.phi_hat.push_back(e.phi_hat);
  r.delta_hat.push_back(e.delta_hat);
  r.d_hat.push_back(e.d_hat);
  r.epsilon.push_back(e.delta_hat.size() ? e.epsilon : kNaN);
  const bool saturated = (have_command && slot.command.saturated) || next.state.tau_clamped;
  r.saturated.push_back(saturated ? 1 : 0);
  appendSupervisorColumns(r, next.state, n_);

  // The summary of `rmc sim` (summarizeRunRecord), over the rows with a setpoint (a tracking error).
  ++rows_;
  summary_.steps = rows_;
  if (have_setpoint) {
    double error = (q_d - q).norm();
    if (std::isnan(error)) error = std::numeric_limits<double>::infinity();
    summary_.max_error = std::max(summary_.max_error, error);
    sum_squares_ += error * error;
    summary_.final_error = error;
    ++error_rows_;
    summary_.rms_error = std::sqrt(sum_squares_ / static_cast<double>(error_rows_));
  }
  if (saturated) ++summary_.saturated_steps;
  for (Eigen::Index i = 0; i < tau.size(); ++i)
    if (std::isfinite(tau[i])) summary_.max_abs_tau = std::max(summary_.max_abs_tau, std::fabs(tau[i]));

  // What the supervisor did, as the record's safety_state shows it.
  const std::uint8_t supervisor = next.state.supervisor_state;
  if (last_supervisor_ != 0xff && supervisor != last_supervisor_) {
    if (changes_.size() < kMaxChangesKept)
      changes_.push_back({k, last_supervisor_, supervisor, next.state.safety_reason});
    ++change_count_;
  }
  last_supervisor_ = supervisor;

  if (r.size() >= options_.chunk_rows) flushChunk();
}

// Appends the chunk's rows to the CSV (the header once) and starts a new chunk.
void RecordAssembler::flushChunk() {
  rmc::sim::RunRecord& r = *chunk_;
  if (csv_ && (r.size() > 0 || !header_written_)) {
    std::ostringstream text;
    rmc::sim::writeRunRecordCsv(text, r);
    const std::string block = text.str();
    if (header_written_) {
      const std::size_t end_of_header = block.find('\n');
      *csv_ << std::string_view(block).substr(end_of_header == std::string::npos ? block.size()
                                                                                 : end_of_header + 1);
    } else {
      // An empty first chunk has the header of a record without estimate columns: only write it at the end.
      if (r.size() == 0 && !finished_) return;
      *csv_ << block;
      header_written_ = true;
    }
  }
  const int dof = r.dof;
  r = rmc::sim::RunRecord{};
  r.dof = dof;
}

void RecordAssembler::finish() {
  if (finished_) return;
  advance(steps_, true);
  finished_ = true;
  flushChunk();
  if (csv_) csv_->flush();
}

bool RecordAssembler::complete() const {
  return rows_ == static_cast<std::size_t>(steps_) && first_missing_.empty();
}

std::string RecordAssembler::incompleteReason() const {
  if (complete()) return {};
  std::string missing = first_missing_;
  if (missing.empty())
    missing = "joint_state " + std::to_string(head_ < steps_ ? head_ : steps_) + " or later";
  return "recorder: the run is incomplete: " + std::to_string(rows_) + " of " + std::to_string(steps_) +
         " rows, first missing sample: " + missing;
}

// ---- the recorder on DDS
// ----------------------------------------------------------------------------------------

namespace {
// The recorder polls every few milliseconds: in real time its readers keep a deep history (best effort, keep
// last 4096) instead of the control loop's keep-last-1, and no deadline (it does not act on gaps).
tr::QosProfile recorderQos(const ServiceSetup& setup, tr::TopicId topic) {
  tr::QosProfile q = setup.qos[topic];
  if (q.history == tr::History::kKeepLast)
    q.depth = std::max(q.depth, static_cast<std::int32_t>(kRecordWindowSteps));
  q.deadline = tr::Nanoseconds(0);
  q.watchdog = tr::Nanoseconds(0);
  return q;
}
}  // namespace

Recorder::Recorder(tr::Participant& participant,
                   const RecorderSetup& setup,
                   std::ostream* csv,
                   RecorderOptions options)
    : setup_(setup),
      status_(participant, setup),
      state_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kJointState)),
      setpoint_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kSetpoint)),
      estimate_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kEstimate)),
      command_sub_(participant, setup.robot, recorderQos(setup, tr::TopicId::kTorqueCommand)),
      assembler_(setup, csv, std::move(options)),
      has_estimator_(static_cast<bool>(setup.scenario.scheme->make_estimation_law)) {}

Recorder::~Recorder() = default;

bool Recorder::inputsMatched() const {
  return state_sub_.matched() >= 1 && setpoint_sub_.matched() >= 1 && command_sub_.matched() >= 1 &&
         (!has_estimator_ || estimate_sub_.matched() >= 1);
}

void Recorder::announce() {
  status_.setState(tr::service_state::kRunning, "recording");
}

void Recorder::poll() {
  const std::int64_t now = tr::monotonicNs();
  std::uint64_t writer = 0;
  // joint_state first: inputs that arrive before the first joint_state are kept by step until its session is
  // known.
  while (state_sub_.take(state_, &writer)) assembler_.onJointState(state_, writer, now);
  while (setpoint_sub_.take(setpoint_, &writer)) assembler_.onSetpoint(setpoint_, writer, now);
  while (estimate_sub_.take(estimate_, &writer)) assembler_.onEstimate(estimate_, writer, now);
  while (command_sub_.take(command_, &writer)) assembler_.onCommand(command_, writer, now);
  status_.publish();
}

void Recorder::finish() {
  if (finished_) return;
  finished_ = true;
  poll();
  assembler_.finish();
  status_.setState(tr::service_state::kExited, "recorded " + std::to_string(assembler_.rows()) + " rows");
  status_.flush();
}

}  // namespace rmc::services
