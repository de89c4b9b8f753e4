#include "rmc/safety/safety_settings.hpp"

#include <tinyxml2.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "rmc/safety/safety_supervisor.hpp"

namespace rmc::safety {

namespace ctl = rmc::control;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

std::string joinedNames(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

ctl::ParameterSchema makeSchema() {
  ctl::ParameterSchema s;
  s.choice(
      "collision.enabled",
      "collision detection: a controlled stop (reason COLLISION) when an estimated external joint torque "
      "(momentum observer) exceeds collision.threshold",
      {"true", "false"}, "true");
  s.perJoint(
      "collision.threshold", "N m",
      "|tau_ext,i| above this stops the robot (reason COLLISION). An unmodelled payload or friction is an "
      "external torque too: see docs/sim.md for how to choose it",
      20.0);
  s.perJoint("collision.observer_gain", "1/s",
             "K_O, the momentum observer's bandwidth: tau_ext,i reaches 63 % of a step after 1 / K_O", 100.0);
  s.perJoint("max_tracking_error", "rad",
             "|q_d,i - q_i| above this stops the robot (reason TRACKING_ERROR); default: not checked", 1.0);
  s.choice(
      "limits.braking_distance",
      "stop (reason POSITION_LIMIT) when the stopping point q + qd T + qd|qd| / (2 a_stop) + a_stop / (2 "
      "stop_gain^2) would pass the limit - margin",
      {"true", "false"}, "true");
  s.perJoint(
      "limits.margin", "rad",
      "distance kept from the URDF limits (and <safety_controller> soft limits) by the braking-distance "
      "check and the setpoint clamp",
      0.01, 0.0, false);
  s.choice("limits.clamp_setpoints", "setpoints are clamped into [lower + margin, upper - margin]",
           {"true", "false"}, "true");
  return s;
}

// A number given for every joint at once that is out of range: one error without a joint, not n of them.
bool scalarOutOfRange(const ctl::ParameterSpec& spec, const ctl::RawParameter& raw, std::string& what) {
  if (raw.is_text || raw.numbers.size() != 1 || spec.shape == ctl::ParameterShape::kChoice) return false;
  const double v = raw.numbers[0];
  const bool below = spec.minimum_exclusive ? !(v > spec.minimum) : !(v >= spec.minimum);
  if (std::isfinite(v) && !below && v <= spec.maximum) return false;
  std::ostringstream out;
  out << v << " is out of range, expected " << (spec.minimum_exclusive ? "> " : ">= ") << spec.minimum << " ["
      << spec.unit << "] (a finite number for every joint, or a list of one per joint)";
  what = out.str();
  return true;
}

}  // namespace

const ctl::ParameterSchema& safetySchema() {
  static const ctl::ParameterSchema schema = makeSchema();
  return schema;
}

SafetySettings resolveSafetySettings(const std::map<std::string, ctl::RawParameter>& given,
                                     const rmc::dynamics::Model& model,
                                     const std::string& path,
                                     std::vector<std::string>& errors) {
  const ctl::ParameterSchema& schema = safetySchema();
  const std::string prefix = path.empty() ? "" : path + ".";
  std::map<std::string, ctl::RawParameter> checked;
  for (const auto& [key, raw] : given) {
    const ctl::ParameterSpec* spec = schema.find(key);
    std::string what;
    if (spec && scalarOutOfRange(*spec, raw, what)) {
      errors.push_back(prefix + key + ": " + what);
      continue;  // resolved to its default below; the error is reported
    }
    checked[key] = raw;
  }
  std::vector<std::string> found;
  const ctl::ParameterValues values = ctl::resolveParameters(schema, checked, model, path, found);
  // A list of the wrong length: say which joints the values are for.
  for (std::string& e : found) {
    if (e.find(": has ") != std::string::npos && e.find("(one per joint)") != std::string::npos) {
      e.replace(e.find("(one per joint)"), 15, "(one per joint: " + joinedNames(model.joint_names) + ")");
    }
    errors.push_back(e);
  }
  SafetySettings s;
  s.collision_enabled = values.choice("collision.enabled") == "true";
  s.collision_threshold = values.vector("collision.threshold");
  s.observer_gain = values.vector("collision.observer_gain");
  s.tracking_error_enabled = given.count("max_tracking_error") > 0;
  s.max_tracking_error = values.vector("max_tracking_error");
  s.braking_distance = values.choice("limits.braking_distance") == "true";
  s.limit_margin = values.vector("limits.margin");
  s.clamp_setpoints = values.choice("limits.clamp_setpoints") == "true";
  s.soft_lower_limits = Eigen::VectorXd::Constant(model.dof(), -kInfinity);
  s.soft_upper_limits = Eigen::VectorXd::Constant(model.dof(), kInfinity);
  return s;
}

SafetySettings defaultSafetySettings(const rmc::dynamics::Model& model) {
  std::vector<std::string> errors;
  return resolveSafetySettings({}, model, "safety", errors);
}

void readUrdfSoftLimits(const std::string& urdf_path,
                        const rmc::dynamics::Model& model,
                        Eigen::VectorXd& soft_lower,
                        Eigen::VectorXd& soft_upper,
                        std::vector<std::string>& problems) {
  const int n = model.dof();
  soft_lower = Eigen::VectorXd::Constant(n, -kInfinity);
  soft_upper = Eigen::VectorXd::Constant(n, kInfinity);
  tinyxml2::XMLDocument document;
  if (document.LoadFile(urdf_path.c_str()) != tinyxml2::XML_SUCCESS) {
    problems.push_back(
        urdf_path + ": cannot read the URDF for its <safety_controller> soft limits: " + document.ErrorStr());
    return;
  }
  const tinyxml2::XMLElement* robot = document.FirstChildElement("robot");
  if (!robot) return;  // the model loader has reported this already
  for (const tinyxml2::XMLElement* joint = robot->FirstChildElement("joint"); joint;
       joint = joint->NextSiblingElement("joint")) {
    const char* name = joint->Attribute("name");
    const tinyxml2::XMLElement* safety = joint->FirstChildElement("safety_controller");
    if (!name || !safety) continue;
    const int i = model.jointIndex(name);
    if (i < 0) continue;  // a fixed joint, or outside the chain the model uses
    const auto& limits = model.limits[static_cast<std::size_t>(i)];
    const std::string where = urdf_path + ": joint " + name + " <safety_controller ";
    for (const bool lower : {true, false}) {
      const char* attribute = lower ? "soft_lower_limit" : "soft_upper_limit";
      const char* text = safety->Attribute(attribute);
      if (!text) continue;
      double value = 0.0;
      if (safety->QueryDoubleAttribute(attribute, &value) != tinyxml2::XML_SUCCESS || !std::isfinite(value)) {
        problems.push_back(where + attribute + ">: expected a number, got \"" + text + "\"");
        continue;
      }
      if (limits.hasPositionLimits() && (value < limits.lower || value > limits.upper)) {
        std::ostringstream out;
        out << where << attribute << ">: " << value << " is outside the joint's limits [" << limits.lower
            << ", " << limits.upper << "]";
        problems.push_back(out.str());
        continue;
      }
      (lower ? soft_lower : soft_upper)[i] = value;
    }
    if (soft_lower[i] > soft_upper[i]) {
      std::ostringstream out;
      out << where << ">: soft_lower_limit " << soft_lower[i] << " is above soft_upper_limit "
          << soft_upper[i];
      problems.push_back(out.str());
      soft_lower[i] = -kInfinity;
      soft_upper[i] = kInfinity;
    }
  }
}

void applySafetySettings(const SafetySettings& s, SupervisorConfig& c) {
  c.collision_detection = s.collision_enabled;
  c.collision_threshold = s.collision_threshold;
  c.observer_gain = s.observer_gain;
  c.max_tracking_error = s.tracking_error_enabled ? s.max_tracking_error : Eigen::VectorXd();
  c.braking_distance_check = s.braking_distance;
  c.limit_margin = s.limit_margin;
  c.clamp_setpoints = s.clamp_setpoints;
  c.soft_lower_limits = s.soft_lower_limits;
  c.soft_upper_limits = s.soft_upper_limits;
}

}  // namespace rmc::safety
