// The URDF loader: structure, fixed-joint merging, options, and the documented errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "test_robots.hpp"

namespace {

using namespace rmc::dynamics;

const char* kInertial = R"(<inertial><origin xyz="0.1 0 0.05" rpy="0 0 0"/><mass value="1.5"/>
  <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial>)";

// base -> j1 (revolute z) -> l1 -> j2 (kind/extra) -> l2
std::string twoLink(const std::string& j2_type, const std::string& l2_inertial, const std::string& extra = "") {
  return std::string(R"(<?xml version="1.0"?><robot name="two">
  <link name="base"/>
  <link name="l1">)") + kInertial + R"(</link>
  <link name="l2">)" + l2_inertial + R"(</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <joint name="j2" type=")" + j2_type + R"("><parent link="l1"/><child link="l2"/><origin xyz="0.4 0 0" rpy="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="20" velocity="3"/></joint>)" + extra + "</robot>";
}

std::string errorOf(const std::string& xml, const ModelOptions& options = {}) {
  try {
    buildModelFromUrdfString(xml, options, "test.urdf");
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

TEST(UrdfModelBuilder, LoadsJointsInChainOrderWithLimits) {
  const Model model = buildModelFromUrdfFile(rmc::test::robotPath("panda"));
  ASSERT_EQ(model.dof(), 7);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(model.joint_names[static_cast<std::size_t>(i)], "panda_joint" + std::to_string(i + 1));
    EXPECT_EQ(model.parent[static_cast<std::size_t>(i)], i - 1);
  }
  EXPECT_DOUBLE_EQ(model.limits[0].effort, 87.0);
  EXPECT_DOUBLE_EQ(model.limits[0].upper, 2.8973);
  EXPECT_DOUBLE_EQ(model.limits[0].velocity, 2.175);
  EXPECT_EQ(model.robot_name, "panda");
  EXPECT_EQ(model.base_link, "panda_link0");
  // The hand and fingers are merged into link 7: moving mass = all links but link0.
  double moving_mass = 0.0;
  for (const auto& inertia : model.inertia) moving_mass += inertia.mass;
  EXPECT_NEAR(moving_mass, 16.822132, 1e-9);
  EXPECT_GE(model.frameIndex("panda_hand_tcp"), 0);
  EXPECT_EQ(model.frames[static_cast<std::size_t>(model.frameIndex("panda_hand_tcp"))].body, 6);
}

TEST(UrdfModelBuilder, MovingMassOfEveryRobotMatchesItsReadme) {
  const std::vector<std::pair<std::string, double>> expected{
      {"panda", 16.822132}, {"ur5", 16.9939}, {"iiwa14", 25.61}, {"puma560", 23.45}, {"planar2", 0.59941}};
  for (const auto& [name, mass] : expected) {
    const Model model = buildModelFromUrdfFile(rmc::test::robotPath(name));
    double total = 0.0;
    for (const auto& inertia : model.inertia) total += inertia.mass;
    EXPECT_NEAR(total, mass, 1e-9) << name;
  }
}

TEST(UrdfModelBuilder, PumaGravityAtZeroMatchesPublishedReference) {
  const Model model = buildModelFromUrdfFile(rmc::test::robotPath("puma560"));
  Data data(model);
  const Eigen::VectorXd g = computeGravity(model, data, Eigen::VectorXd::Zero(6));
  Eigen::VectorXd expected(6);
  expected << 0, 37.48366665, 0.24892875, 0, 0, 0;
  EXPECT_LT((g - expected).cwiseAbs().maxCoeff(), 1e-7) << g.transpose();
  // PUMA's published link-3 inertia violates the triangle inequality: a warning, not an error.
  bool warned = false;
  for (const auto& w : model.warnings) warned |= w.find("link3") != std::string::npos && w.find("triangle") != std::string::npos;
  EXPECT_TRUE(warned);
  // Its effort and velocity limits are unknown (0 in the file).
  EXPECT_FALSE(model.limits[0].effortKnown());
  EXPECT_TRUE(std::isinf(model.effortLimits()[0]));
}

TEST(UrdfModelBuilder, StrictModeRejectsTriangleInequalityViolation) {
  ModelOptions options;
  options.strict_physical_consistency = true;
  try {
    buildModelFromUrdfFile(rmc::test::robotPath("puma560"), options);
    FAIL() << "strict mode accepted PUMA link3";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("triangle"), std::string::npos) << e.what();
  }
}

TEST(UrdfModelBuilder, FixedChildIsMergedExactly) {
  // l2 attached by a fixed joint must give the same dynamics as one body carrying both inertias.
  const Model merged = buildModelFromUrdfString(twoLink("fixed", kInertial));
  ASSERT_EQ(merged.dof(), 1);
  EXPECT_NEAR(merged.inertia[0].mass, 3.0, 1e-15);
  // Compare with KDL-independent physics: the gravity torque of both COMs about joint 1 is zero (vertical axis),
  // and the inertia about z is I1_zz' + I2_zz' with the parallel axis terms.
  Data data(merged);
  const Eigen::MatrixXd m = crba(merged, data, Eigen::VectorXd::Zero(1));
  // l1: izz 0.025 + 1.5 (0.1^2) ; l2 at (0.4,0,0) rotated 0.3 about x, COM (0.1, 0, 0.05) in l2 coordinates.
  const Eigen::Matrix3d rx = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d c2 = Eigen::Vector3d(0.4, 0, 0) + rx * Eigen::Vector3d(0.1, 0, 0.05);
  const Eigen::Matrix3d i2 = rx * Eigen::Vector3d(0.02, 0.03, 0.025).asDiagonal() * rx.transpose();
  const double expected = 0.025 + 1.5 * 0.01 + i2(2, 2) + 1.5 * (c2.x() * c2.x() + c2.y() * c2.y());
  EXPECT_NEAR(m(0, 0), expected, 1e-14);
  EXPECT_EQ(merged.frames[static_cast<std::size_t>(merged.frameIndex("l2"))].body, 0);
}

TEST(UrdfModelBuilder, BaseAndTipSelectASubChain) {
  ModelOptions options;
  options.base_link = "panda_link2";
  options.tip_link = "panda_link5";
  const Model model = buildModelFromUrdfFile(rmc::test::robotPath("panda"), options);
  ASSERT_EQ(model.dof(), 3);
  EXPECT_EQ(model.joint_names[0], "panda_joint3");
  EXPECT_EQ(model.joint_names[2], "panda_joint5");
  EXPECT_EQ(model.tip_link, "panda_link5");
}

TEST(UrdfModelBuilder, GravityIsConfigurable) {
  ModelOptions options;
  options.gravity = Eigen::Vector3d(0, 0, -1.62);   // the Moon
  const Model moon = buildModelFromUrdfFile(rmc::test::robotPath("panda"), options);
  const Model earth = buildModelFromUrdfFile(rmc::test::robotPath("panda"));
  Data dm(moon), de(earth);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.4);
  EXPECT_LT((computeGravity(moon, dm, q) * 9.81 / 1.62 - computeGravity(earth, de, q)).norm(), 1e-12);
}

TEST(UrdfModelBuilder, ZeroEffortOrVelocityLimitWarnsAsUnknown) {
  std::string xml = twoLink("revolute", kInertial);
  xml.replace(xml.find("effort=\"20\" velocity=\"3\""), 24, "effort=\"0\" velocity=\"0\"");
  const Model model = buildModelFromUrdfString(xml);
  int effort_warnings = 0, velocity_warnings = 0;
  for (const auto& w : model.warnings) {
    if (w.find("'j2'") != std::string::npos && w.find("effort") != std::string::npos) ++effort_warnings;
    if (w.find("'j2'") != std::string::npos && w.find("velocity") != std::string::npos) ++velocity_warnings;
  }
  EXPECT_EQ(effort_warnings, 1);
  EXPECT_EQ(velocity_warnings, 1);
  EXPECT_TRUE(std::isinf(model.effortLimits()[1]));
  EXPECT_DOUBLE_EQ(model.effortLimits()[0], 50.0);
}

TEST(UrdfModelBuilder, MissingFileNamesTheFile) {
  try {
    buildModelFromUrdfFile("/nonexistent/robot.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
}

TEST(UrdfModelBuilder, MalformedXmlNamesTheLine) {
  const std::string message = errorOf("<robot name=\"x\">\n<link name=\"a\">\n</robot>");
  EXPECT_NE(message.find("test.urdf"), std::string::npos) << message;
  EXPECT_NE(message.find("malformed XML"), std::string::npos) << message;
  EXPECT_NE(message.find("line"), std::string::npos) << message;
}

TEST(UrdfModelBuilder, MovingBodyWithoutInertialNamesTheLinkAndJoint) {
  const std::string message = errorOf(twoLink("revolute", ""));
  EXPECT_NE(message.find("link 'l2'"), std::string::npos) << message;
  EXPECT_NE(message.find("'j2'"), std::string::npos) << message;
  EXPECT_NE(message.find("<inertial>"), std::string::npos) << message;
}

TEST(UrdfModelBuilder, NegativeMassNamesTheLink) {
  const std::string message = errorOf(twoLink(
      "revolute", R"(<inertial><mass value="-2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)"));
  EXPECT_NE(message.find("link 'l2'"), std::string::npos) << message;
  EXPECT_NE(message.find("<mass value=\"-2\">"), std::string::npos) << message;
}

TEST(UrdfModelBuilder, NonPositiveDefiniteInertiaNamesTheLink) {
  const std::string message = errorOf(twoLink(
      "revolute", R"(<inertial><mass value="1"/><inertia ixx="1" ixy="2" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)"));
  EXPECT_NE(message.find("link 'l2'"), std::string::npos) << message;
  EXPECT_NE(message.find("not positive definite"), std::string::npos) << message;
}

TEST(UrdfModelBuilder, FloatingAndPlanarJointsAreRejectedByName) {
  for (const std::string type : {"floating", "planar"}) {
    const std::string message = errorOf(twoLink(type, kInertial));
    EXPECT_NE(message.find("joint 'j2'"), std::string::npos) << message;
    EXPECT_NE(message.find(type), std::string::npos) << message;
  }
}

TEST(UrdfModelBuilder, ReportsEveryProblemAtOnce) {
  std::string xml = twoLink(
      "revolute", R"(<inertial><mass value="-1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)");
  xml.replace(xml.find("<mass value=\"1.5\"/>"), 19, "<mass value=\"-3\"/>");
  try {
    buildModelFromUrdfString(xml, {}, "test.urdf");
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_EQ(e.problems().size(), 2u) << e.what();
    EXPECT_NE(std::string(e.what()).find("'l1'"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'l2'"), std::string::npos);
  }
}

TEST(UrdfModelBuilder, UnknownBaseOrTipLinkIsNamed) {
  ModelOptions options;
  options.tip_link = "no_such_link";
  const std::string message = errorOf(twoLink("revolute", kInertial), options);
  EXPECT_NE(message.find("tip link 'no_such_link' not found"), std::string::npos) << message;
  options.tip_link.clear();
  options.base_link = "nowhere";
  EXPECT_NE(errorOf(twoLink("revolute", kInertial), options).find("base link 'nowhere'"), std::string::npos);
}

}  // namespace
