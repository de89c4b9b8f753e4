// Scenario files of `rmc sim` (YAML): a robot (rmc/robot/robot_config.hpp, inline or `robot: FILE.yaml`) plus the
// plant (payload, friction, disturbance, initial state), the trajectory program and the duration. docs/sim.md
// documents every key.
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

#include "rmc/config/config_error.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/robot/robot_config.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/safety/black_box.hpp"
#include "rmc/safety/safety_settings.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/trajectory.hpp"

namespace rmc::sim {

class ScenarioError : public rmc::config::ConfigError {
 public:
  using rmc::config::ConfigError::ConfigError;
};

struct PayloadSpec {
  bool present = false;
  std::string link;
  double mass = 0.0;                                  // [kg]
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // in the link's frame [m]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // about the COM, link-frame axes [kg m^2]
};

// A robot (rmc/robot/robot_config.hpp: model, scheme and gains, estimator, safety, trajectory, driver) plus what
// only a simulation has: the plant, the trajectory program's start and the run length.
struct Scenario : rmc::robot::RobotConfig {
  std::string plant_urdf_path;  // resolved URDF path of the plant (default: robot_path)

  PayloadSpec payload;
  Eigen::VectorXd viscous_friction, coulomb_friction;  // per joint
  Eigen::VectorXd disturbance_torque;                  // per joint, constant from disturbance_start_s on
  double disturbance_start_s = 0.0;
  Eigen::VectorXd initial_q, initial_qd;
  PlantEngineKind plant_engine = PlantEngineKind::kRmc;  // plant.engine: which engine integrates the plant

  rmc::dynamics::Model plant_model;  // what is simulated (payload added)
};

using ScenarioOptions = rmc::robot::RobotOptions;

// rmc sim keeps its run record in memory (about 1.4 kB per step for panda with an adaptive scheme): at most this
// many steps per run (1000 s at 1 kHz, about 1.4 GB). `rmc launch` streams its record and allows 10 000 000
// (services/recorder/recorder.hpp, kMaxRunSteps).
inline constexpr long kMaxSimSteps = 1'000'000;
// "" or why the scenario's run is too long for rmc sim (naming duration_s and rate_hz and what is allowed).
std::string checkSimSteps(const Scenario& scenario);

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

// The supervisor's configuration: rmc::robot::makeSupervisorConfig of the scenario's robot.
using rmc::robot::makeSupervisorConfig;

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
