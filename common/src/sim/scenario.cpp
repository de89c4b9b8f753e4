#include "rmc/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/dynamics/model_edit.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"

namespace rmc::sim {

namespace {

namespace dyn = rmc::dynamics;
namespace ctl = rmc::control;
namespace fs = std::filesystem;

std::string joined(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

std::string child(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}
std::string element(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

// How a value that was rejected looks, for "..., got <this>".
std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  return "a map";
}

// Lower bound of a number: none, >= minimum or > minimum.
struct Bound {
  double minimum = -std::numeric_limits<double>::infinity();
  bool exclusive = false;
  bool accepts(double v) const { return std::isfinite(v) && (exclusive ? v > minimum : v >= minimum); }
  std::string text() const {
    if (!std::isfinite(minimum)) return "";
    std::ostringstream out;
    out << (exclusive ? " > " : " >= ") << minimum;
    return out.str();
  }
};
const Bound kAnyNumber{};
const Bound kNonNegative{0.0, false};
const Bound kPositive{0.0, true};

bool decodeNumber(const YAML::Node& node, double& out) {
  // yaml-cpp also decodes .inf and .nan; Bound::accepts rejects them.
  return node.IsScalar() && YAML::convert<double>::decode(node, out);
}

// Collects every problem of the scenario; nothing stops at the first.
class Checker {
 public:
  std::vector<std::string> errors;

  void error(const std::string& path, const std::string& what) { errors.push_back(path + ": " + what); }

  // False (with an error) when `node` is not a map; reports every key that is not in `allowed`.
  bool map(const YAML::Node& node, const std::string& path, const std::vector<std::string>& allowed) {
    if (!node.IsMap()) {
      error(path.empty() ? "scenario" : path,
            "expected a map with keys " + joined(allowed) + ", got " + describe(node));
      return false;
    }
    for (const auto& entry : node) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        error(child(path, key), "unknown key (expected one of: " + joined(allowed) + ")");
      }
    }
    return true;
  }

  std::optional<double> number(const YAML::Node& node, const std::string& path, const Bound& bound) {
    double v = 0.0;
    if (decodeNumber(node, v) && bound.accepts(v)) return v;
    error(path, "expected a number" + bound.text() + ", got " + describe(node));
    return std::nullopt;
  }

  std::optional<std::string> word(const YAML::Node& node, const std::string& path, const std::string& what) {
    if (node.IsScalar() && !node.Scalar().empty()) return node.Scalar();
    error(path, "expected " + what + ", got " + describe(node));
    return std::nullopt;
  }

  // Exactly `size` numbers.
  std::optional<Eigen::VectorXd> numbers(const YAML::Node& node,
                                         const std::string& path,
                                         std::size_t size,
                                         const Bound& bound = kAnyNumber) {
    if (!node.IsSequence() || node.size() != size) {
      error(path, "expected a list of " + std::to_string(size) + " numbers, got " + describe(node));
      return std::nullopt;
    }
    return elements(node, path, bound, {});
  }

  // Per joint: one number (broadcast to every joint) or a list of one number per joint. dof < 0: the robot
  // could not be loaded, so only the types are checked.
  std::optional<Eigen::VectorXd> perJoint(const YAML::Node& node,
                                          const std::string& path,
                                          int dof,
                                          const std::vector<std::string>& joint_names,
                                          const Bound& bound) {
    const std::string expected = "expected a number" + bound.text() + " or a list of " +
                                 (dof >= 0 ? std::to_string(dof) : std::string("n")) +
                                 " numbers (one per joint" +
                                 (joint_names.empty() ? "" : ": " + joined(joint_names)) + ")";
    if (node.IsScalar()) {
      double v = 0.0;
      if (decodeNumber(node, v) && bound.accepts(v)) return Eigen::VectorXd::Constant(std::max(dof, 1), v);
      error(path, expected + ", got " + describe(node));
      return std::nullopt;
    }
    if (!node.IsSequence() || (dof >= 0 && node.size() != static_cast<std::size_t>(dof))) {
      error(path, expected + ", got " + describe(node));
      return std::nullopt;
    }
    return elements(node, path, bound, joint_names);
  }

 private:
  std::optional<Eigen::VectorXd> elements(const YAML::Node& node,
                                          const std::string& path,
                                          const Bound& bound,
                                          const std::vector<std::string>& joint_names) {
    Eigen::VectorXd out(static_cast<Eigen::Index>(node.size()));
    bool ok = true;
    for (std::size_t i = 0; i < node.size(); ++i) {
      double v = 0.0;
      if (decodeNumber(node[i], v) && bound.accepts(v)) {
        out[static_cast<Eigen::Index>(i)] = v;
      } else {
        const std::string where =
            element(path, i) + (i < joint_names.size() ? " (joint " + joint_names[i] + ")" : std::string());
        error(where, "expected a number" + bound.text() + ", got " + describe(node[i]));
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return out;
  }
};

// Relative paths: the scenario's folder first, then the current directory.
std::optional<std::string> resolveFile(const std::string& file, const std::string& base_directory) {
  const fs::path p(file);
  std::vector<fs::path> candidates;
  if (p.is_absolute()) {
    candidates.push_back(p);
  } else {
    if (!base_directory.empty()) candidates.push_back(fs::path(base_directory) / p);
    candidates.push_back(p);
  }
  for (const fs::path& candidate : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return fs::absolute(candidate).lexically_normal().string();
  }
  return std::nullopt;
}

std::optional<dyn::Model> loadUrdf(const YAML::Node& node,
                                   const std::string& path,
                                   const std::string& base_directory,
                                   const Eigen::Vector3d& gravity,
                                   Checker& check,
                                   std::vector<std::string>& warnings,
                                   std::string& resolved) {
  const std::optional<std::string> file = check.word(node, path, "a URDF file path");
  if (!file) return std::nullopt;
  const std::optional<std::string> found = resolveFile(*file, base_directory);
  if (!found) {
    check.error(path, "file not found: \"" + *file + "\" (looked in " +
                          (base_directory.empty() ? std::string() : "\"" + base_directory + "\" and ") +
                          "the current directory)");
    return std::nullopt;
  }
  resolved = *found;
  try {
    dyn::ModelOptions options;
    options.gravity = gravity;
    dyn::Model model = dyn::buildModelFromUrdfFile(*found, options);
    for (const std::string& w : model.warnings) warnings.push_back(path + ": " + *found + ": " + w);
    return model;
  } catch (const std::exception& e) {
    check.error(path, e.what());
    return std::nullopt;
  }
}

// Inertia about the COM: 3 numbers (diagonal), 6 (ixx, ixy, ixz, iyy, iyz, izz) or a 3x3 list of rows.
std::optional<Eigen::Matrix3d> readInertia(const YAML::Node& node, const std::string& path, Checker& check) {
  const std::string expected =
      "expected 3 numbers (ixx, iyy, izz), 6 (ixx, ixy, ixz, iyy, iyz, izz) or a 3x3 list of rows";
  if (!node.IsSequence() || (node.size() != 3 && node.size() != 6)) {
    check.error(path, expected + ", got " + describe(node));
    return std::nullopt;
  }
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  if (node.size() == 3 && node[0].IsSequence()) {
    for (std::size_t r = 0; r < 3; ++r) {
      const std::optional<Eigen::VectorXd> row = check.numbers(node[r], element(path, r), 3);
      if (!row) return std::nullopt;
      inertia.row(static_cast<Eigen::Index>(r)) = row->transpose();
    }
    if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, inertia.norm())) {
      check.error(path, "the 3x3 inertia must be symmetric");
      return std::nullopt;
    }
  } else {
    const std::optional<Eigen::VectorXd> v = check.numbers(node, path, node.size());
    if (!v) return std::nullopt;
    const Eigen::VectorXd& i = *v;
    if (i.size() == 3) {
      inertia.diagonal() = i;
    } else {
      inertia << i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5];
    }
  }
  // About the COM the inertia must be positive semi-definite (a point mass has zero inertia).
  const double smallest = inertia.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff();
  if (smallest < -1e-12 * std::max(1.0, inertia.norm())) {
    check.error(path, "expected a positive semi-definite inertia about the COM [kg m^2]");
    return std::nullopt;
  }
  return inertia;
}

ctl::RawParameter rawParameter(const YAML::Node& node, const std::string& path, Checker& check, bool& ok) {
  ctl::RawParameter raw;
  ok = true;
  double v = 0.0;
  if (node.IsScalar()) {
    if (decodeNumber(node, v)) {
      raw.numbers.push_back(v);
    } else {
      raw.is_text = true;
      raw.text = node.Scalar();
    }
  } else if (node.IsSequence() && node.size() > 0) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (decodeNumber(node[i], v)) {
        raw.numbers.push_back(v);
      } else {
        check.error(element(path, i), "expected a number, got " + describe(node[i]));
        ok = false;
      }
    }
  } else {
    check.error(path,
                "expected a number, a list of numbers (one per joint) or a word, got " + describe(node));
    ok = false;
  }
  return raw;
}

std::vector<std::string> registeredIds(const ScenarioOptions& options) {
  std::vector<std::string> ids;
  for (const ctl::SchemeDefinition& s : ctl::schemes()) ids.push_back(s.id);
  for (const ctl::SchemeDefinition* s : options.extra_schemes) ids.push_back(s->id);
  return ids;
}

const ctl::SchemeDefinition* lookupScheme(const std::string& id, const ScenarioOptions& options) {
  if (const ctl::SchemeDefinition* s = ctl::findScheme(id)) return s;
  for (const ctl::SchemeDefinition* s : options.extra_schemes) {
    if (s->id == id) return s;
  }
  return nullptr;
}

// --set key.path=value: the value is parsed as YAML and replaces (or adds) the key.
void applyOverride(YAML::Node& root, const std::string& assignment, Checker& check) {
  const std::size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    check.error("--set " + assignment, "expected key.path=value");
    return;
  }
  const std::string key = assignment.substr(0, equals);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(equals + 1));
  } catch (const YAML::Exception& e) {
    check.error("--set " + key, std::string("the value is not valid YAML: ") + e.what());
    return;
  }
  std::vector<std::string> parts;
  std::stringstream stream(key);
  for (std::string part; std::getline(stream, part, '.');) parts.push_back(part);
  if (std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
    check.error("--set " + key, "empty key in the path");
    return;
  }
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  // yaml-cpp nodes are references: walk with fresh handles (Node::reset), never by assigning one node to
  // another.
  YAML::Node node;
  node.reset(root);
  std::string walked;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    walked = child(walked, parts[i]);
    YAML::Node next = node[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    } else if (!next.IsMap()) {
      check.error("--set " + key, walked + " is not a map (it is " + describe(next) + ")");
      return;
    }
    YAML::Node deeper = node[parts[i]];
    node.reset(deeper);
  }
  node[parts.back()] = value;
}

// The trajectory: exactly one kind (hold, quintic, sine, waypoints) plus the options shared by all kinds.
// Targets, waypoints and the sine's extremes must be within the robot's joint limits (errors); quintic and
// waypoint motion times that would exceed the velocity or acceleration limits are stretched (warnings).
void readTrajectory(const YAML::Node& node,
                    int dof,
                    const std::vector<std::string>& joint_names,
                    const std::optional<dyn::Model>& model,
                    const Eigen::VectorXd& initial_q,
                    Checker& check,
                    TrajectorySpec& spec,
                    std::vector<std::string>& warnings) {
  if (!node) {
    check.error("trajectory",
                "required: one of hold {target}, quintic {target, duration_s}, "
                "sine {center, amplitude, frequency_hz}, waypoints {points, durations or duration_s}");
    return;
  }
  if (!check.map(
          node, "trajectory",
          {"hold", "quintic", "sine", "waypoints", "start_time_s", "respect_limits", "max_acceleration"})) {
    return;
  }
  const std::size_t errors_before = check.errors.size();
  auto perJoint = [&](const YAML::Node& value, const std::string& path, const Bound& bound,
                      Eigen::VectorXd& out) {
    if (const auto v = check.perJoint(value, path, dof, joint_names, bound)) out = *v;
  };
  auto required = [&](const YAML::Node& map, const std::string& path, const char* key, const Bound& bound,
                      Eigen::VectorXd& out) {
    if (!map[key]) {
      check.error(child(path, key), "required (a number or one per joint)");
    } else {
      perJoint(map[key], child(path, key), bound, out);
    }
  };
  // A position the reference must reach: an error naming the joint when it is outside the joint limits. A
  // hold target only warns: regulation scenarios start and hold wherever they like (the simulated plant has
  // no position limits, and e.g. panda at q = 0 has joint 4 outside its limits).
  auto withinLimits = [&](const Eigen::VectorXd& q, const std::string& what, bool error = true) {
    if (!model || q.size() != dof) return;  // unknown robot or already reported
    const std::string reason = checkWithinJointLimits(*model, q, what.c_str());
    if (reason.empty()) return;
    if (error) {
      check.errors.push_back(reason);
    } else {
      warnings.push_back(reason);
    }
  };

  if (node["start_time_s"]) {
    if (const auto t = check.number(node["start_time_s"], "trajectory.start_time_s", kNonNegative))
      spec.start_time_s = *t;
  }
  if (const YAML::Node respect = node["respect_limits"]) {
    bool value = true;
    if (respect.IsScalar() && YAML::convert<bool>::decode(respect, value)) {
      spec.respect_limits = value;
    } else {
      check.error("trajectory.respect_limits", "expected true or false, got " + describe(respect));
    }
  }
  Eigen::VectorXd max_acceleration;  // empty: the default rule of trajectoryLimits()
  if (node["max_acceleration"])
    perJoint(node["max_acceleration"], "trajectory.max_acceleration", kNonNegative, max_acceleration);
  if (model)
    spec.limits =
        trajectoryLimits(*model, max_acceleration.size() == dof ? max_acceleration : Eigen::VectorXd());

  const int kinds = (node["hold"] ? 1 : 0) + (node["quintic"] ? 1 : 0) + (node["sine"] ? 1 : 0) +
                    (node["waypoints"] ? 1 : 0);
  if (kinds != 1) {
    // (The first words are kept as they were before waypoints existed.)
    check.error("trajectory", "expected exactly one of hold, quintic, sine, got " + std::to_string(kinds) +
                                  " (waypoints is a kind too)");
    return;
  }
  bool durations_given = false;  // waypoints: per segment (else the total duration_s)
  if (const YAML::Node hold = node["hold"]) {
    spec.kind = TrajectoryKind::kHold;
    if (check.map(hold, "trajectory.hold", {"target"})) {
      required(hold, "trajectory.hold", "target", kAnyNumber, spec.target);
      withinLimits(spec.target, "trajectory.hold.target", false);
    }
  } else if (const YAML::Node quintic = node["quintic"]) {
    spec.kind = TrajectoryKind::kQuintic;
    if (check.map(quintic, "trajectory.quintic", {"target", "duration_s"})) {
      required(quintic, "trajectory.quintic", "target", kAnyNumber, spec.target);
      withinLimits(spec.target, "trajectory.quintic.target");
      if (!quintic["duration_s"]) {
        check.error("trajectory.quintic.duration_s", "required: the motion time in seconds (a number > 0)");
      } else if (const auto d =
                     check.number(quintic["duration_s"], "trajectory.quintic.duration_s", kPositive)) {
        spec.duration_s = *d;
      }
    }
  } else if (const YAML::Node sine = node["sine"]) {
    spec.kind = TrajectoryKind::kSine;
    if (check.map(sine, "trajectory.sine", {"center", "amplitude", "frequency_hz"})) {
      required(sine, "trajectory.sine", "center", kAnyNumber, spec.center);
      required(sine, "trajectory.sine", "amplitude", kAnyNumber, spec.amplitude);
      required(sine, "trajectory.sine", "frequency_hz", kNonNegative, spec.frequency_hz);
      if (spec.center.size() == dof && spec.amplitude.size() == dof) {
        withinLimits(spec.center + spec.amplitude.cwiseAbs(), "trajectory.sine (center + |amplitude|)");
        withinLimits(spec.center - spec.amplitude.cwiseAbs(), "trajectory.sine (center - |amplitude|)");
      }
    }
  } else if (const YAML::Node waypoints = node["waypoints"]) {
    spec.kind = TrajectoryKind::kWaypoints;
    const std::string path = "trajectory.waypoints";
    if (check.map(waypoints, path, {"points", "durations", "duration_s", "dwell_s"})) {
      const YAML::Node points = waypoints["points"];
      const std::string points_path = child(path, "points");
      if (!points) {
        check.error(points_path,
                    "required: the positions visited after plant.initial_q, a list of waypoints "
                    "(each a number or a list of one number per joint)");
      } else if (!points.IsSequence() || points.size() == 0) {
        check.error(points_path,
                    "expected a list of waypoints (each a number or a list of one number per joint), "
                    "got " +
                        describe(points));
      } else {
        for (std::size_t k = 0; k < points.size(); ++k) {
          const std::string what = element(points_path, k);
          if (const auto q = check.perJoint(points[k], what, dof, joint_names, kAnyNumber)) {
            spec.waypoints.push_back(*q);
            withinLimits(*q, what);
          }
        }
      }
      // Per-segment or per-waypoint lists must have one entry per waypoint (when the points are readable).
      const std::size_t segments = points && points.IsSequence() ? points.size() : 0;
      auto perWaypoint = [&](const YAML::Node& value, const std::string& key_path, const Bound& bound,
                             const std::string& what,
                             bool scalar_allowed) -> std::optional<std::vector<double>> {
        const std::string expected =
            std::string("expected ") + (scalar_allowed ? "a number" + bound.text() + " or " : "") +
            "a list of " + (segments > 0 ? std::to_string(segments) : std::string("n")) + " numbers" +
            bound.text() + " (" + what + ")";
        if (scalar_allowed && value.IsScalar()) {
          if (const auto v = check.number(value, key_path, bound)) return std::vector<double>{*v};
          return std::nullopt;
        }
        if (!value.IsSequence() || (segments > 0 && value.size() != segments)) {
          check.error(key_path, expected + ", got " + describe(value));
          return std::nullopt;
        }
        const std::optional<Eigen::VectorXd> v = check.numbers(value, key_path, value.size(), bound);
        if (!v) return std::nullopt;
        return std::vector<double>(v->data(), v->data() + v->size());
      };
      const YAML::Node durations = waypoints["durations"], total = waypoints["duration_s"];
      if (durations && total) {
        check.error(path, "give durations (one per segment) or duration_s (the total), not both");
      } else if (!durations && !total) {
        check.error(
            child(path, "durations"),
            "required: one motion time per segment in seconds, the segment k ending at points[k] "
            "(or duration_s: the total motion time, split by each segment's largest joint displacement)");
      } else if (durations) {
        durations_given = true;
        if (const auto d = perWaypoint(durations, child(path, "durations"), kPositive,
                                       "one per segment; segment k ends at points[k]", false)) {
          spec.segment_durations_s = *d;
        }
      } else if (const auto d = check.number(total, child(path, "duration_s"), kPositive)) {
        spec.duration_s = *d;
      }
      if (const YAML::Node dwell = waypoints["dwell_s"]) {
        if (const auto d = perWaypoint(dwell, child(path, "dwell_s"), kNonNegative, "one per waypoint", true))
          spec.dwell_s = *d;
      }
    }
  }

  // Build the trajectory once to report the stretched motion times (makeTrajectory() builds the same).
  if (check.errors.size() != errors_before || !model || initial_q.size() != dof) return;
  try {
    const Trajectory trajectory(spec, initial_q);
    for (const TimeScaling& scaling : trajectory.timeScaling()) {
      std::string key = "trajectory.quintic.duration_s";
      if (spec.kind == TrajectoryKind::kWaypoints) {
        const std::string segment = std::to_string(scaling.segment);
        key = durations_given
                  ? "trajectory.waypoints.durations[" + segment + "]"
                  : "trajectory.waypoints.duration_s (segment " + segment + ", to points[" + segment + "])";
      }
      warnings.push_back(key + ": " + scaling.message);
    }
  } catch (const std::exception& e) {
    check.error("trajectory", e.what());
    return;
  }
  // Sines are excitation signals and are never rescaled: say so when one exceeds the limits.
  if (spec.kind == TrajectoryKind::kSine && spec.respect_limits) {
    for (int i = 0; i < dof; ++i) {
      const double omega = 2.0 * std::numbers::pi * spec.frequency_hz[i];
      const double velocity = std::abs(spec.amplitude[i]) * omega, acceleration = velocity * omega;
      const double velocity_limit = spec.limits.velocity[i], acceleration_limit = spec.limits.acceleration[i];
      std::ostringstream out;
      if (velocity > velocity_limit)
        out << " " << velocity << " rad/s (limit " << velocity_limit << " rad/s)";
      if (acceleration > acceleration_limit)
        out << (velocity > velocity_limit ? " and" : "") << " " << acceleration << " rad/s^2 (limit "
            << acceleration_limit << " rad/s^2)";
      if (!out.str().empty()) {
        warnings.push_back("trajectory.sine: joint " + joint_names[static_cast<std::size_t>(i)] +
                           " peaks at" + out.str() + "; sine trajectories are not rescaled");
      }
    }
  }
}

// The `safety:` section: nested maps flattened to the keys of rmc::safety::safetySchema()
// ("collision.threshold", ...) and validated against it. The robot URDF's <safety_controller> soft limits are
// read here too; problems with them are warnings (the URDF limits still apply).
void readSafety(const YAML::Node& node, const dyn::Model& model, const std::string& urdf_path, Checker& check,
                rmc::safety::SafetySettings& settings, std::vector<std::string>& warnings) {
  std::map<std::string, ctl::RawParameter> given;
  auto take = [&](const YAML::Node& value, const std::string& key) {
    bool ok = true;
    ctl::RawParameter raw = rawParameter(value, "safety." + key, check, ok);
    if (ok) given[key] = std::move(raw);
  };
  if (node && check.map(node, "safety", {"collision", "max_tracking_error", "limits"})) {
    for (const char* group : {"collision", "limits"}) {
      const YAML::Node section = node[group];
      if (!section) continue;
      const bool collision = std::string(group) == "collision";
      const std::vector<std::string> keys =
          collision ? std::vector<std::string>{"enabled", "threshold", "observer_gain"}
                    : std::vector<std::string>{"braking_distance", "margin", "clamp_setpoints"};
      if (!check.map(section, std::string("safety.") + group, keys)) continue;
      for (const std::string& key : keys) {
        if (section[key]) take(section[key], std::string(group) + "." + key);
      }
    }
    if (node["max_tracking_error"]) take(node["max_tracking_error"], "max_tracking_error");
  }
  settings = rmc::safety::resolveSafetySettings(given, model, "safety", check.errors);
  std::vector<std::string> problems;
  rmc::safety::readUrdfSoftLimits(urdf_path, model, settings.soft_lower_limits, settings.soft_upper_limits,
                                  problems);
  for (const std::string& p : problems) warnings.push_back("robot: " + p + " (ignored)");
}

Scenario loadFromNode(YAML::Node root,
                      const std::string& base_directory,
                      const ScenarioOptions& options,
                      const std::string& source_name) {
  Checker check;
  for (const std::string& assignment : options.overrides) applyOverride(root, assignment, check);

  Scenario s;
  s.source = source_name;
  if (!check.map(
          root, "",
          {"robot", "gravity", "rate_hz", "duration_s", "plant", "trajectory", "controller", "estimator",
           "safety"})) {
    throw ScenarioError(check.errors);
  }

  if (root["gravity"]) {
    if (const auto g = check.numbers(root["gravity"], "gravity", 3)) s.gravity = *g;
  }
  if (root["rate_hz"]) {
    if (const auto r = check.number(root["rate_hz"], "rate_hz", kPositive)) s.rate_hz = *r;
  }
  if (!root["duration_s"]) {
    check.error("duration_s", "required: the run length in seconds (a number > 0)");
  } else if (const auto d = check.number(root["duration_s"], "duration_s", kPositive)) {
    s.duration_s = *d;
  }

  // The controller's model.
  std::optional<dyn::Model> controller_model;
  if (!root["robot"]) {
    check.error("robot", "required: the URDF of the controller's model");
  } else {
    controller_model =
        loadUrdf(root["robot"], "robot", base_directory, s.gravity, check, s.warnings, s.robot_path);
  }

  // The plant: its URDF (default: the robot's), payload, friction, disturbance and initial state.
  const YAML::Node plant = root["plant"];
  const bool plant_ok = !plant || check.map(plant, "plant",
                                            {"urdf", "payload", "friction", "disturbance_torque",
                                             "disturbance_start_s", "initial_q", "initial_qd", "engine"});
  if (plant_ok && plant && plant["engine"]) {
    // Which engine integrates the plant (docs/sim.md "Plant engines"); everything else stays the same.
    const YAML::Node engine = plant["engine"];
    const std::optional<PlantEngineKind> kind =
        engine.IsScalar() ? plantEngineFromName(engine.Scalar()) : std::optional<PlantEngineKind>();
    if (!kind) {
      check.error("plant.engine",
                  "expected one of: " + std::string(plantEngineNames()) + ", got " + describe(engine));
    } else if (!plantEngineAvailable(*kind)) {
      check.error("plant.engine", std::string(plantEngineName(*kind)) +
                                      ": this build of rmc has no MuJoCo (install libmujoco-dev, e.g. with "
                                      "scripts/setup.sh, and configure again)");
    } else {
      s.plant_engine = *kind;
    }
  }
  std::optional<dyn::Model> plant_model;
  if (plant_ok && plant && plant["urdf"]) {
    plant_model = loadUrdf(plant["urdf"], "plant.urdf", base_directory, s.gravity, check, s.warnings,
                           s.plant_urdf_path);
  } else if (controller_model) {
    plant_model = controller_model;
    s.plant_urdf_path = s.robot_path;
  }
  if (controller_model && plant_model && plant_model->dof() != controller_model->dof()) {
    check.error("plant.urdf", "the plant has " + std::to_string(plant_model->dof()) +
                                  " joints but the robot has " + std::to_string(controller_model->dof()));
    plant_model.reset();
  }
  const int dof = controller_model ? controller_model->dof() : plant_model ? plant_model->dof() : -1;
  const std::vector<std::string> joint_names = controller_model ? controller_model->joint_names
                                               : plant_model    ? plant_model->joint_names
                                                                : std::vector<std::string>{};
  const std::size_t n = static_cast<std::size_t>(std::max(dof, 0));
  auto perJoint = [&](const YAML::Node& node, const std::string& path, const Bound& bound,
                      Eigen::VectorXd& out) {
    if (const auto v = check.perJoint(node, path, dof, joint_names, bound)) out = *v;
  };
  s.viscous_friction = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  s.coulomb_friction = s.viscous_friction;
  s.disturbance_torque = s.viscous_friction;
  s.initial_q = s.viscous_friction;
  s.initial_qd = s.viscous_friction;
  if (plant_ok && plant) {
    if (const YAML::Node payload = plant["payload"]) {
      if (check.map(payload, "plant.payload", {"link", "mass", "com", "inertia"})) {
        s.payload.present = true;
        if (!payload["link"]) {
          check.error("plant.payload.link", "required: the link the payload is attached to");
          s.payload.present = false;
        } else if (const auto link = check.word(payload["link"], "plant.payload.link", "a link name")) {
          s.payload.link = *link;
        } else {
          s.payload.present = false;
        }
        if (!payload["mass"]) {
          check.error("plant.payload.mass", "required: the payload mass in kg (a number >= 0)");
        } else if (const auto m = check.number(payload["mass"], "plant.payload.mass", kNonNegative)) {
          s.payload.mass = *m;
        }
        if (payload["com"]) {
          if (const auto c = check.numbers(payload["com"], "plant.payload.com", 3)) s.payload.com = *c;
        }
        if (payload["inertia"]) {
          if (const auto i = readInertia(payload["inertia"], "plant.payload.inertia", check))
            s.payload.inertia = *i;
        }
      }
    }
    if (const YAML::Node friction = plant["friction"]) {
      if (check.map(friction, "plant.friction", {"viscous", "coulomb"})) {
        if (friction["viscous"])
          perJoint(friction["viscous"], "plant.friction.viscous", kNonNegative, s.viscous_friction);
        if (friction["coulomb"])
          perJoint(friction["coulomb"], "plant.friction.coulomb", kNonNegative, s.coulomb_friction);
      }
    }
    if (plant["disturbance_torque"]) {
      perJoint(plant["disturbance_torque"], "plant.disturbance_torque", kAnyNumber, s.disturbance_torque);
    }
    if (plant["disturbance_start_s"]) {
      if (const auto t =
              check.number(plant["disturbance_start_s"], "plant.disturbance_start_s", kNonNegative)) {
        s.disturbance_start_s = *t;
      }
    }
    if (plant["initial_q"]) perJoint(plant["initial_q"], "plant.initial_q", kAnyNumber, s.initial_q);
    if (plant["initial_qd"]) perJoint(plant["initial_qd"], "plant.initial_qd", kAnyNumber, s.initial_qd);
  }
  if (plant_model && s.payload.present) {
    const int frame = plant_model->frameIndex(s.payload.link);
    if (frame < 0) {
      std::vector<std::string> links;
      for (const dyn::Frame& f : plant_model->frames) {
        if (f.body >= 0) links.push_back(f.name);
      }
      check.error("plant.payload.link",
                  "unknown link \"" + s.payload.link + "\" (moving links: " + joined(links) + ")");
    } else if (plant_model->frames[static_cast<std::size_t>(frame)].body < 0) {
      check.error("plant.payload.link",
                  "link \"" + s.payload.link + "\" is fixed to the base: a payload there does not move");
    } else {
      dyn::addInertiaToFrame(*plant_model, frame, s.payload.mass, s.payload.com, s.payload.inertia);
    }
  }

  readTrajectory(root["trajectory"], dof, joint_names, controller_model, s.initial_q, check, s.trajectory,
                 s.warnings);

  // The controller: a scheme id and that scheme's gains.
  if (!root["controller"]) {
    check.error("controller", "required: {scheme: <id>, <gain>: <value>, ...}");
  } else if (!root["controller"].IsMap()) {
    check.error("controller",
                "expected a map {scheme: <id>, <gain>: <value>, ...}, got " + describe(root["controller"]));
  } else {
    const YAML::Node controller = root["controller"];
    std::map<std::string, ctl::RawParameter> given;
    for (const auto& entry : controller) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      if (key == "scheme") continue;
      bool ok = true;
      ctl::RawParameter raw = rawParameter(entry.second, child("controller", key), check, ok);
      if (ok) given[key] = std::move(raw);  // malformed entries were reported already
    }
    if (!controller["scheme"]) {
      check.error("controller.scheme", "required, one of: " + joined(registeredIds(options)));
    } else if (const auto id = check.word(controller["scheme"], "controller.scheme", "a scheme id")) {
      s.scheme = lookupScheme(*id, options);
      if (!s.scheme) {
        const std::vector<std::string> ids = registeredIds(options);
        check.error("controller.scheme",
                    "unknown scheme \"" + *id +
                        "\" (valid: " + (ids.empty() ? std::string("none registered") : joined(ids)) + ")");
      } else if (controller_model) {
        std::vector<std::string> gain_errors;
        s.gains = ctl::resolveParameters(s.scheme->parameters, given, *controller_model, "controller",
                                         gain_errors, {"scheme"});
        // A gain with the wrong number of values is also range-checked on its placeholder value; report only
        // the size error for it.
        std::vector<std::string> wrong_size;
        for (const std::string& e : gain_errors) {
          const std::size_t colon = e.find(": has ");
          if (colon != std::string::npos) wrong_size.push_back(e.substr(0, colon) + "[");
        }
        for (const std::string& e : gain_errors) {
          const bool placeholder =
              std::any_of(wrong_size.begin(), wrong_size.end(),
                          [&](const std::string& prefix) { return e.rfind(prefix, 0) == 0; });
          if (!placeholder) check.errors.push_back(e);
        }
      }
    }
  }

  if (const YAML::Node estimator = root["estimator"]) {
    if (check.map(estimator, "estimator", {"initial"}) && estimator["initial"]) {
      const YAML::Node initial = estimator["initial"];
      if (initial.IsScalar() && initial.Scalar() == "nominal") {
        s.initial_estimate = ctl::InitialEstimate::kNominal;
      } else if (initial.IsScalar() && initial.Scalar() == "zero") {
        s.initial_estimate = ctl::InitialEstimate::kZero;
      } else {
        check.error("estimator.initial", "expected nominal or zero, got " + describe(initial));
      }
    }
  }

  if (controller_model) {
    readSafety(root["safety"], *controller_model, s.robot_path, check, s.safety, s.warnings);
  }

  if (!check.errors.empty()) throw ScenarioError(check.errors);
  s.controller_model = std::move(*controller_model);
  s.plant_model = std::move(*plant_model);
  if (s.plant_engine == PlantEngineKind::kMujoco) {
    // MuJoCo compiles the URDF with its own parser: what it rejects (e.g. an inertia violating the triangle
    // inequality) is a scenario error too, reported here rather than when the run starts.
    try {
      makePlant(s);
    } catch (const std::exception& e) {
      std::string message = e.what();
      const std::string prefix = "plant engine mujoco: ";
      if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
      for (std::size_t at = message.find('\n'); at != std::string::npos; at = message.find('\n', at))
        message.replace(at, 1, "; ");
      throw ScenarioError({"plant.engine: mujoco: " + message});
    }
  }
  return s;
}

}  // namespace

ScenarioError::ScenarioError(std::vector<std::string> errors)
    : std::runtime_error(joined(errors, "\n")), errors_(std::move(errors)) {}

long Scenario::steps() const {
  return std::lround(duration_s * rate_hz);
}

namespace {
// yaml-cpp keeps a repeated key (the loader would read the first and ignore the other) and loads only the first
// document of a file: both are errors, naming the key path and its line.
void duplicateKeys(const YAML::Node& node, const std::string& where, std::vector<std::string>& errors) {
  if (node.IsMap()) {
    std::set<std::string> seen;
    for (const auto& entry : node) {
      const std::string key = entry.first.Scalar();
      const std::string path = where.empty() ? key : where + "." + key;
      if (!seen.insert(key).second)
        errors.push_back(path + ": the key appears twice in its map (line " + std::to_string(entry.first.Mark().line + 1) +
                         "); expected each key once");
      duplicateKeys(entry.second, path, errors);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) duplicateKeys(node[i], where + "[" + std::to_string(i) + "]", errors);
  }
}

YAML::Node loadOneDocument(const std::string& text, const std::string& source) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError({source + ": " + e.what()});
  }
  if (documents.size() > 1)
    throw ScenarioError({source + ": " + std::to_string(documents.size()) +
                         " YAML documents (separated by ---); expected one scenario per file"});
  YAML::Node root = documents.empty() ? YAML::Node() : documents.front();
  std::vector<std::string> errors;
  duplicateKeys(root, "", errors);
  if (!errors.empty()) {
    for (std::string& e : errors) e = source + ": " + e;
    throw ScenarioError(errors);
  }
  return root;
}
}  // namespace

Scenario loadScenarioFile(const std::string& path, const ScenarioOptions& options) {
  std::ifstream in(path);
  if (!in || fs::is_directory(path)) throw ScenarioError({path + ": cannot open the scenario file"});
  std::stringstream text;
  text << in.rdbuf();
  const YAML::Node root = loadOneDocument(text.str(), path);
  return loadFromNode(root, fs::path(path).parent_path().string(), options, path);
}

Scenario loadScenarioString(const std::string& yaml,
                            const std::string& base_directory,
                            const ScenarioOptions& options,
                            const std::string& source_name) {
  const YAML::Node root = loadOneDocument(yaml, source_name);
  return loadFromNode(root, base_directory, options, source_name);
}

Plant makePlant(const Scenario& scenario) {
  PlantOptions options;
  options.viscous_friction = scenario.viscous_friction;
  options.coulomb_friction = scenario.coulomb_friction;
  options.disturbance_torque = scenario.disturbance_torque;
  options.disturbance_start_s = scenario.disturbance_start_s;
  // effort_limits left empty: the plant clamps to its URDF effort limits (unknown limits: no clamp).
  options.engine = scenario.plant_engine;
  if (scenario.plant_engine == PlantEngineKind::kMujoco) {
    // MuJoCo compiles the plant's URDF itself and carries the payload as a body of its own.
    options.urdf_path = scenario.plant_urdf_path;
    if (scenario.payload.present) {
      const PayloadSpec& payload = scenario.payload;
      options.payload = PlantPayload{payload.link, payload.mass, payload.com, payload.inertia};
    }
  }
  Plant plant(scenario.plant_model, options);
  plant.reset(scenario.initial_q, scenario.initial_qd);
  return plant;
}

Trajectory makeTrajectory(const Scenario& scenario) {
  return Trajectory(scenario.trajectory, scenario.initial_q);
}

ClosedLoopOptions closedLoopOptions(const Scenario& scenario) {
  ClosedLoopOptions options;
  options.rate_hz = scenario.rate_hz;
  options.duration_s = scenario.duration_s;
  options.initial_estimate = scenario.initial_estimate;
  return options;
}

Eigen::VectorXd truePlantParameters(const Scenario& scenario) {
  if (scenario.plant_model.dof() != scenario.controller_model.dof()) return {};
  return dyn::modelParameters(scenario.plant_model);
}

rmc::safety::SupervisorConfig makeSupervisorConfig(const Scenario& scenario, bool lockstep) {
  rmc::safety::SupervisorConfig config =
      rmc::safety::bridgeSupervisorDefaults(1.0 / scenario.rate_hz, lockstep);
  rmc::safety::applySafetySettings(scenario.safety, config);
  return config;
}

RunRecord runScenario(const Scenario& scenario) { return runScenario(scenario, RunOptions{}); }

RunRecord runScenario(const Scenario& scenario, const RunOptions& run) {
  if (!scenario.scheme) throw std::invalid_argument("scenario has no scheme");
  Plant plant = makePlant(scenario);
  std::unique_ptr<ctl::ControlLaw> law =
      scenario.scheme->make_control_law(scenario.controller_model, scenario.gains);
  if (!law) throw std::runtime_error("scheme " + scenario.scheme->id + ": no control law");
  std::unique_ptr<ctl::EstimationLaw> estimator;
  if (scenario.scheme->make_estimation_law) {
    estimator = scenario.scheme->make_estimation_law(scenario.controller_model, scenario.gains);
  }
  const Trajectory trajectory = makeTrajectory(scenario);
  if (!run.supervised) {
    return runClosedLoop(plant, *law, estimator.get(), trajectory.setpointFunction(),
                         closedLoopOptions(scenario), truePlantParameters(scenario));
  }
  rmc::safety::SafetySupervisor supervisor(scenario.controller_model, makeSupervisorConfig(scenario));
  supervisor.attachBlackBox(run.black_box);
  return runSupervisedLoop(plant, *law, estimator.get(), trajectory.setpointFunction(),
                           closedLoopOptions(scenario), truePlantParameters(scenario), supervisor, run.hooks);
}

}  // namespace rmc::sim
