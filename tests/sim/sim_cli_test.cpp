// `rmc sim` as a user runs it, and the example scenarios in config/scenarios/.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "rmc/control/scheme.hpp"
#include "rmc/sim/scenario.hpp"
#include "run_command.hpp"

namespace {

using Result = rmc::test::CommandResult;   // out: stdout, or stdout + stderr

Result run(const std::string& arguments, bool with_stderr = false) {
  const std::string command =
      std::string(RMC_BINARY_DIR) + "/bin/rmc " + arguments + (with_stderr ? " 2>&1" : " 2>/dev/null");
  return rmc::test::runCommand(command);
}

const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios";

std::string tempFile(const std::string& suffix) {
  return ::testing::TempDir() + "rmc_sim_" + ::testing::UnitTest::GetInstance()->current_test_info()->name() +
         suffix;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::size_t column(const std::string& name) const {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  }
};

Csv readCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::istringstream head(line);
  for (std::string cell; std::getline(head, cell, ',');) csv.header.push_back(cell);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) row.push_back(std::strtod(cell.c_str(), nullptr));
    csv.rows.push_back(row);
  }
  return csv;
}

TEST(SimCli, PdGravityOnPlanar2ConvergesAndWritesOneRowPerStep) {
  if (!rmc::control::findScheme("pd_gravity")) GTEST_SKIP() << "pd_gravity is not registered yet";
  const std::string csv_path = tempFile(".csv");
  std::filesystem::remove(csv_path);
  const Result r = run("sim " + kScenarios +
                       "/planar2_pd_gravity.yaml --set duration_s=2.5 --set rate_hz=400 --out " + csv_path);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("tracking error"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + csv_path), std::string::npos) << r.out;
  const Csv csv = readCsv(csv_path);
  ASSERT_EQ(csv.rows.size(), 1000u);  // duration_s * rate_hz
  for (const char* name :
       {"t", "q.0", "q.1", "qd.1", "q_d.0", "qd_d.1", "qdd_d.0", "tau.1", "V", "epsilon", "saturated"}) {
    EXPECT_LT(csv.column(name), csv.header.size()) << name;
  }
  EXPECT_EQ(csv.header.front(), "t");
  // The safety columns come after saturated (the last column before them).
  EXPECT_EQ(csv.column("safety_state"), csv.column("saturated") + 1);
  EXPECT_EQ(csv.header.back(), "tau_ext.1");
  for (const auto& row : csv.rows) ASSERT_EQ(row.size(), csv.header.size());
  EXPECT_DOUBLE_EQ(csv.rows[1][0] - csv.rows[0][0], 1.0 / 400.0);
  // Convergence to the hold target: the error falls by more than 1000x and the arm comes to rest.
  auto error = [&](const std::vector<double>& row) {
    return std::hypot(row[csv.column("q_d.0")] - row[csv.column("q.0")],
                      row[csv.column("q_d.1")] - row[csv.column("q.1")]);
  };
  const double initial = error(csv.rows.front()), final = error(csv.rows.back());
  EXPECT_GT(initial, 0.5);
  EXPECT_LT(final, 1e-3 * initial);
  EXPECT_LT(std::abs(csv.rows.back()[csv.column("qd.0")]) + std::abs(csv.rows.back()[csv.column("qd.1")]),
            1e-3);
}

TEST(SimCli, WithoutOutPrintsTheSummaryOnly) {
  if (!rmc::control::findScheme("pd_gravity")) GTEST_SKIP() << "pd_gravity is not registered yet";
  const Result r =
      run("sim --set duration_s=0.05 " + kScenarios + "/planar2_pd_gravity.yaml");  // --set before the file
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("scheme pd_gravity"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("50 steps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("saturated steps"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("wrote"), std::string::npos) << r.out;
}

TEST(SimCli, BadValuesExitNonZeroWithEveryErrorOnStderr) {
  const std::string scenario = kScenarios + "/planar2_pd_gravity.yaml";
  const Result r = run(
      "sim " + scenario + " --set plant.payload.mass=heavy --set duration_s=-2 --set controller.scheme=nope" +
          " --set plant.initial_q=[1,2,3]",
      true);
  EXPECT_EQ(r.exit_code, 2);
  for (const char* e :
       {"plant.payload.mass: expected a number >= 0 and <= 1000, got \"heavy\"",
        "duration_s: expected a number > 0 and <= 1e+06, got \"-2\"", "controller.scheme: unknown scheme \"nope\"",
        "plant.initial_q: expected a number >= -1000 and <= 1000 or a list of 2 numbers"}) {
    EXPECT_NE(r.out.find(e), std::string::npos) << e << "\nin:\n" << r.out;
  }
  const Result missing = run("sim " + kScenarios + "/no_such_scenario.yaml", true);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.out.find("cannot open the scenario file"), std::string::npos) << missing.out;
}

TEST(SimCli, ListSchemesPrintsOneTableRowPerRegisteredScheme) {
  const Result r =
      run("sim --list-schemes --robot " + std::string(RMC_SOURCE_DIR) + "/config/robots/planar2.urdf");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("| scheme | title | equations | gains |", 0), 0u) << r.out.substr(0, 200);
  for (const rmc::control::SchemeDefinition& s : rmc::control::schemes()) {
    EXPECT_NE(r.out.find("| `" + s.id + "` | "), std::string::npos) << s.id;
    EXPECT_NE(r.out.find("#### `" + s.id + "`"), std::string::npos) << s.id;
    for (const auto& p : s.parameters.specs())
      EXPECT_NE(r.out.find("| `" + p.name + "` |"), std::string::npos);
  }
}

// Cells as text (the safety columns are names).
std::vector<std::vector<std::string>> readCells(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::istringstream s(line);
    for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

std::size_t columnOf(const std::vector<std::string>& header, const std::string& name) {
  return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
}

// Issue 13 part 2, as a user runs it: a 30 N m push on panda_joint2 during a computed-torque motion, collision
// threshold 10 N m.
TEST(SimCli, ACollisionStopsTheRobotAndTheRecordSaysWhy) {
  const std::string csv_path = tempFile(".csv");
  const Result r = run("sim " + kScenarios +
                       "/panda_computed_torque.yaml --set safety.collision.threshold=10 --set "
                       "'plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]' --set plant.disturbance_start_s=1 --out " +
                       csv_path);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("safety: STOPPING at t = 1.005 s (step 1005): COLLISION"), std::string::npos) << r.out;
  const auto rows = readCells(csv_path);
  ASSERT_EQ(rows.size(), 3001u);
  const auto& header = rows[0];
  const std::size_t state = columnOf(header, "safety_state"), why = columnOf(header, "safety_reason");
  ASSERT_LT(why, header.size());
  for (int i = 0; i < 7; ++i) EXPECT_LT(columnOf(header, "tau_ext." + std::to_string(i)), header.size());
  EXPECT_EQ(rows[1000][state], "ACTIVE");
  EXPECT_EQ(rows[1000][why], "NONE");
  EXPECT_EQ(rows[1 + 1005][state], "STOPPING");
  EXPECT_EQ(rows[1 + 1005][why], "COLLISION");
  EXPECT_GT(std::strtod(rows[1 + 1005][columnOf(header, "tau_ext.1")].c_str(), nullptr), 10.0);
  EXPECT_EQ(rows.back()[state], "HOLD");   // a collision needs an enable to resume
  EXPECT_EQ(rows.back()[why], "COLLISION");
  // The setpoint holds where the robot came to rest (q_d constant to the end).
  EXPECT_EQ(rows.back()[columnOf(header, "q_d.0")], rows[2500][columnOf(header, "q_d.0")]);
}

// Issue 13 part 3: a soft PD drives panda_joint4 towards its lower limit (-3.0718 rad); its target is beyond.
std::string limitScenario() {
  const std::string path = tempFile(".yaml");
  std::ofstream(path) << "robot: " << RMC_SOURCE_DIR << "/config/robots/panda.urdf\n"
                      << "duration_s: 2\nrate_hz: 1000\n"
                      << "plant:\n  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]\n"
                      << "trajectory:\n  hold:\n    target: [0, -0.785398, 0, -3.9, 0, 1.5708, 0.785398]\n"
                      << "controller:\n  scheme: pd_gravity\n  kp: [100, 100, 100, 20, 20, 20, 20]\n"
                      << "  kv: [20, 20, 20, 4, 2, 2, 2]\n";
  return path;
}

double lowest(const std::string& csv_path, const std::string& column) {
  const Csv csv = readCsv(csv_path);
  double low = 0.0;
  for (const auto& row : csv.rows) low = std::min(low, row[csv.column(column)]);
  return low;
}

TEST(SimCli, AJointDrivenTowardsItsLimitStopsBeforeIt) {
  const std::string scenario = limitScenario(), csv_path = tempFile(".csv");
  Result r = run("sim " + scenario + " --out " + csv_path);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("POSITION_LIMIT"), std::string::npos) << r.out;
  const double with_check = lowest(csv_path, "q.3");
  EXPECT_GE(with_check, -3.0718);
  // Without the braking-distance check the joint passes its limit before the beyond-the-limit check stops it.
  r = run("sim " + scenario + " --set safety.limits.braking_distance=false --out " + csv_path);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const double without_check = lowest(csv_path, "q.3");
  std::cout << "panda_joint4 towards -3.0718: lowest " << with_check << " rad with the braking-distance check, "
            << without_check << " rad without\n";
  EXPECT_LT(without_check, -3.0718);
}

TEST(SimCli, ListSafetyPrintsEveryKeyOfTheSection) {
  const Result r = run("sim --list-safety");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("| key | unit | shape | default | range | description |", 0), 0u) << r.out;
  for (const char* key : {"safety.collision.enabled", "safety.collision.threshold", "safety.collision.observer_gain",
                          "safety.max_tracking_error", "safety.limits.braking_distance", "safety.limits.margin",
                          "safety.limits.clamp_setpoints"}) {
    EXPECT_NE(r.out.find(std::string("| `") + key + "` |"), std::string::npos) << key;
  }
  EXPECT_NE(r.out.find("not checked"), std::string::npos);
}

TEST(SimCli, BlackBoxDirWritesTheSecondsBeforeAStop) {
  const std::string dir = ::testing::TempDir() + "rmc_sim_black_box";
  std::filesystem::remove_all(dir);
  const Result r = run("sim " + limitScenario() + " --black-box-dir " + dir);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("black box: 1 file in " + dir), std::string::npos) << r.out;
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_NE(entry.path().filename().string().find("_POSITION_LIMIT.csv"), std::string::npos) << entry.path();
    const auto rows = readCells(entry.path().string());
    ASSERT_GT(rows.size(), 100u);
    EXPECT_EQ(rows[0][2], "safety_state");
    EXPECT_EQ(rows[1][2], "ACTIVE");
    EXPECT_EQ(rows.back()[2], "HOLD");
  }
  EXPECT_EQ(files, 1);
}

TEST(SimCli, BadSafetyValuesExitNonZeroNamingTheKeyAndJoint) {
  const Result r = run("sim " + kScenarios + "/panda_computed_torque.yaml --set safety.collision.threshold=0 " +
                           "--set 'safety.max_tracking_error=[0.1, 0.1, 0.1, .inf, 0.1, 0.1, 0.1]'",
                       true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("safety.collision.threshold: 0 is out of range, expected > 0 [N m]"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("safety.max_tracking_error[3] (joint panda_joint4): inf is out of range"), std::string::npos)
      << r.out;
}

// Every example scenario loads (its scheme's gains validated against the scheme's schema); scenarios of
// schemes that are not registered yet are listed, not failed.
TEST(ExampleScenarios, AllLoadWithoutErrorAndCoverEverySchemeOnPlanar2AndPanda) {
  std::vector<std::string> not_registered;
  std::map<std::string, std::set<std::string>> robots_per_scheme;
  int loaded = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().filename().string();
    try {
      const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(entry.path().string());
      ++loaded;
      EXPECT_GT(s.steps(), 0) << name;
      const std::string robot = name.substr(0, name.find('_'));
      if (name == robot + "_" + s.scheme->id + ".yaml") robots_per_scheme[s.scheme->id].insert(robot);
    } catch (const rmc::sim::ScenarioError& e) {
      const auto& errors = e.errors();
      if (errors.size() == 1 && errors[0].find("controller.scheme: unknown scheme") == 0) {
        not_registered.push_back(name);
      } else {
        ADD_FAILURE() << name << ":\n" << e.what();
      }
    }
  }
  EXPECT_GE(loaded + static_cast<int>(not_registered.size()), 45);
  for (const rmc::control::SchemeDefinition& s : rmc::control::schemes()) {
    for (const char* robot : {"planar2", "panda", "puma560"}) {
      EXPECT_TRUE(robots_per_scheme[s.id].count(robot)) << "no loadable " << robot << "_" << s.id << ".yaml";
    }
  }
  if (!not_registered.empty()) {
    std::string list;
    for (const std::string& n : not_registered) list += " " + n;
    std::cout << "[ SKIPPED  ] scenarios of schemes not registered yet:" << list << "\n";
  }
}

}  // namespace
