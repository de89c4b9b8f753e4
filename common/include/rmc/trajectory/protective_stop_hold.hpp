// After a protective stop the setpoint holds where the robot came to rest: the trajectory generator
// (rmc::core::TrajectoryCore) and rmc sim's supervised loop run this same class, so a lockstep run equals rmc sim
// through stops.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace rmc::trajectory {

// After a protective stop the setpoint holds where the robot came to rest instead of running on, as
// rmc-trajectory does (services/trajectory/trajectory_main.cpp, protectiveStop()): once the supervisor was
// seen STOPPING and then no longer STOPPING (or ACTIVE, then HOLD / FAULT directly), the setpoint is the
// position measured then, with zero velocity and acceleration, for the rest of the run. (A stand-in until the
// closed loop uses the trajectory generator's core.)
class ProtectiveStopHold {
 public:
  // The supervisor state a joint_state carried and the q measured with it.
  void observe(std::uint8_t supervisor_state, const Eigen::VectorXd& q);
  bool holding() const { return holding_; }
  const Eigen::VectorXd& target() const { return target_; }
  // When holding: q_d = target, qd_d = qdd_d = 0.
  void apply(Eigen::VectorXd& q_d, Eigen::VectorXd& qd_d, Eigen::VectorXd& qdd_d) const;

 private:
  std::uint8_t last_state_ = 0;  // INIT
  bool stopping_seen_ = false, holding_ = false;
  Eigen::VectorXd target_;
};

}  // namespace rmc::trajectory
