// The torque controller's fault logic, deterministic: injected clock, no DDS (rmc::core::ControllerCore).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core_test_support.hpp"
#include "rmc/core/controller_core.hpp"

namespace {

using namespace rmc::core;
using namespace rmc::core::testing;

ControllerCoreConfig configFor(const rmc::sim::Scenario& s, bool lockstep = false) {
  ControllerCoreConfig c;
  c.model = &s.controller_model;
  c.scheme = s.scheme;
  c.gains = s.gains;
  c.initial_estimate = s.initial_estimate;
  c.lockstep = lockstep;
  c.robot = "panda";
  c.period_s = kPeriod;
  return c;
}

tr::Estimate estimateOf(const ControllerCoreConfig& c, std::uint32_t session, std::int64_t step, double scale) {
  auto law = c.scheme->make_estimation_law(*c.model, c.gains);
  rmc::control::Estimate e;
  law->initialize(rmc::control::InitialEstimate::kNominal, e);
  tr::Estimate m{};
  m.robot.assign("panda");
  m.session = session;
  m.step = step;
  m.scheme.assign(c.scheme->id);
  m.phi_hat.assign(e.phi_hat * scale);
  m.delta_hat.assign(e.delta_hat);
  m.d_hat.assign(e.d_hat);
  m.epsilon = e.epsilon;
  return m;
}

struct Fixture : ::testing::Test {
  rmc::sim::Scenario computed_torque = scenario("panda_computed_torque");
  rmc::sim::Scenario adaptive = scenario("panda_adaptive_slotine_li");
  tr::TorqueCommand command{};
  tr::Diagnostics diagnostics{};
};

TEST_F(Fixture, CommandsEveryJointStateWithTheNewestSetpoint) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  Eigen::VectorXd target = q;
  target[0] += 0.1;
  for (std::int64_t k = 0; k < 5; ++k) {
    ASSERT_TRUE(core.onSetpoint(setpoint(7, k, target), 2, k * kMs).accepted());
    ASSERT_TRUE(core.onJointState(jointState(7, k, q), 1, k * kMs).accepted());
    ASSERT_TRUE(core.step(k * kMs, command, diagnostics));
    EXPECT_EQ(command.step, k);
    EXPECT_EQ(command.session, 7u);
    EXPECT_EQ(command.setpoint_step, k);
    EXPECT_EQ(command.fault, tr::reason::kNone);
    EXPECT_TRUE(command.tau.allFinite());
    EXPECT_NEAR(command.q_d[0], target[0], 1e-15);
  }
  EXPECT_EQ(core.state(), tr::service_state::kRunning);
  EXPECT_FALSE(core.step(5 * kMs, command, diagnostics)) << "nothing pending: no second command for a state";
}

TEST_F(Fixture, StaleSetpointHoldsItsPositionWithZeroVelocity) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  tr::Setpoint moving = setpoint(7, 0, q);
  moving.qd_d[0] = 0.5;
  core.onSetpoint(moving, 2, 0);
  for (std::int64_t k = 0; k < 20; ++k) {
    core.onJointState(jointState(7, k, q), 1, k * kMs);
    ASSERT_TRUE(core.step(k * kMs, command, diagnostics));
    if (k == 5) {
      // 5 steps late (<= 10): continued along its velocity, q_d = q + 0.5 rad/s * 5 ms.
      EXPECT_NEAR(command.q_d[0], q[0] + 0.5 * 5 * kPeriod, 1e-12);
    }
  }
  // Step 19 uses setpoint 0, 19 steps old (> 10): its position, zero velocity (the feed-forward is gone).
  EXPECT_EQ(command.setpoint_step, 0);
  ControllerCore fresh(configFor(computed_torque));
  tr::Setpoint still = setpoint(7, 19, q);
  fresh.onSetpoint(still, 2, 0);
  fresh.onJointState(jointState(7, 19, q), 1, 0);
  tr::TorqueCommand reference{};
  ASSERT_TRUE(fresh.step(0, reference, diagnostics));
  for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(command.tau[i], reference.tau[i], 1e-9) << "joint " << i;
}

TEST_F(Fixture, AfterAProtectiveStopAStaleSetpointAimsAtTheRestPosition) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  Eigen::VectorXd far = q;
  far[3] += 0.3;
  core.onSetpoint(setpoint(7, 0, far), 2, 0);
  core.onJointState(jointState(7, 0, q), 1, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics));
  EXPECT_NEAR(command.q_d[3], far[3], 1e-15);
  // The bridge stops the robot (protective_stops 1) and holds it at `rest`; the setpoints have stopped.
  Eigen::VectorXd rest = q;
  rest[3] += 0.05;
  for (std::int64_t k = 1; k < 30; ++k) {
    core.onJointState(jointState(7, k, rest, k < 20 ? tr::supervisor::kStopping : tr::supervisor::kHold, 1), 1, k * kMs);
    ASSERT_TRUE(core.step(k * kMs, command, diagnostics));
  }
  EXPECT_NEAR(command.q_d[3], rest[3], 1e-15) << "aims at where the robot came to rest, not at the old setpoint";
}

TEST_F(Fixture, StaleEstimateFallsBackToTheNominalModelAndSaysDegraded) {
  const ControllerCoreConfig config = configFor(adaptive);
  ControllerCore core(config);
  const Eigen::VectorXd q = pandaHome();
  for (std::int64_t k = 0; k < 40; ++k) {
    core.onSetpoint(setpoint(7, k, q), 2, k * kMs);
    if (k < 5) core.onEstimate(estimateOf(config, 7, k, 2.0), 3, k * kMs);
    core.onJointState(jointState(7, k, q), 1, k * kMs);
    ASSERT_TRUE(core.step(k * kMs, command, diagnostics));
    if (k == 3) {
      EXPECT_EQ(command.estimate_step, 2);
      EXPECT_EQ(core.state(), tr::service_state::kRunning);
    }
  }
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("nominal model"), std::string_view::npos) << core.detail().c_str();
  // The nominal estimate: the same torque as a controller that never had an estimate... at the same step.
  ControllerCore nominal(config);
  nominal.onSetpoint(setpoint(7, 39, q), 2, 0);
  nominal.onJointState(jointState(7, 39, q), 1, 0);
  tr::TorqueCommand reference{};
  ASSERT_TRUE(nominal.step(0, reference, diagnostics));
  for (std::size_t i = 0; i < 7; ++i) EXPECT_NEAR(command.tau[i], reference.tau[i], 1e-9) << "joint " << i;
}

TEST_F(Fixture, LostBridgeStreamStopsCommandingUntilItComesBack) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  core.onJointState(jointState(7, 0, q), 1, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics));
  core.tick(40 * kMs);
  EXPECT_TRUE(core.commanding());
  core.tick(60 * kMs);   // joint_state's lease is 50 ms
  EXPECT_FALSE(core.commanding());
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("no joint_state from the bridge"), std::string_view::npos);
  core.onJointState(jointState(7, 61, q), 1, 61 * kMs);
  ASSERT_TRUE(core.step(61 * kMs, command, diagnostics));
  EXPECT_EQ(core.state(), tr::service_state::kRunning);
}

TEST_F(Fixture, ANewBridgeSessionIsFollowedAndRestartsTheEstimate) {
  const ControllerCoreConfig config = configFor(adaptive);
  ControllerCore core(config);
  const Eigen::VectorXd q = pandaHome();
  core.onEstimate(estimateOf(config, 7, 0, 3.0), 3, 0);
  core.onJointState(jointState(7, 1, q), 1, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics));
  EXPECT_EQ(command.estimate_step, 0);
  // The bridge restarted: a new writer and session after the old one went silent for more than 50 ms.
  core.onJointState(jointState(9, 0, q), 5, 100 * kMs);
  ASSERT_TRUE(core.step(100 * kMs, command, diagnostics));
  EXPECT_EQ(core.session(), 9u);
  EXPECT_EQ(command.session, 9u);
  EXPECT_EQ(command.estimate_step, -1) << "the old session's estimate is not used";
}

TEST_F(Fixture, ASecondJointStateWriterIsRefusedWhileTheBridgeIsAlive) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  ASSERT_TRUE(core.onJointState(jointState(7, 0, q), 1, 0).accepted());
  ASSERT_TRUE(core.step(0, command, diagnostics));
  Eigen::VectorXd fake = q;
  fake[0] += 0.3;
  const InputResult r = core.onJointState(jointState(7, 1, fake), 666, 1 * kMs);
  EXPECT_EQ(r.verdict, Verdict::kSecondWriter) << r.why.c_str();
  EXPECT_NE(r.why.view().find("second writer"), std::string_view::npos);
  EXPECT_FALSE(core.step(1 * kMs, command, diagnostics)) << "no command from a rogue state";
  core.tick(2 * kMs);
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  // The real bridge goes on; the rogue's samples never move the controller's state.
  ASSERT_TRUE(core.onJointState(jointState(7, 2, q), 1, 2 * kMs).accepted());
  ASSERT_TRUE(core.step(2 * kMs, command, diagnostics));
  EXPECT_EQ(core.secondWriterSamples(), 1);
  core.onJointState(jointState(7, 1500, q), 1, 1500 * kMs);   // the rogue quiet for over a second
  core.tick(1500 * kMs);
  EXPECT_EQ(core.state(), tr::service_state::kRunning) << core.detail().c_str();
}

TEST_F(Fixture, InvalidInputsAreRefusedNamingTheField) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  tr::JointState bad = jointState(7, 0, q);
  bad.q[3] = std::numeric_limits<double>::quiet_NaN();
  InputResult r = core.onJointState(bad, 1, 0);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_NE(r.why.view().find("joint_state.q[3]"), std::string_view::npos) << r.why.c_str();
  for (double period : {0.0, 1e6, -1.0}) {
    bad = jointState(7, 0, q);
    bad.period = period;
    r = core.onJointState(bad, 1, 0);
    EXPECT_EQ(r.verdict, Verdict::kRejected);
    EXPECT_NE(r.why.view().find("joint_state.period"), std::string_view::npos) << r.why.c_str();
  }
  tr::Setpoint sp = setpoint(7, 0, q);
  sp.qdd_d[6] = 1e300;
  r = core.onSetpoint(sp, 2, 0);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_NE(r.why.view().find("setpoint.qdd_d[6]"), std::string_view::npos) << r.why.c_str();
  EXPECT_FALSE(core.step(0, command, diagnostics));
}

TEST_F(Fixture, LockstepWaitsForSetpointKAndEstimateKMinus1) {
  const ControllerCoreConfig config = configFor(adaptive, true);
  ControllerCore core(config);
  const Eigen::VectorXd q = pandaHome();
  core.onJointState(lockstepState(7, 0, q), 1, 0);
  EXPECT_FALSE(core.step(0, command, diagnostics)) << "setpoint 0 missing";
  core.onSetpoint(setpoint(7, 0, q), 2, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics)) << "step 0 uses the initial estimate";
  core.onSetpoint(setpoint(7, 1, q), 2, 0);
  core.onJointState(lockstepState(7, 1, q), 1, 0);
  EXPECT_FALSE(core.step(0, command, diagnostics)) << "estimate 0 missing";
  core.onEstimate(estimateOf(config, 7, 0, 1.0), 3, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics));
  EXPECT_EQ(command.estimate_step, 0);
}

// A law whose output is not finite: the command says so (fault), it never carries a made-up torque.
class NanLaw final : public rmc::control::ControlLaw {
 public:
  void reset(const Eigen::VectorXd&) override {}
  void compute(const rmc::control::ControlInput&, rmc::control::ControlOutput& out) override {
    out.tau.setConstant(std::numeric_limits<double>::infinity());
  }
};

TEST_F(Fixture, ANonFiniteLawOutputIsAFaultNotAZeroTorque) {
  rmc::control::SchemeDefinition nan_scheme;
  nan_scheme.id = "nan_law";
  nan_scheme.make_control_law = [](const rmc::dynamics::Model&, const rmc::control::ParameterValues&) {
    return std::make_unique<NanLaw>();
  };
  ControllerCoreConfig config = configFor(computed_torque);
  config.scheme = &nan_scheme;
  ControllerCore core(config);
  core.onJointState(jointState(7, 0, pandaHome()), 1, 0);
  ASSERT_TRUE(core.step(0, command, diagnostics));
  EXPECT_EQ(command.fault, tr::reason::kControllerFault);
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("not finite"), std::string_view::npos) << core.detail().c_str();
}

}  // namespace

namespace {

using namespace rmc::core;
using namespace rmc::core::testing;

// Issue 10 item 5: the fields of joint_state not checked before: t (the bridge's own clock, step * period),
// safety_reason (a REASON_*), the lockstep flag (this service's mode). Each refusal names the field and the
// expected value.
TEST_F(Fixture, JointStateTimeSafetyReasonAndModeAreChecked) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  ASSERT_TRUE(core.onJointState(jointState(7, 100, q), 1, 0).accepted());
  auto refused = [&](const tr::JointState& m, const char* field) {
    const InputResult r = core.onJointState(m, 1, kMs);
    EXPECT_EQ(r.verdict, Verdict::kRejected) << field;
    EXPECT_NE(r.why.view().find(field), std::string_view::npos) << r.why.c_str();
    EXPECT_NE(r.why.view().find("expected"), std::string_view::npos) << r.why.c_str();
    return std::string(r.why.c_str());
  };
  tr::JointState m = jointState(7, 101, q);
  m.t += 1e-3;   // a step off
  EXPECT_NE(refused(m, "joint_state.t").find("0.101"), std::string::npos);
  m.t = std::nan("");
  refused(m, "joint_state.t");
  m = jointState(7, 101, q);
  m.t = -0.101;
  refused(m, "joint_state.t");
  m = jointState(7, 101, q);
  m.safety_reason = 999;
  refused(m, "joint_state.safety_reason");
  m = jointState(7, 101, q);
  m.lockstep = true;   // a lockstep bridge's state in a real-time deployment
  EXPECT_NE(refused(m, "joint_state.lockstep").find("real time"), std::string::npos);
  m = jointState(7, 101, q);
  m.safety_reason = tr::reason::kStopSpeedIncrease;   // the last reason is valid
  m.t += 1e-9;                                          // rounding of another process's t
  EXPECT_TRUE(core.onJointState(m, 1, kMs).accepted());
  ControllerCore lockstep(configFor(computed_torque, true));
  EXPECT_EQ(lockstep.onJointState(jointState(7, 0, q), 1, 0).verdict, Verdict::kRejected);
  EXPECT_TRUE(lockstep.onJointState(lockstepState(7, 0, q), 1, 0).accepted());
}

// Issue 10 item 5: a second setpoint writer (and a second estimate writer) is refused and shown: DEGRADED naming
// the topic and the writer, changing the status only when it begins or ends, not per sample.
TEST_F(Fixture, ASecondSetpointOrEstimateWriterIsShownNamingTheTopicAndTheWriter) {
  ControllerCore core(configFor(computed_torque));
  const Eigen::VectorXd q = pandaHome();
  Eigen::VectorXd rogue_target = q;
  rogue_target[2] += 1.0;
  std::uint64_t version = core.statusVersion();
  int changes = 0;
  for (std::int64_t k = 0; k < 300; ++k) {
    const std::int64_t now = k * kMs;
    ASSERT_TRUE(core.onSetpoint(setpoint(7, k, q), 2, now).accepted());
    if (k >= 10) {
      EXPECT_EQ(core.onSetpoint(setpoint(7, k + 1, rogue_target), 0xbad5e7, now).verdict, Verdict::kSecondWriter);
    }
    ASSERT_TRUE(core.onJointState(jointState(7, k, q), 1, now).accepted());
    ASSERT_TRUE(core.step(now, command, diagnostics));
    ASSERT_NEAR(command.q_d[2], q[2], 1e-12) << "step " << k << ": followed the rogue's setpoint";
    if (k % 10 == 0) core.tick(now);
    if (core.statusVersion() != version) ++changes, version = core.statusVersion();
  }
  EXPECT_EQ(core.state(), tr::service_state::kDegraded);
  EXPECT_NE(core.detail().view().find("second setpoint writer"), std::string_view::npos) << core.detail().c_str();
  EXPECT_NE(core.detail().view().find("0000000000bad5e7"), std::string_view::npos) << core.detail().c_str();
  EXPECT_LE(changes, 3) << "the status changed per refused sample";
  // The rogue goes quiet: RUNNING again after a second.
  ASSERT_TRUE(core.onJointState(jointState(7, 1400, q), 1, 1400 * kMs).accepted());
  core.tick(1400 * kMs);
  EXPECT_EQ(core.state(), tr::service_state::kRunning) << core.detail().c_str();
  // A second estimate writer.
  const ControllerCoreConfig config = configFor(adaptive);
  ControllerCore adaptive_core(config);
  for (std::int64_t k = 0; k < 30; ++k) {
    const std::int64_t now = k * kMs;
    ASSERT_TRUE(adaptive_core.onSetpoint(setpoint(7, k, q), 2, now).accepted());
    ASSERT_TRUE(adaptive_core.onJointState(jointState(7, k, q), 1, now).accepted());
    if (k > 0) {
      ASSERT_TRUE(adaptive_core.onEstimate(estimateOf(config, 7, k - 1, 1.0), 3, now).accepted());
      EXPECT_EQ(adaptive_core.onEstimate(estimateOf(config, 7, k - 1, 2.0), 0xe57, now).verdict, Verdict::kSecondWriter);
    }
    ASSERT_TRUE(adaptive_core.step(now, command, diagnostics));
    adaptive_core.tick(now);
  }
  EXPECT_EQ(adaptive_core.state(), tr::service_state::kDegraded);
  EXPECT_NE(adaptive_core.detail().view().find("second estimate writer (writer 0000000000000e57)"),
            std::string_view::npos)
      << adaptive_core.detail().c_str();
}

}  // namespace
