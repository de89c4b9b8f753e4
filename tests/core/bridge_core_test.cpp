// The bridge's command arbitration and peer checks, deterministic (rmc::bridge::BridgeCore, no DDS): hot
// standby, the configured controller ids, one writer per id, invalid commands of a non-commanding writer, the
// controller's fault flag, the safety requesters, the protective-stop counter in joint_state.
#include <gtest/gtest.h>

#include <vector>

#include "core_test_support.hpp"
#include "rmc/bridge/bridge_core.hpp"

namespace {

using namespace rmc::core::testing;
using rmc::bridge::BridgeCore;
using rmc::bridge::BridgeCoreConfig;
using rmc::bridge::SupervisorConfig;
using rmc::bridge::SupervisorEvent;
using rmc::core::Verdict;
namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;

struct Bridge : ::testing::Test {
  rmc::sim::Scenario s = scenario("panda_computed_torque");
  std::unique_ptr<BridgeCore> core;
  tr::JointState published{};
  Eigen::VectorXd q = pandaHome(), qd = Eigen::VectorXd::Zero(7), tau = Eigen::VectorXd::Zero(7);
  std::int64_t k = 0;

  void make(std::vector<std::string> controllers = {"controller", "controller-b"}) {
    BridgeCoreConfig c;
    c.robot = "panda";
    c.period_s = kPeriod;
    c.controllers = std::move(controllers);
    c.safety_requesters = {"operator", "rmc-safety-*"};
    SupervisorConfig supervisor;
    supervisor.command_timeout_s = 0.02;
    supervisor.max_torque_rate = 5000.0;
    core = std::make_unique<BridgeCore>(s.controller_model, c, supervisor, 7);
    core->start(q, 0);
  }
  // One cycle: begin, the given commands (id, strength, writer), decide. Returns whether a command decided it
  // before the window closed.
  bool cycle(const std::vector<std::tuple<const char*, int, std::uint64_t>>& commands) {
    core->beginCycle(k, static_cast<double>(k) * kPeriod, q, qd, tau, false, published);
    bool decided = false;
    for (const auto& [id, strength, writer] : commands) {
      bool d = false;
      core->onCommand(command(7, k, id, strength, 1.0), writer, k * kMs, d);
      decided |= d;
    }
    core->decide(k, static_cast<double>(k) * kPeriod, tau);
    ++k;
    return decided;
  }
  std::vector<SupervisorEvent> events() {
    std::vector<SupervisorEvent> all;
    SupervisorEvent e;
    while (core->popEvent(e)) all.push_back(e);
    return all;
  }
  static bool has(const std::vector<SupervisorEvent>& all, std::uint16_t why) {
    for (const auto& e : all)
      if (e.reason == why) return true;
    return false;
  }
};

TEST_F(Bridge, TheStrongestControllerCommandsAndAFailoverIsAnEventNotAStop) {
  make();
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}, {"controller-b", 50, 2}});
  EXPECT_EQ(core->supervisor().state(), state::kActive);
  EXPECT_EQ(core->commandingController().view(), "controller");
  events();
  // The strong one dies: the standby decides only once the strong one has been silent for two cycles, then
  // commands; the bridge stays ACTIVE and says who commands now.
  EXPECT_FALSE(cycle({{"controller-b", 50, 2}}));
  cycle({{"controller-b", 50, 2}});
  EXPECT_TRUE(cycle({{"controller-b", 50, 2}}));
  EXPECT_EQ(core->supervisor().state(), state::kActive);
  EXPECT_EQ(core->commandingController().view(), "controller-b");
  EXPECT_TRUE(has(events(), reason::kControllerChanged));
}

TEST_F(Bridge, CommandsOfAnUnknownControllerIdAreRefusedAndNeverApplied) {
  make({"controller"});
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}});
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  bool decided = false;
  const auto r = core->onCommand(command(7, k, "rogue", 1000000, 80.0), 9, k * kMs, decided);
  EXPECT_EQ(r.verdict, Verdict::kRejected);
  EXPECT_NE(r.why.view().find("\"rogue\""), std::string_view::npos) << r.why.c_str();
  EXPECT_FALSE(decided);
  core->onCommand(command(7, k, "controller", 100, 1.0), 1, k * kMs, decided);
  core->decide(k, k * kPeriod, tau);
  EXPECT_NEAR(tau[0], 1.0, 1e-12) << "the named controller's torque, not the rogue's";
}

TEST_F(Bridge, ASecondWriterUsingARunningControllersIdIsRefused) {
  make({"controller"});
  for (int i = 0; i < 50; ++i) cycle({{"controller", 100, 1}});
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  bool decided = false;
  const auto r = core->onCommand(command(7, k, "controller", 1000, 50.0), 2, k * kMs, decided);
  EXPECT_EQ(r.verdict, Verdict::kSecondWriter) << r.why.c_str();
  // After the first writer has been silent for longer than the takeover time, a new writer is the restarted
  // controller.
  k += 100;
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  EXPECT_TRUE(core->onCommand(command(7, k, "controller", 100, 1.0), 2, k * kMs, decided).accepted());
}

TEST_F(Bridge, InvalidCommandsStopTheRobotOnlyFromTheCommandingController) {
  make();
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}, {"controller-b", 50, 2}});
  events();
  // Garbage from the standby: refused, counted, the loop untouched.
  for (int i = 0; i < 20; ++i) {
    core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
    bool decided = false;
    tr::TorqueCommand garbage = command(7, k, "controller-b", 50, 0.0);
    garbage.tau[2] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(core->onCommand(garbage, 2, k * kMs, decided).verdict, Verdict::kRejected);
    core->onCommand(command(7, k, "controller", 100, 1.0), 1, k * kMs, decided);
    core->decide(k, k * kPeriod, tau);
    ++k;
  }
  EXPECT_EQ(core->supervisor().state(), state::kActive);
  EXPECT_EQ(core->protectiveStops(), 0u);
  // Garbage from the commanding controller: a controlled stop, counted in joint_state.
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  bool decided = false;
  tr::TorqueCommand garbage = command(7, k, "controller", 100, 0.0);
  garbage.tau[2] = std::numeric_limits<double>::infinity();
  core->onCommand(garbage, 1, k * kMs, decided);
  core->decide(k, k * kPeriod, tau);
  ++k;
  // (at rest: STOPPING ends at once in HOLD)
  EXPECT_NE(core->supervisor().state(), state::kActive);
  EXPECT_TRUE(has(events(), reason::kCommandNonFinite));
  EXPECT_EQ(core->protectiveStops(), 1u);
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  EXPECT_EQ(published.protective_stops, 1u);
  EXPECT_EQ(published.safety_reason, reason::kCommandNonFinite);
}

TEST_F(Bridge, AControllerFaultStopsTheRobot) {
  make({"controller"});
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}});
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  bool decided = false;
  tr::TorqueCommand fault = command(7, k, "controller", 100, 0.0);
  fault.fault = reason::kControllerFault;
  core->onCommand(fault, 1, k * kMs, decided);
  core->decide(k, k * kPeriod, tau);
  EXPECT_NE(core->supervisor().state(), state::kActive);
  EXPECT_TRUE(has(events(), reason::kControllerFault));
  EXPECT_EQ(core->lastReason(), reason::kControllerFault);
}

TEST_F(Bridge, SafetyRequestsOnlyFromTheConfiguredRequesters) {
  make({"controller"});
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}});
  tr::SafetyRequest request{};
  request.robot.assign("panda");
  request.issuer.assign("operator");
  request.request = tr::request::kStop;
  EXPECT_TRUE(core->onSafetyRequest(request, k).accepted());
  EXPECT_NE(core->supervisor().state(), state::kActive);
  for (int i = 0; i < 400; ++i) cycle({});
  EXPECT_EQ(core->supervisor().state(), state::kHold);
  events();
  request.issuer.assign("rogue");
  request.request = tr::request::kEnable;
  EXPECT_EQ(core->onSafetyRequest(request, k).verdict, Verdict::kRejected);
  EXPECT_TRUE(has(events(), reason::kRejectedPeer));
  request.issuer.assign("rmc-safety-4242");   // `rmc safety`'s default issuer (a prefix entry)
  EXPECT_TRUE(core->onSafetyRequest(request, k).accepted());
}

TEST_F(Bridge, CommandsOfAnotherSessionOrRobotNeverDecide) {
  make({"controller"});
  core->beginCycle(k, k * kPeriod, q, qd, tau, false, published);
  bool decided = false;
  tr::TorqueCommand other = command(8, k, "controller", 100, 1.0);
  EXPECT_EQ(core->onCommand(other, 1, 0, decided).verdict, Verdict::kIgnored);
  other = command(7, k, "controller", 100, 1.0);
  other.robot.assign("ur5");
  EXPECT_EQ(core->onCommand(other, 1, 0, decided).verdict, Verdict::kRejected);
  EXPECT_FALSE(decided);
}

// Issue 10 item 7: a flood of refused safety requests (10 per cycle for 2.5 s) does no per-request work beyond a
// count: an event (REJECTED_PEER) for each of the first few, then one per second saying how many were refused,
// and one summary after the flood; the supervisor is never touched (a rogue enable after an operator stop).
TEST_F(Bridge, AFloodOfRefusedSafetyRequestsRaisesAFewEventsAndOneSummaryPerSecond) {
  make({"controller"});
  for (int i = 0; i < 200; ++i) cycle({{"controller", 100, 1}});
  tr::SafetyRequest request{};
  request.robot.assign("panda");
  request.issuer.assign("operator");
  request.request = tr::request::kStop;
  ASSERT_TRUE(core->onSafetyRequest(request, k, k * kMs).accepted());
  for (int i = 0; i < 400; ++i) cycle({});
  ASSERT_EQ(core->supervisor().state(), state::kHold);
  events();
  request.issuer.assign("rogue");
  request.request = tr::request::kEnable;
  int refusal_events = 0;
  std::string last;
  auto collect = [&] {
    for (const SupervisorEvent& e : events()) {
      ASSERT_NE(e.to_state, state::kActive) << e.detail.data();
      if (e.reason != reason::kRejectedPeer) continue;
      ++refusal_events;
      last = e.detail.data();
    }
  };
  const std::int64_t flood_start = k;
  for (int c = 0; c < 2500; ++c) {
    for (int i = 0; i < 10; ++i) {
      const rmc::core::InputResult r = core->onSafetyRequest(request, k, k * kMs);
      ASSERT_EQ(r.verdict, Verdict::kRejected);
      ASSERT_NE(r.why.view().find("safety_request.issuer"), std::string_view::npos) << r.why.c_str();
    }
    core->flushRefusals(k, k * kMs);
    cycle({{"controller", 100, 1}});
    collect();
  }
  EXPECT_EQ(core->supervisor().state(), state::kHold) << "a refused enable re-armed the robot";
  EXPECT_EQ(core->refusedRequests(), 25000);
  // The first 5, then one at 1 s and 2 s after the first.
  EXPECT_EQ(refusal_events, BridgeCore::kRefusedRequestBurst + 2) << "flood from step " << flood_start;
  for (int c = 0; c < 1200; ++c) {
    core->flushRefusals(k, k * kMs);
    cycle({{"controller", 100, 1}});
    collect();
  }
  EXPECT_EQ(refusal_events, BridgeCore::kRefusedRequestBurst + 3) << "no summary after the flood";
  EXPECT_NE(last.find("more requests refused"), std::string::npos) << last;
  EXPECT_NE(last.find("25000 in all"), std::string::npos) << last;
  EXPECT_NE(last.find("\"rogue\""), std::string::npos) << last;
  EXPECT_NE(last.find("operator, rmc-safety-*"), std::string::npos) << last;
  // Nothing more once it is quiet; an allowed issuer is still heard at once.
  for (int c = 0; c < 1200; ++c) core->flushRefusals(k + c, (k + c) * kMs);
  EXPECT_TRUE(events().empty());
  request.issuer.assign("operator");
  EXPECT_TRUE(core->onSafetyRequest(request, k, k * kMs).accepted());
}

}  // namespace
