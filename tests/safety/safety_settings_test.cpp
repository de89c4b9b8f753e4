// The `safety:` section of a scenario: every key declared once (safetySchema), defaults, per-joint values,
// and bad input reported at once with the key and the joint; the URDF's <safety_controller> soft limits.
#include "rmc/safety/safety_settings.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

const std::string kRobots = std::string(RMC_SOURCE_DIR) + "/config/robots/";

rmc::sim::Scenario loadPanda(const std::vector<std::string>& sets) {
  rmc::sim::ScenarioOptions options;
  options.overrides = sets;
  return rmc::sim::loadScenarioFile(
      std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_computed_torque.yaml", options);
}

std::vector<std::string> errorsOf(const std::vector<std::string>& sets) {
  try {
    loadPanda(sets);
  } catch (const rmc::sim::ScenarioError& e) {
    return e.errors();
  }
  return {};
}

bool contains(const std::vector<std::string>& errors, const std::string& text) {
  for (const std::string& e : errors)
    if (e.find(text) != std::string::npos) return true;
  return false;
}

std::string joined(const std::vector<std::string>& errors) {
  std::string out;
  for (const std::string& e : errors) out += e + "\n";
  return out;
}

TEST(SafetySettings, EveryKeyIsDeclaredOnceWithUnitDefaultAndDescription) {
  const auto& specs = rmc::safety::safetySchema().specs();
  std::vector<std::string> names;
  for (const auto& spec : specs) {
    names.push_back(spec.name);
    EXPECT_FALSE(spec.description.empty()) << spec.name;
    if (spec.shape != rmc::control::ParameterShape::kChoice) {
      EXPECT_FALSE(spec.unit.empty()) << spec.name;
    } else {
      EXPECT_FALSE(spec.default_choice.empty()) << spec.name;
    }
  }
  for (const char* key :
       {"collision.enabled", "collision.threshold", "collision.observer_gain", "max_tracking_error",
        "limits.braking_distance", "limits.margin", "limits.clamp_setpoints"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), key), names.end()) << key;
  }
}

TEST(SafetySettings, DefaultsWithoutASafetySection) {
  const rmc::sim::Scenario s = loadPanda({});
  EXPECT_TRUE(s.safety.collision_enabled);
  EXPECT_EQ(s.safety.collision_threshold, Eigen::VectorXd::Constant(7, 20.0));
  EXPECT_EQ(s.safety.observer_gain, Eigen::VectorXd::Constant(7, 100.0));
  EXPECT_FALSE(s.safety.tracking_error_enabled);
  EXPECT_TRUE(s.safety.braking_distance);
  EXPECT_EQ(s.safety.limit_margin, Eigen::VectorXd::Constant(7, 0.01));
  EXPECT_TRUE(s.safety.clamp_setpoints);
  // panda.urdf has <safety_controller> soft limits (equal to its limits): read per joint.
  EXPECT_DOUBLE_EQ(s.safety.soft_lower_limits[3], -3.0718);
  EXPECT_DOUBLE_EQ(s.safety.soft_upper_limits[5], 3.7525);
  // The same settings reach the supervisor (makeSupervisorConfig), with the bridge's defaults.
  const rmc::safety::SupervisorConfig c = rmc::sim::makeSupervisorConfig(s);
  EXPECT_TRUE(c.collision_detection);
  EXPECT_TRUE(c.braking_distance_check);
  EXPECT_TRUE(c.clamp_setpoints);
  EXPECT_EQ(c.max_tracking_error.size(), 0);  // not checked
  EXPECT_DOUBLE_EQ(c.command_timeout_s, 20e-3);
  EXPECT_DOUBLE_EQ(c.max_torque_rate, 0.0);  // lockstep: no rate limit
  EXPECT_DOUBLE_EQ(c.fallback_effort, 1000.0);
}

TEST(SafetySettings, ScalarsBroadcastListsArePerJointAndSetWorks) {
  const rmc::sim::Scenario s = loadPanda({"safety.collision.threshold=10", "safety.collision.enabled=false",
                                          "safety.max_tracking_error=[0.1, 0.1, 0.1, 0.2, 0.3, 0.3, 0.3]",
                                          "safety.limits={margin: 0.05, braking_distance: false}"});
  EXPECT_FALSE(s.safety.collision_enabled);
  EXPECT_EQ(s.safety.collision_threshold, Eigen::VectorXd::Constant(7, 10.0));
  ASSERT_TRUE(s.safety.tracking_error_enabled);
  EXPECT_DOUBLE_EQ(s.safety.max_tracking_error[3], 0.2);
  EXPECT_DOUBLE_EQ(s.safety.max_tracking_error[6], 0.3);
  EXPECT_FALSE(s.safety.braking_distance);
  EXPECT_EQ(s.safety.limit_margin, Eigen::VectorXd::Constant(7, 0.05));
  const rmc::safety::SupervisorConfig c = rmc::sim::makeSupervisorConfig(s);
  EXPECT_FALSE(c.collision_detection);
  EXPECT_EQ(c.max_tracking_error.size(), 7);
  // The window of the braking check and the setpoint clamp: limits shrunk by the margin.
  const rmc::safety::SafetySupervisor supervisor(s.controller_model, c);
  EXPECT_NEAR(supervisor.windowLower()[3], -3.0718 + 0.05, 1e-12);
  EXPECT_NEAR(supervisor.windowUpper()[3], -0.0698 - 0.05, 1e-12);
}

TEST(SafetySettings, BadValuesNameTheKeyAndTheJointAllAtOnce) {
  const std::vector<std::string> errors =
      errorsOf({"safety.collision.threshold=[10, 10, 10, -1, 10, 10, 10]", "safety.collision.observer_gain=0",
                "safety.max_tracking_error=[0.1, 0.2]", "safety.limits.margin=.nan",
                "safety.collision.enabled=maybe", "safety.colision.threshold=3", "safety.limits.speed=1"});
  const std::string all = joined(errors);
  // <= 0 per joint: the key, the element and the joint.
  EXPECT_TRUE(contains(
      errors, "safety.collision.threshold[3] (joint panda_joint4): -1 is out of range, expected > 0 [N m]"))
      << all;
  // A scalar <= 0 or non-finite: one error for the key (for every joint).
  EXPECT_TRUE(contains(errors, "safety.collision.observer_gain: 0 is out of range, expected > 0 [1/s]"))
      << all;
  EXPECT_TRUE(contains(errors, "safety.limits.margin: nan is out of range, expected >= 0 [rad]")) << all;
  // A list of the wrong length names the joints it is for.
  EXPECT_TRUE(
      contains(errors,
               "safety.max_tracking_error: has 2 values, expected 1 or 7 (one per joint: panda_joint1, "
               "panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6, panda_joint7)"))
      << all;
  EXPECT_TRUE(contains(errors, "safety.collision.enabled: expected one of true, false, got 'maybe'")) << all;
  // Unknown keys, with the valid ones.
  EXPECT_TRUE(contains(
      errors, "safety.colision: unknown key (expected one of: collision, max_tracking_error, limits)"))
      << all;
  EXPECT_TRUE(contains(errors,
                       "safety.limits.speed: unknown key (expected one of: braking_distance, margin, "
                       "clamp_setpoints)"))
      << all;
  EXPECT_EQ(errors.size(), 7u) << all;
}

TEST(SafetySettings, InfiniteThresholdIsAnError) {
  const std::vector<std::string> errors = errorsOf({"safety.collision.threshold=.inf"});
  EXPECT_TRUE(contains(errors, "safety.collision.threshold: inf is out of range, expected > 0 [N m]"))
      << joined(errors);
}

TEST(SafetySettings, SoftLimitsFromTheUrdfAndTheirProblems) {
  const std::string dir = ::testing::TempDir() + "rmc_soft_limits/";
  std::filesystem::create_directories(dir);
  std::ifstream in(kRobots + "planar2.urdf");
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const rmc::dynamics::Model model = rmc::dynamics::buildModelFromUrdfFile(kRobots + "planar2.urdf");
  Eigen::VectorXd lower, upper;
  std::vector<std::string> problems;
  rmc::safety::readUrdfSoftLimits(kRobots + "planar2.urdf", model, lower, upper, problems);
  EXPECT_TRUE(problems.empty());
  EXPECT_TRUE(std::isinf(lower[0]) && std::isinf(upper[1]));  // none in planar2.urdf
  // Add soft limits to joint2 of a copy, one of them not a number.
  const std::string marker = "<joint name=\"joint2\"";
  const std::size_t at = urdf.find('>', urdf.find(marker));
  ASSERT_NE(at, std::string::npos);
  urdf.insert(at + 1, "<safety_controller soft_lower_limit=\"-1.5\" soft_upper_limit=\"abc\"/>");
  const std::string path = dir + "planar2_soft.urdf";
  std::ofstream(path) << urdf;
  problems.clear();
  rmc::safety::readUrdfSoftLimits(path, model, lower, upper, problems);
  EXPECT_DOUBLE_EQ(lower[1], -1.5);
  EXPECT_TRUE(std::isinf(upper[1]));
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(
      problems[0].find("joint joint2 <safety_controller soft_upper_limit>: expected a number, got \"abc\""),
      std::string::npos)
      << problems[0];
  problems.clear();
  rmc::safety::readUrdfSoftLimits(dir + "missing.urdf", model, lower, upper, problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("missing.urdf"), std::string::npos);
}

}  // namespace
