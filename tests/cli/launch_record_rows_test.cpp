// The row count `rmc launch` reports (issue 10 item 17): it logged "run record: run.csv (7482 rows)" and then the
// recorder's "status EXITED: recorded 0 rows". A short launch over Cyclone DDS on the loopback interface, once in
// lockstep and once in real time; the number in the "run record" line, the number in the recorder's EXITED status
// and the CSV's data rows must be one number (lockstep: the run's steps).
//   DDS domains 185 (lockstep) and 186 (real time): tests/transport/README.md leaves them unused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;
using rmc::test::CommandResult;
using rmc::test::runCommand;

const std::string kRmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
const std::string kScenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/planar2_pd_gravity.yaml";

struct Mode {
  const char* name;
  const char* flag;
  int domain;
  double duration_s;
};

// The number in the first match of `pattern` (one group) in `text`, -1 when it does not occur.
long long numberAfter(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) return -1;
  return std::stoll(m[1].str());
}

long long csvDataRows(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return -1;
  long long lines = 0;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ++lines;
  return lines - 1;   // the header
}

class LaunchRecordRows : public ::testing::TestWithParam<Mode> {};

TEST_P(LaunchRecordRows, TheRunRecordLineTheRecorderStatusAndTheCsvAgree) {
  const Mode& mode = GetParam();
  const fs::path dir = fs::path(::testing::TempDir()) / ("rmc_launch_record_rows_" + std::string(mode.name) + "_" +
                                                         std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path csv = dir / "run.csv";
  const std::string command = kRmc + " launch " + kScenario + " " + mode.flag + " --dds cyclonedds --loopback --domain " +
                              std::to_string(mode.domain) + " --set duration_s=" + std::to_string(mode.duration_s) +
                              " --timeout 120 --out " + csv.string() + " 2>&1";
  const CommandResult r = runCommand(command);
  ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.out;
  const long long logged = numberAfter(r.out, "run record: [^\\n]* \\(([0-9]+) rows\\)");
  const long long status = numberAfter(r.out, "status EXITED: recorded ([0-9]+) rows");
  const long long rows = csvDataRows(csv);
  ASSERT_GE(logged, 0) << "no \"run record: ... (N rows)\" line:\n" << r.out;
  ASSERT_GE(status, 0) << "no \"status EXITED: recorded N rows\" line:\n" << r.out;
  EXPECT_GT(rows, 0) << csv;
  EXPECT_EQ(logged, rows) << "the run record line against the CSV's data rows:\n" << r.out;
  EXPECT_EQ(status, rows) << "the recorder's EXITED status against the CSV's data rows:\n" << r.out;
  if (std::string(mode.name) == "lockstep") {   // every step is a row (planar2_pd_gravity: 1 kHz)
    EXPECT_EQ(rows, static_cast<long long>(mode.duration_s * 1000 + 0.5)) << r.out;
  }
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Modes, LaunchRecordRows,
                         ::testing::Values(Mode{"lockstep", "--lockstep", 185, 0.5}, Mode{"realtime", "--realtime", 186, 1.0}),
                         [](const ::testing::TestParamInfo<Mode>& p) { return std::string(p.param.name); });

}  // namespace
