// A control scheme of the chapter = a control law (torque from state, setpoint and the latest estimate) plus,
// where the chapter has one, an estimation law (parameter adaptation phi_hat, bound estimates delta_hat and
// epsilon, disturbance estimate d_hat). The two are kept apart because they run in different processes: the
// estimation law in the dynamics-estimator service, the control law in the torque controller.
//
// Timing contract (identical in `rmc sim` and the distributed system):
//   step k:  controller:  tau_k = law(q_k, qd_k, setpoint_k, estimate_{k-1})      (estimate_{-1}: the initial one)
//            estimator:   estimate_k = update(estimate_{k-1}, q_k, qd_k, setpoint_k, tau_{k-1})
// so the two work in parallel on the same joint_state k. Controller-owned integrated states (the PID integral,
// the filter state xi, K(s) filter states) live in the ControlLaw; estimates live in Estimate.
//
// Hot path: compute(), update() and lyapunov() must not allocate. Construct everything in the factories.
// The symbols, equations, corrections and defaults are specified in docs/control-laws.md.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "rmc/control/parameters.hpp"
#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::control {

// What the estimator publishes (later the `estimate` topic). Unused members stay empty.
struct Estimate {
  long step = -1;                  // control step this estimate belongs to (-1: initial estimate)
  Eigen::VectorXd phi_hat;         // 10 n inertial parameters, regressor column order (adaptive schemes)
  Eigen::VectorXd delta_hat;       // bound estimates, e.g. [delta0, delta1, delta2] (adaptive_robust)
  double epsilon = 0.0;            // epsilon of (90) (adaptive_robust)
  Eigen::VectorXd d_hat;           // disturbance estimate per joint [N m] (dob, nonlinear_dob)
};

struct ControlInput {
  long step = 0;
  double t = 0.0;                  // [s]
  double dt = 1e-3;                // control period T [s]
  const Eigen::VectorXd& q;        // measured joint state k
  const Eigen::VectorXd& qd;
  const Eigen::VectorXd& q_d;      // setpoint k
  const Eigen::VectorXd& qd_d;
  const Eigen::VectorXd& qdd_d;
  const Estimate& estimate;        // estimate_{k-1}
};

struct ControlOutput {
  Eigen::VectorXd tau;             // applied (clipped) torque, size n (the caller sizes it once)
  bool saturated = false;          // any joint clipped at tau_max (or the law's own saturation active)
};

// Truth for the Lyapunov function: in simulation the plant's model and its parameters (same body structure as
// the controller's model, so phi_tilde = phi_true - phi_hat is meaningful).
struct LyapunovInput {
  const ControlInput& control;
  const rmc::dynamics::Model& true_model;
  rmc::dynamics::Data& true_data;
  const Eigen::VectorXd& phi_true;   // 10 n
};

class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  // Resets controller-owned states (integrators, filters) before a run starting at q0.
  virtual void reset(const Eigen::VectorXd& q0) = 0;
  // tau_k; then advances the controller-owned states to k + 1.
  virtual void compute(const ControlInput& input, ControlOutput& output) = 0;
  // The chapter's Lyapunov function V_k (NaN where the chapter defines none), evaluated on the controller-owned
  // states of step k: the simulator calls it before compute() of the same step.
  virtual double lyapunov(const LyapunovInput& /*input*/) const { return std::numeric_limits<double>::quiet_NaN(); }
};

struct EstimationInput {
  long step = 0;
  double t = 0.0;
  double dt = 1e-3;
  const Eigen::VectorXd& q;
  const Eigen::VectorXd& qd;
  const Eigen::VectorXd& q_d;
  const Eigen::VectorXd& qd_d;
  const Eigen::VectorXd& qdd_d;
  const Eigen::VectorXd& tau_applied;   // torque applied over [t_{k-1}, t_k) (zero at k = 0)
};

enum class InitialEstimate { kNominal, kZero };   // scenario `estimator: {initial: nominal|zero}`

class EstimationLaw {
 public:
  virtual ~EstimationLaw() = default;
  // Sizes every member the scheme uses and sets estimate_{-1}.
  virtual void initialize(InitialEstimate initial, Estimate& estimate) = 0;
  // estimate_k from estimate_{k-1} (in place); sets estimate.step = input.step.
  virtual void update(const EstimationInput& input, Estimate& estimate) = 0;
};

struct SchemeDefinition {
  std::string id;            // config name: pd, pd_gravity, ..., nonlinear_dob
  std::string title;         // "PD with gravity compensation"
  std::string equations;     // "(5)-(8)"
  std::string guarantee;     // what the chapter proves, one sentence (for --help and docs)
  ParameterSchema parameters;   // control and estimation laws alike, declared once
  std::function<std::unique_ptr<ControlLaw>(const rmc::dynamics::Model&, const ParameterValues&)> make_control_law;
  // Empty for schemes without an estimation law.
  std::function<std::unique_ptr<EstimationLaw>(const rmc::dynamics::Model&, const ParameterValues&)>
      make_estimation_law;
};

// Every scheme, in the order of the chapter.
const std::vector<SchemeDefinition>& schemes();
const SchemeDefinition* findScheme(const std::string& id);

// tau <- clip(tau, -tau_max, tau_max) element-wise; returns true if any element was clipped. A non-finite
// element is left as it is (and counts as clipped): whoever applies the torque treats it as a fault (the
// controller commands a stop, the supervisor of `rmc sim` and of the bridge stops the robot). Replacing it with 0
// would let the arm fall under gravity (issue 10: 3998 of 4000 steps at zero torque, exit 0).
bool clipTorque(Eigen::Ref<Eigen::VectorXd> tau, const Eigen::VectorXd& tau_max);

// The default of every `tau_max`: the URDF effort limits, with unknown (0) limits replaced by `fallback`.
Eigen::VectorXd effortLimitsOr(const rmc::dynamics::Model& model, double fallback);

}  // namespace rmc::control
