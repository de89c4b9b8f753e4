// Joint-space reference trajectories: hold, quintic point-to-point, per-joint sine (excitation) and smooth
// multi-waypoint splines, with the robot's velocity and acceleration limits respected by stretching motion
// times (TrajectoryLimits), a start time (for goals that arrive mid-run) and a joint-limit check for goals.
//
// evaluate() is a pure function of t and writes into preallocated vectors (no allocation; everything is
// precomputed by the constructor), so it can serve as the closed loop's SetpointFunction.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"

namespace rmc::trajectory {

// Desired q, qd, qdd at time t (a pure function of t and the goals).
using SetpointFunction =
    std::function<void(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd)>;

enum class TrajectoryKind { kHold, kQuintic, kSine, kWaypoints };

// Per-joint bounds on the reference's |q'| and |q''|. An entry of 0 or +inf, or an empty vector, means
// unlimited.
struct TrajectoryLimits {
  Eigen::VectorXd velocity;              // [rad/s] (prismatic: m/s)
  Eigen::VectorXd acceleration;          // [rad/s^2] (prismatic: m/s^2)
  std::vector<std::string> joint_names;  // for messages; empty: "joint <index>"
};

// URDFs carry velocity limits but no acceleration limits. Unless given, a joint's acceleration limit is this
// many times its velocity limit (full speed in 1/3 s): 6.5 rad/s^2 on panda joints 1-4 and 7.8 rad/s^2 on
// joints 5-7, below every value of the Panda datasheet (15, 7.5, 10, 12.5, 15, 20, 20 rad/s^2). Joints whose
// velocity limit is unknown (URDF 0) get no acceleration limit either.
inline constexpr double kDefaultAccelerationPerVelocity = 3.0;  // [1/s]

// The model's velocity limits (unknown = unlimited) and `max_acceleration` (one value per joint, 0 =
// unlimited; empty: kDefaultAccelerationPerVelocity x the velocity limit). Throws std::invalid_argument on a
// size mismatch or a negative/NaN acceleration.
TrajectoryLimits trajectoryLimits(const rmc::dynamics::Model& model,
                                  const Eigen::VectorXd& max_acceleration = Eigen::VectorXd());

// "" when q has one finite value per joint and every joint with position limits is within [lower, upper];
// else the reason, starting with `what`:
//   "goal target: joint panda_joint4 = 0.5 rad is outside its limits [-3.0718, -0.0698] rad"
// (every offending joint, separated by "; "), or "goal target: 6 values, expected 7 (one per joint)".
std::string checkWithinJointLimits(const rmc::dynamics::Model& model,
                                   const Eigen::VectorXd& q,
                                   const char* what);

struct TrajectorySpec {
  TrajectoryKind kind = TrajectoryKind::kHold;
  Eigen::VectorXd target;        // hold, quintic [rad]
  double duration_s = 1.0;       // quintic: time from start to target; waypoints: total motion time when
                                 // segment_durations_s is empty (dwells not included) [s]
  Eigen::VectorXd center;        // sine [rad]
  Eigen::VectorXd amplitude;     // sine [rad]
  Eigen::VectorXd frequency_hz;  // sine, per joint [Hz]

  // Waypoints: the positions visited after the start (the constructor's `start`), in order.
  std::vector<Eigen::VectorXd> waypoints;
  // One motion time per segment (segment k ends at waypoints[k]); empty: duration_s is split in proportion
  // to each segment's largest joint displacement (at least 5 % of the largest one's share).
  std::vector<double> segment_durations_s;
  // Hold at waypoints[k] for dwell_s[k] after arriving: one value per waypoint, one for all, or empty (none).
  // A waypoint with a dwell is passed at rest.
  std::vector<double> dwell_s;

  // The trajectory begins at this time: evaluate(t) uses t - start_time_s; quintic and waypoints hold the
  // start before it (a sine is just shifted). 0 leaves every existing result bit for bit unchanged.
  double start_time_s = 0.0;

  // Quintic and waypoint motions: stretch a motion time that would exceed `limits` to the smallest time that
  // does not (see Trajectory::timeScaling()). Sine and hold are never changed.
  bool respect_limits = true;
  TrajectoryLimits limits;  // default: unlimited
};

// One motion time that was stretched to respect the limits.
struct TimeScaling {
  int segment = 0;           // quintic: 0; waypoints: the segment (ending at waypoints[segment])
  double requested_s = 0.0;  // the motion time asked for [s]
  double duration_s = 0.0;   // the motion time used [s]
  int joint = 0;  // quintic: the joint whose limit set the stretched time; waypoints: the joint the segment
                  // violated most (by peak / limit) when it was first found violating
  bool acceleration_bound = false;  // that limit is the acceleration limit (else the velocity limit)
  double needed = 0.0;  // peak |q'| [rad/s] or |q''| [rad/s^2] the requested time would need there
  double limit = 0.0;   // that joint's limit
  // "0.5 s would need 3.75 rad/s on joint panda_joint1 (limit 2.175 rad/s); stretched to 0.8621 s"; for a
  // waypoint segment that was admissible until a neighbour was stretched, "... (limit ...) once an adjacent
  // segment was stretched; stretched to ..."
  std::string message;
};

class Trajectory;

// "" when the reference stays finite and within the model's position limits and within `limits` (velocity and
// acceleration, 1e-6 relative slack) at all times; else the reason starting with `what`, naming the joint, the
// quantity, the value and the limit, e.g. "goal: joint panda_joint7 velocity 6.28 rad/s exceeds its limit
// 2.61 rad/s". A sine is checked analytically (peaks 2 pi f |a| and (2 pi f)^2 |a|, overflow = not finite);
// motions are sampled (2000 points per segment, and the exact times of the peaks of a quintic).
std::string checkReference(const Trajectory& trajectory, const rmc::dynamics::Model& model,
                           const TrajectoryLimits& limits, const char* what);

class Trajectory {
 public:
  // `start` is the q at start_time_s (the plant's initial q, or the current set-point for a goal that arrives
  // mid-run): the first endpoint of quintic and waypoints, unused by hold and sine. Throws
  // std::invalid_argument on sizes that do not match `start`, non-positive motion times, negative dwells.
  Trajectory(TrajectorySpec spec, Eigen::VectorXd start);

  // Desired q, q', q'' at time t. q, qd, qdd must already have the trajectory's size.
  void evaluate(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const;
  int size() const { return static_cast<int>(start_.size()); }
  const TrajectorySpec& spec() const { return spec_; }  // as requested (durations unstretched)

  // The motion times used: quintic one, waypoints one per segment, hold and sine none [s].
  const std::vector<double>& segmentDurations() const { return segment_durations_; }
  // The motion times that were stretched (empty: the trajectory is exactly as requested).
  const std::vector<TimeScaling>& timeScaling() const { return time_scaling_; }
  bool stretched() const { return !time_scaling_.empty(); }
  // When the trajectory has arrived (absolute time, last dwell included): hold start_time_s, sine +inf.
  double endTime() const;

  // A SetpointFunction that evaluates a copy of this trajectory.
  SetpointFunction setpointFunction() const;

 private:
  void buildQuintic();
  void buildWaypoints();
  void evaluateWaypoints(double local_t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const;

  TrajectorySpec spec_;
  Eigen::VectorXd start_;
  double quintic_duration_s_ = 1.0;  // spec_.duration_s unless stretched
  std::vector<double> segment_durations_;
  std::vector<TimeScaling> time_scaling_;

  // Waypoints: segment k runs from segment_start_s_[k] (local time) for segment_durations_[k], as
  // q = p0 + u (c1 + u^2 (c3 + u (c4 + u c5))) with u = (t - start) / T; then holds end_points_.col(k) until
  // the next segment's start. Columns are segments.
  std::vector<double> segment_start_s_;
  Eigen::MatrixXd start_points_, end_points_, c1_, c3_, c4_, c5_;
  double motion_end_s_ = 0.0;  // local time when the last dwell ends
};

}  // namespace rmc::trajectory
