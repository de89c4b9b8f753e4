#include "rmc/dynamics/rnea.hpp"

#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::SV;
using detail::V3;

// Forward step of rnea() / nonlinearEffects() for body k of joint kind K, X_k(q) already computed: v_k, a_k
// (with -g as the base acceleration, Featherstone's trick) and the body force f_k = I a + v x* I v.
template <int K, bool kWithAcceleration>
RMC_BODY_STEP void rneaForwardStep(const Model& model, Data& data, std::size_t k, double qd, double qdd) {
  const detail::Subspace<K> s(model, k);
  const SpatialTransform& x = data.parent_transform[k];
  const int parent = model.parent[k];
  SV v, a;
  if (parent < 0) {
    v = SV{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    a.ang = {0.0, 0.0, 0.0};
    a.lin = -detail::rotate(x.rotation, detail::load(model.gravity));
    s.add(v, qd);
  } else {
    const std::size_t p = static_cast<std::size_t>(parent);
    v = detail::motionToChild(x, detail::load(data.velocity[p]));
    a = detail::motionToChild(x, detail::load(data.acceleration[p]));
    s.add(v, qd);
    s.addCross(a, v, qd);
  }
  if constexpr (kWithAcceleration) s.add(a, qdd);
  detail::store(v, data.velocity[k]);
  detail::store(a, data.acceleration[k]);
  const detail::Inertia inertia = detail::load(model.inertia[k]);
  const SV momentum = detail::inertiaTimes(inertia, v);
  detail::store(detail::inertiaTimes(inertia, a) + detail::crossForce(v, momentum), data.force[k]);
}

// Backward pass shared by the inverse-dynamics recursions: out_i = S_i^T f_i, f_parent += X^T f_i.
inline void forceBackwardPass(const Model& model, Data& data, Eigen::VectorXd& out) {
  for (int i = model.num_bodies - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const SV f = detail::load(data.force[k]);
    detail::withJointKind(model, k,
                          [&](auto kind) { out[i] = detail::Subspace<kind()>(model, k).project(f); });
    const int parent = model.parent[k];
    if (parent >= 0) {
      detail::accumulate(detail::forceToParent(data.parent_transform[k], f),
                         data.force[static_cast<std::size_t>(parent)]);
    }
  }
}

template <bool kWithAcceleration>
void rneaPasses(const Model& model,
                Data& data,
                const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Eigen::VectorXd>& qd,
                const double* qdd,
                Eigen::VectorXd& out) {
  detail::computeJointTransforms(model, data, q);
  for (int i = 0; i < model.num_bodies; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const double qdd_i = kWithAcceleration ? qdd[i] : 0.0;
    detail::withJointKind(model, k, [&](auto kind) {
      rneaForwardStep<kind(), kWithAcceleration>(model, data, k, qd[i], qdd_i);
    });
  }
  forceBackwardPass(model, data, out);
}

// Forward step of slotineLiTorque(): v, v_r, a_r and f = I a_r + B(I, v) v_r with the skew-consistent
// body-frame factorisation B(I, v) v_r = 1/2 [v x* (I v_r) + I (v x v_r) + v_r x* (I v)].
template <int K>
RMC_BODY_STEP void slotineLiStep(
    const Model& model, Data& data, std::size_t k, double qd, double qd_r, double qdd_r) {
  const detail::Subspace<K> s(model, k);
  const SpatialTransform& x = data.parent_transform[k];
  const int parent = model.parent[k];
  SV v, vr, ar;
  if (parent < 0) {
    v = SV{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    vr = v;
    ar.ang = {0.0, 0.0, 0.0};
    ar.lin = -detail::rotate(x.rotation, detail::load(model.gravity));
    s.add(v, qd);
    s.add(vr, qd_r);
  } else {
    const std::size_t p = static_cast<std::size_t>(parent);
    v = detail::motionToChild(x, detail::load(data.velocity[p]));
    vr = detail::motionToChild(x, detail::load(data.reference_velocity[p]));
    ar = detail::motionToChild(x, detail::load(data.acceleration[p]));
    s.add(v, qd);
    s.add(vr, qd_r);
    s.addCross(ar, vr, qd);
  }
  s.add(ar, qdd_r);
  detail::store(v, data.velocity[k]);
  detail::store(vr, data.reference_velocity[k]);
  detail::store(ar, data.acceleration[k]);
  const detail::Inertia inertia = detail::load(model.inertia[k]);
  const SV w = detail::crossMotion(v, vr);
  const SV driven{ar.ang + 0.5 * w.ang, ar.lin + 0.5 * w.lin};
  const SV half = detail::crossForce(v, detail::inertiaTimes(inertia, vr)) +
                  detail::crossForce(vr, detail::inertiaTimes(inertia, v));
  const SV f = detail::inertiaTimes(inertia, driven);
  detail::store(SV{f.ang + 0.5 * half.ang, f.lin + 0.5 * half.lin}, data.force[k]);
}

}  // namespace

const Eigen::VectorXd& rnea(const Model& model,
                            Data& data,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd,
                            const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  rneaPasses<true>(model, data, q, qd, qdd.data(), data.tau);
  return data.tau;
}

const Eigen::VectorXd& nonlinearEffects(const Model& model,
                                        Data& data,
                                        const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd) {
  rneaPasses<false>(model, data, q, qd, nullptr, data.nle);
  return data.nle;
}

const Eigen::VectorXd& slotineLiTorque(const Model& model,
                                       Data& data,
                                       const Eigen::Ref<const Eigen::VectorXd>& q,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd,
                                       const Eigen::Ref<const Eigen::VectorXd>& qd_reference,
                                       const Eigen::Ref<const Eigen::VectorXd>& qdd_reference) {
  detail::computeJointTransforms(model, data, q);
  for (int i = 0; i < model.num_bodies; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) {
      slotineLiStep<kind()>(model, data, k, qd[i], qd_reference[i], qdd_reference[i]);
    });
  }
  forceBackwardPass(model, data, data.tau);
  return data.tau;
}

}  // namespace rmc::dynamics
