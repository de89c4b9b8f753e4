// Plant engine "mujoco": MuJoCo 2.2 (Debian's libmujoco-dev) compiles the plant's URDF and integrates it with
// its own RK4. MuJoCo shares no code with rmc's dynamics (its own URDF parser, composite-rigid-body mass
// matrix, recursive Newton-Euler bias forces, sparse LDL solve), so the same scheme run on both engines
// checks the scheme, and rmc's dynamics, against an independent model of the same robot.
//
// How rmc's plant semantics are mapped (docs/sim.md "Plant engines"):
// - Model: the URDF text with <visual>/<collision> removed, compiled with fusestatic="false" (every link
//   keeps its body and name) and inertiafromgeom="false" (inertias only from <inertial>, as rmc), every
//   <inertial> rewritten in its principal axes (MuJoCo's own diagonalisation stops at ~1e-6 rad). The payload
//   is a link "rmc_payload" welded to its link at the COM by a fixed joint (its inertia about the COM, link
//   axes).
// - After compiling: gravity from the model, integrator RK4 with timestep = period / substeps, every
//   constraint disabled (no contacts: the URDFs have no collision geometry; no joint limits: the safety
//   supervisor, not the plant, enforces them), and per joint limited = 0, stiffness = damping = frictionloss
//   = armature = 0 (MuJoCo's URDF import reads <dynamics damping/friction>, which rmc's plant ignores).
// - Torque: the clamped torque in qfrc_applied, held over the period (zero-order hold).
// - Friction and disturbance: added to qfrc_passive by MuJoCo's passive-force callback (mjcb_passive) at
//   every RK4 stage, with rmc's formula d(t) - (viscous qd + coulomb tanh(qd / coulomb_velocity)) at the
//   stage's time and velocity. qfrc_applied would hold them constant over a sub-step; MuJoCo's own damping
//   would give the viscous part exactly but its frictionloss is a constraint-based dry friction, another
//   model.
// - Stage times: d->time is set to t + s h before sub-step s, so the disturbance step switches at the same
//   RK4 stage as with engine rmc.
// - A state MuJoCo rejects (NaN, or above 1e10) makes q and qd NaN, as a diverged rmc plant: MuJoCo would
//   otherwise reset it to the initial pose.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "rmc/dynamics/model.hpp"
#include "rmc/sim/plant.hpp"

struct mjModel_;
struct mjData_;

namespace rmc::sim {

class MujocoPlantEngine final : public PlantEngine {
 public:
  // `options` with every per-joint vector sized (Plant's constructor does it). Throws std::invalid_argument
  // naming the URDF and the MuJoCo compiler's message, a joint that differs from `model`, or a total moving
  // mass that differs from `model`'s (a payload given to one and not the other).
  MujocoPlantEngine(const rmc::dynamics::Model& model, const PlantOptions& options);
  MujocoPlantEngine(const MujocoPlantEngine& other);
  MujocoPlantEngine& operator=(const MujocoPlantEngine&) = delete;
  ~MujocoPlantEngine() override;

  PlantEngineKind kind() const override { return PlantEngineKind::kMujoco; }
  std::unique_ptr<PlantEngine> clone() const override;
  void advance(
      double t, double dt, const Eigen::VectorXd& applied, Eigen::VectorXd& q, Eigen::VectorXd& qd) override;

  // MuJoCo's own quantities at a state, in rmc's joint order (tests compare them with rmc's dynamics): the
  // joint-space inertia M(q), the bias C(q, qd) qd + g(q), the rigid-body inverse dynamics M qdd + C qd + g
  // (mj_inverse, without friction and disturbance), and the kinetic and potential energy.
  Eigen::MatrixXd massMatrix(const Eigen::VectorXd& q);
  Eigen::VectorXd bias(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  Eigen::VectorXd inverseDynamics(const Eigen::VectorXd& q,
                                  const Eigen::VectorXd& qd,
                                  const Eigen::VectorXd& qdd);
  double kineticEnergy(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  double potentialEnergy(const Eigen::VectorXd& q);

  // The URDF text MuJoCo compiled (after the edits above) and the compiled model.
  const std::string& compiledUrdf() const { return urdf_text_; }
  const mjModel_* mujocoModel() const { return mj_model_; }
  // mj_versionString(), e.g. "2.2.2".
  static std::string version();

  // Called by the passive-force callback: friction and disturbance at the current stage.
  void addPlantForces(const mjModel_* m, mjData_* d) const;

 private:
  void setState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

  PlantOptions options_;
  std::string urdf_text_;
  mjModel_* mj_model_ = nullptr;
  mjData_* mj_data_ = nullptr;
  Eigen::VectorXi qpos_address_, dof_address_;  // rmc joint i -> MuJoCo qpos / dof index
};

}  // namespace rmc::sim
