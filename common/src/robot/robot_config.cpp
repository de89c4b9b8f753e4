#include "rmc/robot/robot_config.hpp"

#include "rmc/robot/robot_sections.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <sstream>

#include "rmc/dynamics/urdf_model_builder.hpp"

namespace rmc::robot {

using namespace rmc::config;
namespace dyn = rmc::dynamics;
namespace ctl = rmc::control;
namespace fs = std::filesystem;
using rmc::trajectory::checkWithinJointLimits;
using rmc::trajectory::TimeScaling;
using rmc::trajectory::Trajectory;
using rmc::trajectory::TrajectoryKind;
using rmc::trajectory::trajectoryLimits;
using rmc::trajectory::TrajectorySpec;

std::optional<dyn::Model> loadUrdfFile(const std::string& file, const std::string& path, const std::string& where,
                                       const std::string& base_directory, const Eigen::Vector3d& gravity,
                                       const std::string& base_link, const std::string& tip_link, Checker& check,
                                       std::vector<std::string>& warnings, std::string& resolved) {
  const std::optional<std::string> found = resolveFile(file, base_directory);
  if (!found) {
    check.error(where, "file not found: \"" + file + "\" (looked in " +
                           (base_directory.empty() ? std::string() : "\"" + base_directory + "\" and ") +
                           "the current directory)");
    return std::nullopt;
  }
  resolved = *found;
  try {
    dyn::ModelOptions options;
    options.gravity = gravity;
    options.base_link = base_link;
    options.tip_link = tip_link;
    dyn::Model model = dyn::buildModelFromUrdfFile(*found, options);
    for (const std::string& w : model.warnings) warnings.push_back(path + ": " + *found + ": " + w);
    return model;
  } catch (const std::exception& e) {
    check.error(path, e.what());
    return std::nullopt;
  }
}

namespace {

std::optional<dyn::Model> loadUrdf(const YAML::Node& node,
                                   const std::string& path,
                                   const std::string& base_directory,
                                   const Eigen::Vector3d& gravity,
                                   Checker& check,
                                   std::vector<std::string>& warnings,
                                   std::string& resolved,
                                   std::string& base_link,
                                   std::string& tip_link) {
  // A path, or {urdf: PATH, base: LINK, tip: LINK} for a chain of the URDF's tree.
  std::optional<std::string> file;
  std::string where = path;
  if (node.IsMap()) {
    if (check.map(node, path, {"urdf", "base", "tip"})) {
      if (!node["urdf"]) check.error(child(path, "urdf"), "required: the URDF file path");
      else file = check.word(node["urdf"], child(path, "urdf"), "a URDF file path");
      if (node["base"]) {
        if (const auto b = check.word(node["base"], child(path, "base"), "a link name")) base_link = *b;
      }
      if (node["tip"]) {
        if (const auto t = check.word(node["tip"], child(path, "tip"), "a link name")) tip_link = *t;
      }
    }
    where = child(path, "urdf");
  } else {
    file = check.word(node, path, "a URDF file path (or a map with urdf, base, tip)");
  }
  if (!file) return std::nullopt;
  return loadUrdfFile(*file, path, where, base_directory, gravity, base_link, tip_link, check, warnings, resolved);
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

std::vector<std::string> registeredIds(const RobotOptions& options) {
  std::vector<std::string> ids;
  for (const ctl::SchemeDefinition& s : ctl::schemes()) ids.push_back(s.id);
  for (const ctl::SchemeDefinition* s : options.extra_schemes) ids.push_back(s->id);
  return ids;
}

const ctl::SchemeDefinition* lookupScheme(const std::string& id, const RobotOptions& options) {
  if (const ctl::SchemeDefinition* s = ctl::findScheme(id)) return s;
  for (const ctl::SchemeDefinition* s : options.extra_schemes) {
    if (s->id == id) return s;
  }
  return nullptr;
}

// The trajectory: exactly one kind (hold, quintic, sine, waypoints) plus the options shared by all kinds.
// Targets, waypoints and the sine's extremes must be within the robot's joint limits (errors); quintic and
// waypoint motion times that would exceed the velocity or acceleration limits are stretched (warnings).
}  // namespace

void readTrajectorySection(const YAML::Node& node, const std::optional<dyn::Model>& model,
                           const Eigen::VectorXd* start, bool program_required, Checker& check, RobotConfig& robot) {
  TrajectorySpec& spec = robot.trajectory;
  std::vector<std::string>& warnings = robot.warnings;
  const int dof = model ? model->dof() : -1;
  const std::vector<std::string> joint_names = model ? model->joint_names : std::vector<std::string>{};
  if (model) spec.limits = trajectoryLimits(*model);
  const std::vector<std::string> keys = {"hold", "quintic", "sine", "waypoints", "start_time_s", "respect_limits",
                                         "max_acceleration"};
  const bool program = node && node.IsMap() &&
                       (node["hold"] || node["quintic"] || node["sine"] || node["waypoints"]);
  if (!program_required && (!node || (node.IsMap() && !program))) {
    // A robot file: limits only (or nothing); goals bring the motions.
    if (node && check.map(node, "trajectory", keys) && node["max_acceleration"]) {
      if (const auto a = check.perJoint(node["max_acceleration"], "trajectory.max_acceleration", dof, joint_names,
                                        kNonNegative);
          a && model && a->size() == dof)
        spec.limits = trajectoryLimits(*model, *a);
    }
    return;
  }
  robot.has_trajectory = true;
  if (!node) {
    check.error("trajectory",
                "required: one of hold {target}, quintic {target, duration_s}, "
                "sine {center, amplitude, frequency_hz}, waypoints {points, durations or duration_s}");
    return;
  }
  if (!check.map(node, "trajectory", keys)) return;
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
    if (const auto t = check.number(node["start_time_s"], "trajectory.start_time_s", kTime))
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
      required(hold, "trajectory.hold", "target", kPosition, spec.target);
      withinLimits(spec.target, "trajectory.hold.target", false);
    }
  } else if (const YAML::Node quintic = node["quintic"]) {
    spec.kind = TrajectoryKind::kQuintic;
    if (check.map(quintic, "trajectory.quintic", {"target", "duration_s"})) {
      required(quintic, "trajectory.quintic", "target", kPosition, spec.target);
      withinLimits(spec.target, "trajectory.quintic.target");
      if (!quintic["duration_s"]) {
        check.error("trajectory.quintic.duration_s", "required: the motion time in seconds (a number > 0)");
      } else if (const auto d =
                     check.number(quintic["duration_s"], "trajectory.quintic.duration_s", kDuration)) {
        spec.duration_s = *d;
      }
    }
  } else if (const YAML::Node sine = node["sine"]) {
    spec.kind = TrajectoryKind::kSine;
    if (check.map(sine, "trajectory.sine", {"center", "amplitude", "frequency_hz"})) {
      required(sine, "trajectory.sine", "center", kPosition, spec.center);
      required(sine, "trajectory.sine", "amplitude", kPosition, spec.amplitude);
      required(sine, "trajectory.sine", "frequency_hz", kFrequency, spec.frequency_hz);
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
          if (const auto q = check.perJoint(points[k], what, dof, joint_names, kPosition)) {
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
        if (const auto d = perWaypoint(durations, child(path, "durations"), kDuration,
                                       "one per segment; segment k ends at points[k]", false)) {
          spec.segment_durations_s = *d;
        }
      } else if (const auto d = check.number(total, child(path, "duration_s"), kDuration)) {
        spec.duration_s = *d;
      }
      if (const YAML::Node dwell = waypoints["dwell_s"]) {
        if (const auto d = perWaypoint(dwell, child(path, "dwell_s"), kTime, "one per waypoint", true))
          spec.dwell_s = *d;
      }
    }
  }

  // Build the trajectory once to report the stretched motion times (makeTrajectory() builds the same).
  if (check.errors.size() != errors_before || !model || !start || start->size() != dof) return;
  try {
    const Trajectory trajectory(spec, *start);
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
  // Sines are excitation signals and are never rescaled: one beyond the limits is refused, as the trajectory
  // generator refuses it (checkReference); `respect_limits: false` lets rmc sim run it anyway (a warning), never a
  // non-finite one.
  if (spec.kind == TrajectoryKind::kSine) {
    for (int i = 0; i < dof; ++i) {
      const double omega = 2.0 * std::numbers::pi * spec.frequency_hz[i];
      const double velocity = std::abs(spec.amplitude[i]) * omega, acceleration = velocity * omega;
      const double velocity_limit = spec.limits.velocity[i], acceleration_limit = spec.limits.acceleration[i];
      std::ostringstream out;
      const bool finite = std::isfinite(velocity) && std::isfinite(acceleration);
      if (velocity > velocity_limit || !std::isfinite(velocity))
        out << " " << velocity << " rad/s (limit " << velocity_limit << " rad/s)";
      if (acceleration > acceleration_limit || !std::isfinite(acceleration))
        out << (out.str().empty() ? "" : " and") << " " << acceleration << " rad/s^2 (limit " << acceleration_limit
            << " rad/s^2)";
      if (out.str().empty()) continue;
      const std::string what = "trajectory.sine: joint " + joint_names[static_cast<std::size_t>(i)] + " peaks at" +
                               out.str();
      if (spec.respect_limits || !finite) {
        check.errors.push_back(what + "; a sine is never rescaled: expected a smaller amplitude or frequency" +
                               (finite ? " (or trajectory.respect_limits: false, rmc sim only: the trajectory "
                                         "generator refuses it)"
                                       : std::string()));
      } else {
        warnings.push_back(what + "; sine trajectories are not rescaled (trajectory.respect_limits: false)");
      }
    }
  }
}


void readControlSections(const YAML::Node& root, const std::optional<dyn::Model>& controller_model,
                         const RobotOptions& options, Checker& check, RobotConfig& s) {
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

  // The bridge's driver and its options (passed to the driver as they are).
  if (const YAML::Node driver = root["driver"]) {
    if (check.map(driver, "driver", {"name", "options"})) {
      s.driver.given = true;
      if (!driver["name"]) check.error("driver.name", "required: a driver plugin name (sim) or a path to librmc_driver_<name>.so");
      else if (const auto name = check.word(driver["name"], "driver.name", "a driver plugin name or path")) s.driver.name = *name;
      if (const YAML::Node o = driver["options"]) {
        if (!o.IsMap()) {
          check.error("driver.options", "expected a map (the driver's own options), got " + describe(o));
        } else {
          YAML::Emitter out;
          out << YAML::Flow << o;
          s.driver.options_yaml = out.c_str();
        }
      }
    }
  }
}

namespace {

bool isRobotFileName(const std::string& name) {
  const std::string ext = fs::path(name).extension().string();
  return ext == ".yaml" || ext == ".yml";
}

// Maps merged key by key; anything else in `overlay` replaces what `base` has.
void mergeInto(YAML::Node base, const YAML::Node& overlay) {
  for (const auto& entry : overlay) {
    const std::string key = entry.first.Scalar();
    YAML::Node existing = base[key];
    if (existing.IsDefined() && existing.IsMap() && entry.second.IsMap()) {
      mergeInto(existing, entry.second);
    } else {
      base[key] = entry.second;
    }
  }
}

}  // namespace

YAML::Node includeRobotFile(const YAML::Node& root, const std::string& base_directory, Checker& check) {
  if (!root.IsMap() || !root["robot"] || !root["robot"].IsScalar() || !isRobotFileName(root["robot"].Scalar()))
    return root;
  const std::string name = root["robot"].Scalar();
  const std::optional<std::string> found = resolveFile(name, base_directory);
  if (!found) {
    check.error("robot", "robot file not found: \"" + name + "\" (looked in " +
                             (base_directory.empty() ? std::string() : "\"" + base_directory + "\" and ") +
                             "the current directory)");
    return root;
  }
  YAML::Node robot;
  try {
    robot = YAML::Clone(loadOneDocument(readTextFile(*found, "robot file"), *found, "robot"));
  } catch (const ConfigError& e) {
    for (const std::string& line : e.errors()) check.error("robot", line);
    return root;
  }
  if (!robot.IsMap()) {
    check.error("robot", *found + ": expected a robot file (a map with robot, controller, ...), got " + describe(robot));
    return root;
  }
  if (robot["robot"] && robot["robot"].IsScalar() && isRobotFileName(robot["robot"].Scalar())) {
    check.error("robot", *found + ": robot: a robot file cannot include another robot file");
    return root;
  }
  // The robot file's URDF path is relative to the robot file.
  const std::string robot_directory = fs::path(*found).parent_path().string();
  auto absolute = [&](YAML::Node node) {
    if (!node || !node.IsScalar()) return;
    if (const auto urdf = resolveFile(node.Scalar(), robot_directory)) node = *urdf;
  };
  if (robot["robot"] && robot["robot"].IsMap()) absolute(robot["robot"]["urdf"]);
  else absolute(robot["robot"]);
  YAML::Node overlay = YAML::Clone(root);
  overlay.remove("robot");
  mergeInto(robot, overlay);
  return robot;
}

std::optional<dyn::Model> readRobotModel(const YAML::Node& root, const std::string& base_directory, Checker& check,
                                         RobotConfig& s) {
  if (root["gravity"]) {
    if (const auto g = check.numbers(root["gravity"], "gravity", 3, Bound{-1000.0, false, 1000.0})) s.gravity = *g;
  }
  if (root["rate_hz"]) {
    if (const auto r = check.number(root["rate_hz"], "rate_hz", kRate)) s.rate_hz = *r;
  }
  if (!root["robot"]) {
    check.error("robot", "required: the URDF of the controller's model");
    return std::nullopt;
  }
  return loadUrdf(root["robot"], "robot", base_directory, s.gravity, check, s.warnings, s.robot_path, s.base_link,
                  s.tip_link);
}

long RobotConfig::steps() const { return std::lround(duration_s * rate_hz); }

namespace {
RobotConfig loadRobotNode(YAML::Node root, const std::string& base_directory, const RobotOptions& options,
                          const std::string& source_name) {
  Checker check;
  check.top_level = "robot file";
  for (const std::string& assignment : options.overrides) applyOverride(root, assignment, check);
  root = includeRobotFile(root, base_directory, check);
  RobotConfig s;
  s.source = source_name;
  s.directory = base_directory;
  // `plant` and `duration_s` are a scenario's: allowed (a service given a scenario) but not read here.
  if (!check.map(root, "",
                 {"robot", "gravity", "rate_hz", "duration_s", "plant", "trajectory", "controller", "estimator",
                  "safety", "driver"})) {
    throw ConfigError(check.errors);
  }
  if (root["duration_s"]) {
    if (const auto d = check.number(root["duration_s"], "duration_s", kDuration)) s.duration_s = *d;
  }
  std::optional<dyn::Model> model = readRobotModel(root, base_directory, check, s);
  readTrajectorySection(root["trajectory"], model, nullptr, false, check, s);
  readControlSections(root, model, options, check, s);
  if (!check.errors.empty()) throw ConfigError(check.errors);
  s.controller_model = std::move(*model);
  return s;
}
}  // namespace

RobotConfig loadRobotFile(const std::string& path, const RobotOptions& options) {
  const YAML::Node root = loadOneDocument(readTextFile(path, "robot file"), path, "robot");
  return loadRobotNode(root, fs::path(path).parent_path().string(), options, path);
}

RobotConfig loadRobotString(const std::string& yaml, const std::string& base_directory, const RobotOptions& options,
                            const std::string& source_name) {
  return loadRobotNode(loadOneDocument(yaml, source_name, "robot"), base_directory, options, source_name);
}

rmc::safety::SupervisorConfig makeSupervisorConfig(const RobotConfig& robot, bool lockstep) {
  rmc::safety::SupervisorConfig config = rmc::safety::bridgeSupervisorDefaults(1.0 / robot.rate_hz, lockstep);
  rmc::safety::applySafetySettings(robot.safety, config);
  return config;
}

}  // namespace rmc::robot
