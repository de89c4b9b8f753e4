// The simulated robot: the URDF rigid-body dynamics integrated with RK4 sub-steps under a zero-order-hold
// torque, plus friction and an input disturbance that the controller's model does not know.
//   M(q) qdd + C(q, qd) qd + g(q) = clamp(tau) + d(t) - tau_friction(qd)
//
// Two engines integrate the same equation (PlantOptions::engine, docs/sim.md "Plant engines"):
// - rmc: our articulated-body algorithm (ABA) with RK4 sub-steps (the plant as it always was);
// - mujoco: MuJoCo 2.2 compiles the same URDF and integrates it with its own RK4. It shares no code with
//   rmc's dynamics, so a run on it checks every scheme against an independent model of the robot.
// The Plant does the parts that are the same for both: the effort clamp, the clock and the torque hold.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::sim {

enum class PlantEngineKind { kRmc, kMujoco };

// "rmc" / "mujoco".
const char* plantEngineName(PlantEngineKind kind);
// The kind named `name`, or nullopt.
std::optional<PlantEngineKind> plantEngineFromName(std::string_view name);
// "rmc, mujoco": the accepted names, for error messages.
const char* plantEngineNames();
// False for mujoco when rmc was built without MuJoCo (libmujoco-dev not found at configure time).
bool plantEngineAvailable(PlantEngineKind kind);

// A payload as a body of its own (engine mujoco). The rmc engine needs none: its model already carries the
// payload (rmc::dynamics::addInertiaToFrame, see makePlant).
struct PlantPayload {
  std::string link;                                   // a moving link of the URDF
  double mass = 0.0;                                  // [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the link's frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM, link-frame axes [kg m^2]
};

struct PlantOptions {
  Eigen::VectorXd viscous_friction;  // per joint [N m s/rad]; empty = 0
  // Per joint [N m]; empty = 0. Smoothed: coulomb tanh(qd / coulomb_velocity).
  Eigen::VectorXd coulomb_friction;
  // [rad/s], keeps the ODE smooth enough for RK4 while coulomb / coulomb_velocity / M_ii times the sub-step
  // stays below ~2.8 (larger: the stick phases are stiff, docs/sim.md "Plant engines").
  double coulomb_velocity = 1e-3;
  Eigen::VectorXd disturbance_torque;  // per joint [N m], constant from disturbance_start_s on; empty = 0
  double disturbance_start_s = 0.0;
  Eigen::VectorXd effort_limits;  // per joint [N m]; empty = the model's (unknown = no clamp)
  int substeps = 4;               // RK4 steps per control period

  PlantEngineKind engine = PlantEngineKind::kRmc;
  // Engine mujoco only. MuJoCo compiles this URDF (empty: the model's source file) and welds `payload` to its
  // link as a body. The model given to the Plant must be the same robot with the same payload merged in (the
  // Lyapunov functions use it): the MuJoCo engine checks the joints and the total moving mass.
  std::string urdf_path;
  std::optional<PlantPayload> payload;
};

// How one engine advances the state over a control period. Implementations: rmc_plant_engine.hpp,
// mujoco_plant_engine.hpp.
class PlantEngine {
 public:
  virtual ~PlantEngine() = default;
  virtual PlantEngineKind kind() const = 0;
  virtual std::unique_ptr<PlantEngine> clone() const = 0;
  // Advances (q, qd) from time t by dt with `applied` held (zero-order hold), adding the options' friction
  // and disturbance wherever the integrator evaluates the dynamics. No allocation.
  virtual void advance(
      double t, double dt, const Eigen::VectorXd& applied, Eigen::VectorXd& q, Eigen::VectorXd& qd) = 0;
};

class Plant {
 public:
  // Throws std::invalid_argument on wrong sizes, and (engine mujoco) when MuJoCo cannot compile the URDF or
  // its robot differs from `model` (the message names the URDF, the joint or the link).
  Plant(rmc::dynamics::Model model, PlantOptions options);
  Plant(const Plant& other);
  Plant& operator=(const Plant& other);
  Plant(Plant&&) noexcept = default;
  Plant& operator=(Plant&&) noexcept = default;
  ~Plant();

  void reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  // Advances by dt with tau held; returns the torque actually applied (after the effort clamp). No
  // allocation.
  const Eigen::VectorXd& step(const Eigen::VectorXd& tau, double dt);

  const Eigen::VectorXd& q() const { return q_; }
  const Eigen::VectorXd& qd() const { return qd_; }
  double time() const { return time_; }
  bool lastStepClamped() const { return clamped_; }
  // rmc's model of the plant (with the payload), whichever engine integrates it: the Lyapunov functions and
  // truePlantParameters use it.
  const rmc::dynamics::Model& model() const { return model_; }
  rmc::dynamics::Data& data() { return data_; }
  const Eigen::VectorXd& disturbanceAt(double t);  // d(t)
  PlantEngineKind engineKind() const { return engine_->kind(); }
  PlantEngine& engine() { return *engine_; }

 private:
  rmc::dynamics::Model model_;
  rmc::dynamics::Data data_;
  PlantOptions options_;
  std::unique_ptr<PlantEngine> engine_;
  Eigen::VectorXd q_, qd_, applied_, disturbance_;
  double time_ = 0.0;
  bool clamped_ = false;
};

}  // namespace rmc::sim
