// Scenario files of `rmc sim` (YAML): robot, plant (payload, friction, disturbance, initial state),
// trajectory, controller (scheme id and its gains) and estimator. docs/sim.md documents every key.
//
// Loading validates everything and reports ALL problems at once in one ScenarioError, each naming the key
// path
// ("plant.payload.mass: expected a number >= 0, got \"heavy\""). The scheme's gains are validated by
// rmc::control::resolveParameters against the scheme's ParameterSchema under the path "controller".
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/safety/black_box.hpp"
#include "rmc/safety/safety_settings.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/trajectory.hpp"

namespace rmc::sim {

class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(std::vector<std::string> errors);
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

struct PayloadSpec {
  bool present = false;
  std::string link;
  double mass = 0.0;                                  // [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the link's frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM, link-frame axes [kg m^2]
};

struct Scenario {
  std::string source;           // the scenario file ("<string>" when loaded from text)
  std::string robot_path;       // resolved (absolute) URDF path of the controller's model
  std::string plant_urdf_path;  // resolved URDF path of the plant (default: robot_path)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  double rate_hz = 1000.0;
  double duration_s = 0.0;

  PayloadSpec payload;
  Eigen::VectorXd viscous_friction, coulomb_friction;  // per joint
  Eigen::VectorXd disturbance_torque;                  // per joint, constant from disturbance_start_s on
  double disturbance_start_s = 0.0;
  Eigen::VectorXd initial_q, initial_qd;
  PlantEngineKind plant_engine = PlantEngineKind::kRmc;  // plant.engine: which engine integrates the plant

  TrajectorySpec trajectory;

  const rmc::control::SchemeDefinition* scheme = nullptr;
  rmc::control::ParameterValues gains;  // every parameter of the scheme's schema, defaults filled in
  rmc::control::InitialEstimate initial_estimate = rmc::control::InitialEstimate::kNominal;

  // The `safety:` section (rmc/safety/safety_settings.hpp), with the robot URDF's <safety_controller> soft
  // limits. The bridge and `rmc sim` apply the same settings (makeSupervisorConfig).
  rmc::safety::SafetySettings safety;

  rmc::dynamics::Model controller_model;  // what the control and estimation laws know
  rmc::dynamics::Model plant_model;       // what is simulated (payload added)
  std::vector<std::string> warnings;      // URDF loader warnings, prefixed with the key (robot / plant.urdf)

  long steps() const;  // round(duration_s * rate_hz)
};

struct ScenarioOptions {
  // `key.path=value` overrides applied to the YAML tree before validation (the value is parsed as YAML).
  std::vector<std::string> overrides;
  // Extra schemes accepted besides the registry's (tests use this to run a law of their own).
  std::vector<const rmc::control::SchemeDefinition*> extra_schemes;
};

// Throws ScenarioError listing every problem.
Scenario loadScenarioFile(const std::string& path, const ScenarioOptions& options = {});
// `base_directory`: where relative URDF paths are looked up first (then the current directory).
Scenario loadScenarioString(const std::string& yaml,
                            const std::string& base_directory,
                            const ScenarioOptions& options = {},
                            const std::string& source_name = "<string>");

// The pieces of a run, built from a scenario.
Plant makePlant(const Scenario& scenario);  // reset to initial_q, initial_qd
Trajectory makeTrajectory(const Scenario& scenario);
ClosedLoopOptions closedLoopOptions(const Scenario& scenario);
// The plant's parameters in the regressor's body order (10 n), for the Lyapunov functions.
Eigen::VectorXd truePlantParameters(const Scenario& scenario);

// The supervisor's configuration for this scenario: the bridge's defaults (rmc::safety::
// bridgeSupervisorDefaults at 1 / rate_hz) and the scenario's `safety:` settings. `rmc sim` uses
// lockstep = true.
rmc::safety::SupervisorConfig makeSupervisorConfig(const Scenario& scenario, bool lockstep = true);

struct RunOptions {
  bool supervised = true;                     // false: the loop without the supervisor (runClosedLoop)
  SupervisedLoopHooks hooks;                  // test hooks of the supervised loop
  rmc::safety::BlackBox* black_box = nullptr;   // attached to the supervisor when given
};

// Builds the scheme's control (and estimation) law from the scenario and runs the closed loop, with the
// safety supervisor between the law and the plant (runSupervisedLoop) unless options.supervised is false.
// The factories' configuration-time checks throw std::exception with their message.
RunRecord runScenario(const Scenario& scenario);
RunRecord runScenario(const Scenario& scenario, const RunOptions& options);

}  // namespace rmc::sim
