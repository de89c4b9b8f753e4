// A robot configuration: what a deployment on a real arm needs, and nothing of a simulated plant. The URDF
// (with an optional base and tip link), the control rate, the controller's scheme and gains, the estimator, the
// safety supervisor's settings, the trajectory limits (and optionally a trajectory program) and the bridge's
// driver with its options. docs/robot.md documents every key.
//
// A robot file is a scenario without its plant: the same keys with the same meaning (robot, gravity, rate_hz,
// trajectory, controller, estimator, safety) plus `driver`. A scenario (rmc/sim/scenario.hpp) is a robot, given
// inline or as `robot: FILE.yaml`, plus the plant, the trajectory program and the duration.
//
// The services (rmc-controller, rmc-estimator, rmc-trajectory, rmc-bridge) read only this: given a scenario they
// take its robot sections and never look at its plant, which only the sim driver reads. Loading reports every
// problem at once in one rmc::config::ConfigError, each naming the key path.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "rmc/config/config_error.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/safety/safety_settings.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/trajectory/trajectory.hpp"

namespace rmc::robot {

// `driver:` of a robot file: which driver the bridge loads and that driver's own options (passed to it verbatim
// as YAML; the sim driver's are documented in docs/robot.md).
struct DriverSection {
  bool given = false;
  std::string name;          // a plugin name ("sim") or a path to a librmc_driver_*.so
  std::string options_yaml;  // the `options:` map as YAML text ("{}" when none)
};

struct RobotConfig {
  std::string source;      // the robot file or scenario ("<string>" when loaded from text)
  std::string directory;   // the folder its relative paths are resolved in
  std::string robot_path;  // resolved (absolute) URDF path of the controller's model
  std::string base_link, tip_link;  // robot.base / robot.tip (empty: the URDF's root / the whole tree)
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  double rate_hz = 1000.0;
  double duration_s = 0.0;  // a scenario's run length; 0 in a robot file: run until stopped

  // `trajectory:`: a program (hold, quintic, sine, waypoints) is optional in a robot file (without one the
  // trajectory generator holds the measured position until a goal); its limits always apply to goals.
  // trajectory.limits is set whenever the URDF loaded (its velocity limits, trajectory.max_acceleration).
  bool has_trajectory = false;
  rmc::trajectory::TrajectorySpec trajectory;

  const rmc::control::SchemeDefinition* scheme = nullptr;
  rmc::control::ParameterValues gains;  // every parameter of the scheme's schema, defaults filled in
  rmc::control::InitialEstimate initial_estimate = rmc::control::InitialEstimate::kNominal;

  // The `safety:` section (rmc/safety/safety_settings.hpp), with the robot URDF's <safety_controller> soft
  // limits. The bridge and `rmc sim` apply the same settings (makeSupervisorConfig).
  rmc::safety::SafetySettings safety;

  DriverSection driver;

  rmc::dynamics::Model controller_model;  // what the control and estimation laws know
  std::vector<std::string> warnings;      // URDF loader warnings, prefixed with the key

  long steps() const;  // round(duration_s * rate_hz); 0 when the run has no set length
};

struct RobotOptions {
  // `key.path=value` overrides applied to the YAML tree before validation (the value is parsed as YAML).
  std::vector<std::string> overrides;
  // Extra schemes accepted besides the registry's (tests use this to run a law of their own).
  std::vector<const rmc::control::SchemeDefinition*> extra_schemes;
};

// A robot file, or the robot sections of a scenario (its plant is not read): throws rmc::config::ConfigError
// listing every problem.
RobotConfig loadRobotFile(const std::string& path, const RobotOptions& options = {});
RobotConfig loadRobotString(const std::string& yaml, const std::string& base_directory,
                            const RobotOptions& options = {}, const std::string& source_name = "<string>");

// The supervisor's configuration for this robot: the bridge's defaults (rmc::safety::bridgeSupervisorDefaults at
// 1 / rate_hz) and the `safety:` settings. `rmc sim` uses lockstep = true.
rmc::safety::SupervisorConfig makeSupervisorConfig(const RobotConfig& robot, bool lockstep = true);

}  // namespace rmc::robot
