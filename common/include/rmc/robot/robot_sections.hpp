// The pieces of the robot loader, for the scenario loader (rmc/sim/scenario.hpp), which reads the plant between
// them: every problem goes to one Checker, so one run reports the robot's and the plant's problems together.
#pragma once

#include <yaml-cpp/yaml.h>

#include <optional>
#include <string>
#include <vector>

#include "rmc/config/yaml_check.hpp"
#include "rmc/robot/robot_config.hpp"

namespace rmc::robot {

// `robot: FILE.yaml`: the robot file's tree with `root`'s other keys merged over it (maps key by key, anything
// else replaced); the file's relative URDF path is made absolute. Otherwise `root` unchanged.
YAML::Node includeRobotFile(const YAML::Node& root, const std::string& base_directory, config::Checker& check);
// The URDF `file` (relative: to base_directory, then the cwd) as a model, the chain base_link -> tip_link (empty:
// the whole tree); problems go to `check` under `path` ("file not found" under `where`), the loader's warnings to
// `warnings` prefixed with `path`; `resolved` receives the absolute path. The robot's and the plant's URDF.
std::optional<rmc::dynamics::Model> loadUrdfFile(const std::string& file, const std::string& path,
                                                 const std::string& where, const std::string& base_directory,
                                                 const Eigen::Vector3d& gravity, const std::string& base_link,
                                                 const std::string& tip_link, config::Checker& check,
                                                 std::vector<std::string>& warnings, std::string& resolved);
// gravity, rate_hz and the robot's URDF: the controller's model (nothing when it could not be loaded).
std::optional<rmc::dynamics::Model> readRobotModel(const YAML::Node& root, const std::string& base_directory,
                                                   config::Checker& check, RobotConfig& robot);
// `trajectory:` (required when `required`). `start`: where the program starts (a scenario's plant.initial_q),
// used to check it and report stretched motion times; nullptr: the start is the measured position, known at run
// time (the trajectory generator checks the program then).
void readTrajectorySection(const YAML::Node& node, const std::optional<rmc::dynamics::Model>& model,
                           const Eigen::VectorXd* start, bool required, config::Checker& check, RobotConfig& robot);
// controller, estimator, safety, driver.
void readControlSections(const YAML::Node& root, const std::optional<rmc::dynamics::Model>& model,
                         const RobotOptions& options, config::Checker& check, RobotConfig& robot);

}  // namespace rmc::robot
