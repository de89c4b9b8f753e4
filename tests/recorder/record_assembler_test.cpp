// The recorder's logic without DDS (services/recorder/recorder.hpp, RecordAssembler): samples in, CSV rows
// out, deterministically (writer ids and the clock are the test's).
//   - only validated samples of the followed bridge writer and session are recorded (issue 10, item 8: a
//   rogue
//     NaN joint_state row reached the run record);
//   - real time, a row for every bridge step when a service stops (issue 13, part 5), NaN setpoint columns
//     where no setpoint came, the newest estimate held;
//   - the window is bounded: rows leave it while the run goes on (issue 10, item 12), the CSV in chunks is
//   the
//     same text as in one piece, one header;
//   - lockstep: an incomplete record names its first missing sample;
//   - the bounds of a run (steps, real-time rate) and the rows reported at the end (issue 10, item 17).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "common/service.hpp"
#include "recorder/recorder.hpp"

namespace {

namespace svc = rmc::services;
namespace tr = rmc::transport;

const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios/";
constexpr std::uint32_t kSession = 0x1234abcd;
constexpr std::uint64_t kBridge = 11, kRogue = 99, kTrajectory = 21, kEstimator = 31, kController = 41;

svc::RecorderSetup makeSetup(const std::string& scenario, bool lockstep, double duration_s) {
  svc::CommonOptions o;
  o.scenario = kScenarios + scenario;
  o.dds = "inprocess";
  o.lockstep = lockstep;
  o.realtime = !lockstep;
  o.duration_s = duration_s;
  o.name = "recorder";
  return svc::makeRecorderSetup(o);
}

int dof(const svc::RecorderSetup& s) {
  return s.scenario.controller_model.dof();
}

tr::JointState state(const svc::RecorderSetup& s,
                     std::int64_t k,
                     std::uint8_t supervisor = tr::supervisor::kActive) {
  tr::JointState m{};
  m.robot.assign(s.robot);
  m.session = kSession;
  m.step = k;
  m.t = static_cast<double>(k) * s.period_s;
  m.period = s.period_s;
  m.lockstep = s.mode == tr::Mode::kLockstep;  // as the bridge fills it
  const int n = dof(s);
  m.q.resize(n);
  m.qd.resize(n);
  m.tau_measured.resize(n);
  for (int i = 0; i < n; ++i) {
    m.q[i] = 0.1 * i + 1e-3 * static_cast<double>(k);
    m.qd[i] = 0.5 - 1e-3 * static_cast<double>(k);
    m.tau_measured[i] = 1.0 + static_cast<double>(k);
  }
  m.supervisor_state = supervisor;
  return m;
}

tr::Setpoint setpoint(const svc::RecorderSetup& s, std::int64_t k) {
  tr::Setpoint m{};
  m.robot.assign(s.robot);
  m.session = kSession;
  m.step = k;
  m.t = static_cast<double>(k) * s.period_s;
  const int n = dof(s);
  m.q_d.resize(n);
  m.qd_d.resize(n);
  m.qdd_d.resize(n);
  for (int i = 0; i < n; ++i) m.q_d[i] = 0.1 * i + 2e-3 * static_cast<double>(k);
  return m;
}

tr::Estimate estimate(const svc::RecorderSetup& s, std::int64_t k) {
  tr::Estimate m{};
  m.robot.assign(s.robot);
  m.session = kSession;
  m.step = k;
  m.scheme.assign(s.scenario.scheme->id);
  m.phi_hat.resize(10 * static_cast<std::size_t>(dof(s)));
  for (std::size_t i = 0; i < m.phi_hat.size(); ++i)
    m.phi_hat[i] = static_cast<double>(k) + 1e-3 * static_cast<double>(i);
  return m;
}

tr::TorqueCommand command(const svc::RecorderSetup& s,
                          std::int64_t k,
                          const char* id = "controller",
                          std::int32_t strength = 100,
                          bool saturated = false) {
  tr::TorqueCommand m{};
  m.robot.assign(s.robot);
  m.session = kSession;
  m.step = k;
  m.tau.resize(static_cast<std::size_t>(dof(s)));
  m.saturated = saturated;
  m.controller_id.assign(id);
  m.strength = strength;
  return m;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    ADD_FAILURE() << "no column " << name;
    return 0;
  }
  double at(std::size_t row, const std::string& name) const {
    return std::stod(rows.at(row).at(column(name)));
  }
};

Csv parse(const std::string& text) {
  Csv csv;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    std::string cell;
    while (std::getline(fields, cell, ',')) cells.push_back(cell);
    if (first)
      csv.header = cells;
    else
      csv.rows.push_back(cells);
    first = false;
  }
  return csv;
}

TEST(RecordAssembler, RecordsOnlyValidatedSamplesOfTheFollowedBridge) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", true, 0.02);  // 20 steps, no estimator
  std::ostringstream out;
  svc::RecordAssembler a(s, &out);
  for (std::int64_t k = 0; k <= s.steps; ++k) {
    if (k == 5) {
      tr::JointState nan = state(s, k);
      nan.q[0] = std::nan("");
      a.onJointState(nan, kRogue, k);   // a rogue writer's NaN row (issue 10, item 8)
      a.onJointState(nan, kBridge, k);  // even from the bridge's writer: refused by the input check
      tr::JointState other = state(s, k);
      other.q[0] = 42.0;
      a.onJointState(other, kRogue, k);  // valid, but of a second writer
      tr::JointState wrong_period = state(s, k);
      wrong_period.period = 2 * s.period_s;
      a.onJointState(wrong_period, kBridge, k);
    }
    a.onJointState(state(s, k), kBridge, k);
    if (k < s.steps) {
      a.onSetpoint(setpoint(s, k), kTrajectory, k);
      a.onCommand(command(s, k), kController, k);
    }
  }
  a.finish();
  EXPECT_TRUE(a.complete()) << a.incompleteReason();
  EXPECT_EQ(a.refused(), 4u);
  EXPECT_NE(a.firstRefusal().find("joint_state.q[0]"), std::string::npos) << a.firstRefusal();
  const Csv csv = parse(out.str());
  ASSERT_EQ(csv.rows.size(), 20u);
  for (std::size_t k = 0; k < csv.rows.size(); ++k)
    EXPECT_DOUBLE_EQ(csv.at(k, "q.0"), 1e-3 * static_cast<double>(k)) << "row " << k;
  for (const auto& row : csv.rows) EXPECT_NE(row.at(csv.column("q.0")), "nan");
}

TEST(RecordAssembler, SamplesOfAnotherSessionOrRobotAreRefused) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", true, 0.005);
  std::ostringstream out;
  svc::RecordAssembler a(s, &out);
  // A setpoint of an earlier bridge session arrives before the first joint_state: kept by step, then dropped.
  tr::Setpoint stale = setpoint(s, 0);
  stale.session = 7;
  stale.q_d[0] = 99.0;
  a.onSetpoint(stale, kTrajectory, 0);
  tr::Setpoint wrong_robot = setpoint(s, 1);
  wrong_robot.robot.assign("ur5");
  a.onSetpoint(wrong_robot, kTrajectory, 0);
  for (std::int64_t k = 0; k <= s.steps; ++k) {
    a.onJointState(state(s, k), kBridge, k);
    if (k < s.steps) {
      a.onSetpoint(setpoint(s, k), kTrajectory, k);
      a.onCommand(command(s, k), kController, k);
    }
  }
  tr::JointState other_session = state(s, 2);
  other_session.session = 8;
  a.onJointState(other_session, kBridge, 10);
  a.finish();
  EXPECT_TRUE(a.complete()) << a.incompleteReason();
  const Csv csv = parse(out.str());
  ASSERT_EQ(csv.rows.size(), 5u);
  EXPECT_DOUBLE_EQ(csv.at(0, "q_d.0"), 0.0);
  EXPECT_GE(a.refused(), 2u);  // the robot of another name, the session after the end (or late)
}

TEST(RecordAssembler, RealTimeRowsGoOnForEveryBridgeStepAfterTheControllerStops) {
  // planar2 adaptive: with an estimator. The controller "dies" after step 39, the estimator after step 59,
  // the trajectory generator after step 79; the bridge goes on (STOPPING, then HOLD) to the end of its run.
  const svc::RecorderSetup s = makeSetup("planar2_adaptive_slotine_li.yaml", false, 0.2);  // 200 steps
  std::ostringstream out;
  svc::RecordAssembler a(s, &out);
  for (std::int64_t k = 0; k < s.steps; ++k) {  // real time: no joint_state after the last step
    const std::uint8_t supervisor = k <= 40    ? tr::supervisor::kActive
                                    : k <= 120 ? tr::supervisor::kStopping
                                               : tr::supervisor::kHold;
    tr::JointState js = state(s, k, supervisor);
    js.safety_reason =
        supervisor == tr::supervisor::kActive ? tr::reason::kNone : tr::reason::kCommandDeadlineMissed;
    js.tau_clamped = k == 150;
    a.onJointState(js, kBridge, k);
    if (k < 80) a.onSetpoint(setpoint(s, k), kTrajectory, k);
    if (k < 60) a.onEstimate(estimate(s, k), kEstimator, k);
    if (k < 40) a.onCommand(command(s, k, "controller", 100, k == 10), kController, k);
  }
  EXPECT_GT(a.rows(), 0u) << "complete rows are written while the run goes on";
  a.finish();
  const Csv csv = parse(out.str());
  ASSERT_EQ(csv.rows.size(), static_cast<std::size_t>(s.steps - 1))
      << "a row for every step with its next state";
  EXPECT_EQ(a.rows(), csv.rows.size());
  for (std::size_t k = 0; k < csv.rows.size(); ++k) {
    EXPECT_DOUBLE_EQ(csv.at(k, "t"), static_cast<double>(k) * s.period_s);
    EXPECT_DOUBLE_EQ(csv.at(k, "tau.0"), 2.0 + static_cast<double>(k)) << "tau of row k is joint_state k+1's";
    EXPECT_EQ(std::isnan(csv.at(k, "q_d.0")), k >= 80) << "row " << k;
    // The newest estimate up to step k: estimate min(k, 59).
    EXPECT_DOUBLE_EQ(csv.at(k, "phi_hat.0"), static_cast<double>(std::min<std::size_t>(k, 59)))
        << "row " << k;
    EXPECT_EQ(csv.at(k, "saturated"), (k == 10 || k == 149) ? 1.0 : 0.0) << "row " << k;
  }
  // The supervisor's transitions as the record shows them (row k: joint_state k+1's state).
  ASSERT_EQ(a.supervisorChanges().size(), 2u);
  EXPECT_EQ(a.supervisorChanges()[0].row, 40);
  EXPECT_EQ(a.supervisorChanges()[0].to, tr::supervisor::kStopping);
  EXPECT_EQ(a.supervisorChanges()[0].reason, tr::reason::kCommandDeadlineMissed);
  EXPECT_EQ(a.supervisorChanges()[1].row, 120);
  EXPECT_EQ(a.supervisorChanges()[1].to, tr::supervisor::kHold);
  // The summary is over the rows with a setpoint.
  EXPECT_EQ(a.summary().steps, csv.rows.size());
  EXPECT_TRUE(std::isfinite(a.summary().max_error));
  EXPECT_EQ(a.summary().saturated_steps, 2u);
}

TEST(RecordAssembler, TheWindowIsBoundedRowsLeaveItWhileTheRunGoesOn) {
  // Real time, nothing but joint_states (every service dead from the start): rows cannot complete, and leave
  // the window when newer steps need their slots. 100 000 steps through a window of 64.
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", false, 100.0);
  std::ostringstream out;
  svc::RecorderOptions options;
  options.window_steps = 64;
  options.chunk_rows = 100;
  svc::RecordAssembler a(s, &out, options);
  for (std::int64_t k = 0; k < s.steps; ++k) {
    a.onJointState(state(s, k), kBridge, k);
    ASSERT_GE(static_cast<std::int64_t>(a.rows()) + 64 + 100, k) << "rows held back at step " << k;
  }
  a.finish();
  EXPECT_EQ(a.rows(), static_cast<std::size_t>(s.steps - 1));
  EXPECT_EQ(parse(out.str()).rows.size(), a.rows());
}

TEST(RecordAssembler, ChunkedCsvIsTheSameTextAsOneChunkWithOneHeader) {
  const svc::RecorderSetup s = makeSetup("planar2_adaptive_slotine_li.yaml", true, 0.05);
  auto run = [&](std::size_t chunk_rows) {
    std::ostringstream out;
    svc::RecorderOptions options;
    options.chunk_rows = chunk_rows;
    svc::RecordAssembler a(s, &out, options);
    for (std::int64_t k = 0; k <= s.steps; ++k) {
      a.onJointState(state(s, k), kBridge, k);
      if (k < s.steps) {
        a.onSetpoint(setpoint(s, k), kTrajectory, k);
        a.onEstimate(estimate(s, k), kEstimator, k);
        a.onCommand(command(s, k), kController, k);
      }
    }
    a.finish();
    EXPECT_TRUE(a.complete()) << a.incompleteReason();
    return out.str();
  };
  const std::string one = run(100000), chunked = run(3);
  EXPECT_EQ(chunked, one);
  const Csv csv = parse(one);
  EXPECT_EQ(csv.rows.size(), 50u);
  EXPECT_EQ(csv.header.front(), "t");
  EXPECT_EQ(one.find("\nt,"), std::string::npos) << "a second header";
}

TEST(RecordAssembler, InputsArrivingBeforeTheirStateAndOutOfOrderAreKept) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", true, 0.01);
  std::ostringstream out;
  svc::RecordAssembler a(s, &out);
  // Everything but the joint_states first (newest step first), then the joint_states.
  for (std::int64_t k = s.steps - 1; k >= 0; --k) {
    a.onCommand(command(s, k), kController, 0);
    a.onSetpoint(setpoint(s, k), kTrajectory, 0);
  }
  EXPECT_EQ(a.rows(), 0u);
  for (std::int64_t k = 0; k <= s.steps; ++k) a.onJointState(state(s, k), kBridge, 1);
  EXPECT_TRUE(a.complete()) << a.incompleteReason();
  a.finish();
  EXPECT_EQ(parse(out.str()).rows.size(), 10u);
}

TEST(RecordAssembler, LockstepIncompleteNamesTheFirstMissingSample) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", true, 0.02);
  std::ostringstream out;
  svc::RecordAssembler a(s, &out);
  for (std::int64_t k = 0; k <= s.steps; ++k) {
    a.onJointState(state(s, k), kBridge, k);
    if (k < s.steps && k != 7) a.onSetpoint(setpoint(s, k), kTrajectory, k);
    if (k < s.steps) a.onCommand(command(s, k), kController, k);
  }
  EXPECT_EQ(a.rows(), 7u) << "rows 0..6; row 7 waits for its setpoint";
  a.finish();
  EXPECT_FALSE(a.complete());
  EXPECT_NE(a.incompleteReason().find("first missing sample: setpoint 7"), std::string::npos)
      << a.incompleteReason();
}

TEST(RecordAssembler, TheStrongestConfiguredControllerCounts) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", true, 0.003);
  std::ostringstream out;
  svc::RecorderOptions options;
  options.controllers = {"controller", "controller-standby-1"};
  svc::RecordAssembler a(s, &out, options);
  for (std::int64_t k = 0; k <= s.steps; ++k) {
    a.onJointState(state(s, k), kBridge, k);
    if (k >= s.steps) continue;
    a.onSetpoint(setpoint(s, k), kTrajectory, k);
    // Step 1: the standby (weaker) says saturated, the strong one not: not saturated. A rogue id: refused.
    a.onCommand(command(s, k, "intruder", 1000, true), 77, k);
    if (k == 1) a.onCommand(command(s, k, "controller-standby-1", 50, true), 42, k);
    a.onCommand(command(s, k, "controller", 100, k == 2), kController, k);
  }
  a.finish();
  const Csv csv = parse(out.str());
  ASSERT_EQ(csv.rows.size(), 3u);
  EXPECT_EQ(csv.at(0, "saturated"), 0.0);
  EXPECT_EQ(csv.at(1, "saturated"), 0.0);
  EXPECT_EQ(csv.at(2, "saturated"), 1.0);
  EXPECT_NE(a.firstRefusal().find("\"intruder\""), std::string::npos) << a.firstRefusal();
}

// Issue 10 item 8: joint_state does not say which writer commanded, so the record follows what the bridge does:
// each controller id is bound to its first writer, and a second writer using that id (a rogue with the configured
// id and a higher strength, whose commands the bridge refuses) is refused, not recorded. Once the bound writer has
// been silent for the takeover time (a restarted controller), the new writer is recorded.
TEST(RecordAssembler, ASecondWriterOfARecordedControllerIdIsRefused) {
  const svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", false, 2.0);  // real time, 2000 steps
  std::ostringstream out;
  svc::RecorderOptions options;
  options.controllers = {"controller"};
  svc::RecordAssembler a(s, &out, options);
  constexpr std::uint64_t kRestarted = 43;
  for (std::int64_t k = 0; k <= s.steps; ++k) {
    const std::int64_t now = k * 1'000'000;
    a.onJointState(state(s, k), kBridge, now);
    if (k >= s.steps) continue;
    a.onSetpoint(setpoint(s, k), kTrajectory, now);
    // The rogue: the configured id, stronger, its commands say saturated; from step 1 on, before the real one.
    if (k >= 1 && k < 1000) a.onCommand(command(s, k, "controller", 1000, true), kRogue, now);
    if (k < 1000) a.onCommand(command(s, k, "controller", 100, false), kController, now);
    // Both stop at step 1000; a new writer with the id (a restarted controller; its commands say saturated)
    // appears at step 1600, 0.6 s later.
    if (k >= 1600) a.onCommand(command(s, k, "controller", 100, true), kRestarted, now);
  }
  a.finish();
  const Csv csv = parse(out.str());
  ASSERT_EQ(csv.rows.size(), 2000u);
  for (std::size_t k = 0; k < 1000; ++k)
    ASSERT_EQ(csv.at(k, "saturated"), 0.0) << "row " << k << ": the rogue's command was recorded";
  EXPECT_NE(a.firstRefusal().find("second writer"), std::string::npos) << a.firstRefusal();
  EXPECT_NE(a.firstRefusal().find("\"controller\""), std::string::npos) << a.firstRefusal();
  EXPECT_EQ(a.refused(), 999u);
  for (std::size_t k = 1600; k < 2000; ++k)
    ASSERT_EQ(csv.at(k, "saturated"), 1.0) << "row " << k << ": the restarted controller was not recorded";
}

TEST(RecordAssembler, RunBoundsAreCheckedAndNamed) {
  svc::RecorderSetup s = makeSetup("planar2_pd_gravity.yaml", false, 1.0);
  EXPECT_EQ(svc::checkRunBounds(s, "--duration 1"), "");
  s.steps = 0;
  EXPECT_NE(svc::checkRunBounds(s, "--duration 0.0001").find("expected at least 1 step"), std::string::npos);
  s.steps = svc::kMaxRunSteps + 1;
  const std::string too_long = svc::checkRunBounds(s, "duration_s 1e9 s");
  EXPECT_NE(too_long.find("duration_s 1e9 s"), std::string::npos) << too_long;
  EXPECT_NE(too_long.find("at most 10000000 steps"), std::string::npos) << too_long;
  EXPECT_THROW(svc::RecordAssembler(s, nullptr), std::invalid_argument);
  s.steps = 2'000'000;
  s.robot_config.rate_hz = 1e6;  // 2 s at 1 MHz: within the steps, beyond the real-time rate
  EXPECT_NE(svc::checkRunBounds(s, "--duration 2").find("expected at most 10000 Hz"), std::string::npos);
  s.mode = tr::Mode::kLockstep;
  EXPECT_EQ(svc::checkRunBounds(s, "--duration 2"), "");
}

}  // namespace
