// The `safety:` section of a scenario: collision detection, the tracking-error limit and the joint-limit
// enforcement that the safety supervisor applies, the same in `rmc sim` and in the bridge. Every setting is
// declared once in safetySchema() (name, unit, shape, default, range, description; `rmc sim --list-safety`
// prints the table of docs/sim.md from it) and validated by rmc::control::resolveParameters, so every error
// names the key and, for per-joint values, the joint.
//
//   safety:
//     collision:
//       enabled: true           # momentum-observer collision detection (true / false)
//       threshold: 20           # [N m] |tau_ext,i| above -> controlled stop (COLLISION); or per joint
//       observer_gain: 100      # [1/s] K_O, the observer's bandwidth; or per joint
//     max_tracking_error: 0.2   # [rad] |q_d,i - q_i| above -> controlled stop (TRACKING_ERROR); or per
//                               #   joint; absent: not checked
//     limits:
//       braking_distance: true  # stop when the stopping point would pass the limit - margin
//       margin: 0.01            # [rad] (or per joint) inside the URDF (and <safety_controller> soft) limits
//       clamp_setpoints: true   # setpoints are clamped into [lower + margin, upper - margin]
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "rmc/control/parameters.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::safety {

struct SupervisorConfig;

struct SafetySettings {
  bool collision_enabled = true;
  Eigen::VectorXd collision_threshold;  // [N m] per joint
  Eigen::VectorXd observer_gain;        // [1/s] per joint
  bool tracking_error_enabled = false;  // max_tracking_error given
  Eigen::VectorXd max_tracking_error;   // [rad] per joint (when enabled)
  bool braking_distance = true;
  Eigen::VectorXd limit_margin;  // [rad] per joint, >= 0
  bool clamp_setpoints = true;
  // URDF <safety_controller soft_lower_limit / soft_upper_limit> per joint; +-inf where the joint has none.
  Eigen::VectorXd soft_lower_limits, soft_upper_limits;
};

// The declaration of every key under `safety.` (flat names: "collision.threshold", "limits.margin", ...).
const rmc::control::ParameterSchema& safetySchema();

// Validates `given` (flat keys as in safetySchema(), values as read from YAML or --set) for `model`; appends
// every problem to `errors` as "<path>.<key>...: ..." naming the joint for per-joint values. Missing keys
// take their defaults; soft limits are +-inf (see readUrdfSoftLimits).
SafetySettings resolveSafetySettings(const std::map<std::string, rmc::control::RawParameter>& given,
                                     const rmc::dynamics::Model& model,
                                     const std::string& path,
                                     std::vector<std::string>& errors);
// The defaults for `model` (no `safety:` section).
SafetySettings defaultSafetySettings(const rmc::dynamics::Model& model);

// <safety_controller soft_lower_limit=... soft_upper_limit=...> of every movable joint of `model` in the URDF
// file (joints matched by name; +-inf where absent). Appends to `problems` (naming the file and joint) when
// the file cannot be read or a soft limit is not a number, or lies outside the joint's limits.
void readUrdfSoftLimits(const std::string& urdf_path,
                        const rmc::dynamics::Model& model,
                        Eigen::VectorXd& soft_lower,
                        Eigen::VectorXd& soft_upper,
                        std::vector<std::string>& problems);

// Writes the settings into a supervisor configuration (the members documented in safety_supervisor.hpp).
void applySafetySettings(const SafetySettings& settings, SupervisorConfig& config);

}  // namespace rmc::safety
