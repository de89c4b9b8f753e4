// Reading YAML configuration (robot files, scenarios) with every problem collected, never only the first:
// each error names its key path and what was expected ("plant.payload.mass: expected a number >= 0, got
// \"heavy\""). The robot loader (rmc/robot/robot_config.hpp) and the scenario loader (rmc/sim/scenario.hpp) share
// these helpers.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/config/config_error.hpp"
#include "rmc/control/parameters.hpp"

namespace rmc::config {

std::string joined(const std::vector<std::string>& items, const std::string& separator = ", ");
inline std::string child(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
inline std::string element(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

// How a value that was rejected looks, for "..., got <this>".
std::string describe(const YAML::Node& node);

// The range of a number: a lower bound (none, >= or >) and an upper bound (none or <=). Non-finite numbers are
// never accepted.
struct Bound {
  double minimum = -std::numeric_limits<double>::infinity();
  bool exclusive = false;
  double maximum = std::numeric_limits<double>::infinity();
  bool accepts(double v) const {
    return std::isfinite(v) && (exclusive ? v > minimum : v >= minimum) && v <= maximum;
  }
  std::string text() const;  // " >= 0", " > 0 and <= 1e+06", " <= 10", ""
};
inline const Bound kAnyNumber{};
inline const Bound kNonNegative{0.0, false};
inline const Bound kPositive{0.0, true};
// Plausible ranges (issue 10: a number that passes its sign check but no physical meaning, 1e308 kg, 1e30 rad,
// makes a run whose states overflow). Documented with every key in docs/sim.md and docs/robot.md.
inline const Bound kPosition{-1000.0, false, 1000.0};      // joint positions, trajectory targets [rad | m]
inline const Bound kVelocity{-1000.0, false, 1000.0};      // joint velocities [rad/s | m/s]
inline const Bound kTorque{-1e4, false, 1e4};              // torques, disturbances [N m | N]
inline const Bound kNonNegativeTorque{0.0, false, 1e4};    // friction [N m s/rad, N m]
inline const Bound kMass{0.0, false, 1000.0};              // [kg]
inline const Bound kLength{-10.0, false, 10.0};            // offsets [m]
inline const Bound kTime{0.0, false, 1e6};                 // start times, dwells [s]
inline const Bound kDuration{0.0, true, 1e6};              // motion times, run lengths [s]
inline const Bound kRate{1.0, false, 1e6};                 // control rates [Hz] (real time: at most 10 kHz, rmc launch)
inline const Bound kFrequency{0.0, false, 1e4};            // sine frequencies [Hz]

// yaml-cpp also decodes .inf and .nan; Bound::accepts rejects them.
bool decodeNumber(const YAML::Node& node, double& out);

class Checker {
 public:
  std::vector<std::string> errors;
  // The word used for the top level in "expected a map" messages ("scenario", "robot file").
  std::string top_level = "scenario";

  void error(const std::string& path, const std::string& what) { errors.push_back(path + ": " + what); }

  // False (with an error) when `node` is not a map; reports every key that is not in `allowed`.
  bool map(const YAML::Node& node, const std::string& path, const std::vector<std::string>& allowed);
  std::optional<double> number(const YAML::Node& node, const std::string& path, const Bound& bound);
  std::optional<std::string> word(const YAML::Node& node, const std::string& path, const std::string& what);
  // Exactly `size` numbers.
  std::optional<Eigen::VectorXd> numbers(const YAML::Node& node, const std::string& path, std::size_t size,
                                         const Bound& bound = kAnyNumber);
  // Per joint: one number (broadcast to every joint) or a list of one number per joint. dof < 0: the robot
  // could not be loaded, so only the types are checked.
  std::optional<Eigen::VectorXd> perJoint(const YAML::Node& node, const std::string& path, int dof,
                                          const std::vector<std::string>& joint_names, const Bound& bound);

 private:
  std::optional<Eigen::VectorXd> elements(const YAML::Node& node, const std::string& path, const Bound& bound,
                                          const std::vector<std::string>& joint_names);
};

// Relative paths: `base_directory` first, then the current directory. The absolute, normalised path or nothing.
std::optional<std::string> resolveFile(const std::string& file, const std::string& base_directory);

// A value of a ParameterSchema entry as written (a number, a list of numbers or a word); `ok` false with an
// error when it is none of them.
rmc::control::RawParameter rawParameter(const YAML::Node& node, const std::string& path, Checker& check, bool& ok);

// --set key.path=value: the value is parsed as YAML and replaces (or adds) the key.
void applyOverride(YAML::Node& root, const std::string& assignment, Checker& check);

// The one YAML document of `text`: a syntax error, a second document or a repeated key (naming its path and
// line) throws ConfigError, each line prefixed with `source`.
YAML::Node loadOneDocument(const std::string& text, const std::string& source, const std::string& what = "scenario");
// The text of a file; throws ConfigError "<path>: cannot open the <what>" (also for a directory).
std::string readTextFile(const std::string& path, const std::string& what);

}  // namespace rmc::config
