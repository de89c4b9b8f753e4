// The run record CSV: column names and order, optional estimate columns, the safety columns, round-trip
// precision, and the summary.
#include "rmc/sim/run_record_csv.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "rmc/transport/messages.hpp"

namespace {

using rmc::sim::RunRecord;

// A synthetic record: n joints, `rows` steps, estimate members of the given sizes.
RunRecord makeRecord(int n, int rows, int phi = 0, int delta = 0, int d = 0) {
  RunRecord r;
  r.dof = n;
  for (int k = 0; k < rows; ++k) {
    r.t.push_back(k * 1e-3);
    r.q.push_back(Eigen::VectorXd::Constant(n, 0.1 * k));
    r.qd.push_back(Eigen::VectorXd::Constant(n, 1.0 / 3.0));
    r.q_d.push_back(Eigen::VectorXd::Constant(n, 1.0));
    r.qd_d.push_back(Eigen::VectorXd::Zero(n));
    r.qdd_d.push_back(Eigen::VectorXd::Zero(n));
    r.tau.push_back(Eigen::VectorXd::LinSpaced(n, -2.0, 2.0 + k));
    r.lyapunov.push_back(k == 0 ? std::numeric_limits<double>::quiet_NaN() : 0.1 + 0.2 * k);
    r.phi_hat.push_back(Eigen::VectorXd::Constant(phi, 7.0 + k));
    r.delta_hat.push_back(Eigen::VectorXd::Constant(delta, 5.0));
    r.d_hat.push_back(Eigen::VectorXd::Constant(d, -0.5));
    r.epsilon.push_back(delta ? 1e-300 : std::numeric_limits<double>::quiet_NaN());
    r.saturated.push_back(k % 2);
    // Supervised: ACTIVE, then a collision stop from step 3 on.
    r.safety_state.push_back(k < 3 ? rmc::transport::supervisor::kActive : rmc::transport::supervisor::kStopping);
    r.safety_reason.push_back(k < 3 ? rmc::transport::reason::kNone : rmc::transport::reason::kCollision);
    r.tau_ext.push_back(Eigen::VectorXd::Constant(n, 0.25 * k));
  }
  return r;
}

std::vector<std::vector<std::string>> parse(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream cell_stream(line);
    for (std::string cell; std::getline(cell_stream, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

TEST(RunRecordCsv, HeaderWithoutEstimatesHasTheFixedColumnsOnly) {
  const std::vector<std::string> header = rmc::sim::runRecordCsvHeader(makeRecord(2, 1));
  // The safety columns come last, so that every column before them keeps its position.
  const std::vector<std::string> expected{
      "t",     "q.0",     "q.1",       "qd.0",         "qd.1",          "q_d.0",    "q_d.1",   "qd_d.0",
      "qd_d.1", "qdd_d.0", "qdd_d.1",  "tau.0",        "tau.1",         "V",        "epsilon", "saturated",
      "safety_state", "safety_reason", "tau_ext.0", "tau_ext.1"};
  EXPECT_EQ(header, expected);
}

TEST(RunRecordCsv, EstimateColumnsAppearWithTheEstimatesSizes) {
  const std::vector<std::string> header = rmc::sim::runRecordCsvHeader(makeRecord(2, 1, 20, 3, 2));
  ASSERT_EQ(header.size(), 16u + 20u + 3u + 2u + 4u);
  EXPECT_EQ(header[13], "V");
  EXPECT_EQ(header[14], "phi_hat.0");
  EXPECT_EQ(header[33], "phi_hat.19");
  EXPECT_EQ(header[34], "delta_hat.0");
  EXPECT_EQ(header[36], "delta_hat.2");
  EXPECT_EQ(header[37], "epsilon");
  EXPECT_EQ(header[38], "d_hat.0");
  EXPECT_EQ(header[39], "d_hat.1");
  EXPECT_EQ(header[40], "saturated");
  EXPECT_EQ(header[41], "safety_state");
  EXPECT_EQ(header.back(), "tau_ext.1");
}

TEST(RunRecordCsv, OneRowPerStepAndNumbersReadBackBitExactly) {
  const RunRecord record = makeRecord(3, 25, 30, 3, 3);
  std::ostringstream out;
  rmc::sim::writeRunRecordCsv(out, record);
  const auto rows = parse(out.str());
  ASSERT_EQ(rows.size(), 26u);  // header + one row per control step
  const std::vector<std::string> header = rmc::sim::runRecordCsvHeader(record);
  auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  for (std::size_t k = 0; k < record.size(); ++k) {
    const auto& row = rows[k + 1];
    ASSERT_EQ(row.size(), header.size()) << "row " << k;
    EXPECT_EQ(std::strtod(row[column("t")].c_str(), nullptr), record.t[k]);
    EXPECT_EQ(std::strtod(row[column("q.2")].c_str(), nullptr), record.q[k][2]);
    EXPECT_EQ(std::strtod(row[column("qd.1")].c_str(), nullptr), 1.0 / 3.0);  // needs 17 significant digits
    EXPECT_EQ(std::strtod(row[column("tau.2")].c_str(), nullptr), record.tau[k][2]);
    EXPECT_EQ(std::strtod(row[column("phi_hat.29")].c_str(), nullptr), record.phi_hat[k][29]);
    EXPECT_EQ(std::strtod(row[column("epsilon")].c_str(), nullptr), 1e-300);
    EXPECT_EQ(std::strtod(row[column("d_hat.2")].c_str(), nullptr), -0.5);
    EXPECT_EQ(row[column("saturated")], k % 2 ? "1" : "0");
    EXPECT_EQ(row[column("safety_state")], k < 3 ? "ACTIVE" : "STOPPING");
    EXPECT_EQ(row[column("safety_reason")], k < 3 ? "NONE" : "COLLISION");
    EXPECT_EQ(std::strtod(row[column("tau_ext.2")].c_str(), nullptr), 0.25 * static_cast<double>(k));
    if (k == 0) {
      EXPECT_EQ(row[column("V")], "nan");
    } else {
      EXPECT_EQ(std::strtod(row[column("V")].c_str(), nullptr), record.lyapunov[k]);
    }
  }
}

TEST(RunRecordCsv, SchemesWithoutBoundEstimatesWriteNanEpsilon) {
  std::ostringstream out;
  rmc::sim::writeRunRecordCsv(out, makeRecord(1, 2));
  const auto rows = parse(out.str());
  const auto& header = rows[0];
  const auto epsilon = std::find(header.begin(), header.end(), "epsilon") - header.begin();
  EXPECT_EQ(rows[1][static_cast<std::size_t>(epsilon)], "nan");
}

TEST(RunRecordCsv, ARecordWithoutSafetyDataWritesUnknownAndNan) {
  RunRecord record = makeRecord(2, 2);
  record.safety_state.clear();
  record.safety_reason.clear();
  record.tau_ext.clear();
  std::ostringstream out;
  rmc::sim::writeRunRecordCsv(out, record);
  const auto rows = parse(out.str());
  ASSERT_EQ(rows[1].size(), rows[0].size());
  EXPECT_EQ(rows[1][rows[0].size() - 4], "UNKNOWN");
  EXPECT_EQ(rows[1][rows[0].size() - 3], "UNKNOWN");
  EXPECT_EQ(rows[1].back(), "nan");
}

TEST(RunRecordCsv, EveryStateAndReasonHasItsUpperCaseName) {
  namespace sv = rmc::transport::supervisor;
  namespace reason = rmc::transport::reason;
  EXPECT_STREQ(rmc::safety::stateName(sv::kInit), "INIT");
  EXPECT_STREQ(rmc::safety::stateName(sv::kHold), "HOLD");
  EXPECT_STREQ(rmc::safety::stateName(sv::kActive), "ACTIVE");
  EXPECT_STREQ(rmc::safety::stateName(sv::kStopping), "STOPPING");
  EXPECT_STREQ(rmc::safety::stateName(sv::kFault), "FAULT");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kNone), "NONE");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kCollision), "COLLISION");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kPositionLimit), "POSITION_LIMIT");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kVelocityLimit), "VELOCITY_LIMIT");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kTrackingError), "TRACKING_ERROR");
  EXPECT_STREQ(rmc::safety::reasonName(reason::kCommandDeadlineMissed), "COMMAND_DEADLINE_MISSED");
  // Every reason code up to the last one has a name (as the lower-case one of messages.cpp, upper case).
  for (std::uint16_t r = 0; r <= reason::kStopSpeedIncrease; ++r) {
    EXPECT_STRNE(rmc::safety::reasonName(r), "UNKNOWN") << r;
  }
}

TEST(RunRecordCsv, WritingToAnUnwritablePathThrows) {
  EXPECT_THROW(rmc::sim::writeRunRecordCsvFile("/nonexistent_folder/run.csv", makeRecord(1, 1)),
               std::runtime_error);
}

TEST(RunSummary, FinalMaxAndRmsTrackingErrorAndSaturationCount) {
  RunRecord record = makeRecord(2, 4);
  // e_k = q_d - q = (1 - 0.1 k) in both joints: |e_k| = sqrt(2) (1 - 0.1 k).
  const rmc::sim::RunSummary s = rmc::sim::summarizeRunRecord(record);
  EXPECT_EQ(s.steps, 4u);
  EXPECT_NEAR(s.final_error, std::sqrt(2.0) * 0.7, 1e-15);
  EXPECT_NEAR(s.max_error, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(s.rms_error, std::sqrt((2.0 * (1.0 + 0.81 + 0.64 + 0.49)) / 4.0), 1e-15);
  EXPECT_EQ(s.saturated_steps, 2u);
  EXPECT_EQ(s.max_abs_tau, 5.0);
  // A diverged run (NaN state) reports an infinite error rather than hiding it.
  record.q[2][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isinf(rmc::sim::summarizeRunRecord(record).max_error));
}

}  // namespace
