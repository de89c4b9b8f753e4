// The dynamics estimator's logic, without transport (injected clock). Per joint_state k of the followed bridge:
//   estimate_k = update(estimate_{k-1}, joint_state k, setpoint k, tau_measured of joint_state k)
// Lockstep: once setpoint k is there. Real time: at once; without setpoint k, or while the bridge's supervisor is
// not ACTIVE (the torques are the supervisor's, not the scheme's: adapting on them would corrupt the estimate),
// the estimate freezes (nothing published) and the status says DEGRADED with the reason, until both are back.
// A new bridge session restarts the estimate from its initial value.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "rmc/control/scheme.hpp"
#include "rmc/core/input_check.hpp"
#include "rmc/core/step_buffer.hpp"
#include "rmc/core/writer_follower.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::core {

struct EstimatorCoreConfig {
  const rmc::dynamics::Model* model = nullptr;
  const rmc::control::SchemeDefinition* scheme = nullptr;   // must have an estimation law
  rmc::control::ParameterValues gains;
  rmc::control::InitialEstimate initial_estimate = rmc::control::InitialEstimate::kNominal;
  bool lockstep = false;
  std::string robot;
  double period_s = 1e-3;
  std::int64_t input_timeout_ns = 2'000'000;   // joint_state / setpoint missing past this: freeze (2 T)
  std::int64_t bridge_timeout_ns = 50'000'000; // a second bridge writer is adopted after this silence
};

// A change of the estimation law (`rmc param set`, `rmc switch`, `rmc payload`), prepared off the loop and
// installed by step() at the first step >= at_step: the estimate carries over what the two schemes share
// (carryOverEstimate). A scheme without an estimation law leaves the estimator idle (nothing published).
struct EstimationChange {
  const rmc::control::SchemeDefinition* scheme = nullptr;
  rmc::control::ParameterValues gains;
  std::shared_ptr<const rmc::dynamics::Model> model;
  std::int64_t at_step = -1;
  std::uint64_t tag = 0;
  std::unique_ptr<rmc::control::EstimationLaw> law;   // null: idle
  rmc::control::Estimate start_estimate;
};

class EstimatorCore {
 public:
  explicit EstimatorCore(EstimatorCoreConfig config);   // throws std::invalid_argument without an estimation law
  ~EstimatorCore();

  InputResult onJointState(const tr::JointState& m, std::uint64_t writer, std::int64_t now_ns);
  InputResult onSetpoint(const tr::Setpoint& m, std::uint64_t writer, std::int64_t now_ns);
  // The estimate of the pending joint_state (lockstep: of the next step, in order), when it can be computed.
  // True when `out` was filled; call again until false.
  bool step(std::int64_t now_ns, tr::Estimate& out);
  void tick(std::int64_t now_ns);   // input watchdogs; a second joint_state / setpoint writer: DEGRADED, naming it

  std::uint8_t state() const { return state_; }
  const tr::Text& detail() const { return detail_; }
  std::uint64_t statusVersion() const { return status_version_; }
  std::uint32_t session() const { return session_; }
  std::int64_t lastStep() const { return last_step_; }
  bool frozen() const { return frozen_; }
  const rmc::control::Estimate& estimate() const { return estimate_; }

  // Live changes (see EstimationChange). prepareChange: nullptr with `error` when the factory refuses.
  std::unique_ptr<EstimationChange> prepareChange(const rmc::control::SchemeDefinition& scheme,
                                                  rmc::control::ParameterValues gains,
                                                  std::shared_ptr<const rmc::dynamics::Model> model,
                                                  std::int64_t at_step, std::uint64_t tag, std::string& error) const;
  bool scheduleChange(std::unique_ptr<EstimationChange> change);   // false while another is pending
  bool changePending() const { return static_cast<bool>(pending_change_); }
  bool takeApplied(std::uint64_t& tag, std::int64_t& step);
  const rmc::control::SchemeDefinition& scheme() const { return *scheme_; }
  const rmc::control::ParameterValues& gains() const { return gains_; }
  const rmc::dynamics::Model& model() const { return *model_; }
  bool idle() const { return !law_; }

 private:
  void freeze(const char* reason);
  void installChange(std::int64_t k);
  void setState(std::uint8_t state);
  void setDetailState(std::uint8_t state);   // a new detail (not a second writer's) and state
  void noteSecondWriters(std::int64_t now_ns);

  EstimatorCoreConfig config_;
  int n_;
  const rmc::control::SchemeDefinition* scheme_ = nullptr;
  rmc::control::ParameterValues gains_;
  std::shared_ptr<const rmc::dynamics::Model> owned_model_;
  const rmc::dynamics::Model* model_ = nullptr;
  std::unique_ptr<rmc::control::EstimationLaw> law_;
  std::unique_ptr<EstimationChange> pending_change_, retired_change_;
  std::uint64_t applied_tag_ = 0;
  std::int64_t applied_step_ = -1;
  bool applied_ = false;
  rmc::control::Estimate estimate_;
  Eigen::VectorXd q_, qd_, q_d_, qd_d_, qdd_d_, tau_;
  tr::JointState state_in_{};
  std::unique_ptr<StepBuffer<tr::Setpoint>> setpoints_;
  std::unique_ptr<StepBuffer<tr::JointState>> states_;   // lockstep: states not yet estimated
  WriterFollower bridge_, trajectory_;
  std::int64_t last_setpoint_ns_ = 0;
  std::uint32_t session_ = 0;
  std::int64_t last_step_ = -1;
  bool pending_ = false, frozen_ = false;
  std::uint8_t state_ = 0;
  tr::Text detail_;
  std::uint64_t status_version_ = 0;
  const char* second_writer_topic_ = nullptr;   // the second writer the status names (null: none)
  std::uint64_t second_writer_shown_ = 0;
};

}  // namespace rmc::core
