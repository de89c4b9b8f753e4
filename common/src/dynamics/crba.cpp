#include "rmc/dynamics/crba.hpp"

#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::Inertia;
using detail::SV;

// S_j^T f with the axis of joint j (one predictable branch instead of a joint-kind dispatch per step).
template <typename T>
RMC_KERNEL T projectOnJoint(const Model& model,
                            std::size_t j,
                            const T& n0,
                            const T& n1,
                            const T& n2,
                            const T& l0,
                            const T& l1,
                            const T& l2) {
  const Eigen::Vector3d& a = model.axis[j];
  if (model.joint_type[j] == JointType::kPrismatic) return a[0] * l0 + a[1] * l1 + a[2] * l2;
  return a[0] * n0 + a[1] * n1 + a[2] * n2;
}

// f <- X^T f on six coordinates (scalars, or pairs of columns in SIMD lanes).
template <typename T>
RMC_KERNEL void forceToParentInPlace(const SpatialTransform& x, T& n0, T& n1, T& n2, T& l0, T& l1, T& l2) {
  const Eigen::Matrix3d& e = x.rotation;
  const Eigen::Vector3d& p = x.translation;
  const T fl0 = e(0, 0) * l0 + e(1, 0) * l1 + e(2, 0) * l2;
  const T fl1 = e(0, 1) * l0 + e(1, 1) * l1 + e(2, 1) * l2;
  const T fl2 = e(0, 2) * l0 + e(1, 2) * l1 + e(2, 2) * l2;
  const T fn0 = e(0, 0) * n0 + e(1, 0) * n1 + e(2, 0) * n2 + (p[1] * fl2 - p[2] * fl1);
  const T fn1 = e(0, 1) * n0 + e(1, 1) * n1 + e(2, 1) * n2 + (p[2] * fl0 - p[0] * fl2);
  const T fn2 = e(0, 2) * n0 + e(1, 2) * n1 + e(2, 2) * n2 + (p[0] * fl1 - p[1] * fl0);
  n0 = fn0, n1 = fn1, n2 = fn2, l0 = fl0, l1 = fl1, l2 = fl2;
}

// Column i of M above body `from`: F (in the frame of body `from`) walked up to the root, F <- X^T F,
// M_ij = S_j^T F.
RMC_BODY_STEP void crbaColumn(const Model& model, Data& data, Eigen::Index i, std::size_t from, SV f) {
  Eigen::MatrixXd& m = data.M;
  double n0 = f.ang.x, n1 = f.ang.y, n2 = f.ang.z, l0 = f.lin.x, l1 = f.lin.y, l2 = f.lin.z;
  for (std::size_t j = from; model.parent[j] >= 0;) {
    forceToParentInPlace(data.parent_transform[j], n0, n1, n2, l0, l1, l2);
    j = static_cast<std::size_t>(model.parent[j]);
    const double value = projectOnJoint(model, j, n0, n1, n2, l0, l1, l2);
    m(i, static_cast<Eigen::Index>(j)) = value;
    m(static_cast<Eigen::Index>(j), i) = value;
  }
}

// Two columns a and b of M whose forces are both in the frame of body `from` walk up together, one in each
// SIMD lane: the walks of a chain's columns i + 1 and i coincide above body i, so pairing them halves the
// arithmetic of the O(n d) part. (GCC/Clang vector extension: two doubles in one SSE2 register.)
typedef double Pair __attribute__((vector_size(16)));

RMC_BODY_STEP void crbaColumnPair(const Model& model,
                                  Data& data,
                                  Eigen::Index a,
                                  Eigen::Index b,
                                  std::size_t from,
                                  const SV& fa,
                                  const SV& fb) {
  Eigen::MatrixXd& m = data.M;
  Pair n0{fa.ang.x, fb.ang.x}, n1{fa.ang.y, fb.ang.y}, n2{fa.ang.z, fb.ang.z};
  Pair l0{fa.lin.x, fb.lin.x}, l1{fa.lin.y, fb.lin.y}, l2{fa.lin.z, fb.lin.z};
  for (std::size_t j = from; model.parent[j] >= 0;) {
    forceToParentInPlace(data.parent_transform[j], n0, n1, n2, l0, l1, l2);
    j = static_cast<std::size_t>(model.parent[j]);
    const Pair value = projectOnJoint(model, j, n0, n1, n2, l0, l1, l2);
    const Eigen::Index c = static_cast<Eigen::Index>(j);
    m(a, c) = value[0];
    m(c, a) = value[0];
    m(b, c) = value[1];
    m(c, b) = value[1];
  }
}

template <int K>
RMC_BODY_STEP SV crbaDiagonal(const Model& model, Data& data, std::size_t k, const Inertia& composite) {
  const detail::Subspace<K> s(model, k);
  const SV f = s.inertiaTimes(composite);
  data.M(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k)) = s.project(f);
  return f;
}

}  // namespace

// Body coordinates throughout: composite inertias are shifted child -> parent (Featherstone 2008, table 6.2).
// (Accumulating in base coordinates instead saves the force transforms of the upward walk but loses digits
// far from the base origin.) Entries M_ij with j neither in the subtree nor among the ancestors of i are
// never written: they stay zero from the Data constructor.
//
// Columns i + 1 and i of a chain walk up together (crbaColumnPair). The composite inertia of a body's only
// child, processed just before it (every body of a serial chain), is handed over in registers; other children
// add into data.composite_inertia of their parent, the last child (processed first) storing instead of
// adding, so nothing needs clearing.
const Eigen::MatrixXd& crba(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = model.num_bodies;
  detail::computeJointTransforms(model, data, q);
  Inertia carry{};
  bool carry_valid = false;
  SV pending{};
  bool pending_valid = false;
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    const int end = model.subtree_end[k];
    Inertia composite = detail::load(model.inertia[k]);
    if (carry_valid) {
      composite = composite + carry;
    } else if (end > i + 1) {
      composite = composite + detail::load(data.composite_inertia[k]);
    }
    SV f;
    detail::withJointKind(model, k, [&](auto kind) { f = crbaDiagonal<kind()>(model, data, k, composite); });
    if (pending_valid) {  // column i + 1, already in frame i: walk both
      crbaColumnPair(model, data, i + 1, i, k, pending, f);
      pending_valid = false;
    } else if (i > 0 &&
               model.parent[k] == i - 1) {  // pair with column i - 1: one step now, the rest together
      double n0 = f.ang.x, n1 = f.ang.y, n2 = f.ang.z, l0 = f.lin.x, l1 = f.lin.y, l2 = f.lin.z;
      forceToParentInPlace(data.parent_transform[k], n0, n1, n2, l0, l1, l2);
      const double value = projectOnJoint(model, k - 1, n0, n1, n2, l0, l1, l2);
      data.M(i, i - 1) = value;
      data.M(i - 1, i) = value;
      pending = SV{{n0, n1, n2}, {l0, l1, l2}};
      pending_valid = true;
    } else {
      crbaColumn(model, data, i, k, f);
    }
    carry_valid = false;
    const int parent = model.parent[k];
    if (parent < 0) continue;
    const std::size_t p = static_cast<std::size_t>(parent);
    const Inertia contribution = detail::inertiaToParent(data.parent_transform[k], composite);
    if (end == model.subtree_end[p]) {  // the last child of the parent: its first contribution
      if (parent == i - 1) {
        carry = contribution;
        carry_valid = true;
      } else {
        detail::store(contribution, data.composite_inertia[p]);
      }
    } else {
      RigidBodyInertia& sum = data.composite_inertia[p];
      detail::store(detail::load(sum) + contribution, sum);
    }
  }
  return data.M;
}

}  // namespace rmc::dynamics
