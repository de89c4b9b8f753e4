#include "rmc/trajectory/trajectory.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace rmc::trajectory {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Peaks of the rest-to-rest quintic s(u) = 10u^3 - 15u^4 + 6u^5 per unit displacement: max s' = 15/8 (at
// u = 1/2) and max |s''| = 10/sqrt(3) (at u = 1/2 -+ 1/sqrt(12)).
constexpr double kQuinticVelocityPeak = 15.0 / 8.0;
const double kQuinticAccelerationPeak = 10.0 / std::sqrt(3.0);

// Bounds of a waypoint segment's peaks per unit displacement for ANY boundary velocities the
// interior-velocity rule can produce (normalized V0/D, V1/D in [0, 2]): q'(u) and q''(u) are linear in (V0,
// V1), so the extremes over that box are at its corners, where max |q'| = 2 and max |q''| = 10/sqrt(3). A
// segment time at or above these bounds satisfies the limits whatever its neighbours do, which makes the
// stretching terminate.
constexpr double kSegmentVelocityBound = 2.0;
const double kSegmentAccelerationBound = 10.0 / std::sqrt(3.0);

void requireSize(const Eigen::VectorXd& v, Eigen::Index n, const std::string& name) {
  if (v.size() != n) {
    throw std::invalid_argument("trajectory " + name + ": " + std::to_string(v.size()) +
                                " values, expected " + std::to_string(n));
  }
}

void requireFinite(const Eigen::VectorXd& v, const std::string& name) {
  if (!v.allFinite()) throw std::invalid_argument("trajectory " + name + ": values must be finite");
}

// Shortest text that reads back to the same double: a limit prints as the URDF wrote it.
std::string exact(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

// A joint value that is outside [lower, upper]: six significant digits unless that text would read back as
// inside (a value just past a limit), then exactly.
std::string outsideValue(double value, double lower, double upper) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6g", value);
  const double read_back = std::strtod(buffer, nullptr);
  return read_back < lower || read_back > upper ? std::string(buffer) : exact(value);
}

// Four significant digits, for the time-scaling messages.
std::string rounded(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.4g", value);
  return buffer;
}

// A limit entry: 0, +inf, NaN or a missing vector mean unlimited (+inf).
double limitOf(const Eigen::VectorXd& limits, Eigen::Index i) {
  if (limits.size() == 0) return kInfinity;
  const double limit = limits[i];
  return limit > 0.0 && std::isfinite(limit) ? limit : kInfinity;
}

std::string jointName(const TrajectoryLimits& limits, Eigen::Index i) {
  const auto index = static_cast<std::size_t>(i);
  return index < limits.joint_names.size() ? limits.joint_names[index] : std::to_string(i);
}

std::string scalingMessage(double requested,
                           double duration,
                           const std::string& joint,
                           bool acceleration,
                           double needed,
                           double limit,
                           const std::string& context) {
  const char* unit = acceleration ? " rad/s^2" : " rad/s";
  return rounded(requested) + " s would need " + rounded(needed) + unit + " on joint " + joint + " (limit " +
         rounded(limit) + unit + ")" + context + "; stretched to " + rounded(duration) + " s";
}

// The quintic segment q(u) = p0 + V0 u + c3 u^3 + c4 u^4 + c5 u^5 on u in [0, 1] (derivatives with respect
// to u) from displacement D and boundary velocities V0, V1 with zero boundary accelerations.
struct SegmentPolynomial {
  double c1, c3, c4, c5;
  SegmentPolynomial(double displacement, double v0, double v1)
      : c1(v0),
        c3(10.0 * displacement - 6.0 * v0 - 4.0 * v1),
        c4(-15.0 * displacement + 8.0 * v0 + 7.0 * v1),
        c5(6.0 * displacement - 3.0 * v0 - 3.0 * v1) {}
  double velocity(double u) const { return c1 + u * u * (3.0 * c3 + u * (4.0 * c4 + 5.0 * c5 * u)); }
  double acceleration(double u) const { return u * (6.0 * c3 + u * (12.0 * c4 + 20.0 * c5 * u)); }

  // max |q'(u)|: q''(u) = u (u - 1) (20 c5 u - 6 c3), so besides the ends the only candidate is
  // u = 3 c3 / (10 c5).
  double peakVelocity(double v0, double v1) const {
    double peak = std::max(std::abs(v0), std::abs(v1));
    if (c5 != 0.0) {
      const double u = 3.0 * c3 / (10.0 * c5);
      if (u > 0.0 && u < 1.0) peak = std::max(peak, std::abs(velocity(u)));
    }
    return peak;
  }
  // max |q''(u)| (zero at both ends): at the roots of q'''(u) / 6 = c3 + 4 c4 u + 10 c5 u^2 in (0, 1).
  double peakAcceleration() const {
    double roots[2] = {-1.0, -1.0};
    const double a = 10.0 * c5, b = 4.0 * c4, c = c3;
    if (a == 0.0) {
      if (b != 0.0) roots[0] = -c / b;
    } else {
      const double discriminant = b * b - 4.0 * a * c;
      if (discriminant >= 0.0) {
        // Numerically stable pair of roots.
        const double q = -0.5 * (b + std::copysign(std::sqrt(discriminant), b));
        roots[0] = q / a;
        roots[1] = q != 0.0 ? c / q : 0.0;
      }
    }
    double peak = 0.0;
    for (double u : roots) {
      if (u > 0.0 && u < 1.0) peak = std::max(peak, std::abs(acceleration(u)));
    }
    return peak;
  }
};

// How a waypoint segment stands against the limits: the largest peak / limit over the joints and where.
struct SegmentCheck {
  double ratio = 0.0;
  int joint = 0;
  bool acceleration = false;
  double needed = 0.0, limit = 0.0;
};

// The waypoint spline's shape, independent of evaluation: knots, displacements and which knots are at rest.
struct WaypointGeometry {
  Eigen::MatrixXd knots;          // n x (K + 1): start, then the waypoints
  Eigen::MatrixXd displacements;  // n x K
  std::vector<bool> at_rest;      // per knot: the ends and every waypoint with a dwell

  // Interior velocity rule: the harmonic mean of the adjacent segment slopes when they have the same sign,
  // else 0 (Fritsch-Butland). It keeps the normalized boundary velocities V/D within [0, 2], for which every
  // quintic segment is monotone per joint (q' is linear in V0, V1 and >= 0 at the four corners of the box):
  // no overshoot, so the reference never leaves the range of two consecutive waypoints (and hence the joint
  // limits the waypoints were checked against). The plain average of the slopes can overshoot.
  double knotVelocity(Eigen::Index knot, Eigen::Index joint, const std::vector<double>& durations) const {
    if (at_rest[static_cast<std::size_t>(knot)]) return 0.0;
    const double before = displacements(joint, knot - 1) / durations[static_cast<std::size_t>(knot - 1)];
    const double after = displacements(joint, knot) / durations[static_cast<std::size_t>(knot)];
    if (!(before * after > 0.0)) return 0.0;
    return 2.0 * before * after / (before + after);
  }

  SegmentCheck check(Eigen::Index segment,
                     const std::vector<double>& durations,
                     const TrajectoryLimits& limits) const {
    SegmentCheck worst;
    const double duration = durations[static_cast<std::size_t>(segment)];
    for (Eigen::Index i = 0; i < displacements.rows(); ++i) {
      const double v0 = knotVelocity(segment, i, durations) * duration;
      const double v1 = knotVelocity(segment + 1, i, durations) * duration;
      const SegmentPolynomial polynomial(displacements(i, segment), v0, v1);
      const double velocity_limit = limitOf(limits.velocity, i);
      const double acceleration_limit = limitOf(limits.acceleration, i);
      if (std::isfinite(velocity_limit)) {
        const double peak = polynomial.peakVelocity(v0, v1) / duration;
        if (peak / velocity_limit > worst.ratio) {
          worst = {peak / velocity_limit, static_cast<int>(i), false, peak, velocity_limit};
        }
      }
      if (std::isfinite(acceleration_limit)) {
        const double peak = polynomial.peakAcceleration() / (duration * duration);
        if (peak / acceleration_limit > worst.ratio) {
          worst = {peak / acceleration_limit, static_cast<int>(i), true, peak, acceleration_limit};
        }
      }
    }
    return worst;
  }

  // A segment time that satisfies the limits whatever the neighbouring segment times are (with a margin of
  // 1e-12 so that rounding cannot put the bound itself over a limit).
  double safeDuration(Eigen::Index segment, const TrajectoryLimits& limits) const {
    double duration = 0.0;
    for (Eigen::Index i = 0; i < displacements.rows(); ++i) {
      const double span = std::abs(displacements(i, segment));
      duration = std::max(duration, kSegmentVelocityBound * span / limitOf(limits.velocity, i));
      duration =
          std::max(duration, std::sqrt(kSegmentAccelerationBound * span / limitOf(limits.acceleration, i)));
    }
    return duration * (1.0 + 1e-12);
  }
};

void checkLimits(const TrajectoryLimits& limits, Eigen::Index n) {
  for (const Eigen::VectorXd* v : {&limits.velocity, &limits.acceleration}) {
    if (v->size() != 0 && v->size() != n) {
      throw std::invalid_argument("trajectory limits: " + std::to_string(v->size()) + " values, expected " +
                                  std::to_string(n) + " (or none)");
    }
    if ((v->array() < 0.0).any() || v->hasNaN())
      throw std::invalid_argument("trajectory limits: expected values >= 0 (0 or inf = unlimited)");
  }
}

}  // namespace

TrajectoryLimits trajectoryLimits(const rmc::dynamics::Model& model,
                                  const Eigen::VectorXd& max_acceleration) {
  TrajectoryLimits limits;
  limits.velocity = model.velocityLimits();
  limits.joint_names = model.joint_names;
  const Eigen::Index n = model.dof();
  if (max_acceleration.size() == 0) {
    limits.acceleration = kDefaultAccelerationPerVelocity * limits.velocity;  // unknown velocity: inf
    return limits;
  }
  if (max_acceleration.size() != n) {
    throw std::invalid_argument("max_acceleration: " + std::to_string(max_acceleration.size()) +
                                " values, expected " + std::to_string(n) + " (one per joint)");
  }
  if ((max_acceleration.array() < 0.0).any() || max_acceleration.hasNaN())
    throw std::invalid_argument("max_acceleration: expected values >= 0 (0 = unlimited)");
  limits.acceleration = max_acceleration;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (limits.acceleration[i] == 0.0) limits.acceleration[i] = kInfinity;
  }
  return limits;
}

std::string checkWithinJointLimits(const rmc::dynamics::Model& model,
                                   const Eigen::VectorXd& q,
                                   const char* what) {
  const std::string prefix = std::string(what) + ": ";
  if (q.size() != model.dof()) {
    return prefix + std::to_string(q.size()) + " values, expected " + std::to_string(model.dof()) +
           " (one per joint)";
  }
  std::string reasons;
  for (int i = 0; i < model.dof(); ++i) {
    const auto index = static_cast<std::size_t>(i);
    const rmc::dynamics::JointLimits& limits = model.limits[index];
    const std::string joint = "joint " + model.joint_names[index] + " = ";
    const char* unit = model.isPrismatic(i) ? " m" : " rad";
    std::string reason;
    if (!std::isfinite(q[i])) {
      reason = joint + exact(q[i]) + " is not a finite number";
    } else if (q[i] < limits.lower || q[i] > limits.upper) {
      reason = joint + outsideValue(q[i], limits.lower, limits.upper) + unit + " is outside its limits [" +
               exact(limits.lower) + ", " + exact(limits.upper) + "]" + unit;
    }
    if (!reason.empty()) reasons += (reasons.empty() ? "" : "; ") + reason;
  }
  return reasons.empty() ? std::string() : prefix + reasons;
}

Trajectory::Trajectory(TrajectorySpec spec, Eigen::VectorXd start)
    : spec_(std::move(spec)), start_(std::move(start)) {
  const Eigen::Index n = start_.size();
  if (!std::isfinite(spec_.start_time_s))
    throw std::invalid_argument("trajectory start_time_s must be finite");
  checkLimits(spec_.limits, n);
  switch (spec_.kind) {
    case TrajectoryKind::kHold:
      requireSize(spec_.target, n, "target");
      break;
    case TrajectoryKind::kQuintic:
      requireSize(spec_.target, n, "target");
      if (!(spec_.duration_s > 0.0) || !std::isfinite(spec_.duration_s))
        throw std::invalid_argument("quintic trajectory: duration_s must be > 0");
      buildQuintic();
      break;
    case TrajectoryKind::kSine:
      requireSize(spec_.center, n, "center");
      requireSize(spec_.amplitude, n, "amplitude");
      requireSize(spec_.frequency_hz, n, "frequency_hz");
      break;
    case TrajectoryKind::kWaypoints:
      buildWaypoints();
      break;
  }
}

void Trajectory::buildQuintic() {
  // All joints share one time: the smallest T with 15/8 |dq_i| / T <= v_i and 10/sqrt(3) |dq_i| / T^2 <= a_i.
  const double requested = spec_.duration_s;
  quintic_duration_s_ = requested;
  if (spec_.respect_limits) {
    int binding_joint = -1;
    bool binding_acceleration = false;
    for (Eigen::Index i = 0; i < start_.size(); ++i) {
      const double span = std::abs(spec_.target[i] - start_[i]);
      const double by_velocity = kQuinticVelocityPeak * span / limitOf(spec_.limits.velocity, i);
      const double by_acceleration =
          std::sqrt(kQuinticAccelerationPeak * span / limitOf(spec_.limits.acceleration, i));
      if (by_velocity > quintic_duration_s_) {
        quintic_duration_s_ = by_velocity;
        binding_joint = static_cast<int>(i);
        binding_acceleration = false;
      }
      if (by_acceleration > quintic_duration_s_) {
        quintic_duration_s_ = by_acceleration;
        binding_joint = static_cast<int>(i);
        binding_acceleration = true;
      }
    }
    if (binding_joint >= 0) {
      // A relative 1e-12 beyond the exact bound, so that rounding in evaluate() never puts a peak above a
      // limit.
      quintic_duration_s_ *= 1.0 + 1e-12;
      TimeScaling scaling;
      scaling.requested_s = requested;
      scaling.duration_s = quintic_duration_s_;
      scaling.joint = binding_joint;
      scaling.acceleration_bound = binding_acceleration;
      const double span = std::abs(spec_.target[binding_joint] - start_[binding_joint]);
      scaling.needed = binding_acceleration ? kQuinticAccelerationPeak * span / (requested * requested)
                                            : kQuinticVelocityPeak * span / requested;
      scaling.limit = binding_acceleration ? limitOf(spec_.limits.acceleration, binding_joint)
                                           : limitOf(spec_.limits.velocity, binding_joint);
      scaling.message = scalingMessage(requested, quintic_duration_s_, jointName(spec_.limits, binding_joint),
                                       binding_acceleration, scaling.needed, scaling.limit, "");
      time_scaling_.push_back(std::move(scaling));
    }
  }
  segment_durations_ = {quintic_duration_s_};
}

// Piecewise quintic through the waypoints: each segment has the knot velocities of WaypointGeometry and zero
// accelerations at both knots, so q, q' and q'' are continuous (C2; the jerk jumps at the knots), the ends
// and the dwells are at rest with zero acceleration, and each segment depends only on its own knots (a change
// stays local, unlike a global C2 cubic spline, which also cannot give zero acceleration at the ends).
void Trajectory::buildWaypoints() {
  const Eigen::Index n = start_.size();
  requireFinite(start_, "start");
  const std::size_t segments = spec_.waypoints.size();
  if (segments == 0) throw std::invalid_argument("waypoints trajectory: no waypoints");
  const auto columns = static_cast<Eigen::Index>(segments);
  WaypointGeometry geometry;
  geometry.knots.resize(n, columns + 1);
  geometry.knots.col(0) = start_;
  for (std::size_t k = 0; k < segments; ++k) {
    const std::string name = "waypoints[" + std::to_string(k) + "]";
    requireSize(spec_.waypoints[k], n, name);
    requireFinite(spec_.waypoints[k], name);
    geometry.knots.col(static_cast<Eigen::Index>(k) + 1) = spec_.waypoints[k];
  }
  geometry.displacements = geometry.knots.rightCols(columns) - geometry.knots.leftCols(columns);

  // Dwells: one per waypoint, one for all, or none.
  std::vector<double> dwell(segments, 0.0);
  if (spec_.dwell_s.size() == 1) {
    dwell.assign(segments, spec_.dwell_s[0]);
  } else if (spec_.dwell_s.size() == segments) {
    dwell = spec_.dwell_s;
  } else if (!spec_.dwell_s.empty()) {
    throw std::invalid_argument("waypoints trajectory: dwell_s has " + std::to_string(spec_.dwell_s.size()) +
                                " values, expected 1 or " + std::to_string(segments) + " (one per waypoint)");
  }
  for (double d : dwell) {
    if (!(d >= 0.0) || !std::isfinite(d))
      throw std::invalid_argument("waypoints trajectory: dwell_s must be >= 0");
  }
  geometry.at_rest.assign(segments + 1, false);
  geometry.at_rest.front() = geometry.at_rest.back() = true;
  for (std::size_t k = 0; k + 1 < segments; ++k) geometry.at_rest[k + 1] = dwell[k] > 0.0;

  // Requested segment times: given, or the total split by each segment's largest joint displacement.
  std::vector<double> requested = spec_.segment_durations_s;
  if (requested.empty()) {
    if (!(spec_.duration_s > 0.0) || !std::isfinite(spec_.duration_s))
      throw std::invalid_argument("waypoints trajectory: duration_s must be > 0");
    std::vector<double> weight(segments);
    double largest = 0.0;
    for (std::size_t k = 0; k < segments; ++k) {
      weight[k] = geometry.displacements.col(static_cast<Eigen::Index>(k)).cwiseAbs().maxCoeff();
      largest = std::max(largest, weight[k]);
    }
    double total = 0.0;
    for (double& w : weight) total += (w = largest > 0.0 ? std::max(w, 0.05 * largest) : 1.0);
    for (std::size_t k = 0; k < segments; ++k) requested.push_back(spec_.duration_s * weight[k] / total);
  } else if (requested.size() != segments) {
    throw std::invalid_argument("waypoints trajectory: " + std::to_string(requested.size()) +
                                " segment durations, expected " + std::to_string(segments) +
                                " (one per waypoint)");
  }
  for (double d : requested) {
    if (!(d > 0.0) || !std::isfinite(d))
      throw std::invalid_argument("waypoints trajectory: segment durations must be > 0");
  }

  // Stretch the segments that violate the limits. A segment's knot velocities depend on its neighbours'
  // times, so sweep until no segment violates: each violating segment gets the shortest time (bisection) at
  // which it satisfies the limits with its neighbours' current times. Times only grow and are bounded by
  // safeDuration(), where a segment is feasible whatever its neighbours do; if the sweeps have not settled
  // after kSweeps, the remaining violators take that bound (each such step fixes one segment for good).
  std::vector<double>& durations = segment_durations_;
  durations = requested;
  std::vector<SegmentCheck> first_violation(segments);
  std::vector<bool> violated(segments, false), violated_at_request(segments, false);
  if (spec_.respect_limits) {
    auto recordViolation = [&](std::size_t k, const SegmentCheck& check, bool at_request) {
      if (violated[k]) return;
      violated[k] = true;
      violated_at_request[k] = at_request;
      first_violation[k] = check;
    };
    for (std::size_t k = 0; k < segments; ++k) {
      const SegmentCheck check = geometry.check(static_cast<Eigen::Index>(k), durations, spec_.limits);
      if (check.ratio > 1.0) recordViolation(k, check, true);
    }
    constexpr int kSweeps = 64;
    bool settled = false;
    for (int sweep = 0; sweep < kSweeps && !settled; ++sweep) {
      settled = true;
      for (std::size_t k = 0; k < segments; ++k) {
        const auto segment = static_cast<Eigen::Index>(k);
        const SegmentCheck check = geometry.check(segment, durations, spec_.limits);
        if (!(check.ratio > 1.0)) continue;
        recordViolation(k, check, false);
        settled = false;
        double infeasible = durations[k],
               feasible = std::max(geometry.safeDuration(segment, spec_.limits), infeasible);
        for (int iteration = 0; iteration < 200 && feasible - infeasible > 1e-13 * feasible; ++iteration) {
          durations[k] = 0.5 * (infeasible + feasible);
          (geometry.check(segment, durations, spec_.limits).ratio > 1.0 ? infeasible : feasible) =
              durations[k];
        }
        durations[k] = feasible;
      }
    }
    // Each pass fixes at least one segment at its neighbour-independent bound, so this ends.
    std::vector<bool> at_bound(segments, false);
    for (bool any = !settled; any;) {
      any = false;
      for (std::size_t k = 0; k < segments; ++k) {
        const auto segment = static_cast<Eigen::Index>(k);
        if (!at_bound[k] && geometry.check(segment, durations, spec_.limits).ratio > 1.0) {
          durations[k] = std::max(durations[k], geometry.safeDuration(segment, spec_.limits));
          at_bound[k] = any = true;
        }
      }
    }
    for (std::size_t k = 0; k < segments; ++k) {
      if (!(durations[k] > requested[k])) continue;
      const SegmentCheck& check = first_violation[k];
      TimeScaling scaling;
      scaling.segment = static_cast<int>(k);
      scaling.requested_s = requested[k];
      scaling.duration_s = durations[k];
      scaling.joint = check.joint;
      scaling.acceleration_bound = check.acceleration;
      scaling.needed = check.needed;
      scaling.limit = check.limit;
      scaling.message = scalingMessage(
          requested[k], durations[k], jointName(spec_.limits, check.joint), check.acceleration, check.needed,
          check.limit, violated_at_request[k] ? "" : " once an adjacent segment was stretched");
      time_scaling_.push_back(std::move(scaling));
    }
  }

  // Coefficients and timing for evaluate().
  start_points_ = geometry.knots.leftCols(columns);
  end_points_ = geometry.knots.rightCols(columns);
  c1_.resize(n, columns);
  c3_.resize(n, columns);
  c4_.resize(n, columns);
  c5_.resize(n, columns);
  segment_start_s_.assign(segments, 0.0);
  double time = 0.0;
  for (std::size_t k = 0; k < segments; ++k) {
    const auto segment = static_cast<Eigen::Index>(k);
    for (Eigen::Index i = 0; i < n; ++i) {
      const SegmentPolynomial polynomial(geometry.displacements(i, segment),
                                         geometry.knotVelocity(segment, i, durations) * durations[k],
                                         geometry.knotVelocity(segment + 1, i, durations) * durations[k]);
      c1_(i, segment) = polynomial.c1;
      c3_(i, segment) = polynomial.c3;
      c4_(i, segment) = polynomial.c4;
      c5_(i, segment) = polynomial.c5;
    }
    segment_start_s_[k] = time;
    time += durations[k] + dwell[k];
  }
  motion_end_s_ = time;
}

double Trajectory::endTime() const {
  switch (spec_.kind) {
    case TrajectoryKind::kHold:
      return spec_.start_time_s;
    case TrajectoryKind::kQuintic:
      return spec_.start_time_s + quintic_duration_s_;
    case TrajectoryKind::kSine:
      return kInfinity;
    case TrajectoryKind::kWaypoints:
      return spec_.start_time_s + motion_end_s_;
  }
  return kInfinity;
}

void Trajectory::evaluate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const {
  // t - 0.0 == t exactly, so a start time of 0 leaves every result bit for bit as before.
  const double local_t = t - spec_.start_time_s;
  switch (spec_.kind) {
    case TrajectoryKind::kHold:
      q = spec_.target;
      qd.setZero();
      qdd.setZero();
      return;
    case TrajectoryKind::kQuintic: {
      // s(u) = 10u^3 - 15u^4 + 6u^5 on u = t/T in [0, 1]: s, s', s'' are 0 at u = 0 and 1, 0, 0 at u = 1, so
      // position, velocity and acceleration are continuous when the hold at the target begins.
      const double duration = quintic_duration_s_;
      const double u = std::clamp(local_t / duration, 0.0, 1.0);
      const double u2 = u * u, u3 = u2 * u;
      const double s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
      const double ds = 30.0 * u2 * (1.0 - 2.0 * u + u2) / duration;
      const double dds = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2) / (duration * duration);
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        const double span = spec_.target[i] - start_[i];
        q[i] = start_[i] + span * s;
        qd[i] = span * ds;
        qdd[i] = span * dds;
      }
      return;
    }
    case TrajectoryKind::kSine:
      // Not held before the start: a sine is defined for every t (shifted by the start time).
      for (Eigen::Index i = 0; i < q.size(); ++i) {
        const double omega = 2.0 * std::numbers::pi * spec_.frequency_hz[i];
        const double sine = std::sin(omega * local_t), cosine = std::cos(omega * local_t);
        q[i] = spec_.center[i] + spec_.amplitude[i] * sine;
        qd[i] = spec_.amplitude[i] * omega * cosine;
        qdd[i] = -spec_.amplitude[i] * omega * omega * sine;
      }
      return;
    case TrajectoryKind::kWaypoints:
      evaluateWaypoints(local_t, q, qd, qdd);
      return;
  }
}

void Trajectory::evaluateWaypoints(double local_t,
                                   Eigen::VectorXd& q,
                                   Eigen::VectorXd& qd,
                                   Eigen::VectorXd& qdd) const {
  if (local_t < 0.0) {
    q = start_;
    qd.setZero();
    qdd.setZero();
    return;
  }
  // The last segment that has begun (segment_start_s_[0] = 0 <= local_t).
  const auto found = std::upper_bound(segment_start_s_.begin(), segment_start_s_.end(), local_t);
  const auto segment = static_cast<Eigen::Index>(found - segment_start_s_.begin()) - 1;
  const double duration = segment_durations_[static_cast<std::size_t>(segment)];
  const double tau = local_t - segment_start_s_[static_cast<std::size_t>(segment)];
  if (!(tau < duration)) {  // arrived: dwell at (or, after the last segment, hold) the waypoint
    q = end_points_.col(segment);
    qd.setZero();
    qdd.setZero();
    return;
  }
  const double u = tau / duration, u2 = u * u;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double c1 = c1_(i, segment), c3 = c3_(i, segment), c4 = c4_(i, segment), c5 = c5_(i, segment);
    q[i] = start_points_(i, segment) + u * (c1 + u2 * (c3 + u * (c4 + u * c5)));
    qd[i] = (c1 + u2 * (3.0 * c3 + u * (4.0 * c4 + 5.0 * u * c5))) / duration;
    qdd[i] = u * (6.0 * c3 + u * (12.0 * c4 + 20.0 * u * c5)) / (duration * duration);
  }
}

SetpointFunction Trajectory::setpointFunction() const {
  return [trajectory = *this](double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) {
    trajectory.evaluate(t, q, qd, qdd);
  };
}

std::string checkReference(const Trajectory& trajectory, const rmc::dynamics::Model& model,
                           const TrajectoryLimits& limits, const char* what) {
  const int n = trajectory.size();
  if (n != model.dof())
    return std::string(what) + ": " + std::to_string(n) + " joints, the robot has " + std::to_string(model.dof());
  auto limitOf = [](const Eigen::VectorXd& v, int i) {
    return v.size() > i && v[i] > 0.0 && std::isfinite(v[i]) ? v[i] : kInfinity;
  };
  auto jointText = [&](int i) { return "joint " + model.joint_names[static_cast<std::size_t>(i)]; };
  auto unit = [&](int i, const char* rotational, const char* prismatic) {
    return model.isPrismatic(i) ? prismatic : rotational;
  };
  auto check = [&](int i, double value, double limit, const char* quantity, const char* u) -> std::string {
    if (!std::isfinite(value))
      return std::string(what) + ": " + jointText(i) + " " + quantity + " is not finite (" + exact(value) + ")";
    if (std::fabs(value) > limit * (1.0 + 1e-6))
      return std::string(what) + ": " + jointText(i) + " " + quantity + " " + exact(std::fabs(value)) + " " + u +
             " exceeds its limit " + exact(limit) + " " + u;
    return {};
  };
  const TrajectorySpec& spec = trajectory.spec();
  if (spec.kind == TrajectoryKind::kSine) {
    for (int i = 0; i < n; ++i) {
      const double a = std::fabs(spec.amplitude[i]);
      const double w = 2.0 * std::numbers::pi * spec.frequency_hz[i];
      if (!std::isfinite(spec.center[i]) || !std::isfinite(a) || !std::isfinite(w))
        return std::string(what) + ": " + jointText(i) + " center, amplitude or frequency is not finite";
      const double peak_velocity = a == 0.0 ? 0.0 : w * a;
      const double peak_acceleration = a == 0.0 ? 0.0 : w * w * a;
      if (std::string e = check(i, peak_velocity, limitOf(limits.velocity, i), "velocity", unit(i, "rad/s", "m/s"));
          !e.empty())
        return e;
      if (std::string e = check(i, peak_acceleration, limitOf(limits.acceleration, i), "acceleration",
                                unit(i, "rad/s^2", "m/s^2"));
          !e.empty())
        return e;
    }
    Eigen::VectorXd high = spec.center + spec.amplitude.cwiseAbs(), low = spec.center - spec.amplitude.cwiseAbs();
    if (std::string e = checkWithinJointLimits(model, high, what); !e.empty()) return e;
    return checkWithinJointLimits(model, low, what);
  }
  // Motions: sample every segment densely (the stretched times keep the peaks within the limits already; this
  // catches what stretching cannot: a target out of range, non-finite values, limits turned off).
  Eigen::VectorXd q(n), qd(n), qdd(n);
  const double begin = spec.start_time_s;
  const double end = std::max(begin, std::isfinite(trajectory.endTime()) ? trajectory.endTime() : begin);
  const std::size_t segments = std::max<std::size_t>(1, trajectory.segmentDurations().size());
  const int samples = static_cast<int>(2000 * segments);
  for (int s = 0; s <= samples; ++s) {
    const double t = begin + (end - begin) * static_cast<double>(s) / samples;
    trajectory.evaluate(t, q, qd, qdd);
    if (std::string e = checkWithinJointLimits(model, q, what); !e.empty()) return e;
    for (int i = 0; i < n; ++i) {
      if (std::string e = check(i, qd[i], limitOf(limits.velocity, i), "velocity", unit(i, "rad/s", "m/s")); !e.empty())
        return e;
      if (std::string e = check(i, qdd[i], limitOf(limits.acceleration, i), "acceleration", unit(i, "rad/s^2", "m/s^2"));
          !e.empty())
        return e;
    }
  }
  return {};
}

}  // namespace rmc::trajectory
