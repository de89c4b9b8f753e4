#include "rmc/dynamics/crba.hpp"

#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::Inertia;
using detail::SV;

// Column i of M below the diagonal: F = I^C_i S_i walked up to the root, F <- X^T F, M_ij = S_j^T F.
RMC_BODY_STEP void crbaColumn(const Model& model, Data& data, std::size_t k, SV f) {
  Eigen::MatrixXd& m = data.M;
  const Eigen::Index i = static_cast<Eigen::Index>(k);
  for (std::size_t j = k; model.parent[j] >= 0;) {
    f = detail::forceToParent(data.parent_transform[j], f);
    j = static_cast<std::size_t>(model.parent[j]);
    double value = 0.0;
    detail::withJointKind(model, j,
                          [&](auto kind) { value = detail::Subspace<kind()>(model, j).project(f); });
    m(i, static_cast<Eigen::Index>(j)) = value;
    m(static_cast<Eigen::Index>(j), i) = value;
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
// The composite inertia of a body's only child, processed just before it (every body of a serial chain), is
// handed over in registers; other children add into data.composite_inertia of their parent, the last child
// (processed first) storing instead of adding, so nothing needs clearing.
const Eigen::MatrixXd& crba(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = model.num_bodies;
  detail::computeJointTransforms(model, data, q);
  Inertia carry{};
  bool carry_valid = false;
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
    crbaColumn(model, data, k, f);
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
