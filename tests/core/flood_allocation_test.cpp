// A flood of refused safety requests in the bridge's loop allocates nothing (issue 10 item 7): BridgeCore's
// refusal, its rate-limited events and the summary use fixed-size storage. This binary's malloc is counted
// (tests/support/allocation_counter.hpp, included in this translation unit only).
#include <gtest/gtest.h>

#include "core_test_support.hpp"
#include "rmc/bridge/bridge_core.hpp"
// After the headers that declare the malloc family (as the other allocation tests include it).
#include "../support/allocation_counter.hpp"

namespace {

using namespace rmc::core::testing;

TEST(BridgeFloodAllocation, RefusedSafetyRequestsAllocateNothing) {
  const rmc::sim::Scenario s = scenario("panda_computed_torque");
  rmc::bridge::BridgeCoreConfig c;
  c.robot = "panda";
  c.period_s = kPeriod;
  c.controllers = {"controller"};
  c.safety_requesters = {"operator", "rmc-safety-*"};
  rmc::bridge::BridgeCore core(s.controller_model, c, rmc::bridge::SupervisorConfig{}, 7);
  core.start(pandaHome(), 0);
  tr::SafetyRequest request{};
  request.robot.assign("panda");
  request.issuer.assign("rogue");
  request.request = tr::request::kEnable;
  rmc::bridge::SupervisorEvent event;
  core.onSafetyRequest(request, 0, 0);   // warm-up
  while (core.popEvent(event)) {
  }
  const long before = rmc::test::threadHeapAllocations();
  for (std::int64_t k = 1; k < 3000; ++k) {
    for (int i = 0; i < 10; ++i) EXPECT_FALSE(core.onSafetyRequest(request, k, k * kMs).accepted());
    core.flushRefusals(k, k * kMs);
    while (core.popEvent(event)) {
    }
  }
  EXPECT_EQ(rmc::test::threadHeapAllocations() - before, 0) << "heap allocations in the flood";
  EXPECT_EQ(core.refusedRequests(), 29991);
}

}  // namespace
