// The state behind `rmc view`: it takes every sample of the loop's topics (1 kHz) and condenses them into
// frames for the page, one per frame period (default 1/30 s): per joint the min, max and last of q, q_d,
// the tracking error q_d - q and the applied torque over the frame (so no spike is lost between two frames:
// the page draws min..max per pixel column), plus the supervisor state, the last safety events with their
// reasons, every service's health (status topic) and the loop's latency. Times are injected (now_ns), so the
// decimation is tested without DDS or clocks.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "rmc/transport/messages.hpp"
#include "ros2/mirror.hpp"

namespace rmc::cli::view {

namespace tr = rmc::transport;

struct Range {
  double min = 0, max = 0, last = 0;
  bool empty = true;
  void add(double v);
};

struct ViewConfig {
  std::string robot;
  std::vector<std::string> joint_names;
  std::vector<double> effort_limits;   // [N m]; +inf when unknown
  std::vector<double> lower, upper;    // position limits [rad]
  double rate_hz = 1000;
  std::int64_t frame_ns = 33'333'333;
};

class ViewState {
 public:
  explicit ViewState(ViewConfig config);
  const ViewConfig& config() const { return config_; }
  void addJointState(const tr::JointState& m, std::int64_t now_ns);
  void addSetpoint(const tr::Setpoint& m);
  void addTorqueCommand(const tr::TorqueCommand& m, std::int64_t now_ns);
  void addStatus(const tr::ServiceStatus& m);
  void addSafetyEvent(const tr::SafetyEvent& m);
  // A frame is due every frame period: returns true and the frame's JSON (one line) when one was completed.
  bool takeFrame(std::int64_t now_ns, std::string& json);
  // The configuration as JSON (joint names, limits, robot, rate): the page's /api/config.
  std::string configJson() const;
  std::size_t samplesInFrame() const { return samples_; }

 private:
  ViewConfig config_;
  std::size_t n_;
  std::vector<Range> q_, q_d_, error_, tau_;
  std::array<tr::Setpoint, 64> setpoints_{};
  std::array<bool, 64> have_setpoint_{};
  std::vector<tr::ServiceStatus> services_;
  std::deque<tr::SafetyEvent> events_;
  rmc::services::ros2_mirror::LoopStatsWindow stats_;
  tr::JointState last_state_;
  bool have_state_ = false;
  std::int64_t frame_start_ns_ = 0;
  std::size_t samples_ = 0, frames_ = 0;
  std::uint64_t states_total_ = 0;
  std::int64_t steps_missed_ = 0;   // gaps in the step sequence seen here
};

}  // namespace rmc::cli::view
