// Parameters declared once (ros2_controllers' parameter schemas): name, unit, description, shape, default and
// validation in one place. Loading checks every given value against its declaration and reports every error at
// once, each naming the key path and the expected value.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"

namespace rmc::control {

enum class ParameterShape {
  kScalar,            // one number
  kPerJoint,          // one number per joint; a single number in the input is broadcast to every joint
  kChoice,            // one of `choices` (a string)
};

struct ParameterSpec {
  std::string name;           // the chapter's symbol in snake_case: kp, kv, ki, lambda, gamma, ...
  std::string unit;           // e.g. "N m/rad", "1/s^2", "-"
  std::string description;
  ParameterShape shape = ParameterShape::kPerJoint;
  // Default: a constant (broadcast per joint), or computed from the controller's model (per joint).
  double default_value = 0.0;
  std::function<Eigen::VectorXd(const rmc::dynamics::Model&)> default_from_model;
  std::string default_choice;           // kChoice
  std::vector<std::string> choices;     // kChoice
  double minimum = -std::numeric_limits<double>::infinity();
  double maximum = std::numeric_limits<double>::infinity();
  bool minimum_exclusive = false;       // value must be > minimum (else >= minimum)
  // May change while the robot runs (`rmc param set`, applied at a step boundary with a bumpless blend of the
  // torque). Every scheme parameter is live unless its declaration says otherwise.
  bool live = true;
};

// A scheme's parameters: declaration order is the order of --help and of the docs table.
class ParameterSchema {
 public:
  ParameterSchema& add(ParameterSpec spec);
  // Shorthands for the common cases.
  ParameterSchema& perJoint(std::string name, std::string unit, std::string description, double default_value,
                            double minimum = 0.0, bool minimum_exclusive = true);
  ParameterSchema& perJoint(std::string name, std::string unit, std::string description,
                            std::function<Eigen::VectorXd(const rmc::dynamics::Model&)> default_from_model,
                            double minimum = 0.0, bool minimum_exclusive = true);
  ParameterSchema& scalar(std::string name, std::string unit, std::string description, double default_value,
                          double minimum = 0.0, bool minimum_exclusive = true);
  ParameterSchema& choice(std::string name, std::string description, std::vector<std::string> choices,
                          std::string default_choice);

  const std::vector<ParameterSpec>& specs() const { return specs_; }
  const ParameterSpec* find(const std::string& name) const;

 private:
  std::vector<ParameterSpec> specs_;
};

// A raw value as read from YAML or a --set flag: numbers (one, or one per joint) or a word.
struct RawParameter {
  std::vector<double> numbers;
  std::string text;
  bool is_text = false;
};

// Resolved values: every parameter of the schema, per-joint ones as n-vectors.
class ParameterValues {
 public:
  const Eigen::VectorXd& vector(const std::string& name) const;   // per-joint (or a scalar as a 1-vector)
  double scalar(const std::string& name) const;
  const std::string& choice(const std::string& name) const;
  bool has(const std::string& name) const;

  void set(const std::string& name, Eigen::VectorXd value) { numbers_[name] = std::move(value); }
  void setChoice(const std::string& name, std::string value) { choices_[name] = std::move(value); }

 private:
  std::map<std::string, Eigen::VectorXd> numbers_;
  std::map<std::string, std::string> choices_;
};

// Validates `given` against `schema` for a robot of `model.dof()` joints. Unknown keys, wrong sizes, non-finite
// numbers, values out of range and unknown choices are appended to `errors` as "<path>.<name>: ...", naming the
// expected value; keys in `ignored_keys` (e.g. "scheme") are skipped. Missing keys take their defaults.
ParameterValues resolveParameters(const ParameterSchema& schema, const std::map<std::string, RawParameter>& given,
                                  const rmc::dynamics::Model& model, const std::string& path,
                                  std::vector<std::string>& errors,
                                  const std::vector<std::string>& ignored_keys = {});

}  // namespace rmc::control
