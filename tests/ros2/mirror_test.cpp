// The mirror's core without DDS: JointTrajectory -> goals (validation with the reasons named), the goal
// sequencing, the diagnostics built from the services' status, and the JointState encoder.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/ros2/messages.hpp"
#include "ros2/mirror.hpp"

namespace {

namespace m = rmc::services::ros2_mirror;
namespace ros2 = rmc::ros2;
namespace tr = rmc::transport;

const rmc::dynamics::Model& panda() {
  static const rmc::dynamics::Model model =
      rmc::dynamics::buildModelFromUrdfFile(std::string(std::getenv("RMC_SOURCE_DIR")) + "/config/robots/panda.urdf");
  return model;
}

ros2::JointTrajectory twoPoints() {
  ros2::JointTrajectory t;
  for (int i = 7; i >= 1; --i) t.joint_names.push_back("panda_joint" + std::to_string(i));   // reversed order
  ros2::JointTrajectoryPoint a, b;
  a.positions = {0.7, 1.8, 0.1, -2.0, 0.2, -0.5, 0.3};
  a.time_from_start = {1, 500'000'000};
  b.positions = {0.6, 1.7, 0.0, -1.9, 0.1, -0.4, 0.2};
  b.velocities = std::vector<double>(7, 0.0);
  b.time_from_start = {3, 0};
  t.points = {a, b};
  return t;
}

TEST(Ros2Mirror, TrajectoryBecomesOneQuinticGoalPerPointInUrdfOrder) {
  m::TrajectoryPlan plan;
  ASSERT_EQ(m::planTrajectory(twoPoints(), panda(), "panda", "test", 100, 1'000, plan), "");
  ASSERT_EQ(plan.goals.size(), 2u);
  const tr::Goal& g0 = plan.goals[0];
  EXPECT_EQ(g0.goal_id, 100u);
  EXPECT_EQ(g0.kind, tr::goal_kind::kQuintic);
  EXPECT_DOUBLE_EQ(g0.duration, 1.5);
  EXPECT_TRUE(g0.start.empty());   // from the current setpoint
  ASSERT_EQ(g0.target.size(), 7u);
  EXPECT_EQ(g0.target[0], 0.3);    // panda_joint1 was the last column
  EXPECT_EQ(g0.target[6], 0.7);
  const tr::Goal& g1 = plan.goals[1];
  EXPECT_EQ(g1.goal_id, 101u);
  EXPECT_DOUBLE_EQ(g1.duration, 1.5);
  ASSERT_EQ(g1.start.size(), 7u);
  EXPECT_EQ(g1.start[3], g0.target[3]);
  EXPECT_EQ(g1.robot.view(), "panda");
  EXPECT_EQ(plan.start_delay_s, 0.0);
}

TEST(Ros2Mirror, InvalidTrajectoriesAreRefusedWithTheFieldAndJoint) {
  struct Case {
    const char* expect;
    void (*edit)(ros2::JointTrajectory&);
  };
  const Case cases[] = {
      {"joint_names[2]: \"elbow\" is not a joint of panda", [](ros2::JointTrajectory& t) { t.joint_names[2] = "elbow"; }},
      {"appears twice", [](ros2::JointTrajectory& t) { t.joint_names[0] = t.joint_names[1]; }},
      {"joint_names: expected the 7 joints of panda", [](ros2::JointTrajectory& t) { t.joint_names.pop_back(); }},
      {"points: expected at least one point", [](ros2::JointTrajectory& t) { t.points.clear(); }},
      {"points[1].positions: expected 7 values", [](ros2::JointTrajectory& t) { t.points[1].positions.pop_back(); }},
      {"points[0].velocities: expected 0 or 7 values", [](ros2::JointTrajectory& t) { t.points[0].velocities = {1.0}; }},
      {"points[1].positions[4] (panda_joint3): not finite",
       [](ros2::JointTrajectory& t) { t.points[1].positions[4] = std::nan(""); }},
      {"points[1].time_from_start: expected strictly increasing",
       [](ros2::JointTrajectory& t) { t.points[1].time_from_start = {1, 0}; }},
      {"points[0].time_from_start: expected strictly increasing",
       [](ros2::JointTrajectory& t) { t.points[0].time_from_start = {0, 0}; }},
      {"panda_joint4", [](ros2::JointTrajectory& t) { t.points[0].positions[3] = 0.5; }},   // joint limit
  };
  for (const Case& c : cases) {
    ros2::JointTrajectory t = twoPoints();
    c.edit(t);
    m::TrajectoryPlan plan;
    const std::string why = m::planTrajectory(t, panda(), "panda", "test", 1, 0, plan);
    EXPECT_NE(why.find(c.expect), std::string::npos) << "expected \"" << c.expect << "\" in \"" << why << "\"";
  }
}

TEST(Ros2Mirror, FutureStampDelaysTheStart) {
  ros2::JointTrajectory t = twoPoints();
  t.header.stamp = ros2::timeFromNs(5'500'000'000);
  m::TrajectoryPlan plan;
  ASSERT_EQ(m::planTrajectory(t, panda(), "panda", "test", 1, 5'000'000'000, plan), "");
  EXPECT_DOUBLE_EQ(plan.start_delay_s, 0.5);
  m::GoalSequencer s;
  s.start(plan, 5'000'000'000);
  EXPECT_EQ(s.poll(nullptr, 5'400'000'000), nullptr);
  ASSERT_NE(s.poll(nullptr, 5'500'000'000), nullptr);
}

TEST(Ros2Mirror, NextGoalOnlyWhenTheSetpointRestsAtTheTarget) {
  m::TrajectoryPlan plan;
  ASSERT_EQ(m::planTrajectory(twoPoints(), panda(), "panda", "test", 7, 0, plan), "");
  m::GoalSequencer s;
  s.start(plan, 0);
  const tr::Goal* first = s.poll(nullptr, 1);
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->goal_id, 7u);
  EXPECT_EQ(s.poll(nullptr, 2), nullptr);
  tr::Setpoint sp;
  sp.goal_id = 7;
  sp.q_d = first->target;
  sp.qd_d.assign(std::vector<double>(7, 0.1).data(), 7);   // at the target but still moving
  EXPECT_EQ(s.poll(&sp, 3), nullptr);
  sp.qd_d.assign(std::vector<double>(7, 0.0).data(), 7);
  sp.goal_id = 6;   // another goal's setpoint
  EXPECT_EQ(s.poll(&sp, 4), nullptr);
  sp.goal_id = 7;
  const tr::Goal* second = s.poll(&sp, 5);
  ASSERT_NE(second, nullptr);
  EXPECT_EQ(second->goal_id, 8u);
  EXPECT_TRUE(s.active());
  sp.goal_id = 8;
  sp.q_d = second->target;
  EXPECT_EQ(s.poll(&sp, 6), nullptr);
  EXPECT_FALSE(s.active());
}

TEST(Ros2Mirror, DiagnosticsReportEveryServiceTheSupervisorAndTheLoop) {
  m::DiagnosticsInput in;
  in.robot = "panda";
  in.now_ns = 10'000'000'000;
  tr::ServiceStatus bridge, controller;
  bridge.service.assign("bridge");
  bridge.role = tr::role::kBridge;
  bridge.state = tr::service_state::kRunning;
  bridge.stamp_ns = 9'500'000'000;
  bridge.deadline_misses = 3;
  controller.service.assign("controller");
  controller.state = tr::service_state::kDegraded;
  controller.detail.assign("estimate stale");
  controller.stamp_ns = 5'000'000'000;   // 5 s old: stale
  in.services = {bridge, controller};
  in.have_state = true;
  in.supervisor_state = tr::supervisor::kStopping;
  in.have_event = true;
  in.last_event.reason = tr::reason::kCommandDeadlineMissed;
  in.last_event.from_state = tr::supervisor::kActive;
  in.last_event.to_state = tr::supervisor::kStopping;
  in.loop.rate_hz = 500;
  const ros2::DiagnosticArray a = m::buildDiagnostics(in);
  ASSERT_EQ(a.status.size(), 5u);
  EXPECT_EQ(a.status[0].name, "panda/bridge");
  EXPECT_EQ(a.status[0].level, ros2::diagnostic_level::kOk);
  auto value = [](const ros2::DiagnosticStatus& s, const std::string& key) {
    for (const auto& kv : s.values)
      if (kv.key == key) return kv.value;
    return std::string("missing");
  };
  EXPECT_EQ(value(a.status[0], "deadline_misses"), "3");
  EXPECT_EQ(a.status[1].level, ros2::diagnostic_level::kStale);
  EXPECT_NE(a.status[1].message.find("estimate stale"), std::string::npos);
  EXPECT_EQ(a.status[2].name, "panda/supervisor");
  EXPECT_EQ(a.status[2].level, ros2::diagnostic_level::kWarn);
  EXPECT_EQ(value(a.status[2], "last_event_reason"), tr::reason::name(tr::reason::kCommandDeadlineMissed));
  EXPECT_EQ(a.status[3].name, "panda/loop");
  EXPECT_EQ(a.status[3].level, ros2::diagnostic_level::kWarn);   // 500 Hz of 1000
  EXPECT_EQ(a.status[4].name, "panda/ros2_goals");
}

TEST(Ros2Mirror, EncoderMirrorsStateSetpointAndError) {
  m::JointStateEncoder encoder(panda().joint_names);
  tr::JointState s;
  s.robot.assign("panda");
  s.stamp_ns = 1'234'567'890'123;
  s.step = 5;
  const double q[7] = {1, 2, 3, 4, 5, 6, 7}, qd[7] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7};
  s.q.assign(q, 7);
  s.qd.assign(qd, 7);
  s.tau_measured.assign(qd, 7);
  ros2::JointState out;
  ASSERT_TRUE(ros2::decode(encoder.state(s), out));
  EXPECT_EQ(out.name[6], "panda_joint7");
  EXPECT_EQ(out.position, std::vector<double>(q, q + 7));
  EXPECT_EQ(out.effort, std::vector<double>(qd, qd + 7));
  EXPECT_EQ(ros2::nsFromTime(out.header.stamp), s.stamp_ns);
  tr::Setpoint sp;
  sp.step = 5;
  const double qdes[7] = {1.5, 2, 3, 4, 5, 6, 6.5};
  sp.q_d.assign(qdes, 7);
  sp.qd_d.assign(qd, 7);
  ASSERT_TRUE(ros2::decode(encoder.trackingError(s, sp), out));
  EXPECT_EQ(out.position[0], 0.5);
  EXPECT_EQ(out.position[6], -0.5);
  EXPECT_EQ(out.velocity[3], 0.0);
  EXPECT_TRUE(out.effort.empty());
  m::SetpointRing ring;
  ring.put(sp);
  EXPECT_NE(ring.find(0, 5), nullptr);
  EXPECT_EQ(ring.find(0, 69), nullptr);
  EXPECT_EQ(ring.find(1, 5), nullptr);
}

}  // namespace
