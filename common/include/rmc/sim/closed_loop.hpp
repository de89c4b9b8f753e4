// The single-process closed loop: plant, control law and estimation law stepped exactly as the distributed
// system steps them (scheme.hpp's timing contract: the control law at step k uses the estimate of step k-1),
// with the bridge's safety supervisor between the control law and the plant (runSupervisedLoop).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

#include "rmc/control/scheme.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/trajectory/protective_stop_hold.hpp"
#include "rmc/trajectory/trajectory.hpp"

namespace rmc::sim {

// Desired q, qd, qdd at time t (rmc/trajectory: the trajectory generator's code, which the services share).
using SetpointFunction = rmc::trajectory::SetpointFunction;
using rmc::trajectory::ProtectiveStopHold;

struct ClosedLoopOptions {
  double rate_hz = 1000.0;
  double duration_s = 1.0;
  rmc::control::InitialEstimate initial_estimate = rmc::control::InitialEstimate::kNominal;
};

// One row per control step k, everything at t_k = k / rate_hz. Estimates are estimate_k (what the estimator
// publishes at step k; the control law of step k used estimate_{k-1}).
struct RunRecord {
  int dof = 0;
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q, qd, q_d, qd_d, qdd_d, tau;  // tau: applied torque over [t_k, t_k+1)
  std::vector<double> lyapunov;                               // NaN where the scheme has none
  std::vector<Eigen::VectorXd> phi_hat, delta_hat, d_hat;     // empty vectors where unused
  std::vector<double> epsilon;
  std::vector<int> saturated;  // law saturation, supervisor or plant clamp
  // Supervised runs: the supervisor's state and SafetySupervisor::stopReason() after cycle k (the state whose
  // torque law made tau_k; in `rmc launch`, joint_state k+1 carries them), and its momentum observer's
  // estimate of the external torques at step k [N m]. Empty for unsupervised runs.
  std::vector<std::uint8_t> safety_state;
  std::vector<std::uint16_t> safety_reason;
  std::vector<Eigen::VectorXd> tau_ext;
  std::size_t size() const { return t.size(); }
};

// Runs the loop from the plant's current state. `phi_true` (10 n, the plant's parameters in the controller's
// body structure) is only used for the Lyapunov function; pass an empty vector to skip V.
RunRecord runClosedLoop(Plant& plant,
                        rmc::control::ControlLaw& law,
                        rmc::control::EstimationLaw* estimator,
                        const SetpointFunction& setpoint,
                        const ClosedLoopOptions& options,
                        const Eigen::VectorXd& phi_true);

// Test hooks of the supervised loop (an operator request, a controller that falls silent). Both are optional.
struct SupervisedLoopHooks {
  // Called at step k after the control law and before the supervisor's cycle, e.g. supervisor.requestStop(k).
  std::function<void(long k, rmc::safety::SafetySupervisor& supervisor)> before_cycle;
  // True: the control law's command of step k does not reach the supervisor (a command timeout).
  std::function<bool(long k)> drop_command;
};

// runClosedLoop with `supervisor` (started here at the plant's state) between the control law and the plant,
// as the lockstep bridge runs it at t_k = k / rate_hz. Per step k, mirroring the services:
//   - the setpoint of step k answers the joint_state of step k-1: ProtectiveStopHold sees the supervisor
//   state
//     and q of step k-1; then SafetySupervisor::clampSetpoint();
//   - while the supervisor is not ACTIVE (joint_state k's state; step 0 excepted: the start-up HOLD that the
//     first command ends) the control law restarts from the measured state (reset) and the estimator is
//     frozen;
//   - the command goes through checkCommand() (reject() when it fails) and SafetySupervisor::cycle() with the
//     applied torque of the previous period, the setpoint and the estimate the law used (phi_hat);
//   - the plant integrates the supervisor's torque.
// Without a stop, q, qd, tau and every estimate equal runClosedLoop's bit for bit.
RunRecord runSupervisedLoop(Plant& plant,
                            rmc::control::ControlLaw& law,
                            rmc::control::EstimationLaw* estimator,
                            const SetpointFunction& setpoint,
                            const ClosedLoopOptions& options,
                            const Eigen::VectorXd& phi_true,
                            rmc::safety::SafetySupervisor& supervisor,
                            const SupervisedLoopHooks& hooks = {});

}  // namespace rmc::sim
