// Scalar kernels of the recursions (internal header).
//
// Why not Eigen::Vector3d arithmetic in the hot loops: with SSE2, Eigen splits every 3-vector into one packet
// and one scalar, so cross products and 3x3 products turn into shuffles, unpacks and broadcasts that cost
// more instructions than the arithmetic (measured with callgrind: a cross product took 16 instructions for 9
// flops). Plain doubles in a small struct stay in registers and compile to one instruction per flop. Data
// keeps its Eigen types; the recursions load from and store to them at the body boundaries only.
//
// Joint-axis sparsity: most URDF joint axes are +-x, +-y or +-z of the child frame. The joint operations that
// involve the motion subspace S (S qd, v x S qd, S^T f, I S) are templates on the joint kind, so for an
// aligned axis the zero components of S are not multiplied at all (the compiler cannot drop x * 0.0 itself:
// IEEE).
#pragma once

#include <cstddef>

#include "rmc/dynamics/data.hpp"
#include "rmc/dynamics/model.hpp"
#include "rmc/dynamics/spatial.hpp"
#include "rmc/math/sincos.hpp"

// Small kernels are forced inline and the per-body steps are flattened: GCC's size heuristics otherwise leave
// some of them as calls once eight joint kinds are instantiated in one function (measured: nonlinearEffects
// 15 % slower than rnea for that reason alone).
#define RMC_KERNEL __attribute__((always_inline)) inline
#define RMC_BODY_STEP __attribute__((flatten)) inline

namespace rmc::dynamics::detail {

struct V3 {
  double x, y, z;
};

RMC_KERNEL V3 load(const Eigen::Vector3d& v) {
  return {v[0], v[1], v[2]};
}
RMC_KERNEL void store(const V3& a, Eigen::Vector3d& out) {
  out[0] = a.x;
  out[1] = a.y;
  out[2] = a.z;
}
RMC_KERNEL void accumulate(const V3& a, Eigen::Vector3d& out) {
  out[0] += a.x;
  out[1] += a.y;
  out[2] += a.z;
}
RMC_KERNEL V3 operator+(const V3& a, const V3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
RMC_KERNEL V3 operator-(const V3& a, const V3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
RMC_KERNEL V3 operator-(const V3& a) {
  return {-a.x, -a.y, -a.z};
}
RMC_KERNEL V3 operator*(double s, const V3& a) {
  return {s * a.x, s * a.y, s * a.z};
}
RMC_KERNEL V3& operator+=(V3& a, const V3& b) {
  a.x += b.x;
  a.y += b.y;
  a.z += b.z;
  return a;
}
RMC_KERNEL V3& operator-=(V3& a, const V3& b) {
  a.x -= b.x;
  a.y -= b.y;
  a.z -= b.z;
  return a;
}
RMC_KERNEL V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
RMC_KERNEL double dot(const V3& a, const V3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}

// E v and E^T v (Eigen's Matrix3d is column-major: e(r, c)).
RMC_KERNEL V3 rotate(const Eigen::Matrix3d& e, const V3& v) {
  return {e(0, 0) * v.x + e(0, 1) * v.y + e(0, 2) * v.z, e(1, 0) * v.x + e(1, 1) * v.y + e(1, 2) * v.z,
          e(2, 0) * v.x + e(2, 1) * v.y + e(2, 2) * v.z};
}
RMC_KERNEL V3 rotateTransposed(const Eigen::Matrix3d& e, const V3& v) {
  return {e(0, 0) * v.x + e(1, 0) * v.y + e(2, 0) * v.z, e(0, 1) * v.x + e(1, 1) * v.y + e(2, 1) * v.z,
          e(0, 2) * v.x + e(1, 2) * v.y + e(2, 2) * v.z};
}

// Spatial vectors as two V3: motion (angular w, linear u) or force (moment n, force f).
struct SV {
  V3 ang, lin;
};
RMC_KERNEL SV load(const Motion& m) {
  return {load(m.angular), load(m.linear)};
}
RMC_KERNEL SV load(const Force& f) {
  return {load(f.angular), load(f.linear)};
}
RMC_KERNEL void store(const SV& a, Motion& out) {
  store(a.ang, out.angular);
  store(a.lin, out.linear);
}
RMC_KERNEL void store(const SV& a, Force& out) {
  store(a.ang, out.angular);
  store(a.lin, out.linear);
}
RMC_KERNEL void accumulate(const SV& a, Force& out) {
  accumulate(a.ang, out.angular);
  accumulate(a.lin, out.linear);
}
RMC_KERNEL SV operator+(const SV& a, const SV& b) {
  return {a.ang + b.ang, a.lin + b.lin};
}
RMC_KERNEL SV& operator+=(SV& a, const SV& b) {
  a.ang += b.ang;
  a.lin += b.lin;
  return a;
}
RMC_KERNEL double dot(const SV& m, const SV& f) {
  return dot(m.ang, f.ang) + dot(m.lin, f.lin);
}

// X m: a motion of the parent in child coordinates (E w, E (u - p x w)).
RMC_KERNEL SV motionToChild(const SpatialTransform& x, const SV& m) {
  const V3 p = load(x.translation);
  return {rotate(x.rotation, m.ang), rotate(x.rotation, m.lin - cross(p, m.ang))};
}
// X^T f: a force of the child in parent coordinates (E^T n + p x E^T f, E^T f).
RMC_KERNEL SV forceToParent(const SpatialTransform& x, const SV& f) {
  const V3 lin = rotateTransposed(x.rotation, f.lin);
  return {rotateTransposed(x.rotation, f.ang) + cross(load(x.translation), lin), lin};
}
// v x m and v x* f
RMC_KERNEL SV crossMotion(const SV& v, const SV& m) {
  return {cross(v.ang, m.ang), cross(v.ang, m.lin) + cross(v.lin, m.ang)};
}
RMC_KERNEL SV crossForce(const SV& v, const SV& f) {
  return {cross(v.ang, f.ang) + cross(v.lin, f.lin), cross(v.ang, f.lin)};
}

// Rigid-body inertia (m, h, I_O symmetric) in registers.
struct Inertia {
  double m;
  V3 h;
  double ixx, ixy, iyy, ixz, iyz, izz;
};
RMC_KERNEL Inertia load(const RigidBodyInertia& in) {
  const Eigen::Matrix3d& i = in.rotational_inertia;
  return {in.mass, load(in.first_moment), i(0, 0), i(0, 1), i(1, 1), i(0, 2), i(1, 2), i(2, 2)};
}
RMC_KERNEL V3 rotationalTimes(const Inertia& in, const V3& w) {
  return {in.ixx * w.x + in.ixy * w.y + in.ixz * w.z, in.ixy * w.x + in.iyy * w.y + in.iyz * w.z,
          in.ixz * w.x + in.iyz * w.y + in.izz * w.z};
}
// I v = (I_O w + h x u, m u - h x w)
RMC_KERNEL SV inertiaTimes(const Inertia& in, const SV& v) {
  return {rotationalTimes(in, v.ang) + cross(in.h, v.lin), in.m * v.lin - cross(in.h, v.ang)};
}

// X^T I X: a child inertia (in child coordinates, about the child origin) in parent coordinates about the
// parent origin. Rotation I_r = E^T I E (symmetric: T = I E, then six entries of E^T T), h_r = E^T h; then
// the shift by p, written with h' = h_r + m p so it also holds for m = 0: I' = I_r + (p.h' + p.h_r) 1 - (p
// h'^T + h_r p^T).
RMC_KERNEL Inertia inertiaToParent(const SpatialTransform& x, const Inertia& in) {
  const Eigen::Matrix3d& e = x.rotation;
  const V3 p = load(x.translation);
  const V3 hr = rotateTransposed(e, in.h);
  const V3 h = hr + in.m * p;
  // T = I E, column by column (I symmetric).
  const V3 t0 = rotationalTimes(in, {e(0, 0), e(1, 0), e(2, 0)});
  const V3 t1 = rotationalTimes(in, {e(0, 1), e(1, 1), e(2, 1)});
  const V3 t2 = rotationalTimes(in, {e(0, 2), e(1, 2), e(2, 2)});
  const V3 e0{e(0, 0), e(1, 0), e(2, 0)}, e1{e(0, 1), e(1, 1), e(2, 1)}, e2{e(0, 2), e(1, 2), e(2, 2)};
  const double diagonal = dot(p, h) + dot(p, hr);
  Inertia out;
  out.m = in.m;
  out.h = h;
  out.ixx = dot(e0, t0) + diagonal - p.x * (h.x + hr.x);
  out.iyy = dot(e1, t1) + diagonal - p.y * (h.y + hr.y);
  out.izz = dot(e2, t2) + diagonal - p.z * (h.z + hr.z);
  out.ixy = dot(e0, t1) - (p.x * h.y + hr.x * p.y);
  out.ixz = dot(e0, t2) - (p.x * h.z + hr.x * p.z);
  out.iyz = dot(e1, t2) - (p.y * h.z + hr.y * p.z);
  return out;
}
RMC_KERNEL Inertia operator+(const Inertia& a, const Inertia& b) {
  return {a.m + b.m,     a.h + b.h,     a.ixx + b.ixx, a.ixy + b.ixy,
          a.iyy + b.iyy, a.ixz + b.ixz, a.iyz + b.iyz, a.izz + b.izz};
}
RMC_KERNEL void store(const Inertia& in, RigidBodyInertia& out) {
  out.mass = in.m;
  store(in.h, out.first_moment);
  Eigen::Matrix3d& i = out.rotational_inertia;
  i(0, 0) = in.ixx;
  i(1, 1) = in.iyy;
  i(2, 2) = in.izz;
  i(0, 1) = i(1, 0) = in.ixy;
  i(0, 2) = i(2, 0) = in.ixz;
  i(1, 2) = i(2, 1) = in.iyz;
}

// ---- Joint kinds
// --------------------------------------------------------------------------------------------- kind = 4 *
// prismatic + axis (0, 1, 2: +-x, +-y, +-z with Model::axis_sign; 3: general Model::axis).
RMC_KERNEL int jointKind(const Model& model, std::size_t k) {
  return (model.joint_type[k] == JointType::kPrismatic ? 4 : 0) + static_cast<int>(model.axis_kind[k]);
}

// Operations with the unit joint axis a of kind A (0..2 aligned, 3 general) on 3-vectors.
template <int A>
struct Axis {
  V3 a;         // general axis (A == 3)
  double sign;  // +-1 (A < 3)
  Axis(const Model& model, std::size_t k) : a(load(model.axis[k])), sign(model.axis_sign[k]) {}

  double project(const V3& v) const {  // a . v
    if constexpr (A == 0) return sign * v.x;
    if constexpr (A == 1) return sign * v.y;
    if constexpr (A == 2) return sign * v.z;
    if constexpr (A == 3) return dot(a, v);
  }
  void add(V3& v, double rate) const {  // v += a rate
    if constexpr (A == 0) v.x += sign * rate;
    if constexpr (A == 1) v.y += sign * rate;
    if constexpr (A == 2) v.z += sign * rate;
    if constexpr (A == 3) v += rate * a;
  }
  void addCross(V3& out, const V3& w, double rate) const {  // out += w x (a rate)
    if constexpr (A == 3) {
      out += cross(w, rate * a);
    } else {
      const double r = sign * rate;
      if constexpr (A == 0) {  // w x e_x = (0, w_z, -w_y)
        out.y += w.z * r;
        out.z -= w.y * r;
      }
      if constexpr (A == 1) {  // w x e_y = (-w_z, 0, w_x)
        out.x -= w.z * r;
        out.z += w.x * r;
      }
      if constexpr (A == 2) {  // w x e_z = (w_y, -w_x, 0)
        out.x += w.y * r;
        out.y -= w.x * r;
      }
    }
  }
  V3 crossFrom(const V3& h) const {  // a x h
    if constexpr (A == 0) return {0.0, -sign * h.z, sign * h.y};
    if constexpr (A == 1) return {sign * h.z, 0.0, -sign * h.x};
    if constexpr (A == 2) return {-sign * h.y, sign * h.x, 0.0};
    if constexpr (A == 3) return cross(a, h);
  }
  V3 rotationalColumn(const Inertia& in) const {  // I_O a
    if constexpr (A == 0) return sign * V3{in.ixx, in.ixy, in.ixz};
    if constexpr (A == 1) return sign * V3{in.ixy, in.iyy, in.iyz};
    if constexpr (A == 2) return sign * V3{in.ixz, in.iyz, in.izz};
    if constexpr (A == 3) return rotationalTimes(in, a);
  }
  V3 vector() const {
    if constexpr (A == 0) return {sign, 0.0, 0.0};
    if constexpr (A == 1) return {0.0, sign, 0.0};
    if constexpr (A == 2) return {0.0, 0.0, sign};
    if constexpr (A == 3) return a;
  }
};

// The motion subspace S of joint kind K as operations on spatial vectors.
template <int K>
struct Subspace {
  static constexpr bool kPrismatic = K >= 4;
  Axis<K & 3> axis;
  Subspace(const Model& model, std::size_t k) : axis(model, k) {}

  double project(const SV& f) const {
    return kPrismatic ? axis.project(f.lin) : axis.project(f.ang);
  }                                     // S^T f
  void add(SV& v, double rate) const {  // v += S rate
    if constexpr (kPrismatic) {
      axis.add(v.lin, rate);
    } else {
      axis.add(v.ang, rate);
    }
  }
  void addCross(SV& out, const SV& v, double rate) const {  // out += v x (S rate)
    if constexpr (kPrismatic) {
      axis.addCross(out.lin, v.ang, rate);
    } else {
      axis.addCross(out.ang, v.ang, rate);
      axis.addCross(out.lin, v.lin, rate);
    }
  }
  SV inertiaTimes(const Inertia& in) const {  // I S: revolute (I_O a, a x h), prismatic (h x a, m a)
    if constexpr (kPrismatic) {
      return {-axis.crossFrom(in.h), in.m * axis.vector()};
    } else {
      return {axis.rotationalColumn(in), axis.crossFrom(in.h)};
    }
  }
};

// X_{lambda(i) -> i}(q_i) for joint kind K: E(q) = Rot(axis, q)^T E0, p(q) = p0 (+ R0 axis q for prismatic).
template <int K>
RMC_KERNEL void jointTransform(
    const Model& model, std::size_t k, double q, double s, double c, SpatialTransform& out) {
  const SpatialTransform& tree = model.tree_transform[k];
  const Eigen::Matrix3d& e0 = tree.rotation;
  Eigen::Matrix3d& e = out.rotation;
  if constexpr (K >= 4) {
    e = e0;
    const V3 shift = rotateTransposed(e0, q * Axis<K & 3>(model, k).vector());
    store(load(tree.translation) + shift, out.translation);
    return;
  } else {
    out.translation = tree.translation;
    // Rot(axis, angle)^T applied from the left to E0, row by row (rows a, b rotate; the axis row is copied).
    auto rotateRows = [&](int a, int b) {
      for (int col = 0; col < 3; ++col) {
        const double ra = e0(a, col), rb = e0(b, col);
        e(a, col) = c * ra + s * rb;
        e(b, col) = c * rb - s * ra;
      }
    };
    if constexpr (K == 0) {
      rotateRows(1, 2);
      for (int col = 0; col < 3; ++col) e(0, col) = e0(0, col);
    } else if constexpr (K == 1) {
      rotateRows(2, 0);
      for (int col = 0; col < 3; ++col) e(1, col) = e0(1, col);
    } else if constexpr (K == 2) {
      rotateRows(0, 1);
      for (int col = 0; col < 3; ++col) e(2, col) = e0(2, col);
    } else {
      // Rot(a, q)^T = c 1 - s [a]x + (1 - c) a a^T, times E0.
      const V3 a = load(model.axis[k]);
      const double t = 1.0 - c;
      const double r00 = c + t * a.x * a.x, r11 = c + t * a.y * a.y, r22 = c + t * a.z * a.z;
      const double r01 = t * a.x * a.y + s * a.z, r10 = t * a.x * a.y - s * a.z;
      const double r02 = t * a.x * a.z - s * a.y, r20 = t * a.x * a.z + s * a.y;
      const double r12 = t * a.y * a.z + s * a.x, r21 = t * a.y * a.z - s * a.x;
      for (int col = 0; col < 3; ++col) {
        const double x0 = e0(0, col), x1 = e0(1, col), x2 = e0(2, col);
        e(0, col) = r00 * x0 + r01 * x1 + r02 * x2;
        e(1, col) = r10 * x0 + r11 * x1 + r12 * x2;
        e(2, col) = r20 * x0 + r21 * x1 + r22 * x2;
      }
    }
  }
}

// Calls f(std::integral_constant<int, K>{}) for the joint kind of body k: one switch per body, and inside the
// call everything is specialised for that kind.
template <typename F>
inline void withJointKind(const Model& model, std::size_t k, F&& f) {
  switch (jointKind(model, k)) {
    case 0:
      f(std::integral_constant<int, 0>{});
      break;
    case 1:
      f(std::integral_constant<int, 1>{});
      break;
    case 2:
      f(std::integral_constant<int, 2>{});
      break;
    case 3:
      f(std::integral_constant<int, 3>{});
      break;
    case 4:
      f(std::integral_constant<int, 4>{});
      break;
    case 5:
      f(std::integral_constant<int, 5>{});
      break;
    case 6:
      f(std::integral_constant<int, 6>{});
      break;
    default:
      f(std::integral_constant<int, 7>{});
      break;
  }
}

// sin and cos of angles two at a time (two doubles in one SSE2 register, GCC/Clang vector extension), for
// angle[0 .. 2 pairs): rmc::math::sinCos's arithmetic (the same operations in the same order, so the same bits),
// with the quadrant k mod 4 read from the low bits of the rounding-shifted x 2/pi (its integer part sits in the
// low mantissa bits): odd quadrants swap sin and cos, quadrants 2, 3 negate sin, 1, 2 negate cos (sign-bit
// xor, as the scalar version's negation). No branch: the scalar quadrant switch mispredicted on about one joint
// in four. Returns false when some angle is outside |x| < 1e5 (or NaN); those the caller takes from std::sin /
// std::cos, as sinCos does.
typedef double SinCosPair __attribute__((vector_size(16)));
typedef long long SinCosBits __attribute__((vector_size(16)));

RMC_KERNEL bool sinCosPairs(const double* __restrict angle,
                            double* __restrict sin_out,
                            double* __restrict cos_out,
                            int pairs) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPiOver2High = 1.57079632673412561417e+00;
  constexpr double kPiOver2Low = 6.07710050650619224932e-11;
  constexpr double kRoundingShift = 6755399441055744.0;
  constexpr long long kSignBit = static_cast<long long>(0x8000000000000000ULL);
  SinCosBits in_range = {-1, -1};
  for (int i = 0; i < 2 * pairs; i += 2) {
    SinCosPair x;
    __builtin_memcpy(&x, angle + i, sizeof x);
    const SinCosPair shifted = x * kTwoOverPi + kRoundingShift;
    const SinCosPair k = shifted - kRoundingShift;
    const SinCosPair r = (x - k * kPiOver2High) - k * kPiOver2Low;
    const SinCosPair z = r * r;
    const SinCosPair s =
        r + r * z *
                (-1.66666666666666324348e-01 +
                 z * (8.33333333332248946124e-03 +
                      z * (-1.98412698298579493134e-04 +
                           z * (2.75573137070700676789e-06 +
                                z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
    const SinCosPair poly =
        z * (4.16666666666666019037e-02 +
             z * (-1.38888888888741095749e-03 +
                  z * (2.48015872894767294178e-05 +
                       z * (-2.75573143513906633035e-07 +
                            z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
    const SinCosPair half_z = 0.5 * z;
    const SinCosPair w = 1.0 - half_z;
    const SinCosPair c = w + (((1.0 - w) - half_z) + z * poly);
    // Vector casts reinterpret the bits.
    const SinCosBits quadrant = reinterpret_cast<SinCosBits>(shifted);
    const SinCosBits sb = reinterpret_cast<SinCosBits>(s), cb = reinterpret_cast<SinCosBits>(c);
    const SinCosBits swap = (sb ^ cb) & -(quadrant & 1);
    const SinCosBits sin_bits = (sb ^ swap) ^ ((quadrant & 2) << 62);
    const SinCosBits cos_bits = (cb ^ swap) ^ (((quadrant + 1) & 2) << 62);
    __builtin_memcpy(sin_out + i, &sin_bits, sizeof sin_bits);
    __builtin_memcpy(cos_out + i, &cos_bits, sizeof cos_bits);
    const SinCosPair magnitude = reinterpret_cast<SinCosPair>(reinterpret_cast<SinCosBits>(x) & ~kSignBit);
    in_range &= magnitude < 1e5;
  }
  return (in_range[0] & in_range[1]) != 0;
}

// sin and cos of n angles (any n): sinCosPairs, then the odd last angle and the out-of-range ones from the
// scalar functions.
inline void sinCosBatch(const double* __restrict angle,
                        double* __restrict sin_out,
                        double* __restrict cos_out,
                        int n) {
  const bool in_range = sinCosPairs(angle, sin_out, cos_out, n / 2);
  if (n % 2) rmc::math::sinCos(angle[n - 1], sin_out[n - 1], cos_out[n - 1]);
  if (in_range) return;
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(angle[i]) < 1e5)) {
      sin_out[i] = std::sin(angle[i]);
      cos_out[i] = std::cos(angle[i]);
    }
  }
}

// X_i(q_i) of every joint into data.parent_transform, before any recursion. The transforms are independent of
// each other, so in a loop of their own the sin/cos latency overlaps across joints; computed inside the
// forward recursion, each body's sin/cos sat on the critical path of the chain (measured, panda: rnea 392 ->
// 286 ns from this alone, then 286 -> ... with sinCosBatch).
RMC_BODY_STEP void computeJointTransforms(const Model& model,
                                          Data& data,
                                          const Eigen::Ref<const Eigen::VectorXd>& q) {
  const int n = model.num_bodies;
  double* angle = data.joint_angle.data();
  for (int i = 0; i < n; ++i) angle[i] = model.axis_sign[static_cast<std::size_t>(i)] * q[i];
  // Data pads the three vectors to an even length (the padding angle stays 0).
  if (!sinCosPairs(angle, data.joint_sin.data(), data.joint_cos.data(), (n + 1) / 2)) {
    for (int i = 0; i < n; ++i) {
      if (!(std::abs(angle[i]) < 1e5)) {
        data.joint_sin[i] = std::sin(angle[i]);
        data.joint_cos[i] = std::cos(angle[i]);
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    withJointKind(model, k, [&](auto kind) {
      jointTransform<kind()>(model, k, q[i], data.joint_sin[i], data.joint_cos[i], data.parent_transform[k]);
    });
  }
}

}  // namespace rmc::dynamics::detail
