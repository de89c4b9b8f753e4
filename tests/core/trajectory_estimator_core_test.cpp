// The trajectory generator's and the estimator's logic, deterministic (rmc::core, injected clock, no DDS).
#include <gtest/gtest.h>

#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "core_test_support.hpp"
#include "rmc/core/estimator_core.hpp"
#include "rmc/core/trajectory_core.hpp"

namespace {

using namespace rmc::core;
using namespace rmc::core::testing;

TrajectoryCoreConfig trajectoryConfig(const rmc::sim::Scenario& s, bool lockstep = false) {
  TrajectoryCoreConfig c;
  c.model = &s.controller_model;
  c.initial = s.trajectory;
  c.initial_start = s.initial_q;
  c.limits = rmc::sim::trajectoryLimits(s.controller_model);
  c.lockstep = lockstep;
  c.robot = "panda";
  c.period_s = kPeriod;
  return c;
}

tr::Goal sineGoal(std::uint32_t id, const Eigen::VectorXd& center, double amplitude7, double frequency7) {
  tr::Goal g{};
  g.robot.assign("panda");
  g.issuer.assign("test");
  g.goal_id = id;
  g.kind = tr::goal_kind::kSine;
  g.center.assign(center);
  Eigen::VectorXd a = Eigen::VectorXd::Zero(7), f = Eigen::VectorXd::Zero(7);
  a[6] = amplitude7;
  f[6] = frequency7;
  g.amplitude.assign(a);
  g.frequency.assign(f);
  return g;
}

struct Trajectory : ::testing::Test {
  rmc::sim::Scenario s = scenario("panda_pick_and_place");
  std::array<tr::Setpoint, 2> out{};
};

TEST_F(Trajectory, PublishesKPlus1AndOnANewSessionKToo) {
  TrajectoryCore core(trajectoryConfig(s));
  ASSERT_TRUE(core.onJointState(jointState(7, 10, s.initial_q, tr::supervisor::kHold), 1, 0).accepted());
  ASSERT_EQ(core.takeSetpoints(out), 2u);
  EXPECT_EQ(out[0].step, 10);
  EXPECT_EQ(out[1].step, 11);
  EXPECT_EQ(out[1].session, 7u);
  ASSERT_TRUE(core.onJointState(jointState(7, 11, s.initial_q, tr::supervisor::kHold), 1, kMs).accepted());
  ASSERT_EQ(core.takeSetpoints(out), 1u);
  EXPECT_EQ(out[0].step, 12);
}

TEST_F(Trajectory, RealTimeStartsTheTrajectoryWhenTheBridgeIsActive) {
  TrajectoryCore core(trajectoryConfig(s));
  for (std::int64_t k = 0; k < 500; ++k) core.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kHold), 1, k * kMs);
  core.takeSetpoints(out);
  for (int i = 0; i < 7; ++i) EXPECT_DOUBLE_EQ(out[0].q_d[static_cast<std::size_t>(i)], s.initial_q[i]) << "held before ACTIVE";
  rmc::sim::Trajectory reference(s.trajectory, s.initial_q);
  Eigen::VectorXd q(7), qd(7), qdd(7);
  for (std::int64_t k = 500; k < 1500; ++k) {
    core.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kActive), 1, k * kMs);
    ASSERT_EQ(core.takeSetpoints(out), 1u);
  }
  reference.evaluate(1500 * kPeriod - 500 * kPeriod, q, qd, qdd);   // setpoint 1500, started at t = 0.5 s
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(out[0].q_d[static_cast<std::size_t>(i)], q[i], 1e-12);
}

TEST_F(Trajectory, ASineWithAnInfiniteAccelerationIsRefusedNamingTheJoint) {
  TrajectoryCore core(trajectoryConfig(s));
  core.onJointState(jointState(7, 0, s.initial_q, tr::supervisor::kActive), 1, 0);
  // The adversarial probe's goal: finite positions, overflowing derivatives.
  const InputResult r = core.onGoal(sineGoal(1, s.initial_q, 1e-300, 1e300), 0);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_NE(r.why.view().find("panda_joint7"), std::string_view::npos) << r.why.c_str();
  EXPECT_NE(r.why.view().find("velocity"), std::string_view::npos) << r.why.c_str();
  EXPECT_EQ(core.goalId(), 0u) << "the old trajectory goes on";
  // A sine within the limits is accepted: 0.1 rad at 0.5 Hz (0.31 rad/s, 0.99 rad/s^2).
  EXPECT_TRUE(core.onGoal(sineGoal(2, s.initial_q, 0.1, 0.5), 0).accepted());
  EXPECT_EQ(core.goalId(), 2u);
  // Too fast for joint 7's acceleration limit (3 x 2.61 rad/s^2): 0.05 rad at 3 Hz = 17.8 rad/s^2.
  const InputResult fast = core.onGoal(sineGoal(3, s.initial_q, 0.05, 3.0), 0);
  EXPECT_EQ(fast.verdict, Verdict::kRejected);
  EXPECT_NE(fast.why.view().find("acceleration"), std::string_view::npos) << fast.why.c_str();
}

TEST_F(Trajectory, AGoalOutsideTheJointLimitsIsRefused) {
  TrajectoryCore core(trajectoryConfig(s));
  core.onJointState(jointState(7, 0, s.initial_q, tr::supervisor::kActive), 1, 0);
  tr::Goal g{};
  g.robot.assign("panda");
  g.goal_id = 4;
  g.kind = tr::goal_kind::kQuintic;
  g.duration = 2.0;
  Eigen::VectorXd target = s.initial_q;
  target[3] = 0.5;   // panda_joint4 is limited to [-3.0718, -0.0698]
  g.target.assign(target);
  const InputResult r = core.onGoal(g, 0);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_NE(r.why.view().find("panda_joint4"), std::string_view::npos) << r.why.c_str();
}

TEST_F(Trajectory, AfterAProtectiveStopTheSetpointHoldsTheMeasuredPosition) {
  TrajectoryCore core(trajectoryConfig(s));
  for (std::int64_t k = 0; k < 800; ++k) core.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kActive), 1, k * kMs);
  Eigen::VectorXd rest = s.initial_q;
  rest[1] += 0.02;
  core.onJointState(jointState(7, 800, rest, tr::supervisor::kStopping, 1), 1, 800 * kMs);
  core.onJointState(jointState(7, 900, rest, tr::supervisor::kHold, 1), 1, 900 * kMs);
  core.takeSetpoints(out);
  for (int i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(out[0].q_d[static_cast<std::size_t>(i)], rest[i]);
    EXPECT_EQ(out[0].qd_d[static_cast<std::size_t>(i)], 0.0);
  }
  EXPECT_NE(core.detail().view().find("holding the measured position"), std::string_view::npos);
  // Straight back to ACTIVE without a HOLD sample seen (best effort loses some): the counter still says so.
  TrajectoryCore other(trajectoryConfig(s));
  for (std::int64_t k = 0; k < 800; ++k) other.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kActive), 1, k * kMs);
  other.onJointState(jointState(7, 1200, rest, tr::supervisor::kActive, 1), 1, 1200 * kMs);
  other.takeSetpoints(out);
  EXPECT_DOUBLE_EQ(out[0].q_d[1], rest[1]);
}

TEST_F(Trajectory, ABridgeRestartHoldsTheMeasuredPosition) {
  TrajectoryCore core(trajectoryConfig(s));
  for (std::int64_t k = 0; k < 600; ++k) core.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kActive), 1, k * kMs);
  Eigen::VectorXd there = s.initial_q;
  there[0] += 0.1;
  core.onJointState(jointState(9, 0, there, tr::supervisor::kHold), 2, 700 * kMs);
  ASSERT_EQ(core.takeSetpoints(out), 2u);
  EXPECT_EQ(out[1].session, 9u);
  EXPECT_DOUBLE_EQ(out[1].q_d[0], there[0]);
}

TEST_F(Trajectory, AScenarioTrajectoryBeyondTheLimitsIsRefusedAtStart) {
  TrajectoryCoreConfig c = trajectoryConfig(s);
  c.initial.kind = rmc::sim::TrajectoryKind::kSine;
  c.initial.center = s.initial_q;
  c.initial.amplitude = Eigen::VectorXd::Zero(7);
  c.initial.amplitude[6] = 1e-300;
  c.initial.frequency_hz = Eigen::VectorXd::Zero(7);
  c.initial.frequency_hz[6] = 1e300;
  try {
    TrajectoryCore core(c);
    FAIL() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("panda_joint7"), std::string::npos) << e.what();
  }
}

// ---- estimator -------------------------------------------------------------------------------------------

EstimatorCoreConfig estimatorConfig(const rmc::sim::Scenario& s, bool lockstep = false) {
  EstimatorCoreConfig c;
  c.model = &s.controller_model;
  c.scheme = s.scheme;
  c.gains = s.gains;
  c.initial_estimate = s.initial_estimate;
  c.lockstep = lockstep;
  c.robot = "panda";
  c.period_s = kPeriod;
  return c;
}

struct Estimator : ::testing::Test {
  rmc::sim::Scenario s = scenario("panda_adaptive_slotine_li");
  tr::Estimate out{};
};

TEST_F(Estimator, FreezesWhileTheBridgeIsNotActiveAndResumes) {
  EstimatorCore core(estimatorConfig(s));
  const Eigen::VectorXd q = pandaHome();
  core.onSetpoint(setpoint(7, 0, q), 2, 0);
  core.onJointState(jointState(7, 0, q, tr::supervisor::kHold), 1, 0);
  EXPECT_FALSE(core.step(0, out));
  EXPECT_TRUE(core.frozen());
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("HOLD"), std::string_view::npos) << core.detail().c_str();
  core.onSetpoint(setpoint(7, 1, q), 2, kMs);
  core.onJointState(jointState(7, 1, q, tr::supervisor::kActive), 1, kMs);
  ASSERT_TRUE(core.step(kMs, out));
  EXPECT_EQ(out.step, 1);
  EXPECT_EQ(core.state(), tr::service_state::kRunning);
}

TEST_F(Estimator, FreezesWithoutTheSetpointOfTheStepAndWhenInputsStop) {
  EstimatorCore core(estimatorConfig(s));
  const Eigen::VectorXd q = pandaHome();
  core.onJointState(jointState(7, 0, q), 1, 0);
  EXPECT_FALSE(core.step(0, out));
  EXPECT_NE(core.detail().view().find("setpoint missing for step 0"), std::string_view::npos) << core.detail().c_str();
  core.onSetpoint(setpoint(7, 1, q), 2, kMs);
  core.onJointState(jointState(7, 1, q), 1, kMs);
  ASSERT_TRUE(core.step(kMs, out));
  core.tick(10 * kMs);   // nothing for 9 ms (deadline 2 T)
  EXPECT_TRUE(core.frozen());
  EXPECT_NE(core.detail().view().find("missing past its deadline"), std::string_view::npos);
}

TEST_F(Estimator, LockstepEstimatesEveryStepInOrder) {
  EstimatorCore core(estimatorConfig(s, true));
  const Eigen::VectorXd q = pandaHome();
  core.onJointState(lockstepState(7, 0, q), 1, 0);
  core.onJointState(lockstepState(7, 1, q), 1, 0);
  EXPECT_FALSE(core.step(0, out)) << "waits for setpoint 0";
  core.onSetpoint(setpoint(7, 1, q), 2, 0);
  EXPECT_FALSE(core.step(0, out)) << "still setpoint 0";
  core.onSetpoint(setpoint(7, 0, q), 2, 0);
  ASSERT_TRUE(core.step(0, out));
  EXPECT_EQ(out.step, 0);
  ASSERT_TRUE(core.step(0, out));
  EXPECT_EQ(out.step, 1);
  EXPECT_FALSE(core.step(0, out));
}

TEST_F(Estimator, ANewBridgeSessionRestartsTheEstimate) {
  EstimatorCore core(estimatorConfig(s));
  const Eigen::VectorXd q = pandaHome();
  tr::JointState moving = jointState(7, 0, q);
  moving.qd[0] = 1.0;
  moving.tau_measured[0] = 20.0;
  Eigen::VectorXd off = q;
  off[0] += 0.2;
  for (std::int64_t k = 0; k < 50; ++k) {
    moving.step = k;
    moving.t = static_cast<double>(k) * kPeriod;
    core.onSetpoint(setpoint(7, k, off), 2, k * kMs);
    core.onJointState(moving, 1, k * kMs);
    core.step(k * kMs, out);
  }
  const Eigen::VectorXd adapted = core.estimate().phi_hat;
  core.onSetpoint(setpoint(9, 0, q), 2, 200 * kMs);
  core.onJointState(jointState(9, 0, q), 3, 200 * kMs);
  EstimatorCore fresh(estimatorConfig(s));
  EXPECT_GT((adapted - fresh.estimate().phi_hat).norm(), 0.0) << "the estimate had moved";
  EXPECT_EQ((core.estimate().phi_hat - fresh.estimate().phi_hat).norm(), 0.0) << "and starts again";
}

}  // namespace

namespace {

// Live trajectory limits (issue 14): checked against the URDF, and goals accepted afterwards respect them.
TEST_F(Trajectory, LiveLimitsAreCheckedAndLaterGoalsRespectThem) {
  TrajectoryCore core(trajectoryConfig(s));
  Eigen::VectorXd too_fast = core.limits().velocity;
  too_fast[3] *= 2.0;
  const std::string error = core.setLimits(&too_fast, nullptr);
  EXPECT_NE(error.find("trajectory.max_velocity[3] (joint panda_joint4)"), std::string::npos) << error;
  EXPECT_NE(error.find("(the URDF limit)"), std::string::npos) << error;
  Eigen::VectorXd bad = core.limits().acceleration;
  bad[0] = -1.0;
  EXPECT_FALSE(core.setLimits(nullptr, &bad).empty());
  Eigen::VectorXd slow = Eigen::VectorXd::Constant(7, 0.1);
  ASSERT_EQ(core.setLimits(&slow, nullptr), "");
  EXPECT_EQ(core.limits().velocity[0], 0.1);

  core.onJointState(jointState(7, 0, s.initial_q, tr::supervisor::kActive), 1, 0);
  core.takeSetpoints(out);
  tr::Goal g{};
  g.robot.assign("panda");
  g.issuer.assign("test");
  g.goal_id = 5;
  g.kind = tr::goal_kind::kQuintic;
  g.duration = 0.5;   // 0.3 rad in 0.5 s needs 1.1 rad/s: stretched to the new 0.1 rad/s
  Eigen::VectorXd target = s.initial_q;
  target[0] += 0.3;
  g.target.assign(target);
  ASSERT_TRUE(core.onGoal(g, 0).accepted());
  double fastest = 0.0;
  for (std::int64_t k = 1; k < 6000; ++k) {
    core.onJointState(jointState(7, k, s.initial_q, tr::supervisor::kActive), 1, k * kMs);
    const std::size_t n = core.takeSetpoints(out);
    for (std::size_t j = 0; j < n; ++j) fastest = std::max(fastest, std::abs(out[j].qd_d[0]));
  }
  EXPECT_GT(fastest, 0.05);
  EXPECT_LE(fastest, 0.1 + 1e-9) << "the goal respects the live velocity limit";
}

// The log lines of a scope (the default logger's), counted.
struct CapturedLog {
  std::ostringstream text;
  std::shared_ptr<spdlog::logger> previous = spdlog::default_logger();
  CapturedLog() {
    auto logger = std::make_shared<spdlog::logger>("captured", std::make_shared<spdlog::sinks::ostream_sink_mt>(text));
    logger->set_level(spdlog::level::trace);
    spdlog::set_default_logger(logger);
  }
  ~CapturedLog() { spdlog::set_default_logger(previous); }
  int lines(const std::string& containing = "") const {
    std::istringstream in(text.str());
    std::string line;
    int n = 0;
    while (std::getline(in, line)) n += line.find(containing) != std::string::npos ? 1 : 0;
    return n;
  }
};

// Issue 10 item 7: a flood of goals (1000 in 0.5 s, refused and accepted) does not publish a status (the goal's
// answer) or log a line per goal: the first few at once, then at most one per second; the newest answer is
// published by tick() within a second.
TEST_F(Trajectory, AFloodOfGoalsPublishesAFewAnswersAndTheNewestWithinASecond) {
  TrajectoryCore core(trajectoryConfig(s));
  ASSERT_TRUE(core.onJointState(jointState(7, 0, s.initial_q, tr::supervisor::kActive), 1, 0).accepted());
  CapturedLog log;
  tr::Goal bad{};
  bad.robot.assign("panda");
  bad.issuer.assign("flood");
  bad.kind = tr::goal_kind::kHold;
  Eigen::VectorXd target = s.initial_q;
  target[3] = 0.5;   // panda_joint4 is limited to [-3.0718, -0.0698]
  bad.target.assign(target);
  tr::Goal good = bad;
  good.target.assign(s.initial_q);
  std::uint64_t version = core.statusVersion();
  int changes = 0;
  for (int i = 0; i < 1000; ++i) {
    tr::Goal& g = i % 2 ? good : bad;
    g.goal_id = static_cast<std::uint32_t>(100 + i);
    EXPECT_EQ(core.onGoal(g, i * kMs / 2).accepted(), i % 2 == 1);
    if (core.statusVersion() != version) ++changes, version = core.statusVersion();
  }
  EXPECT_LE(changes, TrajectoryCore::kGoalAnswerBurst) << "a status per goal";
  EXPECT_LE(log.lines(), 2 * TrajectoryCore::kGoalAnswerBurst) << log.text.str();
  EXPECT_LE(log.lines("accepted"), TrajectoryCore::kGoalAnswerBurst) << log.text.str();
  EXPECT_EQ(core.goalId(), 1099u) << "every valid goal is still followed";
  EXPECT_EQ(core.detail().view(), "following goal 1099") << "the detail holds the newest answer";
  core.tick(600 * kMs);
  EXPECT_EQ(core.statusVersion(), version) << "within the second: held back";
  core.tick(1500 * kMs);
  EXPECT_NE(core.statusVersion(), version) << "the newest answer is published within a second";
  EXPECT_EQ(log.lines("answers not logged"), 1) << log.text.str();
  version = core.statusVersion();
  core.tick(3000 * kMs);
  EXPECT_EQ(core.statusVersion(), version) << "nothing more to publish";
  // After the flood a goal is answered at once again.
  good.goal_id = 5000;
  ASSERT_TRUE(core.onGoal(good, 4000 * kMs).accepted());
  EXPECT_NE(core.statusVersion(), version);
  EXPECT_EQ(core.detail().view(), "following goal 5000");
}

// Issue 10 item 5: a second joint_state writer is refused and shown: DEGRADED with a note naming the writer,
// after the goal answer (rmc goal still reads "following goal N" at the start), changed at most when it begins,
// when the writer named changes (at most once a second) or when it ends.
TEST_F(Trajectory, ASecondJointStateWriterIsShownNamingTheWriter) {
  TrajectoryCore core(trajectoryConfig(s));
  ASSERT_TRUE(core.onJointState(jointState(7, 0, s.initial_q, tr::supervisor::kActive), 1, 0).accepted());
  tr::Goal hold{};
  hold.robot.assign("panda");
  hold.goal_id = 3;
  hold.kind = tr::goal_kind::kHold;
  hold.target.assign(s.initial_q);
  ASSERT_TRUE(core.onGoal(hold, 0).accepted());
  std::uint64_t version = core.statusVersion();
  int changes = 0;
  for (std::int64_t k = 1; k < 500; ++k) {
    ASSERT_TRUE(core.onJointState(jointState(7, k, s.initial_q), 1, k * kMs).accepted());
    // Two rogues taking turns.
    EXPECT_EQ(core.onJointState(jointState(7, k, s.initial_q), k % 2 ? 0xbad : 0xbad2, k * kMs).verdict,
              Verdict::kSecondWriter);
    if (k % 10 == 0) core.tick(k * kMs);
    if (core.statusVersion() != version) ++changes, version = core.statusVersion();
  }
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_EQ(core.detail().view().rfind("following goal 3; a second joint_state writer (writer 000000000000ba", 0), 0u)
      << core.detail().c_str();
  EXPECT_LE(changes, 2) << "the status changed per refused sample";
  ASSERT_TRUE(core.onJointState(jointState(7, 1600, s.initial_q), 1, 1600 * kMs).accepted());
  core.tick(1600 * kMs);   // the rogues quiet for over a second
  EXPECT_EQ(core.state(), tr::service_state::kRunning);
  EXPECT_EQ(core.detail().view(), "following goal 3");
}

// Issue 10 item 5: the estimator shows a second setpoint writer and a second joint_state writer (DEGRADED, naming
// the topic and the writer), without a status change per sample, and recovers when they go quiet.
TEST_F(Estimator, ASecondSetpointOrJointStateWriterIsShownNamingTheTopicAndTheWriter) {
  EstimatorCore core(estimatorConfig(s));
  const Eigen::VectorXd q = pandaHome();
  Eigen::VectorXd rogue = q;
  rogue[0] += 0.5;
  std::uint64_t version = core.statusVersion();
  int changes = 0;
  for (std::int64_t k = 0; k < 300; ++k) {
    const std::int64_t now = k * kMs;
    ASSERT_TRUE(core.onSetpoint(setpoint(7, k, q), 2, now).accepted());
    if (k >= 10) {
      EXPECT_EQ(core.onSetpoint(setpoint(7, k, rogue), 0x5e7, now).verdict, Verdict::kSecondWriter);
    }
    ASSERT_TRUE(core.onJointState(jointState(7, k, q), 1, now).accepted());
    ASSERT_TRUE(core.step(now, out)) << "step " << k << ": " << core.detail().c_str();
    core.tick(now);
    if (k > 0 && core.statusVersion() != version) ++changes;
    version = core.statusVersion();
  }
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("second setpoint writer (writer 00000000000005e7)"), std::string_view::npos)
      << core.detail().c_str();
  EXPECT_LE(changes, 2) << "the status changed per refused sample";
  for (std::int64_t k = 300; k < 1500; ++k) {
    const std::int64_t now = k * kMs;
    core.onSetpoint(setpoint(7, k, q), 2, now);
    core.onJointState(jointState(7, k, q), 1, now);
    if (k >= 1400) {
      EXPECT_EQ(core.onJointState(jointState(7, k, rogue), 0x15, now).verdict, Verdict::kSecondWriter);
    }
    core.step(now, out);
    core.tick(now);
    if (k == 1399) {
      EXPECT_EQ(core.state(), tr::service_state::kRunning) << core.detail().c_str();
    }
  }
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("second joint_state writer (writer 0000000000000015)"), std::string_view::npos)
      << core.detail().c_str();
}

}  // namespace
