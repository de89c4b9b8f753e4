// The view's decimation with injected times: every 1 kHz sample lands in exactly one 30 Hz frame, with its
// min / max / last per joint (a one-sample spike survives), the tracking error pairs setpoint k with state k,
// missed steps are counted, and the frame clock does not drift.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "view/view_state.hpp"

namespace {

namespace v = rmc::cli::view;
namespace tr = rmc::transport;

TEST(ViewFrames, MinMaxPerFrameKeepsSpikesAndPairsSetpoints) {
  v::ViewConfig c;
  c.robot = "panda";
  c.joint_names = {"j1", "j2"};
  c.effort_limits = {87, 12};
  c.frame_ns = 33'333'333;
  v::ViewState s(c);
  std::string json;
  std::vector<nlohmann::json> frames;
  const std::int64_t t0 = 1'000'000'000'000;
  EXPECT_FALSE(s.takeFrame(t0, json));
  std::size_t samples = 0;
  for (int k = 0; k < 1000; ++k) {
    if (k == 500) continue;   // one step missing
    const std::int64_t now = t0 + static_cast<std::int64_t>(k) * 1'000'000;
    tr::Setpoint sp;
    sp.step = k;
    const double qd[2] = {0.5, -0.5};
    sp.q_d.assign(qd, 2);
    s.addSetpoint(sp);
    tr::JointState js;
    js.robot.assign("panda");
    js.step = k;
    const double q[2] = {k == 321 ? 9.0 : 0.001 * k, -0.001 * k};
    js.q.assign(q, 2);
    js.tau_measured.assign(q, 2);
    s.addJointState(js, now);
    ++samples;
    if (s.takeFrame(now, json)) frames.push_back(nlohmann::json::parse(json));
  }
  ASSERT_GE(frames.size(), 29u);
  ASSERT_LE(frames.size(), 30u);
  std::size_t counted = 0;
  bool spike = false;
  for (const auto& f : frames) {
    counted += f["samples"].get<std::size_t>();
    const auto& q0 = f["q"][0];
    if (q0[1].get<double>() == 9.0) spike = true;
    EXPECT_LE(q0[0].get<double>(), q0[2].get<double>());
    EXPECT_GE(q0[1].get<double>(), q0[2].get<double>());
    EXPECT_DOUBLE_EQ(f["q_d"][1][0].get<double>(), -0.5);
    // error = q_d - q: joint 2 error is -0.5 + 0.001 k, within the frame's q range
    const double e_max = f["error"][1][1].get<double>();
    EXPECT_NEAR(e_max, -0.5 - f["q"][1][0].get<double>(), 1e-12);
  }
  EXPECT_TRUE(spike);
  EXPECT_LE(counted, samples);
  EXPECT_GE(counted, samples - 40);   // the last partial frame is not out yet
  EXPECT_EQ(frames.back()["steps_missed"].get<int>(), 1);
  EXPECT_EQ(frames.back()["supervisor"].get<std::string>(), "INIT");
  const auto config = nlohmann::json::parse(s.configJson());
  EXPECT_EQ(config["joints"][1], "j2");
  EXPECT_EQ(config["effort_limits"][0], 87);
  EXPECT_NEAR(config["frame_hz"].get<double>(), 30.0, 1e-6);
}

TEST(ViewFrames, OtherRobotsAreIgnoredAndServicesKeptByName) {
  v::ViewConfig c;
  c.robot = "panda";
  c.joint_names = {"j1"};
  v::ViewState s(c);
  tr::JointState js;
  js.robot.assign("ur5");
  const double q[1] = {1};
  js.q.assign(q, 1);
  s.addJointState(js, 1);
  tr::ServiceStatus a, b;
  a.robot.assign("panda");
  a.service.assign("bridge");
  a.state = tr::service_state::kWaiting;
  s.addStatus(a);
  a.state = tr::service_state::kRunning;
  s.addStatus(a);
  b = a;
  b.robot.assign("ur5");
  s.addStatus(b);
  std::string json;
  s.takeFrame(1, json);
  ASSERT_TRUE(s.takeFrame(100'000'000, json));
  const auto f = nlohmann::json::parse(json);
  EXPECT_EQ(f["samples"], 0);
  ASSERT_EQ(f["services"].size(), 1u);
  EXPECT_EQ(f["services"][0]["state"], "RUNNING");
  EXPECT_TRUE(f["q"][0].is_null());
}

}  // namespace
