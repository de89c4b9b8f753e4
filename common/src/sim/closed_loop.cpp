#include "rmc/sim/closed_loop.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <limits>

#include "rmc/transport/messages.hpp"

namespace rmc::sim {

namespace {
// A plant whose state is no longer finite (gravity, payload, friction or disturbance of 1e308, an initial state of
// 1e30, ...) ends the run with an error naming the step, the joint and the value, instead of recording NaN.
void requireFiniteState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const rmc::dynamics::Model& model,
                        long k, double t) {
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const bool q_bad = !std::isfinite(q[i]);
    if (!q_bad && std::isfinite(qd[i])) continue;
    char text[320];
    std::snprintf(text, sizeof text,
                  "the plant's state is not finite at step %ld (t = %.6g s): %s of joint %s is %g; check the "
                  "scenario's gravity, payload, friction, disturbance, initial state and gains for implausible values",
                  k, t, q_bad ? "q" : "qd", model.joint_names[static_cast<std::size_t>(i)].c_str(), q_bad ? q[i] : qd[i]);
    throw std::runtime_error(text);
  }
}
// One row of the run record (both loops record the same columns; the supervised loop adds its own).
void appendRow(RunRecord& record, double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
               const Eigen::VectorXd& q_d, const Eigen::VectorXd& qd_d, const Eigen::VectorXd& qdd_d,
               const Eigen::VectorXd& applied, double v, const rmc::control::Estimate& estimate, bool saturated) {
  record.t.push_back(t);
  record.q.push_back(q);
  record.qd.push_back(qd);
  record.q_d.push_back(q_d);
  record.qd_d.push_back(qd_d);
  record.qdd_d.push_back(qdd_d);
  record.tau.push_back(applied);
  record.lyapunov.push_back(v);
  record.phi_hat.push_back(estimate.phi_hat);
  record.delta_hat.push_back(estimate.delta_hat);
  record.d_hat.push_back(estimate.d_hat);
  record.epsilon.push_back(estimate.delta_hat.size() ? estimate.epsilon : std::numeric_limits<double>::quiet_NaN());
  record.saturated.push_back(saturated ? 1 : 0);
}
}  // namespace

RunRecord runClosedLoop(Plant& plant,
                        rmc::control::ControlLaw& law,
                        rmc::control::EstimationLaw* estimator,
                        const SetpointFunction& setpoint,
                        const ClosedLoopOptions& options,
                        const Eigen::VectorXd& phi_true) {
  const int n = plant.model().dof();
  const double dt = 1.0 / options.rate_hz;
  const long steps = std::lround(options.duration_s * options.rate_hz);
  RunRecord record;
  record.dof = n;
  Eigen::VectorXd q_d = Eigen::VectorXd::Zero(n), qd_d = q_d, qdd_d = q_d;
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd q = plant.q(), qd = plant.qd();
  rmc::control::Estimate estimate;
  if (estimator) estimator->initialize(options.initial_estimate, estimate);
  rmc::control::ControlOutput output;
  output.tau = Eigen::VectorXd::Zero(n);
  law.reset(q);
  const bool with_lyapunov = phi_true.size() == 10 * n;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    q = plant.q();
    qd = plant.qd();
    requireFiniteState(q, qd, plant.model(), k, t);
    setpoint(t, q_d, qd_d, qdd_d);
    const rmc::control::ControlInput input{k, t, dt, q, qd, q_d, qd_d, qdd_d, estimate};
    double v = std::numeric_limits<double>::quiet_NaN();
    if (with_lyapunov) {
      const rmc::control::LyapunovInput lyapunov_input{input, plant.model(), plant.data(), phi_true};
      v = law.lyapunov(lyapunov_input);
    }
    law.compute(input, output);
    if (estimator) {
      const rmc::control::EstimationInput estimation{k, t, dt, q, qd, q_d, qd_d, qdd_d, tau_previous};
      estimator->update(estimation, estimate);  // estimate_{k-1} -> estimate_k, after the law has used it
    }
    const Eigen::VectorXd& applied = plant.step(output.tau, dt);
    tau_previous = applied;

    appendRow(record, t, q, qd, q_d, qd_d, qdd_d, applied, v, estimate,
              output.saturated || plant.lastStepClamped());
  }
  return record;
}

}  // namespace rmc::sim

namespace rmc::sim {

namespace sv = rmc::transport::supervisor;

RunRecord runSupervisedLoop(Plant& plant,
                            rmc::control::ControlLaw& law,
                            rmc::control::EstimationLaw* estimator,
                            const SetpointFunction& setpoint,
                            const ClosedLoopOptions& options,
                            const Eigen::VectorXd& phi_true,
                            rmc::safety::SafetySupervisor& supervisor,
                            const SupervisedLoopHooks& hooks) {
  const int n = plant.model().dof();
  const double dt = 1.0 / options.rate_hz;
  const long steps = std::lround(options.duration_s * options.rate_hz);
  RunRecord record;
  record.dof = n;
  Eigen::VectorXd q_d = Eigen::VectorXd::Zero(n), qd_d = q_d, qdd_d = q_d;
  Eigen::VectorXd tau_previous = Eigen::VectorXd::Zero(n), tau_out = tau_previous;
  Eigen::VectorXd q = plant.q(), qd = plant.qd(), q_previous = q;
  Eigen::VectorXd phi_used;
  rmc::control::Estimate estimate;
  if (estimator) estimator->initialize(options.initial_estimate, estimate);
  rmc::control::ControlOutput output;
  output.tau = Eigen::VectorXd::Zero(n);
  law.reset(q);
  supervisor.start(q, 0);
  ProtectiveStopHold hold;
  std::uint8_t seen_previous = supervisor.state();
  const bool with_lyapunov = phi_true.size() == 10 * n;
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * dt;
    q = plant.q();
    qd = plant.qd();
    requireFiniteState(q, qd, plant.model(), k, t);
    const std::uint8_t seen = supervisor.state();        // what joint_state k carries (after cycle k-1)
    if (k > 0) hold.observe(seen_previous, q_previous);  // setpoint k answers joint_state k-1
    setpoint(t, q_d, qd_d, qdd_d);
    hold.apply(q_d, qd_d, qdd_d);
    supervisor.clampSetpoint(q_d, qd_d, qdd_d);
    const bool active = k == 0 || seen == sv::kActive;
    if (!active) law.reset(q);
    const rmc::control::ControlInput input{k, t, dt, q, qd, q_d, qd_d, qdd_d, estimate};
    double v = std::numeric_limits<double>::quiet_NaN();
    if (with_lyapunov) {
      const rmc::control::LyapunovInput lyapunov_input{input, plant.model(), plant.data(), phi_true};
      v = law.lyapunov(lyapunov_input);
    }
    law.compute(input, output);
    phi_used = estimate.phi_hat;  // estimate_{k-1}, the one the law used
    if (estimator && active) {
      const rmc::control::EstimationInput estimation{k, t, dt, q, qd, q_d, qd_d, qdd_d, tau_previous};
      estimator->update(estimation, estimate);
    }
    const Eigen::VectorXd* command = &output.tau;
    if (hooks.drop_command && hooks.drop_command(k)) {
      command = nullptr;
    } else {
      const rmc::safety::CommandCheck check =
          supervisor.checkCommand(output.tau.data(), static_cast<std::size_t>(output.tau.size()));
      if (check.reason != rmc::transport::reason::kNone) {
        supervisor.reject(check, k);
        command = nullptr;
      }
    }
    if (hooks.before_cycle) hooks.before_cycle(k, supervisor);
    rmc::safety::SupervisorInput in;
    in.t = t;
    in.step = k;
    in.q = &q;
    in.qd = &qd;
    in.command = command;
    in.tau_measured = &tau_previous;
    in.q_d = &q_d;
    in.phi_hat = phi_used.size() == 10 * n ? &phi_used : nullptr;
    supervisor.cycle(in, tau_out);
    const Eigen::VectorXd& applied = plant.step(tau_out, dt);
    tau_previous = applied;

    appendRow(record, t, q, qd, q_d, qd_d, qdd_d, applied, v, estimate,
              output.saturated || plant.lastStepClamped() || supervisor.lastCycleClamped());
    record.safety_state.push_back(supervisor.state());
    record.safety_reason.push_back(supervisor.stopReason());
    record.tau_ext.push_back(supervisor.externalTorque());
    seen_previous = seen;
    q_previous = q;
  }
  return record;
}

}  // namespace rmc::sim
