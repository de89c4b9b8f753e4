#include "rmc/dynamics/coriolis.hpp"

#include "joint.hpp"
#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::SV;
using detail::V3;

// B(I, v) = 1/2 [ (v x*) I - I (v x) + (I v) xbar* ] (Echeandia & Wensing 2021, eq. 24), where
// (h xbar*) v := v x* h. With A = (v x*) I, -I (v x) = A^T, so B = 1/2 (A + A^T + (I v) xbar*). For a
// rigid-body inertia (m, h, I_O) and v = (w, u), I v = (n, f) = (I_O w + h x u, m u - h x w), the blocks are
//   A = [[ [w]x I_O + (u.h) 1 - h u^T,  h w^T - (w.h) 1 + m [u]x ], [ (w.h) 1 - h w^T,  m [w]x ]]
// and with h w^T - w h^T = [w x h]x the top-right of B is 1/2 [w x h + m u - f]x = 0, the bottom-left
// 1/2 (-[w x h + m u]x - [f]x) = -[f]x, the bottom-right 0:
//   B = [[ 1/2 ([w]x I_O + ([w]x I_O)^T - h u^T - u h^T - [n]x) + (u.h) 1,  0 ], [ -[f]x,  0 ]].
// That structure is linear, so the composite B^C_i is kept as its top-left block and the force f summed.
RMC_KERNEL void coriolisFactor(const RigidBodyInertia& inertia, const V3& w, const V3& u, Eigen::Matrix3d& block,
                               V3& force) {
  const detail::Inertia in = detail::load(inertia);
  const V3 h = in.h;
  const V3 n = detail::rotationalTimes(in, w) + cross(h, u);
  force = in.m * u - cross(h, w);
  // [w]x I_O column by column (I_O symmetric: its columns are its rows).
  const V3 c0 = cross(w, V3{in.ixx, in.ixy, in.ixz});
  const V3 c1 = cross(w, V3{in.ixy, in.iyy, in.iyz});
  const V3 c2 = cross(w, V3{in.ixz, in.iyz, in.izz});
  const double uh = dot(u, h);
  block(0, 0) = c0.x - h.x * u.x + uh;
  block(1, 1) = c1.y - h.y * u.y + uh;
  block(2, 2) = c2.z - h.z * u.z + uh;
  const double s01 = 0.5 * (c1.x + c0.y - h.x * u.y - u.x * h.y);
  const double s02 = 0.5 * (c2.x + c0.z - h.x * u.z - u.x * h.z);
  const double s12 = 0.5 * (c2.y + c1.z - h.y * u.z - u.y * h.z);
  // - 1/2 [n]x
  block(0, 1) = s01 + 0.5 * n.z;
  block(1, 0) = s01 - 0.5 * n.z;
  block(0, 2) = s02 - 0.5 * n.y;
  block(2, 0) = s02 + 0.5 * n.y;
  block(1, 2) = s12 + 0.5 * n.x;
  block(2, 1) = s12 - 0.5 * n.x;
}

RMC_KERNEL SV load6(const Vector6d& v) {
  return {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
}
RMC_KERNEL void store6(const SV& a, Vector6d& out) {
  out[0] = a.ang.x, out[1] = a.ang.y, out[2] = a.ang.z, out[3] = a.lin.x, out[4] = a.lin.y, out[5] = a.lin.z;
}
RMC_KERNEL V3 times(const Eigen::Matrix3d& m, const V3& v) {
  return detail::rotate(m, v);
}
RMC_KERNEL V3 timesTransposed(const Eigen::Matrix3d& m, const V3& v) {
  return detail::rotateTransposed(m, v);
}

}  // namespace

const Eigen::MatrixXd& computeCoriolisMatrix(const Model& model, Data& data,
                                             const Eigen::Ref<const Eigen::VectorXd>& q,
                                             const Eigen::Ref<const Eigen::VectorXd>& qd) {
  using detail::index;
  const int n = model.num_bodies;
  // Forward pass in base coordinates: S_i, dS_i/dt = v_i x S_i, I_i and B_i.
  for (int i = 0; i < n; ++i) {
    const std::size_t k = index(i);
    SpatialTransform& x = data.parent_transform[k];
    detail::jointTransform(model, i, q[i], x);
    const int parent = model.parent[k];
    Eigen::Matrix3d& rotation = data.world_rotation[k];
    Eigen::Vector3d& origin = data.world_translation[k];
    SV parent_velocity{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    if (parent < 0) {
      rotation = x.rotation.transpose();
      origin = x.translation;
    } else {
      const std::size_t p = index(parent);
      rotation.noalias() = data.world_rotation[p] * x.rotation.transpose();
      origin.noalias() = data.world_translation[p] + data.world_rotation[p] * x.translation;
      parent_velocity = detail::load(data.velocity[p]);
    }
    const V3 direction = detail::rotate(rotation, detail::load(model.axis[k]));
    SV s;
    if (model.isPrismatic(i)) {
      s = {{0.0, 0.0, 0.0}, direction};
    } else {
      s = {direction, cross(detail::load(origin), direction)};
    }
    store6(s, data.world_motion_subspace[k]);
    const double rate = qd[i];
    const SV v{parent_velocity.ang + rate * s.ang, parent_velocity.lin + rate * s.lin};
    detail::store(v, data.velocity[k]);   // base coordinates here, unlike rnea()
    store6(detail::crossMotion(v, s), data.world_motion_subspace_dot[k]);
    SpatialTransform to_world;
    to_world.rotation = rotation.transpose();
    to_world.translation = origin;
    RigidBodyInertia& world_inertia = data.world_composite_inertia[k];
    detail::store(detail::inertiaToParent(to_world, detail::load(model.inertia[k])), world_inertia);
    V3 force;
    coriolisFactor(world_inertia, v.ang, v.lin, data.world_composite_coriolis[k], force);
    detail::store(force, data.world_composite_coriolis_force[k]);
  }
  // Backward pass: C_ij = S_i^T (I^C_j Sdot_j + B^C_j S_j) for i ancestor-or-self of j and
  // C_ji = Sdot_i^T I^C_j S_j + S_i^T B^C_j^T S_j, with B^C_j = [[B, 0], [-[F]x, 0]]:
  // B^C_j S = (B S_ang, S_ang x F), B^C_j^T S = (B^T S_ang + F x S_lin, 0).
  for (int j = n - 1; j >= 0; --j) {
    const std::size_t kj = index(j);
    const detail::Inertia ic = detail::load(data.world_composite_inertia[kj]);
    const Eigen::Matrix3d& bc = data.world_composite_coriolis[kj];
    const V3 fc = detail::load(data.world_composite_coriolis_force[kj]);
    const SV sj = load6(data.world_motion_subspace[kj]);
    const SV ic_sdot = detail::inertiaTimes(ic, load6(data.world_motion_subspace_dot[kj]));
    const SV f1{ic_sdot.ang + times(bc, sj.ang), ic_sdot.lin + cross(sj.ang, fc)};
    const SV f2 = detail::inertiaTimes(ic, sj);
    const V3 f3 = timesTransposed(bc, sj.ang) + cross(fc, sj.lin);
    data.C(j, j) = dot(sj, f1);
    for (int i = model.parent[kj]; i >= 0; i = model.parent[index(i)]) {
      const std::size_t ki = index(i);
      const SV si = load6(data.world_motion_subspace[ki]);
      data.C(i, j) = dot(si, f1);
      data.C(j, i) = dot(load6(data.world_motion_subspace_dot[ki]), f2) + dot(si.ang, f3);
    }
    const int parent = model.parent[kj];
    if (parent >= 0) {
      const std::size_t kp = index(parent);
      RigidBodyInertia& ip = data.world_composite_inertia[kp];
      detail::store(detail::load(ip) + ic, ip);
      data.world_composite_coriolis[kp] += bc;
      data.world_composite_coriolis_force[kp] += data.world_composite_coriolis_force[kj];
    }
  }
  return data.C;
}

const Eigen::MatrixXd& computeMassMatrixDerivative(const Model& model, Data& data,
                                                   const Eigen::Ref<const Eigen::VectorXd>& q,
                                                   const Eigen::Ref<const Eigen::VectorXd>& qd) {
  computeCoriolisMatrix(model, data, q, qd);
  data.Mdot = data.C + data.C.transpose();
  return data.Mdot;
}

}  // namespace rmc::dynamics
