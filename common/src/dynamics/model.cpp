#include "rmc/dynamics/model.hpp"

#include <limits>

#include "rmc/dynamics/data.hpp"

namespace rmc::dynamics {

namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
}

int Model::jointIndex(const std::string& name) const {
  for (std::size_t i = 0; i < joint_names.size(); ++i) {
    if (joint_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

int Model::frameIndex(const std::string& name) const {
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::VectorXd Model::effortLimits() const {
  Eigen::VectorXd out(num_bodies);
  for (int i = 0; i < num_bodies; ++i) {
    const JointLimits& l = limits[static_cast<std::size_t>(i)];
    out[i] = l.effortKnown() ? l.effort : kInfinity;
  }
  return out;
}

Eigen::VectorXd Model::velocityLimits() const {
  Eigen::VectorXd out(num_bodies);
  for (int i = 0; i < num_bodies; ++i) {
    const JointLimits& l = limits[static_cast<std::size_t>(i)];
    out[i] = l.velocityKnown() ? l.velocity : kInfinity;
  }
  return out;
}

Eigen::VectorXd Model::lowerPositionLimits() const {
  Eigen::VectorXd out(num_bodies);
  for (int i = 0; i < num_bodies; ++i) out[i] = limits[static_cast<std::size_t>(i)].lower;
  return out;
}

Eigen::VectorXd Model::upperPositionLimits() const {
  Eigen::VectorXd out(num_bodies);
  for (int i = 0; i < num_bodies; ++i) out[i] = limits[static_cast<std::size_t>(i)].upper;
  return out;
}

Data::Data(const Model& model) {
  const auto n = static_cast<std::size_t>(model.num_bodies);
  const Eigen::Index ni = model.num_bodies;
  // Even length: computeJointTransforms takes sin/cos two angles at a time (kernels.hpp).
  joint_angle = Eigen::VectorXd::Zero(ni + (ni & 1));
  joint_sin = Eigen::VectorXd::Zero(ni + (ni & 1));
  joint_cos = Eigen::VectorXd::Ones(ni + (ni & 1));
  parent_transform.resize(n);
  velocity.resize(n);
  acceleration.resize(n);
  reference_velocity.resize(n);
  force.resize(n);
  composite_inertia.resize(n);
  composite_force_columns = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>::Zero(6, ni);
  world_rotation.assign(n, Eigen::Matrix3d::Identity());
  world_translation.assign(n, Eigen::Vector3d::Zero());
  world_motion_subspace.assign(n, Vector6d::Zero());
  world_motion_subspace_dot.assign(n, Vector6d::Zero());
  world_composite_inertia.resize(n);
  world_composite_coriolis.assign(n, Eigen::Matrix3d::Zero());
  world_composite_coriolis_force.assign(n, Eigen::Vector3d::Zero());
  articulated_inertia.assign(n, Matrix6d::Zero());
  articulated_bias.assign(n, Vector6d::Zero());
  articulated_u.assign(n, Vector6d::Zero());
  velocity_product.resize(n);
  articulated_d = Eigen::VectorXd::Zero(ni);
  articulated_inverse_d = Eigen::VectorXd::Zero(ni);
  articulated_small_u = Eigen::VectorXd::Zero(ni);
  regressor_stride = ni + (ni & 1);   // even: the pairs of regressor.cpp read one column past an odd count
  regressor_columns = Eigen::VectorXd::Zero(6 * regressor_stride * ni);
  regressor_depth.assign(n, 0);
  regressor_path.assign(n, 0);
  regressor_motion.resize(n);
  tau = Eigen::VectorXd::Zero(ni);
  nle = Eigen::VectorXd::Zero(ni);
  g = Eigen::VectorXd::Zero(ni);
  qdd = Eigen::VectorXd::Zero(ni);
  M = Eigen::MatrixXd::Zero(ni, ni);
  C = Eigen::MatrixXd::Zero(ni, ni);
  Mdot = Eigen::MatrixXd::Zero(ni, ni);
  L = Eigen::MatrixXd::Zero(ni, ni);
  // Blocks outside the subtree structure stay zero for the lifetime of the Data.
  Y = Eigen::MatrixXd::Zero(ni, 10 * ni);
  Yt_y = Eigen::VectorXd::Zero(10 * ni);
  momentum = Eigen::VectorXd::Zero(ni);
  coriolis_transpose_qd = Eigen::VectorXd::Zero(ni);
  J = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, ni);
  scratch = Eigen::VectorXd::Zero(ni);
}

}  // namespace rmc::dynamics
