#include "rmc/dynamics/regressor.hpp"

#include "joint.hpp"
#include "kernels.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"

namespace rmc::dynamics {

namespace {

using detail::SV;

// n_I = I_O a + 1/2 w x (I_O r) + 1/2 r x (I_O w) as a 3x6 matrix acting on [I_xx, I_xy, I_yy, I_xz, I_yz, I_zz],
// written out with m_ij = 1/2 (r_i w_j + w_i r_j) (each column is E_p a + 1/2 w x E_p r + 1/2 r x E_p w for the
// symmetric unit matrix E_p of that parameter).
Eigen::Matrix<double, 3, 6> momentFromRotationalInertia(const Eigen::Vector3d& a, const Eigen::Vector3d& w,
                                                        const Eigen::Vector3d& r) {
  const double m11 = r.x() * w.x(), m22 = r.y() * w.y(), m33 = r.z() * w.z();
  const double m12 = 0.5 * (r.x() * w.y() + w.x() * r.y());
  const double m13 = 0.5 * (r.x() * w.z() + w.x() * r.z());
  const double m23 = 0.5 * (r.y() * w.z() + w.y() * r.z());
  Eigen::Matrix<double, 3, 6> k;
  k << a.x(), a.y() - m13, -m23, a.z() + m12, m22 - m33, m23,   //
      m13, a.x() + m23, a.y(), m33 - m11, a.z() - m12, -m13,    //
      -m12, m11 - m22, m12, a.x() - m23, a.y() + m13, a.z();
  return k;
}

// The body block K_k of the derivation below, as the quantities a row s^T K_k needs.
struct BodyBlock {
  BodyBlock(const Data& data, std::size_t k)
      : w(data.velocity[k].angular),
        wr(data.reference_velocity[k].angular),
        alpha(data.acceleration[k].angular),
        linear_term(data.acceleration[k].linear + w.cross(data.reference_velocity[k].linear)),   // b + w x u_r
        w_dot_wr(w.dot(wr)),
        moment_from_inertia(momentFromRotationalInertia(alpha + 0.5 * w.cross(wr), w, wr)) {}

  // s^T K_k for a motion s in body coordinates: [m | h (3) | I_O (6)] coefficients.
  // h part: s_w^T (h x .) + s_u^T (al x h + w x (w_r x h)) = linear_term x s_w + s_u x al + w (w_r . s_u) - (w . w_r) s_u.
  void parameterRow(const Motion& s, Vector10d& row) const {
    row[0] = s.linear.dot(linear_term);
    row.segment<3>(1) =
        linear_term.cross(s.angular) + s.linear.cross(alpha) + w * wr.dot(s.linear) - w_dot_wr * s.linear;
    row.segment<6>(4).noalias() = moment_from_inertia.transpose() * s.angular;
  }

  const Eigen::Vector3d& w;
  const Eigen::Vector3d& wr;
  const Eigen::Vector3d& alpha;
  const Eigen::Vector3d linear_term;
  const double w_dot_wr;
  const Eigen::Matrix<double, 3, 6> moment_from_inertia;
};


// Two doubles in one SSE2 register (GCC/Clang vector extension, as in crba.cpp): the ancestors j of body k are
// handled two at a time, one in each lane.
typedef double Pair __attribute__((vector_size(16)));

RMC_KERNEL Pair splat(double x) { return Pair{x, x}; }
RMC_KERNEL Pair loadPair(const double* p) {
  Pair r;
  __builtin_memcpy(&r, p, sizeof r);
  return r;
}
RMC_KERNEL void storePair(double* p, const Pair& v) { __builtin_memcpy(p, &v, sizeof v); }

// The coefficients of a row s^T K_k of body k (derivation below), for s = (s_w, s_u) in body coordinates:
//   [m]    g . s_u                                  g = b + w x u_r
//   [h]    g x s_w + B s_u                          B = -[al]x + w w_r^T - (w . w_r) 1
//   [I_O]  K^T s_w                                  K = momentFromRotationalInertia(al + 1/2 w x w_r, w, w_r)
// Computed in both lanes of a Pair (the ancestor loop multiplies pairs by them; an operation on a pair costs one
// instruction, as on a double, and broadcasting the 27 entries of B and K would cost more), lane 0 for the
// joint's own row.
struct RowCoefficients {
  Pair g[3];
  Pair b[3][3];
  Pair k[3][6];
};

RMC_KERNEL RowCoefficients rowCoefficients(const detail::V3& w_in, const detail::V3& wr_in,
                                           const detail::V3& alpha_in, const detail::V3& g_in) {
  RowCoefficients out;
  const Pair w[3] = {splat(w_in.x), splat(w_in.y), splat(w_in.z)};
  const Pair wr[3] = {splat(wr_in.x), splat(wr_in.y), splat(wr_in.z)};
  const Pair alpha[3] = {splat(alpha_in.x), splat(alpha_in.y), splat(alpha_in.z)};
  out.g[0] = splat(g_in.x), out.g[1] = splat(g_in.y), out.g[2] = splat(g_in.z);
  const Pair wd = w[0] * wr[0] + w[1] * wr[1] + w[2] * wr[2];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.b[r][c] = w[r] * wr[c];
    out.b[r][r] -= wd;
  }
  out.b[0][1] += alpha[2], out.b[0][2] -= alpha[1];
  out.b[1][0] -= alpha[2], out.b[1][2] += alpha[0];
  out.b[2][0] += alpha[1], out.b[2][1] -= alpha[0];
  // a = al + 1/2 w x w_r
  const Pair a0 = alpha[0] + 0.5 * (w[1] * wr[2] - w[2] * wr[1]);
  const Pair a1 = alpha[1] + 0.5 * (w[2] * wr[0] - w[0] * wr[2]);
  const Pair a2 = alpha[2] + 0.5 * (w[0] * wr[1] - w[1] * wr[0]);
  const Pair m11 = wr[0] * w[0], m22 = wr[1] * w[1], m33 = wr[2] * w[2];
  const Pair m12 = 0.5 * (wr[0] * w[1] + w[0] * wr[1]);
  const Pair m13 = 0.5 * (wr[0] * w[2] + w[0] * wr[2]);
  const Pair m23 = 0.5 * (wr[1] * w[2] + w[1] * wr[2]);
  const Pair k[3][6] = {{a0, a1 - m13, -m23, a2 + m12, m22 - m33, m23},
                        {m13, a0 + m23, a1, m33 - m11, a2 - m12, -m13},
                        {-m12, m11 - m22, m12, a0 - m23, a1 + m13, a2}};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 6; ++c) out.k[r][c] = k[r][c];
  }
  return out;
}

// Row k of Y, block k: s = S_k, which has one nonzero half (revolute (a, 0), prismatic (0, a)).
template <int K>
RMC_KERNEL void diagonalRow(const Model& model, std::size_t k, const RowCoefficients& rc, double* y, Eigen::Index n) {
  const detail::Axis<K & 3> axis(model, k);
  const detail::V3 a = axis.vector();
  double row[10];
  const detail::V3 g{rc.g[0][0], rc.g[1][0], rc.g[2][0]};
  if constexpr (K >= 4) {
    auto b = [&](int r, int c) { return rc.b[r][c][0]; };
    const detail::V3 ba{b(0, 0) * a.x + b(0, 1) * a.y + b(0, 2) * a.z, b(1, 0) * a.x + b(1, 1) * a.y + b(1, 2) * a.z,
                        b(2, 0) * a.x + b(2, 1) * a.y + b(2, 2) * a.z};
    row[0] = axis.project(g);
    row[1] = ba.x, row[2] = ba.y, row[3] = ba.z;
    for (int c = 0; c < 6; ++c) row[4 + c] = 0.0;
  } else {
    const detail::V3 h = -axis.crossFrom(g);  // g x a
    row[0] = 0.0;
    row[1] = h.x, row[2] = h.y, row[3] = h.z;
    for (int c = 0; c < 6; ++c) row[4 + c] = axis.project(detail::V3{rc.k[0][c][0], rc.k[1][c][0], rc.k[2][c][0]});
  }
  for (int c = 0; c < 10; ++c) y[c * n] = row[c];
}

// Forward step for body k of joint kind K (X_k(q) already computed): v (angular part only: the blocks need no
// more), v_r, a_r as in slotineLiTorque, then row k of block k and the rows of the ancestors.
template <int K>
RMC_BODY_STEP void regressorStep(const Model& model, Data& data, std::size_t k, double qd, double qd_r,
                                 double qdd_r) {
  const detail::Subspace<K> s(model, k);
  const SpatialTransform& x = data.parent_transform[k];
  const int parent = model.parent[k];
  SV v, vr, ar;
  int depth = 0;
  if (parent < 0) {
    v = SV{{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
    vr = v;
    ar.ang = {0.0, 0.0, 0.0};
    ar.lin = -detail::rotate(x.rotation, detail::load(model.gravity));
    s.add(v, qd);
    s.add(vr, qd_r);
  } else {
    const std::size_t p = static_cast<std::size_t>(parent);
    depth = data.regressor_depth[p] + 1;
    v.ang = detail::rotate(x.rotation, detail::load(data.velocity[p].angular));
    v.lin = {0.0, 0.0, 0.0};
    vr = detail::motionToChild(x, detail::load(data.reference_velocity[p]));
    ar = detail::motionToChild(x, detail::load(data.acceleration[p]));
    s.add(v, qd);
    s.add(vr, qd_r);
    s.addCross(ar, vr, qd);
  }
  s.add(ar, qdd_r);
  data.regressor_depth[k] = depth;
  data.regressor_path[static_cast<std::size_t>(depth)] = static_cast<int>(k);
  detail::store(v.ang, data.velocity[k].angular);
  detail::store(vr, data.reference_velocity[k]);
  detail::store(ar, data.acceleration[k]);

  const RowCoefficients rc = rowCoefficients(v.ang, vr.ang, ar.ang, ar.lin + detail::cross(v.ang, vr.lin));
  const Eigen::Index n = model.num_bodies;
  double* const y = data.Y.data() + 10 * static_cast<Eigen::Index>(k) * n;  // column 10 k
  diagonalRow<K>(model, k, rc, y + static_cast<Eigen::Index>(k), n);

  // J_k[:, d], the motion subspace of the ancestor at depth d expressed in body k, by depth level: level L holds
  // the columns of the body of depth L on the current path (depth-first order: an ancestor's level is not
  // overwritten before its subtree is done). Component c of column d at level L: (6 L + c) stride + d.
  const Eigen::Index stride = data.regressor_stride;
  double* const out = data.regressor_columns.data() + 6 * stride * depth;
  // S_k at d = depth, after the pairs (the last pair of an odd count writes one column past them).
  auto storeSubspace = [&] {
    const detail::V3 a = s.axis.vector();
    const double sv[6] = {K >= 4 ? 0.0 : a.x, K >= 4 ? 0.0 : a.y, K >= 4 ? 0.0 : a.z,
                          K >= 4 ? a.x : 0.0, K >= 4 ? a.y : 0.0, K >= 4 ? a.z : 0.0};
    for (int c = 0; c < 6; ++c) out[c * stride + depth] = sv[c];
  };
  if (depth == 0) {
    storeSubspace();
    return;
  }
  const double* const in = out - 6 * stride;
  const Eigen::Matrix3d& e = x.rotation;
  const Pair e00 = splat(e(0, 0)), e01 = splat(e(0, 1)), e02 = splat(e(0, 2));
  const Pair e10 = splat(e(1, 0)), e11 = splat(e(1, 1)), e12 = splat(e(1, 2));
  const Pair e20 = splat(e(2, 0)), e21 = splat(e(2, 1)), e22 = splat(e(2, 2));
  const Pair t0 = splat(x.translation[0]), t1 = splat(x.translation[1]), t2 = splat(x.translation[2]);
  const Pair g0 = rc.g[0], g1 = rc.g[1], g2 = rc.g[2];
  const auto& bm = rc.b;
  const auto& km = rc.k;
  const int* const path = data.regressor_path.data();
  for (int d = 0; d < depth; d += 2) {
    const Pair w0 = loadPair(in + d), w1 = loadPair(in + stride + d), w2 = loadPair(in + 2 * stride + d);
    const Pair u0 = loadPair(in + 3 * stride + d) - (t1 * w2 - t2 * w1);
    const Pair u1 = loadPair(in + 4 * stride + d) - (t2 * w0 - t0 * w2);
    const Pair u2 = loadPair(in + 5 * stride + d) - (t0 * w1 - t1 * w0);
    const Pair sw0 = e00 * w0 + e01 * w1 + e02 * w2;
    const Pair sw1 = e10 * w0 + e11 * w1 + e12 * w2;
    const Pair sw2 = e20 * w0 + e21 * w1 + e22 * w2;
    const Pair su0 = e00 * u0 + e01 * u1 + e02 * u2;
    const Pair su1 = e10 * u0 + e11 * u1 + e12 * u2;
    const Pair su2 = e20 * u0 + e21 * u1 + e22 * u2;
    storePair(out + d, sw0), storePair(out + stride + d, sw1), storePair(out + 2 * stride + d, sw2);
    storePair(out + 3 * stride + d, su0), storePair(out + 4 * stride + d, su1), storePair(out + 5 * stride + d, su2);
    Pair row[10];
    row[0] = g0 * su0 + g1 * su1 + g2 * su2;
    row[1] = (g1 * sw2 - g2 * sw1) + (bm[0][0] * su0 + bm[0][1] * su1 + bm[0][2] * su2);
    row[2] = (g2 * sw0 - g0 * sw2) + (bm[1][0] * su0 + bm[1][1] * su1 + bm[1][2] * su2);
    row[3] = (g0 * sw1 - g1 * sw0) + (bm[2][0] * su0 + bm[2][1] * su1 + bm[2][2] * su2);
    for (int c = 0; c < 6; ++c) row[4 + c] = sw0 * km[0][c] + sw1 * km[1][c] + sw2 * km[2][c];
    // Rows path[d] and path[d + 1]: adjacent in the column-major Y along a serial chain (one store per pair).
    double* const y0 = y + path[d];
    if (d + 1 < depth && path[d + 1] == path[d] + 1) {
      for (int c = 0; c < 10; ++c) storePair(y0 + c * n, row[c]);
    } else {
      for (int c = 0; c < 10; ++c) y0[c * n] = row[c][0];
      if (d + 1 < depth) {
        double* const y1 = y + path[d + 1];
        for (int c = 0; c < 10; ++c) y1[c * n] = row[c][1];
      }
    }
  }
  storeSubspace();
}

}  // namespace

// Derivation (body k, body coordinates). The body force of the Slotine-Li recursion (see slotineLiTorque) is
//   f = I a_r + 1/2 [v x* (I v_r) + I (v x v_r) + v_r x* (I v)],
// linear in phi. With v = (w, u), v_r = (w_r, u_r), a_r = (al, b) it expands to
//   n = I_O (al + 1/2 w x w_r) + 1/2 [w x I_O w_r + w_r x I_O w] + h x (b + w x u_r)
//   f = m (b + w x u_r) + al x h + w x (w_r x h),
// i.e. f = K_k phi_k with a sparse 6x10 K_k. Row j of Y, block k, is S_j^T X_{j<-k}^T K_k = (J_k[:, j])^T K_k with
// J_k[:, j] the motion subspace of joint j expressed in body k (RowCoefficients). J_k[:, j] = X_k J_parent[:, j]
// for the ancestors, two of them at a time in SIMD lanes; every joint transform is computed first
// (computeJointTransforms).
const Eigen::MatrixXd& computeRegressor(const Model& model, Data& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd_reference,
                                        const Eigen::Ref<const Eigen::VectorXd>& qdd_reference) {
  detail::computeJointTransforms(model, data, q);
  for (int i = 0; i < model.num_bodies; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    detail::withJointKind(model, k, [&](auto kind) {
      regressorStep<kind()>(model, data, k, qd[i], qd_reference[i], qdd_reference[i]);
    });
  }
  return data.Y;
}

const Eigen::VectorXd& regressorTransposeTimes(const Model& model, Data& data,
                                               const Eigen::Ref<const Eigen::VectorXd>& q,
                                               const Eigen::Ref<const Eigen::VectorXd>& qd,
                                               const Eigen::Ref<const Eigen::VectorXd>& qd_reference,
                                               const Eigen::Ref<const Eigen::VectorXd>& qdd_reference,
                                               const Eigen::Ref<const Eigen::VectorXd>& y) {
  using detail::index;
  const int n = model.num_bodies;
  for (int i = 0; i < n; ++i) {
    const std::size_t k = index(i);
    detail::slotineLiForwardStep(model, data, i, q[i], qd[i], qd_reference[i], qdd_reference[i]);
    // J_k y = X_k (J_parent y) + S_k y_k
    Motion& s = data.regressor_motion[k];
    const int parent = model.parent[k];
    s = parent < 0 ? Motion{} : transformMotion(data.parent_transform[k], data.regressor_motion[index(parent)]);
    detail::addJointMotion(model, i, y[i], s);
    Vector10d block_row;
    BodyBlock(data, k).parameterRow(s, block_row);
    data.Yt_y.segment<10>(10 * static_cast<Eigen::Index>(i)) = block_row;
  }
  return data.Yt_y;
}

}  // namespace rmc::dynamics
