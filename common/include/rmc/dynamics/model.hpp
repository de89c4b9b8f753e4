// The immutable rigid-body model of a fixed-base robot (serial chain or branched tree).
//
// Built once from a URDF (see urdf_model_builder.hpp), then shared read-only by every algorithm. All
// per-call scratch memory lives in rmc::dynamics::Data, so algorithms never allocate.
//
// Conventions
// - One moving body per movable joint (revolute, continuous, prismatic). Links attached by fixed joints are
//   merged exactly into the moving body they hang from (their inertia is transformed into its frame); links
//   fixed to the base contribute nothing to the dynamics.
// - Bodies are numbered in depth-first tree order, so parent[i] < i. Joint i moves body i. For serial chains
//   this is the URDF order of the joints; for trees, children are visited in the order of their joints in
//   the file.
// - Body frame i is the URDF frame of the child link of joint i. Spatial vectors are [angular; linear].
// - Gravity is a vector in the root (base link) frame, default (0, 0, -9.81) m/s^2.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

namespace rmc::dynamics {

using Vector10d = Eigen::Matrix<double, 10, 1>;

enum class JointType { kRevolute, kContinuous, kPrismatic };

// How the joint axis is stored: aligned axes take a cheaper code path (most URDF axes are +-x, +-y or +-z).
enum class AxisKind { kX, kY, kZ, kGeneral };

// Rigid-body inertia about the body frame origin, in body coordinates.
struct RigidBodyInertia {
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();              // m * c  [kg m]
  Eigen::Matrix3d rotational_inertia = Eigen::Matrix3d::Zero();        // about the frame origin [kg m^2]
};

// A pose as used by the recursions: `rotation` maps parent coordinates to child coordinates (E = R^T) and
// `translation` is the child origin in parent coordinates (p).
struct SpatialTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

struct JointLimits {
  double lower = -std::numeric_limits<double>::infinity();   // [rad] or [m]
  double upper = std::numeric_limits<double>::infinity();
  double velocity = 0.0;   // [rad/s] or [m/s]; 0 = unknown (the URDF said 0)
  double effort = 0.0;     // [N m] or [N]; 0 = unknown
  double damping = 0.0;    // URDF <dynamics damping>: viscous [N m s/rad]; not part of rigid-body dynamics
  double friction = 0.0;   // URDF <dynamics friction>: Coulomb [N m]
  // URDF <safety_controller> (the ROS soft limits): soft position limits [rad] or [m] inside [lower, upper]
  // (the loader clamps them there, with a warning), -inf/+inf without a safety controller and for continuous
  // joints; k_position [1/s] and k_velocity [N m s/rad] or [N s/m] are the gains of the ROS safety law
  // (velocity bounded by -k_position (q - soft limit), effort by -k_velocity (qd - velocity bound)).
  bool has_safety_controller = false;
  double soft_lower = -std::numeric_limits<double>::infinity();
  double soft_upper = std::numeric_limits<double>::infinity();
  double k_position = 0.0;
  double k_velocity = 0.0;
  bool hasPositionLimits() const { return lower > -std::numeric_limits<double>::infinity(); }
  bool velocityKnown() const { return velocity > 0.0; }
  bool effortKnown() const { return effort > 0.0; }
};

// A named frame (every URDF link): rigidly attached to a body (or to the base when body == -1).
struct Frame {
  std::string name;
  int body = -1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   // frame orientation in body coordinates
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();    // frame origin in body coordinates
};

struct Model {
  std::string robot_name;
  std::string source;        // file the model was loaded from ("<string>" when loaded from memory)
  std::string base_link;
  std::string tip_link;      // empty: the whole tree below the base

  int num_bodies = 0;        // = number of joints = degrees of freedom

  // Per body / joint, indexed 0..num_bodies-1.
  std::vector<int> parent;                        // -1 for bodies attached to the base
  std::vector<int> subtree_end;                   // bodies i..subtree_end[i]-1 are the subtree of i
  std::vector<std::string> joint_names;
  std::vector<std::string> body_names;            // URDF child link of each joint
  std::vector<JointType> joint_type;
  std::vector<AxisKind> axis_kind;
  std::vector<double> axis_sign;                  // +-1 for aligned axes
  std::vector<Eigen::Vector3d> axis;              // unit joint axis in body coordinates
  std::vector<SpatialTransform> tree_transform;   // body frame at q = 0 relative to its parent body
  std::vector<RigidBodyInertia> inertia;          // merged inertia of each body
  std::vector<JointLimits> limits;

  std::vector<Frame> frames;

  Eigen::Vector3d gravity{0.0, 0.0, -9.81};       // [m/s^2] in base coordinates

  // Non-fatal findings of the loader (unknown limits, physically implausible inertia, massless bodies).
  std::vector<std::string> warnings;

  int dof() const { return num_bodies; }
  bool isPrismatic(int i) const { return joint_type[static_cast<std::size_t>(i)] == JointType::kPrismatic; }
  // Index of the named joint or frame, or -1.
  int jointIndex(const std::string& name) const;
  int frameIndex(const std::string& name) const;
  // Effort / velocity limits with "unknown" reported as +infinity.
  Eigen::VectorXd effortLimits() const;
  Eigen::VectorXd velocityLimits() const;
  Eigen::VectorXd lowerPositionLimits() const;
  Eigen::VectorXd upperPositionLimits() const;
};

}  // namespace rmc::dynamics
