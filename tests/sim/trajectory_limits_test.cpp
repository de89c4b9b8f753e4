// Limits of the reference trajectories: quintic time scaling (stretched to the velocity / acceleration limit,
// admissible motions bit for bit unchanged), the multi-waypoint spline (through the waypoints, C2 at the
// knots, at rest at the ends and dwells, within the limits everywhere), start times, the joint-limit check
// for goals, and the scenario keys and errors of all of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/dynamics.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/sim/trajectory.hpp"

namespace {

namespace dyn = rmc::dynamics;
using rmc::sim::TimeScaling;
using rmc::sim::Trajectory;
using rmc::sim::TrajectoryKind;
using rmc::sim::TrajectoryLimits;
using rmc::sim::TrajectorySpec;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
const std::string kRobots = std::string(RMC_SOURCE_DIR) + "/config/robots";

struct Sample {
  Eigen::VectorXd q, qd, qdd;
};

Sample at(const Trajectory& trajectory, double t) {
  Sample s{Eigen::VectorXd::Zero(trajectory.size()), Eigen::VectorXd::Zero(trajectory.size()),
           Eigen::VectorXd::Zero(trajectory.size())};
  trajectory.evaluate(t, s.q, s.qd, s.qdd);
  return s;
}

const dyn::Model& panda() {
  static const dyn::Model model = dyn::buildModelFromUrdfFile(kRobots + "/panda.urdf");
  return model;
}

TrajectoryLimits limits(const Eigen::VectorXd& velocity, const Eigen::VectorXd& acceleration) {
  TrajectoryLimits l;
  l.velocity = velocity;
  l.acceleration = acceleration;
  for (Eigen::Index i = 0; i < velocity.size(); ++i)
    l.joint_names.push_back(std::string("j").append(std::to_string(i)));
  return l;
}

TrajectorySpec quinticSpec(const Eigen::VectorXd& target, double duration, const TrajectoryLimits& l = {}) {
  TrajectorySpec spec;
  spec.kind = TrajectoryKind::kQuintic;
  spec.target = target;
  spec.duration_s = duration;
  spec.limits = l;
  return spec;
}

// Largest |q'| and |q''| of joint `joint` over [t0, t1] on `samples` + 1 evenly spaced times.
struct Peaks {
  double velocity = 0.0, acceleration = 0.0;
};
Peaks sampledPeaks(const Trajectory& trajectory, int joint, double t0, double t1, int samples) {
  Peaks peaks;
  for (int k = 0; k <= samples; ++k) {
    const Sample s = at(trajectory, t0 + (t1 - t0) * k / samples);
    peaks.velocity = std::max(peaks.velocity, std::abs(s.qd[joint]));
    peaks.acceleration = std::max(peaks.acceleration, std::abs(s.qdd[joint]));
  }
  return peaks;
}

// The quintic's arithmetic before limits and start times existed (common/src/sim/trajectory.cpp at 9f6f00e).
void legacyQuintic(const Eigen::VectorXd& start,
                   const Eigen::VectorXd& target,
                   double duration,
                   double t,
                   Eigen::VectorXd& q,
                   Eigen::VectorXd& qd,
                   Eigen::VectorXd& qdd) {
  const double u = std::clamp(t / duration, 0.0, 1.0);
  const double u2 = u * u, u3 = u2 * u;
  const double s = u3 * (10.0 - 15.0 * u + 6.0 * u2);
  const double ds = 30.0 * u2 * (1.0 - 2.0 * u + u2) / duration;
  const double dds = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2) / (duration * duration);
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const double span = target[i] - start[i];
    q[i] = start[i] + span * s;
    qd[i] = span * ds;
    qdd[i] = span * dds;
  }
}

// ---------------------------------------------------------------------------------------------------------
// Limits from the model

TEST(TrajectoryLimitsFromModel, VelocityFromTheUrdfAccelerationByTheDefaultRuleOrGiven) {
  const TrajectoryLimits l = rmc::sim::trajectoryLimits(panda());
  ASSERT_EQ(l.velocity.size(), 7);
  EXPECT_EQ(l.velocity[0], 2.175);
  EXPECT_EQ(l.velocity[6], 2.61);
  EXPECT_EQ(l.acceleration[0], rmc::sim::kDefaultAccelerationPerVelocity * 2.175);
  // The default stays below every joint's value of the Panda datasheet.
  const Eigen::VectorXd datasheet = (Eigen::VectorXd(7) << 15, 7.5, 10, 12.5, 15, 20, 20).finished();
  EXPECT_TRUE((l.acceleration.array() < datasheet.array()).all()) << l.acceleration.transpose();
  EXPECT_EQ(l.joint_names.front(), "panda_joint1");

  const TrajectoryLimits given = rmc::sim::trajectoryLimits(panda(), datasheet);
  EXPECT_EQ(given.acceleration, datasheet);
  Eigen::VectorXd with_zero = datasheet;
  with_zero[3] = 0.0;  // 0 = unlimited
  EXPECT_EQ(rmc::sim::trajectoryLimits(panda(), with_zero).acceleration[3], kInfinity);
  EXPECT_THROW(rmc::sim::trajectoryLimits(panda(), Eigen::VectorXd::Ones(6)), std::invalid_argument);
  EXPECT_THROW(rmc::sim::trajectoryLimits(panda(), -datasheet), std::invalid_argument);

  // Unknown velocity limits (URDF 0): no velocity and no default acceleration limit.
  const TrajectoryLimits planar =
      rmc::sim::trajectoryLimits(dyn::buildModelFromUrdfFile(kRobots + "/planar2.urdf"));
  EXPECT_EQ(planar.velocity, Eigen::Vector2d::Constant(kInfinity));
  EXPECT_EQ(planar.acceleration, Eigen::Vector2d::Constant(kInfinity));
}

// ---------------------------------------------------------------------------------------------------------
// Quintic time scaling

TEST(QuinticTimeScaling, TooShortForTheVelocityLimitIsStretchedToExactlyTheLimit) {
  const Eigen::Vector2d start(0.0, 0.2), target(1.0, -1.3);  // spans 1 and 1.5
  const TrajectoryLimits l = limits(Eigen::Vector2d(2.0, 1.0), Eigen::Vector2d(100.0, 100.0));
  const Trajectory trajectory(quinticSpec(target, 0.5, l), start);
  // Joint 1 needs 15/8 * 1.5 / 0.5 = 5.625 rad/s (limit 1): T = 15/8 * 1.5 / 1 = 2.8125 s for both joints.
  ASSERT_TRUE(trajectory.stretched());
  ASSERT_EQ(trajectory.timeScaling().size(), 1u);
  const TimeScaling& scaling = trajectory.timeScaling()[0];
  EXPECT_EQ(scaling.joint, 1);
  EXPECT_FALSE(scaling.acceleration_bound);
  EXPECT_EQ(scaling.requested_s, 0.5);
  EXPECT_NEAR(scaling.duration_s, 2.8125, 1e-11);
  EXPECT_NEAR(scaling.needed, 5.625, 1e-12);
  EXPECT_EQ(scaling.limit, 1.0);
  EXPECT_EQ(scaling.message,
            "0.5 s would need 5.625 rad/s on joint j1 (limit 1 rad/s); stretched to 2.813 s");
  EXPECT_EQ(trajectory.segmentDurations(), std::vector<double>{scaling.duration_s});
  EXPECT_EQ(trajectory.endTime(), scaling.duration_s);
  // The sampled peak speed of the limiting joint is the limit; the other joint stays below its own.
  const Peaks limiting = sampledPeaks(trajectory, 1, 0.0, scaling.duration_s, 100000);
  EXPECT_NEAR(limiting.velocity, 1.0, 1e-6);
  EXPECT_LE(limiting.velocity, 1.0);  // never above, not even by rounding
  EXPECT_LE(sampledPeaks(trajectory, 0, 0.0, scaling.duration_s, 20000).velocity, 2.0);
  // Still at rest at both ends and at the target from T on.
  const Sample end = at(trajectory, scaling.duration_s);
  EXPECT_LT((end.q - target).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT(end.qd.cwiseAbs().maxCoeff(), 1e-15);
}

TEST(QuinticTimeScaling, TooShortForTheAccelerationLimitIsStretchedToExactlyTheLimit) {
  const Eigen::Vector3d start(0.0, 0.0, 0.0), target(0.3, -0.8, 0.1);
  const TrajectoryLimits l = limits(Eigen::Vector3d(10, 10, 10), Eigen::Vector3d(5.0, 2.0, kInfinity));
  const Trajectory trajectory(quinticSpec(target, 0.4, l), start);
  ASSERT_EQ(trajectory.timeScaling().size(), 1u);
  const TimeScaling& scaling = trajectory.timeScaling()[0];
  // Joint 1: 10/sqrt(3) * 0.8 / T^2 <= 2  ->  T = sqrt(10/sqrt(3) * 0.8 / 2).
  EXPECT_EQ(scaling.joint, 1);
  EXPECT_TRUE(scaling.acceleration_bound);
  EXPECT_NEAR(scaling.duration_s, std::sqrt(10.0 / std::sqrt(3.0) * 0.8 / 2.0), 1e-11);
  EXPECT_EQ(
      scaling.message.rfind("0.4 s would need 28.87 rad/s^2 on joint j1 (limit 2 rad/s^2); stretched to ", 0),
      0u)
      << scaling.message;
  const Peaks limiting = sampledPeaks(trajectory, 1, 0.0, scaling.duration_s, 100000);
  EXPECT_NEAR(limiting.acceleration / 2.0, 1.0, 1e-6);
  EXPECT_LE(limiting.acceleration, 2.0);
  EXPECT_LE(sampledPeaks(trajectory, 0, 0.0, scaling.duration_s, 20000).acceleration, 5.0);
}

TEST(QuinticTimeScaling, AnAdmissibleDurationIsUntouchedBitForBit) {
  const Eigen::VectorXd start =
      (Eigen::VectorXd(7) << 0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398).finished();
  const Eigen::VectorXd target =
      (Eigen::VectorXd(7) << 0.3, -0.585398, -0.2, -2.05619, 0.2, 1.3708, 1.0854).finished();
  // The panda_computed_torque.yaml motion with the panda's limits.
  const Trajectory limited(quinticSpec(target, 2.0, rmc::sim::trajectoryLimits(panda())), start);
  EXPECT_FALSE(limited.stretched());
  EXPECT_EQ(limited.segmentDurations(), std::vector<double>{2.0});
  Eigen::VectorXd q(7), qd(7), qdd(7);
  for (int k = -10; k <= 2500; ++k) {
    const double t = 1e-3 * k;
    const Sample s = at(limited, t);
    legacyQuintic(start, target, 2.0, t, q, qd, qdd);
    ASSERT_EQ(s.q, q) << t;  // exact equality: the same arithmetic
    ASSERT_EQ(s.qd, qd) << t;
    ASSERT_EQ(s.qdd, qdd) << t;
  }
  // At exactly the limit it is admissible too (no stretching by rounding).
  const Eigen::Vector2d two(0.0, 0.0), to(1.5, 0.0);
  const Trajectory exact(quinticSpec(to, 1.875 * 1.5 / 2.0, limits(Eigen::Vector2d(2, 2), Eigen::VectorXd())),
                         two);
  EXPECT_FALSE(exact.stretched());
}

TEST(QuinticTimeScaling, RespectLimitsFalseKeepsTheRequestedDuration) {
  TrajectorySpec spec =
      quinticSpec(Eigen::Vector2d(3, 3), 0.1, limits(Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)));
  spec.respect_limits = false;
  const Trajectory trajectory(spec, Eigen::Vector2d::Zero());
  EXPECT_FALSE(trajectory.stretched());
  EXPECT_EQ(trajectory.segmentDurations(), std::vector<double>{0.1});
}

TEST(QuinticTimeScaling, RejectsLimitsOfTheWrongSize) {
  const TrajectorySpec spec = quinticSpec(Eigen::Vector2d(1, 1), 1.0, limits(Eigen::Vector3d(1, 1, 1), {}));
  EXPECT_THROW(Trajectory(spec, Eigen::Vector2d::Zero()), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// Start time

TEST(TrajectoryStartTime, ShiftsTheMotionAndHoldsTheStartBefore) {
  const Eigen::Vector2d start(0.5, -0.5), target(1.0, 0.5);
  TrajectorySpec spec = quinticSpec(target, 1.2);
  const Trajectory at_zero(spec, start);
  spec.start_time_s = 3.25;
  const Trajectory shifted(spec, start);
  EXPECT_EQ(shifted.endTime(), 3.25 + 1.2);
  for (double t : {-1.0, 0.0, 3.0, 3.25, 3.5, 4.0, 4.45, 9.0}) {
    const Sample a = at(shifted, t), b = at(at_zero, t - 3.25);
    EXPECT_EQ(a.q, b.q) << t;
    EXPECT_EQ(a.qd, b.qd) << t;
    EXPECT_EQ(a.qdd, b.qdd) << t;
  }
  const Sample before = at(shifted, 1.0);
  EXPECT_EQ(before.q, Eigen::VectorXd(start));
  EXPECT_EQ(before.qd.cwiseAbs().maxCoeff(), 0.0);

  // Waypoints: the same shift; before the start the trajectory holds its start.
  TrajectorySpec waypoints;
  waypoints.kind = TrajectoryKind::kWaypoints;
  waypoints.waypoints = {Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 2)};
  waypoints.segment_durations_s = {1.0, 0.5};
  const Trajectory w0(waypoints, start);
  waypoints.start_time_s = 2.0;
  const Trajectory w2(waypoints, start);
  EXPECT_EQ(w2.endTime(), 3.5);
  for (double t : {0.0, 1.9, 2.0, 2.3, 3.0, 3.2, 5.0}) {
    const Sample a = at(w2, t), b = at(w0, t - 2.0);
    EXPECT_EQ(a.q, b.q) << t;
    EXPECT_EQ(a.qd, b.qd) << t;
    EXPECT_EQ(a.qdd, b.qdd) << t;
  }
  EXPECT_EQ(at(w2, 1.0).q, Eigen::VectorXd(start));

  // A sine is shifted (its phase starts at the start time).
  TrajectorySpec sine;
  sine.kind = TrajectoryKind::kSine;
  sine.center = Eigen::Vector2d(0.1, 0.2);
  sine.amplitude = Eigen::Vector2d(0.3, 0.1);
  sine.frequency_hz = Eigen::Vector2d(0.5, 2.0);
  sine.start_time_s = 1.5;
  const Trajectory shifted_sine(sine, start);
  EXPECT_LT((at(shifted_sine, 1.5).q - sine.center).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(shifted_sine.endTime(), kInfinity);
}

// ---------------------------------------------------------------------------------------------------------
// Waypoints

TrajectorySpec waypointSpec(std::vector<Eigen::VectorXd> points,
                            std::vector<double> durations,
                            std::vector<double> dwell = {},
                            const TrajectoryLimits& l = {}) {
  TrajectorySpec spec;
  spec.kind = TrajectoryKind::kWaypoints;
  spec.waypoints = std::move(points);
  spec.segment_durations_s = std::move(durations);
  spec.dwell_s = std::move(dwell);
  spec.limits = l;
  return spec;
}

// Arrival time at each waypoint (the segment times actually used, dwells in between).
std::vector<double> arrivalTimes(const Trajectory& trajectory) {
  std::vector<double> times;
  double t = trajectory.spec().start_time_s;
  const std::vector<double>& dwell = trajectory.spec().dwell_s;
  for (std::size_t k = 0; k < trajectory.segmentDurations().size(); ++k) {
    t += trajectory.segmentDurations()[k];
    times.push_back(t);
    t += dwell.empty() ? 0.0 : dwell.size() == 1 ? dwell[0] : dwell[k];
  }
  return times;
}

// Checks every property of a waypoint trajectory; `velocity`/`acceleration` the limits to stay within (empty:
// none).
void expectSmoothSplineThroughTheWaypoints(const Trajectory& trajectory,
                                           const Eigen::VectorXd& start,
                                           const TrajectoryLimits& l,
                                           const std::string& label) {
  SCOPED_TRACE(label);
  const std::vector<Eigen::VectorXd>& points = trajectory.spec().waypoints;
  const std::vector<double> arrivals = arrivalTimes(trajectory);
  ASSERT_EQ(arrivals.size(), points.size());
  // Through every waypoint at its time.
  for (std::size_t k = 0; k < points.size(); ++k) {
    EXPECT_LT((at(trajectory, arrivals[k]).q - points[k]).cwiseAbs().maxCoeff(), 1e-12) << "waypoint " << k;
  }
  // At rest with zero acceleration at the start and the end, and holding the last waypoint after it.
  for (double t : {0.0, arrivals.back(), trajectory.endTime() + 1.0}) {
    const Sample s = at(trajectory, t);
    EXPECT_LT(s.qd.cwiseAbs().maxCoeff(), 1e-12) << t;
    EXPECT_LT(s.qdd.cwiseAbs().maxCoeff(), 1e-12) << t;
  }
  EXPECT_LT((at(trajectory, 0.0).q - start).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((at(trajectory, trajectory.endTime() + 1.0).q - points.back()).cwiseAbs().maxCoeff(), 1e-15);
  // q', q'' continuous at every knot: the left and right limits (t -+ 1e-12) agree.
  std::vector<double> knots;
  double t = 0.0;
  const std::vector<double>& dwell = trajectory.spec().dwell_s;
  for (std::size_t k = 0; k < points.size(); ++k) {
    t += trajectory.segmentDurations()[k];
    knots.push_back(t);
    const double d = dwell.empty() ? 0.0 : dwell.size() == 1 ? dwell[0] : dwell[k];
    if (d > 0.0) knots.push_back(t + d);
    t += d;
  }
  for (double knot : knots) {
    const Sample minus = at(trajectory, knot - 1e-12), plus = at(trajectory, knot + 1e-12);
    EXPECT_LT((plus.q - minus.q).cwiseAbs().maxCoeff(), 1e-9) << "knot " << knot;
    EXPECT_LT((plus.qd - minus.qd).cwiseAbs().maxCoeff(), 1e-9) << "knot " << knot;
    EXPECT_LT((plus.qdd - minus.qdd).cwiseAbs().maxCoeff(), 1e-9) << "knot " << knot;
  }
  // Dense sampling: derivatives consistent with finite differences, limits respected, and no overshoot (each
  // joint stays between the two waypoints of its segment).
  const double end = trajectory.endTime(), h = 1e-6;
  const int samples = 20000;
  double worst_velocity_error = 0.0, worst_acceleration_error = 0.0;
  for (int k = 1; k < samples; ++k) {
    const double time = end * k / samples;
    const Sample minus = at(trajectory, time - h), here = at(trajectory, time),
                 plus = at(trajectory, time + h);
    const bool crosses_knot =
        std::any_of(knots.begin(), knots.end(), [&](double knot) { return std::abs(knot - time) <= h; });
    if (!crosses_knot) {
      worst_velocity_error =
          std::max(worst_velocity_error, ((plus.q - minus.q) / (2 * h) - here.qd).cwiseAbs().maxCoeff());
      worst_acceleration_error = std::max(worst_acceleration_error,
                                          ((plus.qd - minus.qd) / (2 * h) - here.qdd).cwiseAbs().maxCoeff());
    }
    for (Eigen::Index i = 0; i < here.q.size(); ++i) {
      if (l.velocity.size() > 0 && std::isfinite(l.velocity[i]) && l.velocity[i] > 0) {
        ASSERT_LE(std::abs(here.qd[i]), l.velocity[i] * (1 + 1e-9)) << "joint " << i << " t " << time;
      }
      if (l.acceleration.size() > 0 && std::isfinite(l.acceleration[i]) && l.acceleration[i] > 0) {
        ASSERT_LE(std::abs(here.qdd[i]), l.acceleration[i] * (1 + 1e-9)) << "joint " << i << " t " << time;
      }
    }
    const auto segment =
        static_cast<std::size_t>(std::lower_bound(arrivals.begin(), arrivals.end(), time) - arrivals.begin());
    if (segment < points.size()) {
      const Eigen::VectorXd& from = segment == 0 ? start : points[segment - 1];
      const Eigen::VectorXd& to = points[segment];
      const Eigen::ArrayXd low = from.cwiseMin(to).array() - 1e-12, high = from.cwiseMax(to).array() + 1e-12;
      ASSERT_TRUE((here.q.array() >= low).all() && (here.q.array() <= high).all())
          << "overshoot at t " << time << ": " << here.q.transpose();
    }
  }
  EXPECT_LT(worst_velocity_error, 1e-6);
  EXPECT_LT(worst_acceleration_error, 1e-4);
}

TEST(WaypointTrajectory, PassesThroughEveryWaypointSmoothlyAndAtRestAtTheEnds) {
  const Eigen::Vector3d start(0.0, 0.5, -0.2);
  const std::vector<Eigen::VectorXd> points = {Eigen::Vector3d(0.4, 0.9, -0.2),
                                               Eigen::Vector3d(1.0, 0.7, 0.3), Eigen::Vector3d(1.6, 0.2, 0.3),
                                               Eigen::Vector3d(0.0, 0.0, 0.0)};
  const Trajectory trajectory(waypointSpec(points, {0.8, 1.0, 0.7, 1.5}), start);
  EXPECT_FALSE(trajectory.stretched());
  EXPECT_EQ(trajectory.segmentDurations(), (std::vector<double>{0.8, 1.0, 0.7, 1.5}));
  EXPECT_DOUBLE_EQ(trajectory.endTime(), 4.0);
  expectSmoothSplineThroughTheWaypoints(trajectory, start, {}, "no limits");
  // Joint 0 keeps moving through waypoints 0 and 1 (same direction on both sides): nonzero velocity there,
  // the harmonic mean of the adjacent slopes 0.4/0.8 and 0.6/1.0.
  EXPECT_NEAR(at(trajectory, 0.8).qd[0], 2 * 0.5 * 0.6 / (0.5 + 0.6), 1e-12);
  // Joint 1 turns at waypoint 0 (up, then down): it stops there.
  EXPECT_LT(std::abs(at(trajectory, 0.8).qd[1]), 1e-12);
  // Joint 2 is constant on the first segment: zero velocity at both of its knots.
  EXPECT_LT(std::abs(at(trajectory, 0.4).q[2] + 0.2), 1e-15);
}

TEST(WaypointTrajectory, DwellsHoldEachWaypointAtRest) {
  const Eigen::Vector2d start(0.0, 0.0);
  const std::vector<Eigen::VectorXd> points = {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(1.0, 1.0),
                                               Eigen::Vector2d(1.5, 0.0)};
  const Trajectory trajectory(waypointSpec(points, {1.0, 1.0, 1.0}, {0.5, 0.0, 0.25}), start);
  EXPECT_DOUBLE_EQ(trajectory.endTime(), 3.75);
  expectSmoothSplineThroughTheWaypoints(trajectory, start, {}, "dwell");
  for (double t : {1.0, 1.2, 1.5}) {  // the dwell at waypoint 0
    const Sample s = at(trajectory, t);
    EXPECT_LT((s.q - points[0]).cwiseAbs().maxCoeff(), 1e-12) << t;
    EXPECT_LT(s.qd.cwiseAbs().maxCoeff(), 1e-12) << t;
  }
  // No dwell at waypoint 1: joint 0 passes it moving.
  EXPECT_GT(at(trajectory, 2.5).qd[0], 0.1);
  // One value for all.
  const Trajectory all(waypointSpec(points, {1.0, 1.0, 1.0}, {0.2}), start);
  EXPECT_DOUBLE_EQ(all.endTime(), 3.6);
  EXPECT_LT(at(all, 2.3).qd.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(WaypointTrajectory, TotalDurationIsSplitByTheLargestJointDisplacement) {
  TrajectorySpec spec =
      waypointSpec({Eigen::Vector2d(1.0, 0.5), Eigen::Vector2d(1.0, -1.5), Eigen::Vector2d(1.0, -1.5)}, {});
  spec.duration_s = 6.0;
  const Trajectory trajectory(spec, Eigen::Vector2d::Zero());
  // Largest displacements 1, 2 and 0 (at least 5 % of 2 = 0.1): 6 s * (1, 2, 0.1) / 3.1.
  const std::vector<double>& d = trajectory.segmentDurations();
  ASSERT_EQ(d.size(), 3u);
  EXPECT_NEAR(d[0], 6.0 / 3.1, 1e-12);
  EXPECT_NEAR(d[1], 12.0 / 3.1, 1e-12);
  EXPECT_NEAR(d[2], 0.6 / 3.1, 1e-12);
  EXPECT_NEAR(trajectory.endTime(), 6.0, 1e-12);
}

TEST(WaypointTrajectory, SegmentsThatViolateTheLimitsAreStretchedAndTheLimitsHoldEverywhere) {
  const Eigen::VectorXd start =
      (Eigen::VectorXd(7) << 0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398).finished();
  const std::vector<Eigen::VectorXd> points = {
      (Eigen::VectorXd(7) << 0.6, -0.2, 0.1, -2.0, 0.1, 1.9, 1.2).finished(),
      (Eigen::VectorXd(7) << 0.6, -0.5, 0.1, -2.3, 0.1, 2.0, 1.2).finished(),
      (Eigen::VectorXd(7) << -0.7, -0.4, -0.2, -2.1, -0.1, 1.8, 0.3).finished(), start};
  const TrajectoryLimits l = rmc::sim::trajectoryLimits(panda());
  const Trajectory trajectory(waypointSpec(points, {0.3, 0.2, 0.6, 2.0}), start);  // no limits in the spec
  const Trajectory limited(waypointSpec(points, {0.3, 0.2, 0.6, 2.0}, {}, l), start);
  EXPECT_FALSE(trajectory.stretched());
  ASSERT_TRUE(limited.stretched());
  // The first three segments are far too short; the last one is admissible as requested.
  ASSERT_EQ(limited.timeScaling().size(), 3u);
  for (int k = 0; k < 3; ++k) {
    const TimeScaling& s = limited.timeScaling()[static_cast<std::size_t>(k)];
    EXPECT_EQ(s.segment, k);
    EXPECT_GT(s.duration_s, s.requested_s);
    EXPECT_GT(s.needed, s.limit);
    EXPECT_NE(s.message.find(" on joint panda_joint"), std::string::npos) << s.message;
  }
  EXPECT_EQ(limited.segmentDurations()[3], 2.0);
  expectSmoothSplineThroughTheWaypoints(limited, start, l, "panda limits");
  // Stretched to the shortest admissible time: each stretched segment reaches a limit (sampled) on some
  // joint.
  const std::vector<double> arrivals = arrivalTimes(limited);
  for (int k = 0; k < 3; ++k) {
    const double t1 = arrivals[static_cast<std::size_t>(k)],
                 t0 = t1 - limited.segmentDurations()[static_cast<std::size_t>(k)];
    double ratio = 0.0;
    for (int i = 0; i < 7; ++i) {
      const Peaks p = sampledPeaks(limited, i, t0, t1, 20000);
      ratio = std::max({ratio, p.velocity / l.velocity[i], p.acceleration / l.acceleration[i]});
    }
    EXPECT_GT(ratio, 0.999) << "segment " << k;
    EXPECT_LE(ratio, 1.0 + 1e-9) << "segment " << k;
  }
}

TEST(WaypointTrajectory, RandomWaypointsDurationsAndDwellsKeepEveryProperty) {
  std::mt19937 random(20261212);
  std::uniform_real_distribution<double> position(-2.0, 2.0), duration(0.05, 1.5), coin(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 1 + trial % 4, segments = 1 + trial % 5;
    Eigen::VectorXd start(n);
    for (Eigen::Index i = 0; i < n; ++i) start[i] = position(random);
    std::vector<Eigen::VectorXd> points;
    std::vector<double> durations, dwell;
    for (int k = 0; k < segments; ++k) {
      Eigen::VectorXd p(n);
      for (Eigen::Index i = 0; i < n; ++i)
        p[i] = coin(random) < 0.2 ? (k == 0 ? start[i] : points.back()[i]) : position(random);
      points.push_back(p);
      durations.push_back(duration(random));
      dwell.push_back(coin(random) < 0.3 ? 0.2 : 0.0);
    }
    const TrajectoryLimits l =
        limits(Eigen::VectorXd::LinSpaced(n, 1.0, 3.0), Eigen::VectorXd::LinSpaced(n, 4.0, 10.0));
    const Trajectory trajectory(waypointSpec(points, durations, dwell, l), start);
    expectSmoothSplineThroughTheWaypoints(trajectory, start, l, "trial " + std::to_string(trial));
  }
}

TEST(WaypointTrajectory, RejectsBadSpecs) {
  const Eigen::Vector2d start(0, 0);
  EXPECT_THROW(Trajectory(waypointSpec({}, {}), start), std::invalid_argument);
  EXPECT_THROW(Trajectory(waypointSpec({Eigen::Vector3d(1, 1, 1)}, {1.0}), start), std::invalid_argument);
  EXPECT_THROW(Trajectory(waypointSpec({Eigen::Vector2d(1, 1)}, {1.0, 2.0}), start), std::invalid_argument);
  EXPECT_THROW(Trajectory(waypointSpec({Eigen::Vector2d(1, 1)}, {0.0}), start), std::invalid_argument);
  EXPECT_THROW(Trajectory(waypointSpec({Eigen::Vector2d(1, 1)}, {1.0}, {-1.0}), start),
               std::invalid_argument);
  EXPECT_THROW(Trajectory(waypointSpec({Eigen::Vector2d(1, NAN)}, {1.0}), start), std::invalid_argument);
  TrajectorySpec no_time = waypointSpec({Eigen::Vector2d(1, 1)}, {});
  no_time.duration_s = 0.0;
  EXPECT_THROW(Trajectory(no_time, start), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// Joint limits of goals

TEST(CheckWithinJointLimits, NamesTheJointTheValueAndTheLimits) {
  Eigen::VectorXd q = (Eigen::VectorXd(7) << 0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398).finished();
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), q, "goal target"), "");
  q[3] = 0.5;
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), q, "goal target"),
            "goal target: joint panda_joint4 = 0.5 rad is outside its limits [-3.0718, -0.0698] rad");
  q[0] = -3.0;
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), q, "goal target"),
            "goal target: joint panda_joint1 = -3 rad is outside its limits [-2.8973, 2.8973] rad; "
            "joint panda_joint4 = 0.5 rad is outside its limits [-3.0718, -0.0698] rad");
  q[0] = 2.8973;  // the limits themselves are inside
  q[3] = -0.0698;
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), q, "goal target"), "");
  q[5] = std::nan("");
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), q, "goal"),
            "goal: joint panda_joint6 = nan is not a finite number");
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(panda(), Eigen::VectorXd::Zero(6), "goal target"),
            "goal target: 6 values, expected 7 (one per joint)");
  // Continuous joints have no position limits.
  const dyn::Model planar = dyn::buildModelFromUrdfFile(kRobots + "/planar2.urdf");
  EXPECT_EQ(rmc::sim::checkWithinJointLimits(planar, Eigen::Vector2d(100, -100), "goal"), "");
}

// ---------------------------------------------------------------------------------------------------------
// Scenario keys

using rmc::sim::loadScenarioString;
using rmc::sim::Scenario;
using rmc::sim::ScenarioError;

const char* kPandaHome = "[0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]";

std::string pandaScenario(const std::string& trajectory) {
  return std::string("robot: panda.urdf\nduration_s: 1\nplant: {initial_q: ") + kPandaHome +
         "}\ncontroller: {scheme: pd_gravity}\ntrajectory:\n" + trajectory;
}

std::vector<std::string> errorsOf(const std::string& yaml) {
  try {
    loadScenarioString(yaml, kRobots);
  } catch (const ScenarioError& e) {
    return e.errors();
  }
  return {};
}

bool anyStartsWith(const std::vector<std::string>& lines, const std::string& prefix) {
  return std::any_of(lines.begin(), lines.end(),
                     [&](const std::string& e) { return e.rfind(prefix, 0) == 0; });
}

std::string joinedLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& e : lines) out += e + "\n";
  return out;
}

std::vector<std::string> trajectoryWarnings(const Scenario& s) {
  std::vector<std::string> out;
  for (const std::string& w : s.warnings) {
    if (w.rfind("trajectory", 0) == 0) out.push_back(w);
  }
  return out;
}

TEST(ScenarioTrajectoryKeys, WaypointsWithDurationsDwellStartTimeAndLimits) {
  const Scenario s = loadScenarioString(pandaScenario(R"(
  waypoints:
    points:
      - [0.3, -0.5, 0, -2.2, 0, 1.7, 0.785398]
      - [0.3, -0.6, 0, -2.3, 0, 1.7, 0.785398]
      - [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]
    durations: [1.0, 0.5, 1.5]
    dwell_s: [0.5, 0, 0.25]
  start_time_s: 0.2
  max_acceleration: [15, 7.5, 10, 12.5, 15, 20, 20]
)"),
                                        kRobots);
  const TrajectorySpec& spec = s.trajectory;
  EXPECT_EQ(spec.kind, TrajectoryKind::kWaypoints);
  ASSERT_EQ(spec.waypoints.size(), 3u);
  EXPECT_EQ(spec.waypoints[1][3], -2.3);
  EXPECT_EQ(spec.segment_durations_s, (std::vector<double>{1.0, 0.5, 1.5}));
  EXPECT_EQ(spec.dwell_s, (std::vector<double>{0.5, 0.0, 0.25}));
  EXPECT_EQ(spec.start_time_s, 0.2);
  EXPECT_TRUE(spec.respect_limits);
  EXPECT_EQ(spec.limits.velocity[0], 2.175);
  EXPECT_EQ(spec.limits.acceleration[1], 7.5);
  EXPECT_TRUE(trajectoryWarnings(s).empty()) << joinedLines(s.warnings);
  const Trajectory trajectory = rmc::sim::makeTrajectory(s);
  EXPECT_FALSE(trajectory.stretched());
  EXPECT_DOUBLE_EQ(trajectory.endTime(), 0.2 + 1.0 + 0.5 + 0.5 + 1.5 + 0.25);
  EXPECT_LT((at(trajectory, 0.2 + 1.0 + 0.25).q - spec.waypoints[0]).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((at(trajectory, 0.0).q - s.initial_q).cwiseAbs().maxCoeff(), 1e-15);

  // The total instead of per-segment times, one dwell for all, the default acceleration rule.
  const Scenario total = loadScenarioString(pandaScenario(R"(
  waypoints:
    points: [[0.3, -0.5, 0, -2.2, 0, 1.7, 0.785398], [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]]
    duration_s: 4
    dwell_s: 0.3
)"),
                                            kRobots);
  EXPECT_TRUE(total.trajectory.segment_durations_s.empty());
  EXPECT_EQ(total.trajectory.duration_s, 4.0);
  EXPECT_EQ(total.trajectory.dwell_s, std::vector<double>{0.3});
  EXPECT_EQ(total.trajectory.limits.acceleration[0], rmc::sim::kDefaultAccelerationPerVelocity * 2.175);
  EXPECT_NEAR(rmc::sim::makeTrajectory(total).endTime(), 4.6, 1e-12);
}

TEST(ScenarioTrajectoryKeys, TooShortMotionsAreStretchedWithAWarningNamingTheKey) {
  const Scenario q = loadScenarioString(
      pandaScenario(
          "  quintic: {target: [1.0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398], duration_s: 0.5}\n"
          "  max_acceleration: 20\n"),
      kRobots);
  // panda_joint1 moves 1 rad: 15/8 / 0.5 = 3.75 rad/s > 2.175 (and 10/sqrt(3) / 0.25 = 23.1 rad/s^2 > 20,
  // but the velocity needs the longer time).
  const std::vector<std::string> warnings = trajectoryWarnings(q);
  ASSERT_EQ(warnings.size(), 1u) << joinedLines(q.warnings);
  EXPECT_EQ(warnings[0],
            "trajectory.quintic.duration_s: 0.5 s would need 3.75 rad/s on joint panda_joint1 (limit 2.175 "
            "rad/s); stretched to 0.8621 s");
  EXPECT_EQ(q.trajectory.duration_s, 0.5);  // the spec keeps the request
  EXPECT_NEAR(rmc::sim::makeTrajectory(q).segmentDurations()[0], 1.875 / 2.175, 1e-11);

  // respect_limits: false keeps the requested time.
  const Scenario unlimited = loadScenarioString(
      pandaScenario(
          "  quintic: {target: [1.0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398], duration_s: 0.5}\n"
          "  respect_limits: false\n"),
      kRobots);
  EXPECT_TRUE(trajectoryWarnings(unlimited).empty());
  // The default acceleration limit (3 x 2.175 rad/s^2) binds first for this motion.
  const Scenario by_default = loadScenarioString(
      pandaScenario(
          "  quintic: {target: [1.0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398], duration_s: 0.5}\n"),
      kRobots);
  EXPECT_EQ(trajectoryWarnings(by_default),
            std::vector<std::string>{"trajectory.quintic.duration_s: 0.5 s would need 23.09 rad/s^2 on joint "
                                     "panda_joint1 (limit 6.525 rad/s^2); stretched to 0.9407 s"});
  EXPECT_FALSE(rmc::sim::makeTrajectory(unlimited).stretched());

  // Waypoints: the key of the stretched segment.
  const Scenario w = loadScenarioString(pandaScenario(R"(
  waypoints:
    points: [[0.3, -0.5, 0, -2.2, 0, 1.7, 0.785398], [1.5, -0.5, 0, -2.2, 0, 1.7, 0.785398]]
    durations: [2, 0.3]
)"),
                                        kRobots);
  const std::vector<std::string> w_warnings = trajectoryWarnings(w);
  ASSERT_EQ(w_warnings.size(), 1u) << joinedLines(w.warnings);
  EXPECT_EQ(w_warnings[0].rfind("trajectory.waypoints.durations[1]: 0.3 s would need ", 0), 0u)
      << w_warnings[0];
  const Scenario w_total = loadScenarioString(pandaScenario(R"(
  waypoints:
    points: [[0.3, -0.5, 0, -2.2, 0, 1.7, 0.785398], [1.5, -0.5, 0, -2.2, 0, 1.7, 0.785398]]
    duration_s: 0.5
)"),
                                              kRobots);
  EXPECT_TRUE(anyStartsWith(trajectoryWarnings(w_total),
                            "trajectory.waypoints.duration_s (segment 1, to points[1]): "))
      << joinedLines(w_total.warnings);

  // A sine is never rescaled: beyond the limits it is refused, as the trajectory generator refuses it (issue 10
  // item 1); with respect_limits: false rmc sim runs it with a warning.
  const std::string fast_sine = std::string("  sine: {center: ") + kPandaHome + ", amplitude: 0.1, frequency_hz: 5}\n";
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario(fast_sine)), "trajectory.sine: joint panda_joint1 peaks at 3.14159 rad/s"));
  const Scenario sine = loadScenarioString(pandaScenario(fast_sine + "  respect_limits: false\n"), kRobots);
  EXPECT_TRUE(
      anyStartsWith(trajectoryWarnings(sine), "trajectory.sine: joint panda_joint1 peaks at 3.14159 rad/s"))
      << joinedLines(sine.warnings);
  // The issue's sine (1e-300 rad at 1e300 Hz, an acceleration of 3.9e301 rad/s^2): beyond the plausible frequencies.
  const std::string overflow = std::string("  sine: {center: ") + kPandaHome +
                               ", amplitude: [0, 0, 0, 0, 0, 0, 1e-300], frequency_hz: [0, 0, 0, 0, 0, 0, 1e300]}\n";
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario(overflow)),
                            "trajectory.sine.frequency_hz[6] (joint panda_joint7): expected a number >= 0 and <= 10000, "
                            "got \"1e300\""))
      << joinedLines(errorsOf(pandaScenario(overflow)));
}

TEST(ScenarioTrajectoryKeys, ExistingScenariosLoadAndAreNotStretched) {
  int checked = 0;
  for (const auto& entry :
       std::filesystem::directory_iterator(std::string(RMC_SOURCE_DIR) + "/config/scenarios")) {
    if (entry.path().extension() != ".yaml") continue;
    SCOPED_TRACE(entry.path().string());
    const Scenario s = rmc::sim::loadScenarioFile(entry.path().string());
    EXPECT_TRUE(trajectoryWarnings(s).empty()) << joinedLines(s.warnings);
    EXPECT_FALSE(rmc::sim::makeTrajectory(s).stretched());
    ++checked;
  }
  EXPECT_GT(checked, 45);
}

TEST(ScenarioTrajectoryErrors, BadWaypointsAreReportedWithTheirKeyPathsAllAtOnce) {
  const std::vector<std::string> errors = errorsOf(pandaScenario(R"(
  waypoints:
    points:
      - [0.3, -0.5, 0, -2.2, 0, 1.7]
      - [0.3, -0.5, 0, 0.5, 0, 1.7, 0.785398]
      - [0.3, -0.5, 0, abc, 0, 1.7, 0.785398]
      - [3.5, -0.5, 0, -2.2, 0, 1.7, 0.785398]
    durations: [1, 1, 1]
    dwell_s: -1
  respect_limits: maybe
  max_acceleration: [1, 2]
  colour: red
)"));
  const std::vector<std::string> expected{
      "trajectory.colour: unknown key (expected one of: hold, quintic, sine, waypoints, start_time_s, "
      "respect_limits, max_acceleration)",
      "trajectory.respect_limits: expected true or false, got \"maybe\"",
      "trajectory.max_acceleration: expected a number >= 0 or a list of 7 numbers (one per joint: "
      "panda_joint1",
      "trajectory.waypoints.points[0]: expected a number >= -1000 and <= 1000 or a list of 7 numbers (one per joint: "
      "panda_joint1, ",
      "trajectory.waypoints.points[1]: joint panda_joint4 = 0.5 rad is outside its limits [-3.0718, -0.0698] "
      "rad",
      "trajectory.waypoints.points[2][3] (joint panda_joint4): expected a number >= -1000 and <= 1000, got \"abc\"",
      "trajectory.waypoints.points[3]: joint panda_joint1 = 3.5 rad is outside its limits [-2.8973, 2.8973] "
      "rad",
      "trajectory.waypoints.durations: expected a list of 4 numbers > 0 and <= 1e+06 (one per segment; segment k ends at "
      "points[k]), got a list of 3",
      "trajectory.waypoints.dwell_s: expected a number >= 0 and <= 1e+06, got \"-1\""};
  for (const std::string& e : expected)
    EXPECT_TRUE(anyStartsWith(errors, e)) << e << "\nin:\n" << joinedLines(errors);
  EXPECT_EQ(errors.size(), expected.size()) << joinedLines(errors);
}

TEST(ScenarioTrajectoryErrors, MissingOrConflictingTimesAndOtherKinds) {
  const std::string points = "  waypoints:\n    points: [" + std::string(kPandaHome) + "]\n";
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario(points)), "trajectory.waypoints.durations: required"));
  EXPECT_TRUE(
      anyStartsWith(errorsOf(pandaScenario(points + "    durations: [1]\n    duration_s: 1\n")),
                    "trajectory.waypoints: give durations (one per segment) or duration_s (the total), "
                    "not both"));
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario(points + "    durations: [0]\n")),
                            "trajectory.waypoints.durations[0]: expected a number > 0 and <= 1e+06, got \"0\""));
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario("  waypoints: {durations: [1]}\n")),
                            "trajectory.waypoints.points: required"));
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario("  waypoints: {points: [], duration_s: 1}\n")),
                            "trajectory.waypoints.points: expected a list of waypoints"));
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario(points + "    duration_s: 1\n    speed: 2\n")),
                            "trajectory.waypoints.speed: unknown key"));
  // Quintic targets and sine extremes outside the joint limits are errors; a hold target only warns.
  EXPECT_TRUE(anyStartsWith(
      errorsOf(pandaScenario("  quintic: {target: [0, 0, 0, 0, 0, 0, 0], duration_s: 2}\n")),
      "trajectory.quintic.target: joint panda_joint4 = 0 rad is outside its limits [-3.0718, -0.0698] rad"));
  const std::vector<std::string> sine =
      errorsOf(pandaScenario(std::string("  sine: {center: ") + kPandaHome +
                             ", amplitude: [0, 0, 0, 0.8, 0, 0, 0], frequency_hz: 0.2}\n"));
  EXPECT_TRUE(anyStartsWith(sine,
                            "trajectory.sine (center - |amplitude|): joint panda_joint4 = -3.15619 rad is "
                            "outside its limits [-3.0718, -0.0698] rad"))
      << joinedLines(sine);
  const Scenario hold = loadScenarioString(pandaScenario("  hold: {target: 0}\n"), kRobots);
  EXPECT_TRUE(anyStartsWith(trajectoryWarnings(hold), "trajectory.hold.target: joint panda_joint4 = 0 rad"))
      << joinedLines(hold.warnings);
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario("  hold: {target: 0}\n  start_time_s: -1\n")),
                            "trajectory.start_time_s: expected a number >= 0"));
  EXPECT_TRUE(anyStartsWith(errorsOf(pandaScenario("  hold: {target: 0}\n  waypoints: {points: [0]}\n")),
                            "trajectory: expected exactly one of hold, quintic, sine, got 2"));
}

}  // namespace
