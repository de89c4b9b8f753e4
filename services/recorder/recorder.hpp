// The recorder: assembles the run record of `rmc sim` (same rows, same columns) from the topics of a
// distributed run. Row k: t, q, qd of joint_state k; q_d, qd_d, qdd_d of setpoint k; tau = tau_measured of
// joint_state k+1 (the torque applied over [t_k, t_k+1)); V_k against the plant's truth (computed here by a
// shadow of the controller's core: the truth never reaches the controller); the estimate of step k;
// saturated = torque_command k saturated || joint_state k+1 tau_clamped.
//
// Rows are streamed: samples wait in a window of at most kRecordWindowSteps steps (message structs of a few
// KB each), and a row leaves the window, in step order, as soon as it is complete or when a newer step needs
// its slot; rows go to the CSV in chunks. Memory does not grow with the length of the run.
//
// What is recorded: only samples that pass the services' own input checks (rmc/core/input_check.hpp: robot,
// sizes, finite, the deployment's period) of the bridge session the recorder follows (the first valid
// joint_state's writer and session; a second joint_state writer, another session, a late or an out-of-range
// step is refused and counted), setpoints of one trajectory generator, estimates of one estimator, commands
// of the configured controller ids, one writer per id as the bridge binds them (a second writer using a
// recorded id is refused; the strongest of a step counts).
//
// Real time, a row for every step whose joint_state k and k+1 arrived (the bridge's steps), whatever else is
// missing (a service died, a sample was lost):
//   t, q, qd, tau, the supervisor's state       always from joint_state (they are the bridge's);
//   q_d, qd_d, qdd_d                            NaN when setpoint k did not arrive;
//   V                                           NaN when the shadow controller could not step;
//   phi_hat, delta_hat, epsilon, d_hat          the newest estimate received up to step k (what the
//   controller
//                                               uses), NaN before the first;
//   saturated                                   joint_state k+1's tau_clamped, or'ed with command k's flag.
// Lockstep: every row 0..steps-1 with every input, or the record is incomplete (an error naming the first
// missing sample).
//
// @system recorder (inside `rmc launch`)
//   in  joint_state, setpoint, estimate, torque_command (the mode's QoS; lockstep: reliable keep all)
//   out status (role recorder, instance "recorder")
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "common/service.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/sim/run_record_csv.hpp"
#include "rmc/sim/scenario.hpp"

namespace rmc::services {

// The recorder's setup: a service's (the scenario's robot sections) plus the whole scenario, whose plant is the
// truth the run record's V column is computed against (only `rmc launch`'s recorder and rmc sim have it).
struct RecorderSetup : ServiceSetup {
  rmc::sim::Scenario scenario;
};
// Loads the scenario once (options.scenario; a robot file has no plant to record against) and the service setup
// from it; throws std::runtime_error with every problem, one per line.
RecorderSetup makeRecorderSetup(const CommonOptions& options);

// Bounds of a distributed run (`rmc launch`, the recorder): the work per run is bounded, and what exceeds
// it is refused before anything starts.
//   kMaxRunSteps: at most 10 000 000 steps per run (2 h 46 min at 1 kHz): the record is streamed. rmc sim, which
//     keeps its record in memory, allows 1 000 000 (rmc::sim::kMaxSimSteps).
//   kMaxRealTimeRateHz: real time at most 10 kHz (every step is a DDS round trip through three processes,
//     100 us or more on a quiet machine; the QoS deadlines are 2 periods).
inline constexpr long kMaxRunSteps = 10'000'000;
inline constexpr double kMaxRealTimeRateHz = 10'000.0;
// Window of the recorder: samples of at most this many steps wait for their row (4 s at 1 kHz, the depth of
// the recorder's readers).
inline constexpr std::size_t kRecordWindowSteps = 4096;

// The run's steps and rate against the bounds above: empty when fine, else the message (what was given, what
// is expected, how to fix it). `duration_source` names where the duration came from (e.g. "--duration 2").
std::string checkRunBounds(const ServiceSetup& setup, const std::string& duration_source);

struct RecorderOptions {
  std::vector<std::string> controllers;  // controller ids whose commands count (empty: any)
  std::size_t window_steps = kRecordWindowSteps;
  std::size_t chunk_rows = 512;  // rows per CSV write
  // A second writer of a controller id is refused while the id's writer was heard within this time of the
  // bridge's steps (the bridge itself adopts a new writer after 50 ms of silence; the recorder polls and may
  // take a batch late, so its window is longer).
  double command_takeover_s = 0.5;
};

// A supervisor state change as the record shows it (safety_state of row `row` = joint_state row+1).
struct SupervisorChange {
  std::int64_t row = 0;
  std::uint8_t from = 0, to = 0;
  std::uint16_t reason = 0;
};

// The recorder's logic without transport: samples in (with the writer and an injected clock), CSV rows out.
// `csv` (may be null: summary only) receives the header and every row; it must outlive the assembler.
class RecordAssembler {
 public:
  RecordAssembler(const RecorderSetup& setup, std::ostream* csv, RecorderOptions options = {});
  ~RecordAssembler();
  RecordAssembler(const RecordAssembler&) = delete;
  RecordAssembler& operator=(const RecordAssembler&) = delete;

  void onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns);
  void onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns);
  void onEstimate(const tr::Estimate& m, std::uint64_t writer, std::int64_t now_ns);
  void onCommand(const tr::TorqueCommand& m, std::uint64_t writer, std::int64_t now_ns);
  // The run is over: every step still in the window becomes a row (or a gap) and the CSV is flushed. Samples
  // that arrive after it are refused.
  void finish();

  std::size_t rows() const { return rows_; }
  bool complete() const;  // every row 0..steps-1 is written (lockstep: required)
  std::string incompleteReason()
      const;  // why not complete (names the first missing sample), empty if complete
  const rmc::sim::RunSummary& summary() const { return summary_; }  // over the rows with a setpoint
  std::uint32_t session() const { return session_; }
  std::uint64_t refused() const { return refused_; }  // samples refused (invalid, rogue, other session)
  const std::string& firstRefusal() const { return first_refusal_; }
  std::uint64_t late() const { return late_; }  // samples of a step already written or of no row (ignored)
  const std::vector<SupervisorChange>& supervisorChanges() const { return changes_; }  // at most 64 kept
  std::uint64_t supervisorChangeCount() const { return change_count_; }

 private:
  struct Window;
  struct Shadow;
  struct Slot;
  Slot* slotFor(std::int64_t step, const char* topic);
  void refuse(const std::string& why);
  void adoptSession(std::uint32_t session, std::uint64_t writer);
  void emitReady();
  void advance(std::int64_t until, bool force);
  void writeRow(std::int64_t k, const Slot& slot, const Slot& next, double lyapunov);
  void flushChunk();

  const RecorderSetup& setup_;
  std::ostream* csv_;
  RecorderOptions options_;
  int n_ = 0;
  long steps_ = 0;
  bool lockstep_ = false, has_estimator_ = false, finished_ = false;
  std::unique_ptr<Window> window_;
  std::unique_ptr<Shadow> shadow_;
  std::unique_ptr<rmc::sim::RunRecord> chunk_;
  bool header_written_ = false;
  std::int64_t head_ = 0;     // the oldest step not yet written
  std::int64_t newest_ = -1;  // the newest step with a sample in the window
  std::size_t rows_ = 0;
  std::string first_missing_;  // lockstep: the first missing sample of a skipped row
  std::uint32_t session_ = 0;
  std::uint64_t bridge_writer_ = 0;
  std::int64_t command_takeover_steps_ = 500;
  std::uint64_t refused_ = 0, late_ = 0;
  std::string first_refusal_;
  std::vector<SupervisorChange> changes_;
  std::uint64_t change_count_ = 0;
  std::uint8_t last_supervisor_ = 0xff;
  rmc::sim::RunSummary summary_;
  double sum_squares_ = 0.0;
  std::size_t error_rows_ = 0;
};

class Recorder {
 public:
  Recorder(tr::Participant& participant,
           const RecorderSetup& setup,
           std::ostream* csv = nullptr,
           RecorderOptions options = {});
  ~Recorder();
  // Every input reader has discovered its writer. A volatile reader that discovers a writer late does not get
  // the samples written before (Cyclone starts it at the writer's current sample), so the recorder announces
  // itself only then: the lockstep bridge waits for that announcement before step 0.
  bool inputsMatched() const;
  void announce();  // status RUNNING (the lockstep bridge waits for it)
  void poll();      // takes everything that arrived, writes the rows that are complete
  bool complete() const { return assembler_.complete(); }
  std::size_t rows() const { return assembler_.rows(); }  // rows written so far
  std::uint32_t session() const { return assembler_.session(); }
  const RecordAssembler& assembler() const { return assembler_; }
  // The run is over: the last samples are taken, every pending row written; status EXITED "recorded N rows".
  void finish();

 private:
  const RecorderSetup& setup_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kSetpoint> setpoint_sub_;
  tr::Subscriber<tr::TopicId::kEstimate> estimate_sub_;
  tr::Subscriber<tr::TopicId::kTorqueCommand> command_sub_;
  RecordAssembler assembler_;
  bool has_estimator_ = false;
  bool finished_ = false;
  tr::JointState state_;
  tr::Setpoint setpoint_;
  tr::Estimate estimate_;
  tr::TorqueCommand command_;
};

}  // namespace rmc::services
