#include "rmc/trajectory/protective_stop_hold.hpp"

#include "rmc/transport/messages.hpp"

namespace rmc::trajectory {

namespace sv = rmc::transport::supervisor;

void ProtectiveStopHold::observe(std::uint8_t supervisor_state, const Eigen::VectorXd& q) {
  const bool was_active = last_state_ == sv::kActive;
  last_state_ = supervisor_state;
  if (supervisor_state == sv::kStopping) {  // being stopped: hold once it is at rest
    stopping_seen_ = true;
    return;
  }
  const bool after_stop = stopping_seen_ || (was_active && supervisor_state != sv::kActive);
  if (!after_stop) return;
  stopping_seen_ = false;
  holding_ = true;
  target_ = q;
}

void ProtectiveStopHold::apply(Eigen::VectorXd& q_d, Eigen::VectorXd& qd_d, Eigen::VectorXd& qdd_d) const {
  if (!holding_ || target_.size() != q_d.size()) return;
  q_d = target_;
  qd_d.setZero();
  qdd_d.setZero();
}

}  // namespace rmc::trajectory
