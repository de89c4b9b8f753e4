// Builds a Model from a URDF (urdfdom). Every problem found is reported at once in one ModelError whose
// message names the file and the link or joint, with the value expected.
//
// urdfdom turns some unparseable numbers into 0 (a failed <inertial> leaves a massless link) and accepts huge
// finite values, self-loops and links with two parents, so the loader first checks the raw XML itself: every
// numeric attribute it uses must be one finite decimal number within the ranges below, and the joints must
// form a tree (one root, one parent joint per link, no cycle). The tree is traversed without recursion; the
// number of links and of degrees of freedom is bounded (ModelOptions). README "Errors" lists every check.
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"

namespace rmc::dynamics {

// The plausible ranges of URDF numbers (README "Errors"). A value outside is a ModelError naming the file,
// the link or joint, the element, the attribute and the value found.
namespace urdf_ranges {
inline constexpr double kMaxAbsLength = 1e3;    // origin xyz [m], per component
inline constexpr double kMaxAbsAngle = 1e3;     // origin rpy [rad], per component
inline constexpr double kMaxAbsPosition = 1e3;  // limit lower/upper, soft limits, calibration [rad] or [m]
inline constexpr double kMaxMass = 1e6;         // mass in [0, kMaxMass] kg
inline constexpr double kMaxAbsInertia = 1e6;   // each of ixx .. izz [kg m^2]
inline constexpr double kMaxRate = 1e6;  // effort, velocity, damping, friction, k_position, k_velocity >= 0
inline constexpr double kMaxAbsFactor = 1e3;  // mimic multiplier
inline constexpr double kMinAxisNorm =
    1e-3;  // |axis| in [kMinAxisNorm, kMaxAxisNorm]; the axis is normalised
inline constexpr double kMaxAxisNorm = 1e3;
inline constexpr double kMaxAbsGravity = 1e3;  // ModelOptions::gravity [m/s^2], per component
}  // namespace urdf_ranges

struct ModelOptions {
  std::string base_link;  // empty: the URDF's root link
  std::string tip_link;   // empty: the whole tree below the base; else only the chain base -> tip
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  // Physically inconsistent inertia (triangle inequality violated) is a warning by default, an error here.
  bool strict_physical_consistency = false;
  // A file with more <link> (or <joint>) elements is refused before anything else is parsed.
  int max_links = 10000;
  // A model with more degrees of freedom is refused: a Data holds several n x n matrices and the n x 10n
  // regressor (about 160 n^2 bytes, 160 MB at n = 1000).
  int max_degrees_of_freedom = 1000;
};

class ModelError : public std::runtime_error {
 public:
  ModelError(const std::string& source, std::vector<std::string> problems);
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  std::vector<std::string> problems_;
};

Model buildModelFromUrdfFile(const std::string& path, const ModelOptions& options = {});
Model buildModelFromUrdfString(const std::string& xml,
                               const ModelOptions& options = {},
                               const std::string& source_name = "<string>");

}  // namespace rmc::dynamics
