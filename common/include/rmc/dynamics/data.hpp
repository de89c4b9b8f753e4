// Preallocated workspace for the algorithms of one Model (Pinocchio's Model / Data split).
// Construct once per model and thread; every algorithm writes its results here without allocating.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "rmc/dynamics/model.hpp"
#include "rmc/dynamics/spatial.hpp"

namespace rmc::dynamics {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct Data {
  explicit Data(const Model& model);

  // Per body, refreshed by every algorithm that takes q.
  Eigen::VectorXd joint_angle, joint_sin, joint_cos;   // sign_i q_i and its sin, cos (revolute joints); even length
  std::vector<SpatialTransform> parent_transform;   // X_{lambda(i) -> i}(q)
  std::vector<Motion> velocity;                     // v_i, body coordinates
  std::vector<Motion> acceleration;                 // a_i (includes -gravity as base acceleration)
  std::vector<Motion> reference_velocity;           // v_r,i of the Slotine-Li recursion
  std::vector<Force> force;                         // f_i, net force transmitted by joint i
  std::vector<RigidBodyInertia> composite_inertia;  // CRBA: sum of the children's composite inertias (see crba.cpp)
  // CRBA: column j holds F_j = I^C_j S_j, expressed in the frame of the body the backward pass has reached;
  // row-major, so that one transform is applied to a whole subtree's columns in one vectorisable loop.
  Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> composite_force_columns;

  // World (base) frame quantities: forward kinematics and the Coriolis-matrix recursion.
  std::vector<Eigen::Matrix3d> world_rotation;      // body orientation in base coordinates
  std::vector<Eigen::Vector3d> world_translation;   // body origin in base coordinates
  std::vector<Vector6d> world_motion_subspace;      // S_i in base coordinates
  std::vector<Vector6d> world_motion_subspace_dot;  // dS_i/dt = v_i x S_i
  std::vector<RigidBodyInertia> world_composite_inertia;  // I^C_i (base coordinates, about base origin)
  // B^C_i (Echeandia & Wensing 2021) in base coordinates is [[B_i, 0], [-[F_i]x, 0]] (coriolis.cpp):
  std::vector<Eigen::Matrix3d> world_composite_coriolis;   // B_i
  std::vector<Eigen::Vector3d> world_composite_coriolis_force;  // F_i

  // Articulated-body algorithm.
  std::vector<Matrix6d> articulated_inertia;
  std::vector<Vector6d> articulated_bias;
  std::vector<Vector6d> articulated_u;              // U_i = I^A_i S_i
  std::vector<Motion> velocity_product;             // c_i = v_i x S_i qd_i
  Eigen::VectorXd articulated_d;                    // D_i = S_i^T U_i
  Eigen::VectorXd articulated_inverse_d;            // 1 / D_i (pass 3 multiplies: no division on its chain)
  Eigen::VectorXd articulated_small_u;              // u_i = tau_i - S_i^T p^A_i

  // Regressor: the motion subspaces of the ancestors of the bodies on the current depth-first path, by depth
  // level (regressor.cpp), component c of the column of depth d at level L at (6 L + c) stride + d; depth and
  // path (path[depth] = body) of the same pass.
  Eigen::VectorXd regressor_columns;
  Eigen::Index regressor_stride = 0;
  std::vector<int> regressor_depth;
  std::vector<int> regressor_path;
  std::vector<Motion> regressor_motion;             // J_k y of regressorTransposeTimes()

  // Results (n = dof, p = 10 n).
  Eigen::VectorXd tau;          // rnea()
  Eigen::VectorXd nle;          // nonlinearEffects(): C(q, qd) qd + g(q)
  Eigen::VectorXd g;            // computeGravity()
  Eigen::VectorXd qdd;          // aba()
  Eigen::MatrixXd M;            // crba(), full symmetric
  Eigen::MatrixXd C;            // computeCoriolisMatrix()
  Eigen::MatrixXd Mdot;         // computeMassMatrixDerivative()
  Eigen::MatrixXd L;            // choleskyFactor(): M = L^T L, L lower triangular with tree sparsity
  Eigen::MatrixXd Y;            // computeRegressor(): n x 10 n
  Eigen::VectorXd Yt_y;         // regressorTransposeTimes(): Y^T y, 10 n
  Eigen::VectorXd momentum;               // computeMomentumAndCoriolisTranspose(): M qd
  Eigen::VectorXd coriolis_transpose_qd;  // computeMomentumAndCoriolisTranspose(): C^T qd
  Eigen::Matrix<double, 6, Eigen::Dynamic> J;   // computeFrameJacobian(): [linear; angular]
  Eigen::VectorXd scratch;      // free n-vector for solves
};

}  // namespace rmc::dynamics
