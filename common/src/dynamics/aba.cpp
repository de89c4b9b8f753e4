#include "rmc/dynamics/aba.hpp"

#include "kernels.hpp"

namespace rmc::dynamics {

namespace {

using detail::SV;
using detail::V3;

// An articulated inertia [[A, B], [B^T, D]] (A, D symmetric) in registers, 3x3 blocks row-major. Data keeps
// it as a symmetric Matrix6d (column-major), loaded and stored at the body boundaries only (kernels.hpp says
// why Eigen's fixed-size 3x3 / 6x6 arithmetic is avoided in the recursions).
struct M3 {
  double m[3][3];
};
struct Articulated {
  M3 a, b, d;
};

RMC_KERNEL V3 row(const M3& x, int r) {
  return {x.m[r][0], x.m[r][1], x.m[r][2]};
}
RMC_KERNEL V3 col(const M3& x, int c) {
  return {x.m[0][c], x.m[1][c], x.m[2][c]};
}
RMC_KERNEL V3 times(const M3& x, const V3& v) {
  return {dot(row(x, 0), v), dot(row(x, 1), v), dot(row(x, 2), v)};
}
RMC_KERNEL V3 timesTransposed(const M3& x, const V3& v) {
  return {dot(col(x, 0), v), dot(col(x, 1), v), dot(col(x, 2), v)};
}

RMC_KERNEL Articulated loadArticulated(const Matrix6d& in) {
  Articulated out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      out.a.m[r][c] = in(r, c);
      out.b.m[r][c] = in(r, 3 + c);
      out.d.m[r][c] = in(3 + r, 3 + c);
    }
  }
  return out;
}

// I^A S and the pieces of S of joint kind K: revolute S = (a, 0): (A a, B^T a); prismatic S = (0, a):
// (B a, D a). Aligned axes pick a (signed) column or row.
template <int K>
RMC_KERNEL SV articulatedTimesSubspace(const Articulated& in, const detail::Axis<K & 3>& axis) {
  constexpr int kA = K & 3;
  if constexpr (kA < 3) {
    const double s = axis.sign;
    if constexpr (K >= 4) return {s * col(in.b, kA), s * col(in.d, kA)};
    else return {s * col(in.a, kA), s * row(in.b, kA)};
  } else {
    if constexpr (K >= 4) return {times(in.b, axis.a), times(in.d, axis.a)};
    else return {times(in.a, axis.a), timesTransposed(in.b, axis.a)};
  }
}

// parent += X^T I X for a symmetric articulated inertia I of the child: rotate the blocks (A_r = E^T A E,
// B_r = E^T B E, D_r = E^T D E), then shift the origin by p: B' = B_r + [p]x D_r,
// A' = A_r + [p]x B_r^T - B' [p]x, D' = D_r.
//
// I = I^A - U U^T / D of an aligned joint has I S = 0, a zero row and column: revolute about axis k, row and column
// k of A and row k of B; prismatic, row and column k of D and column k of B (the caller zeroes them). ZA, ZD
// (-1: none) and ZBR, ZBC name them, and the rotations skip their terms (a product with 0.0 is not dropped by
// the compiler: IEEE).
template <int ZA, int ZBR, int ZBC, int ZD>
RMC_KERNEL void addArticulatedToParent(const SpatialTransform& x, const Articulated& in, Matrix6d& parent) {
  const Eigen::Matrix3d& e = x.rotation;
  const V3 p = detail::load(x.translation);
  // T = block E, then E^T T; Z: zero row and column (symmetric), ZR / ZC: zero row / column.
  auto rotate = [&](const M3& block, auto zr, auto zc, bool symmetric) {
    constexpr int kZr = decltype(zr)::value, kZc = decltype(zc)::value;
    M3 t, out;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        double sum = 0.0;
        bool first = true;
        for (int k = 0; k < 3; ++k) {
          if (r == kZr || k == kZc) continue;
          const double term = block.m[r][k] * e(k, c);
          sum = first ? term : sum + term;
          first = false;
        }
        t.m[r][c] = sum;
      }
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = symmetric ? r : 0; c < 3; ++c) {
        double sum = 0.0;
        bool first = true;
        for (int k = 0; k < 3; ++k) {
          if (k == kZr) continue;
          const double term = e(k, r) * t.m[k][c];
          sum = first ? term : sum + term;
          first = false;
        }
        out.m[r][c] = sum;
      }
    }
    if (symmetric) {
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < r; ++c) out.m[r][c] = out.m[c][r];
      }
    }
    return out;
  };
  const M3 ar = rotate(in.a, std::integral_constant<int, ZA>{}, std::integral_constant<int, ZA>{}, true);
  const M3 br = rotate(in.b, std::integral_constant<int, ZBR>{}, std::integral_constant<int, ZBC>{}, false);
  const M3 dr = rotate(in.d, std::integral_constant<int, ZD>{}, std::integral_constant<int, ZD>{}, true);
  // B' column c = B_r column c + p x (D_r column c).
  M3 bs;
  for (int c = 0; c < 3; ++c) {
    const V3 v = col(br, c) + cross(p, col(dr, c));
    bs.m[0][c] = v.x;
    bs.m[1][c] = v.y;
    bs.m[2][c] = v.z;
  }
  // ([p]x B_r^T) column c = p x (row c of B_r); -(B' [p]x) row r = p x (row r of B').
  V3 pbt[3], bsp[3];
  for (int i = 0; i < 3; ++i) {
    pbt[i] = cross(p, row(br, i));
    bsp[i] = cross(p, row(bs, i));
  }
  auto component = [](const V3& v, int i) { return i == 0 ? v.x : (i == 1 ? v.y : v.z); };
  for (int r = 0; r < 3; ++r) {
    for (int c = r; c < 3; ++c) {
      const double as = ar.m[r][c] + component(pbt[c], r) + component(bsp[r], c);
      parent(r, c) += as;
      if (c != r) parent(c, r) += as;
      parent(3 + r, 3 + c) += dr.m[r][c];
      if (c != r) parent(3 + c, 3 + r) += dr.m[r][c];
    }
    for (int c = 0; c < 3; ++c) {
      parent(r, 3 + c) += bs.m[r][c];
      parent(3 + c, r) += bs.m[r][c];
    }
  }
}

RMC_KERNEL SV loadForce6(const Vector6d& f) {
  return {{f[0], f[1], f[2]}, {f[3], f[4], f[5]}};
}
RMC_KERNEL void storeForce6(const SV& f, Vector6d& out) {
  out[0] = f.ang.x, out[1] = f.ang.y, out[2] = f.ang.z, out[3] = f.lin.x, out[4] = f.lin.y, out[5] = f.lin.z;
}

// Pass 1 for body k: v, c = v x S qd, I^A = I and p^A = v x* I v.
template <int K>
RMC_BODY_STEP void abaForwardStep(const Model& model, Data& data, std::size_t k, double qd) {
  const detail::Subspace<K> s(model, k);
  const int parent = model.parent[k];
  SV v{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  SV c{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  if (parent >= 0) {
    v = detail::motionToChild(data.parent_transform[k], detail::load(data.velocity[static_cast<std::size_t>(parent)]));
    s.add(v, qd);
    s.addCross(c, v, qd);
  } else {
    s.add(v, qd);
  }
  detail::store(v, data.velocity[k]);
  detail::store(c, data.velocity_product[k]);
  const RigidBodyInertia& rigid = model.inertia[k];
  const detail::Inertia inertia = detail::load(rigid);
  storeForce6(detail::crossForce(v, detail::inertiaTimes(inertia, v)), data.articulated_bias[k]);
  Matrix6d& ia = data.articulated_inertia[k];
  const Eigen::Vector3d& h = rigid.first_moment;
  for (int r = 0; r < 3; ++r) {
    for (int cc = 0; cc < 3; ++cc) {
      ia(r, cc) = rigid.rotational_inertia(r, cc);
      ia(3 + r, 3 + cc) = r == cc ? rigid.mass : 0.0;
    }
  }
  // [h]x top right, its transpose bottom left.
  ia(0, 3) = 0.0, ia(0, 4) = -h[2], ia(0, 5) = h[1];
  ia(1, 3) = h[2], ia(1, 4) = 0.0, ia(1, 5) = -h[0];
  ia(2, 3) = -h[1], ia(2, 4) = h[0], ia(2, 5) = 0.0;
  for (int r = 0; r < 3; ++r) {
    for (int cc = 0; cc < 3; ++cc) ia(3 + cc, r) = ia(r, 3 + cc);
  }
}

// Pass 2 for body k: U = I^A S, D = S^T U, u = tau - S^T p^A; the parent receives X^T (I^A - U U^T / D) X and
// X^T (p^A + I^a c + U u / D).
template <int K>
RMC_BODY_STEP void abaBackwardStep(const Model& model, Data& data, std::size_t k, double tau) {
  const detail::Subspace<K> s(model, k);
  const Articulated ia = loadArticulated(data.articulated_inertia[k]);
  const SV pa = loadForce6(data.articulated_bias[k]);
  const SV u = articulatedTimesSubspace<K>(ia, s.axis);
  const double d = s.project(u);
  const double small_u = tau - s.project(pa);
  storeForce6(u, data.articulated_u[k]);
  data.articulated_d[static_cast<Eigen::Index>(k)] = d;
  data.articulated_small_u[static_cast<Eigen::Index>(k)] = small_u;
  const double inv_d = 1.0 / d;
  data.articulated_inverse_d[static_cast<Eigen::Index>(k)] = inv_d;
  const int parent = model.parent[k];
  if (parent < 0) return;
  const V3 ua = inv_d * u.ang, ul = inv_d * u.lin;
  Articulated reduced;
  const double uav[3] = {u.ang.x, u.ang.y, u.ang.z}, ulv[3] = {u.lin.x, u.lin.y, u.lin.z};
  const double uas[3] = {ua.x, ua.y, ua.z}, uls[3] = {ul.x, ul.y, ul.z};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      reduced.a.m[r][c] = ia.a.m[r][c] - uas[r] * uav[c];
      reduced.b.m[r][c] = ia.b.m[r][c] - uas[r] * ulv[c];
      reduced.d.m[r][c] = ia.d.m[r][c] - uls[r] * ulv[c];
    }
  }
  constexpr int kAxis = (K & 3) < 3 ? (K & 3) : -1;
  constexpr bool kRevolute = K < 4;
  if constexpr (kAxis >= 0) {  // I^a S = 0 exactly (see addArticulatedToParent)
    for (int j = 0; j < 3; ++j) {
      if constexpr (kRevolute) {
        reduced.a.m[kAxis][j] = reduced.a.m[j][kAxis] = 0.0;
        reduced.b.m[kAxis][j] = 0.0;
      } else {
        reduced.d.m[kAxis][j] = reduced.d.m[j][kAxis] = 0.0;
        reduced.b.m[j][kAxis] = 0.0;
      }
    }
  }
  const SV c = detail::load(data.velocity_product[k]);
  const double ratio = small_u * inv_d;
  const SV bias{pa.ang + times(reduced.a, c.ang) + times(reduced.b, c.lin) + ratio * u.ang,
                pa.lin + timesTransposed(reduced.b, c.ang) + times(reduced.d, c.lin) + ratio * u.lin};
  const SpatialTransform& x = data.parent_transform[k];
  const std::size_t p = static_cast<std::size_t>(parent);
  constexpr int kZa = kRevolute ? kAxis : -1, kZd = kRevolute ? -1 : kAxis;
  constexpr int kZbRow = kRevolute ? kAxis : -1, kZbCol = kRevolute ? -1 : kAxis;
  addArticulatedToParent<kZa, kZbRow, kZbCol, kZd>(x, reduced, data.articulated_inertia[p]);
  const SV to_parent = detail::forceToParent(x, bias);
  Vector6d& parent_bias = data.articulated_bias[p];
  const SV sum{loadForce6(parent_bias).ang + to_parent.ang, loadForce6(parent_bias).lin + to_parent.lin};
  storeForce6(sum, parent_bias);
}

// Pass 3 for body k: a = X a_parent + c (base acceleration -g), qdd = (u - U^T a) / D, a += S qdd (1 / D from
// pass 2: a division here would sit on the chain's critical path).
template <int K>
RMC_BODY_STEP void abaAccelerationStep(const Model& model, Data& data, std::size_t k) {
  const detail::Subspace<K> s(model, k);
  const SpatialTransform& x = data.parent_transform[k];
  const int parent = model.parent[k];
  SV a;
  if (parent < 0) {
    a.ang = {0.0, 0.0, 0.0};
    a.lin = -detail::rotate(x.rotation, detail::load(model.gravity));
  } else {
    a = detail::motionToChild(x, detail::load(data.acceleration[static_cast<std::size_t>(parent)]));
  }
  a += detail::load(data.velocity_product[k]);
  const Eigen::Index i = static_cast<Eigen::Index>(k);
  const double qdd =
      (data.articulated_small_u[i] - dot(a, loadForce6(data.articulated_u[k]))) * data.articulated_inverse_d[i];
  data.qdd[i] = qdd;
  s.add(a, qdd);
  detail::store(a, data.acceleration[k]);
}

}  // namespace

// Featherstone's articulated-body algorithm in body coordinates on the scalar kernels (kernels.hpp), every
// joint transform computed first (computeJointTransforms).
const Eigen::VectorXd& aba(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                           const Eigen::Ref<const Eigen::VectorXd>& qd,
                           const Eigen::Ref<const Eigen::VectorXd>& tau) {
  const int n = model.num_bodies;
  detail::computeJointTransforms(model, data, q);
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) { abaForwardStep<kind()>(model, data, k, qd[i]); });
  }
  for (int i = n - 1; i >= 0; --i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) { abaBackwardStep<kind()>(model, data, k, tau[i]); });
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) { abaAccelerationStep<kind()>(model, data, k); });
  }
  return data.qdd;
}

}  // namespace rmc::dynamics
