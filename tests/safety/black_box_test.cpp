// The black box: the ring of the last seconds before a protective stop, written as CSV off the control
// thread, named in the safety event; in the closed loop of `rmc sim` with a real stop.
#include "rmc/safety/black_box.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

namespace {

namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;
using rmc::safety::BlackBox;
using rmc::safety::BlackBoxConfig;
using rmc::safety::BlackBoxSample;

std::string freshDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "rmc_black_box_" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t column(const std::string& name) const {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  }
};

Csv readCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::istringstream s(text);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    return cells;
  };
  if (std::getline(in, line)) csv.header = split(line);
  while (std::getline(in, line)) csv.rows.push_back(split(line));
  return csv;
}

// A synthetic cycle k: q.i = k + i / 10, state as given.
void record(BlackBox& box, long k, std::uint8_t st, Eigen::VectorXd& q) {
  for (Eigen::Index i = 0; i < q.size(); ++i) q[i] = static_cast<double>(k) + 0.1 * static_cast<double>(i);
  BlackBoxSample s;
  s.t = static_cast<double>(k) * 1e-3;
  s.step = k;
  s.state = st;
  s.reason = st == state::kActive ? reason::kNone : reason::kCollision;
  s.q = &q;
  s.qd = &q;
  s.tau = &q;
  box.record(s);
}

TEST(BlackBox, DumpHoldsTheSecondsBeforeTheTriggerAndTheStopOldestFirst) {
  BlackBoxConfig config;
  config.directory = freshDir("ring");
  config.prefix = "box";
  config.pre_s = 0.1;    // 100 cycles at 1 kHz
  config.post_s = 0.05;  // at most 50 after the trigger
  BlackBox box(2, config);
  EXPECT_EQ(box.capacity(), 151);
  Eigen::VectorXd q(2);
  for (long k = 0; k < 1000; ++k) record(box, k, state::kActive, q);  // the ring wraps many times
  char path[512];
  ASSERT_TRUE(box.trigger(1000, reason::kCollision, path, sizeof path));
  EXPECT_EQ(std::string(path), config.directory + "/box_1000_COLLISION.csv");
  for (long k = 1000; k < 1020; ++k) record(box, k, state::kStopping, q);
  // A second trigger while the stop is still being recorded joins the same dump.
  char again[512];
  ASSERT_TRUE(box.trigger(1010, reason::kStopTimeout, again, sizeof again));
  EXPECT_EQ(std::string(again), std::string(path));
  EXPECT_FALSE(box.writePending());    // nothing complete yet
  record(box, 1020, state::kHold, q);  // the stop is over: the dump is complete
  record(box, 1021, state::kHold, q);  // (recorded into the fresh ring)
  EXPECT_EQ(box.recorded(), 1);
  std::string error;
  ASSERT_TRUE(box.writePending(&error)) << error;
  EXPECT_EQ(box.dumpsWritten(), 1);
  EXPECT_EQ(box.lastFile(), std::string(path));
  const Csv csv = readCsv(path);
  ASSERT_EQ(csv.header.size(), 4u + 7u * 2u);
  EXPECT_EQ(csv.header[0], "t");
  EXPECT_EQ(csv.header[2], "safety_state");
  EXPECT_EQ(csv.header[4], "q.0");
  EXPECT_EQ(csv.header.back(), "tau_ext.1");
  // The full ring: 151 cycles, 870 .. 1020, oldest first.
  ASSERT_EQ(csv.rows.size(), 151u);
  EXPECT_EQ(csv.rows.front()[1], "870");
  EXPECT_EQ(csv.rows.back()[1], "1020");
  for (std::size_t j = 0; j < csv.rows.size(); ++j) {
    const long k = 870 + static_cast<long>(j);
    ASSERT_EQ(csv.rows[j][1], std::to_string(k));
    EXPECT_EQ(std::strtod(csv.rows[j][csv.column("q.1")].c_str(), nullptr), static_cast<double>(k) + 0.1);
    EXPECT_EQ(csv.rows[j][csv.column("safety_state")],
              k < 1000 ? "ACTIVE" : (k < 1020 ? "STOPPING" : "HOLD"));
    EXPECT_EQ(csv.rows[j][csv.column("command.0")], "nan");  // not given
  }
}

TEST(BlackBox, ALongStopEndsTheDumpAfterPostSeconds) {
  BlackBoxConfig config;
  config.directory = freshDir("post");
  config.pre_s = 0.01;
  config.post_s = 0.02;
  BlackBox box(1, config);
  Eigen::VectorXd q(1);
  for (long k = 0; k < 50; ++k) record(box, k, state::kActive, q);
  ASSERT_TRUE(box.trigger(50, reason::kCollision, nullptr, 0));
  for (long k = 50; k < 200; ++k) record(box, k, state::kStopping, q);  // never leaves STOPPING
  ASSERT_TRUE(box.writePending());
  const Csv csv = readCsv(box.lastFile());
  ASSERT_FALSE(csv.rows.empty());
  EXPECT_EQ(csv.rows.back()[1], "70");  // 20 cycles after the trigger
}

TEST(BlackBox, DisabledWithoutADirectoryAndBadDirectoriesAreErrors) {
  BlackBox off(3, {});
  EXPECT_FALSE(off.enabled());
  char path[64] = "unchanged";
  EXPECT_FALSE(off.trigger(1, reason::kCollision, path, sizeof path));
  EXPECT_STREQ(path, "unchanged");
  // A directory that cannot be created.
  const std::string file = freshDir("file");
  std::ofstream(file) << "x";
  BlackBoxConfig config;
  config.directory = file + "/sub";
  try {
    BlackBox bad(3, config);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(file + "/sub"), std::string::npos) << e.what();
  }
  config.directory = freshDir("period");
  config.period_s = 0.0;
  EXPECT_THROW(BlackBox(3, config), std::invalid_argument);
}

TEST(BlackBox, AWriteErrorNamesTheFileAndIsCounted) {
  BlackBoxConfig config;
  config.directory = freshDir("gone");
  config.pre_s = 0.01;
  BlackBox box(1, config);
  Eigen::VectorXd q(1);
  record(box, 0, state::kActive, q);
  char path[512];
  ASSERT_TRUE(box.trigger(1, reason::kEstop, path, sizeof path));
  box.complete();
  std::filesystem::remove_all(config.directory);  // the disk went away
  std::string error;
  EXPECT_FALSE(box.writePending(&error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_EQ(box.dumpsFailed(), 1);
  EXPECT_EQ(box.lastError(), error);
}

TEST(BlackBox, TheWriterThreadWritesCompletedDumps) {
  BlackBoxConfig config;
  config.directory = freshDir("thread");
  config.pre_s = 0.01;
  BlackBox box(2, config);
  box.startWriter();
  Eigen::VectorXd q(2);
  for (long k = 0; k < 30; ++k) record(box, k, state::kActive, q);
  char path[512];
  ASSERT_TRUE(box.trigger(30, reason::kPositionLimit, path, sizeof path));
  record(box, 30, state::kStopping, q);
  record(box, 31, state::kHold, q);
  // Liveness only (no timing claim): the writer gets it within a generous bound.
  for (int i = 0; i < 2000 && box.dumpsWritten() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  box.stopWriter();
  EXPECT_EQ(box.dumpsWritten(), 1);
  EXPECT_TRUE(std::filesystem::exists(path));
}

// In the closed loop: an operator stop during the pick-and-place demo; the event names the file, and the file
// holds the 2 s before the stop and the stop, with the values of the run record.
TEST(BlackBox, ClosedLoopStopIsRecordedAndNamedInTheEvent) {
  const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(
      std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pick_and_place.yaml", {{"duration_s=3"}, {}});
  BlackBoxConfig config;
  config.directory = freshDir("loop");
  config.prefix = "blackbox_panda";
  config.period_s = 1.0 / s.rate_hz;
  BlackBox box(7, config);
  rmc::sim::RunOptions run;
  run.black_box = &box;
  std::vector<rmc::safety::SupervisorEvent> events;
  run.hooks.before_cycle = [&](long k, rmc::safety::SafetySupervisor& supervisor) {
    rmc::safety::SupervisorEvent e;
    while (supervisor.popEvent(e)) events.push_back(e);
    if (k == 2500) supervisor.requestStop(k);
  };
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s, run);
  ASSERT_TRUE(box.writePending());
  const std::string file = config.directory + "/blackbox_panda_2500_OPERATOR_REQUEST.csv";
  EXPECT_EQ(box.lastFile(), file);
  bool named = false;
  for (const auto& e : events) {
    if (e.reason == reason::kOperatorRequest && e.to_state == state::kStopping) {
      named = std::string(e.detail.data()).find("black box: " + file) != std::string::npos;
    }
  }
  EXPECT_TRUE(named);
  const Csv csv = readCsv(file);
  ASSERT_GT(csv.rows.size(), 2000u);
  const long first = std::stol(csv.rows.front()[1]);
  const long last = std::stol(csv.rows.back()[1]);
  EXPECT_LE(first, 500);  // 2 s before the stop at step 2500
  EXPECT_EQ(csv.rows.back()[csv.column("safety_state")], "HOLD");
  EXPECT_EQ(csv.rows[csv.rows.size() - 2][csv.column("safety_state")], "STOPPING");
  for (const auto& row : csv.rows) {
    const auto k = static_cast<std::size_t>(std::stol(row[1]));
    for (int i = 0; i < 7; ++i) {
      ASSERT_EQ(std::strtod(row[csv.column("q." + std::to_string(i))].c_str(), nullptr), record.q[k][i]) << k;
      ASSERT_EQ(std::strtod(row[csv.column("tau_ext." + std::to_string(i))].c_str(), nullptr),
                record.tau_ext[k][i]);
    }
    ASSERT_EQ(row[csv.column("safety_reason")], rmc::safety::reasonName(record.safety_reason[k]));
  }
  EXPECT_GT(last, 2500);
}

}  // namespace
