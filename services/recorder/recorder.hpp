// The recorder: assembles the run record of `rmc sim` (same rows, same columns) from the topics of a
// distributed run. Row k: t, q, qd of joint_state k; q_d, qd_d, qdd_d of setpoint k; tau = tau_measured of
// joint_state k+1 (the torque applied over [t_k, t_k+1)); V_k against the plant's truth (computed here by a
// shadow of the controller's core: the truth never reaches the controller); the estimate of step k;
// saturated = torque_command k saturated || joint_state k+1 tau_clamped.
//
// @system recorder (inside `rmc launch`)
//   in  joint_state, setpoint, estimate, torque_command (the mode's QoS; lockstep: reliable keep all)
//   out status (role recorder, instance "recorder")
#pragma once

#include <memory>
#include <vector>

#include "common/service.hpp"
#include "rmc/sim/closed_loop.hpp"

namespace rmc::services {

class Recorder {
 public:
  Recorder(tr::Participant& participant, const ServiceSetup& setup);
  ~Recorder();
  // Every input reader has discovered its writer. A volatile reader that discovers a writer late does not get
  // the samples written before (Cyclone starts it at the writer's current sample), so the recorder announces
  // itself only then: the lockstep bridge waits for that announcement before step 0.
  bool inputsMatched() const;
  void announce();                 // status RUNNING (the lockstep bridge waits for it)
  void poll();                     // takes everything that arrived
  bool complete() const;           // every row of the run is there (lockstep: required)
  std::size_t rows() const;        // rows assembled so far (consecutive from 0)
  std::uint32_t session() const { return session_; }
  // The record: lockstep: rows 0..steps-1 (throws std::runtime_error naming the first missing sample if
  // incomplete); real time: every step whose state, next state, setpoint and command arrived.
  rmc::sim::RunRecord record() const;
  void finish();                   // status EXITED

 private:
  struct Storage;
  const ServiceSetup& setup_;
  StatusReporter status_;
  tr::Subscriber<tr::TopicId::kJointState> state_sub_;
  tr::Subscriber<tr::TopicId::kSetpoint> setpoint_sub_;
  tr::Subscriber<tr::TopicId::kEstimate> estimate_sub_;
  tr::Subscriber<tr::TopicId::kTorqueCommand> command_sub_;
  std::unique_ptr<Storage> storage_;
  std::uint32_t session_ = 0;
  bool has_estimator_ = false;
};

}  // namespace rmc::services
