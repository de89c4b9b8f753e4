#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "../../common/src/dynamics/kernels.hpp"  // internal: the batched sin/cos of the joint transforms
#include "rmc/math/sincos.hpp"
#include "test_robots.hpp"

namespace {

using namespace rmc::dynamics;

// J qd equals the finite-difference velocity of the frame (linear) and the rotation rate (angular).
TEST(Kinematics, FrameJacobianMatchesFiniteDifferencesOnEveryRobot) {
  std::mt19937_64 rng(11);
  for (const std::string& name : rmc::test::robotNames()) {
    const Model model = buildModelFromUrdfFile(rmc::test::robotPath(name));
    Data data(model);
    for (const Frame& frame : model.frames) {
      if (frame.body < 0) continue;
      const int index = model.frameIndex(frame.name);
      const Eigen::VectorXd q = rmc::test::randomConfiguration(rng, model);
      const Eigen::VectorXd qd = rmc::test::randomVector(rng, model.dof());
      const Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian = computeFrameJacobian(model, data, q, index);
      const double h = 1e-6;
      forwardKinematics(model, data, q + h * qd);
      const Eigen::Isometry3d plus = framePose(model, data, index);
      forwardKinematics(model, data, q - h * qd);
      const Eigen::Isometry3d minus = framePose(model, data, index);
      const Eigen::Vector3d velocity = (plus.translation() - minus.translation()) / (2 * h);
      const Eigen::AngleAxisd delta(plus.linear() * minus.linear().transpose());
      const Eigen::Vector3d omega = delta.axis() * delta.angle() / (2 * h);
      const Eigen::VectorXd twist = jacobian * qd;
      EXPECT_LT((twist.head<3>() - velocity).norm(), 1e-7) << name << " " << frame.name;
      EXPECT_LT((twist.tail<3>() - omega).norm(), 1e-7) << name << " " << frame.name;
    }
  }
}

// The joint transforms take sin/cos of all joint angles in one branch-free, vectorised loop; it must give the
// same bits as rmc::math::sinCos, the scalar function it replaces, in every quadrant and in the fallback
// range.
TEST(Kinematics, BatchedJointSinCosEqualsScalarSinCosBitForBit) {
  std::vector<double> angles;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> wide(-50.0, 50.0), narrow(-1.0, 1.0);
  for (int i = 0; i < 4000; ++i) angles.push_back(i % 2 ? wide(rng) : narrow(rng));
  for (int k = -40; k <= 40; ++k) {  // quadrant boundaries and their neighbours
    const double boundary = k * 0.78539816339744830962;
    angles.insert(angles.end(), {boundary, std::nextafter(boundary, -1e9), std::nextafter(boundary, 1e9)});
  }
  angles.insert(angles.end(),
                {0.0, -0.0, 99999.0, -99999.0, 1e5, -1e5, 3e7, -1e300,
                 std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()});
  const int n = static_cast<int>(angles.size());
  std::vector<double> sin_batch(angles.size()), cos_batch(angles.size());
  rmc::dynamics::detail::sinCosBatch(angles.data(), sin_batch.data(), cos_batch.data(), n);
  for (int i = 0; i < n; ++i) {
    double s = 0.0, c = 0.0;
    rmc::math::sinCos(angles[static_cast<std::size_t>(i)], s, c);
    const auto bits = [](double x) { return std::bit_cast<std::uint64_t>(x); };
    if (std::isnan(s)) {
      EXPECT_TRUE(std::isnan(sin_batch[static_cast<std::size_t>(i)]) &&
                  std::isnan(cos_batch[static_cast<std::size_t>(i)]));
      continue;
    }
    EXPECT_EQ(bits(sin_batch[static_cast<std::size_t>(i)]), bits(s))
        << "sin " << angles[static_cast<std::size_t>(i)];
    EXPECT_EQ(bits(cos_batch[static_cast<std::size_t>(i)]), bits(c))
        << "cos " << angles[static_cast<std::size_t>(i)];
  }
}

TEST(Kinematics, PandaHomeFlangeHeightIsPositive) {
  const Model model = buildModelFromUrdfFile(rmc::test::robotPath("panda"));
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  forwardKinematics(model, data, q);
  // At q = 0 the Panda stands straight up: link 7's flange (link8) at z = 0.333 + 0.316 + 0.384 - 0.107 ...
  // with the published offsets, x = 0.088, z = 0.926.
  const Eigen::Isometry3d flange = framePose(model, data, model.frameIndex("panda_link8"));
  EXPECT_NEAR(flange.translation().x(), 0.088, 1e-12);
  EXPECT_NEAR(flange.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(flange.translation().z(), 0.333 + 0.316 + 0.384 - 0.107, 1e-12);
}

}  // namespace
