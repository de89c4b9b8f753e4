#include "rmc/dynamics/gravity.hpp"

#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::SV;
using detail::V3;

// With qd = qdd = 0 every body's spatial acceleration is the pure translation -g (in body coordinates), so
// the forward pass only rotates one 3-vector and the body force is I (0, -g) = (h x -g, -m g).
template <int K>
RMC_BODY_STEP void gravityForwardStep(const Model& model, Data& data, std::size_t k) {
  const SpatialTransform& x = data.parent_transform[k];
  const int parent = model.parent[k];
  const V3 up =
      parent < 0 ? -detail::rotate(x.rotation, detail::load(model.gravity))
                 : detail::rotate(x.rotation,
                                  detail::load(data.acceleration[static_cast<std::size_t>(parent)].linear));
  detail::store(up, data.acceleration[k].linear);
  const RigidBodyInertia& inertia = model.inertia[k];
  detail::store(detail::cross(detail::load(inertia.first_moment), up), data.force[k].angular);
  detail::store(inertia.mass * up, data.force[k].linear);
}

template <int K>
RMC_BODY_STEP void gravityBackwardStep(const Model& model, Data& data, std::size_t k) {
  const SV f = detail::load(data.force[k]);
  data.g[static_cast<Eigen::Index>(k)] = detail::Subspace<K>(model, k).project(f);
  const int parent = model.parent[k];
  if (parent >= 0) {
    detail::accumulate(detail::forceToParent(data.parent_transform[k], f),
                       data.force[static_cast<std::size_t>(parent)]);
  }
}

}  // namespace

const Eigen::VectorXd& computeGravity(const Model& model,
                                      Data& data,
                                      const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = model.num_bodies;
  detail::computeJointTransforms(model, data, q);
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) { gravityForwardStep<kind()>(model, data, k); });
  }
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) { gravityBackwardStep<kind()>(model, data, k); });
  }
  return data.g;
}

}  // namespace rmc::dynamics
