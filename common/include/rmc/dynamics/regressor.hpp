// The Slotine-Li regressor: Y(q, qd, qd_r, qdd_r) phi = M(q) qdd_r + C(q, qd) qd_r + g(q)
// (chapter (4), (60), (70)), with C the matrix of computeCoriolisMatrix(). W(q, qd, qdd) = Y(q, qd, qd, qdd).
//
// phi stacks 10 parameters per body, [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz], inertia about
// the body frame origin in body coordinates (see inertial_parameters.hpp). Y is n x 10n and block upper
// triangular: row j is zero for the blocks of bodies that are not in the subtree of joint j.
#pragma once

#include <Eigen/Core>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::dynamics {

// Result in data.Y. Of the body velocities it writes only the angular parts (data.velocity[i].angular): the
// blocks need no more.
const Eigen::MatrixXd& computeRegressor(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd_reference,
                                        const Eigen::Ref<const Eigen::VectorXd>& qdd_reference);

// Y(q, qd, qd_r, qdd_r)^T y without forming Y, in O(n): the adaptation laws' Y^T r (chapter (63), (75)) and
// Craig's W^T M^-1 e1 (56). Block k is K_k^T (J_k y) with J_k y = X_k (J_parent y) + S_k y_k, the same
// 6x10 body block as in computeRegressor(). Result in data.Yt_y.
const Eigen::VectorXd& regressorTransposeTimes(const Model& model, Data& data,
                                               const Eigen::Ref<const Eigen::VectorXd>& q,
                                               const Eigen::Ref<const Eigen::VectorXd>& qd,
                                               const Eigen::Ref<const Eigen::VectorXd>& qd_reference,
                                               const Eigen::Ref<const Eigen::VectorXd>& qdd_reference,
                                               const Eigen::Ref<const Eigen::VectorXd>& y);

}  // namespace rmc::dynamics
