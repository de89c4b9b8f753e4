// `rmc dynamics` as a user runs it: JSON lines in, JSON lines out, errors per line.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "rmc/dynamics.hpp"
#include "run_command.hpp"

namespace {

using nlohmann::json;

using Result = rmc::test::CommandResult;

Result run(const std::string& arguments, const std::string& input) {
  // One input file per test: ctest runs the tests of this binary in parallel.
  const std::string input_path = ::testing::TempDir() + "rmc_cli_" +
                                 ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".jsonl";
  std::ofstream(input_path) << input;
  const std::string command =
      std::string(RMC_BINARY_DIR) + "/bin/rmc " + arguments + " < " + input_path + " 2>/dev/null";
  return rmc::test::runCommand(command);
}

std::vector<json> lines(const std::string& text) {
  std::vector<json> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) out.push_back(json::parse(line));
  return out;
}

const std::string kPanda = std::string(RMC_SOURCE_DIR) + "/config/robots/panda.urdf";

TEST(DynamicsCli, OutputsEveryQuantityMatchingTheLibrary) {
  const Result r = run("dynamics --urdf " + kPanda,
                       R"({"q":[0.1,-0.5,0.3,-2,0.2,1.5,0.7],"qd":[0.5,-0.4,0.3,-0.2,0.1,0.6,-0.7],)"
                       R"("qdd":[1,-1,0.5,0.2,-0.3,0.4,0.9]})"
                       "\n");
  ASSERT_EQ(r.exit_code, 0);
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 1u);
  for (const char* key : {"tau", "nle", "g", "M", "C", "Mdot", "qdd_fd", "Y", "phi", "kinetic_energy",
                          "potential_energy"}) {
    EXPECT_TRUE(out[0].contains(key)) << key;
  }
  // Independent values (KDL, see tests/support) for this state.
  const std::vector<double> tau_kdl{1.43490817266, -13.7868636844, -3.37001365956, 22.5899566558,
                                    0.853753313242, 2.22386096894, -0.00458969059363};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(out[0]["tau"][i].get<double>(), tau_kdl[static_cast<std::size_t>(i)], 1e-9);
  EXPECT_EQ(out[0]["M"].size(), 7u);
  EXPECT_EQ(out[0]["M"][0].size(), 7u);
  EXPECT_EQ(out[0]["Y"].size(), 7u);
  EXPECT_EQ(out[0]["Y"][0].size(), 70u);
  EXPECT_EQ(out[0]["phi"].size(), 70u);
  // Y phi == tau, and qdd_fd == qdd (tau defaults to the computed torque).
  for (int i = 0; i < 7; ++i) {
    double y_phi = 0.0;
    for (int k = 0; k < 70; ++k) y_phi += out[0]["Y"][i][k].get<double>() * out[0]["phi"][k].get<double>();
    EXPECT_NEAR(y_phi, out[0]["tau"][i].get<double>(), 1e-10);
  }
  const std::vector<double> qdd{1, -1, 0.5, 0.2, -0.3, 0.4, 0.9};
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(out[0]["qdd_fd"][i].get<double>(), qdd[static_cast<std::size_t>(i)], 1e-10);
}

TEST(DynamicsCli, NumbersRoundTripAtFullPrecision) {
  const Result r = run("dynamics --urdf " + kPanda, R"({"q":[0.1,0.2,0.3,-1,0.5,1,0.7],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]})" "\n");
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 1u);
  const rmc::dynamics::Model model = rmc::dynamics::buildModelFromUrdfFile(kPanda);
  rmc::dynamics::Data data(model);
  Eigen::VectorXd q(7);
  q << 0.1, 0.2, 0.3, -1, 0.5, 1, 0.7;
  const Eigen::VectorXd g = rmc::dynamics::computeGravity(model, data, q);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(out[0]["g"][i].get<double>(), g[i]) << i;   // bit-exact
}

TEST(DynamicsCli, OptionalReferenceAndTorqueInputs) {
  const Result r = run("dynamics --urdf " + kPanda,
                       R"({"q":[0,0,0,-1,0,1,0],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0],"tau":[0,0,0,0,0,0,0],)"
                       R"("qr_d":[1,0,0,0,0,0,0],"qr_dd":[0,0,0,0,0,0,0]})"
                       "\n");
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 1u);
  // tau = 0 means free fall: qdd_fd = -M^{-1} g, nonzero for the gravity-loaded joints.
  EXPECT_GT(std::abs(out[0]["qdd_fd"][1].get<double>()), 0.1);
}

TEST(DynamicsCli, BadLinesGetAnErrorAndTheToolGoesOn) {
  const Result r = run("dynamics --urdf " + kPanda,
                       "not json\n"
                       R"({"q":[0,0,0],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]})" "\n"
                       R"({"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]})" "\n"
                       R"({"q":[0,0,0,0,0,0,"a"],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]})" "\n"
                       R"({"q":[0,0,0,0,0,0,0],"qd":[0,0,0,0,0,0,0],"qdd":[0,0,0,0,0,0,0]})" "\n");
  ASSERT_EQ(r.exit_code, 0);
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_NE(out[0]["error"].get<std::string>().find("line 1"), std::string::npos);
  EXPECT_NE(out[1]["error"].get<std::string>().find("\"q\" has 3 entries, expected 7"), std::string::npos)
      << out[1]["error"];
  EXPECT_NE(out[2]["error"].get<std::string>().find("missing key \"q\""), std::string::npos);
  EXPECT_NE(out[3]["error"].get<std::string>().find("panda_joint7"), std::string::npos) << out[3]["error"];
  EXPECT_TRUE(out[4].contains("tau"));
}

TEST(DynamicsCli, InfoListsJointsLimitsAndPhi) {
  const Result r = run("dynamics --info --urdf " + kPanda, "");
  ASSERT_EQ(r.exit_code, 0);
  const json info = json::parse(r.out);
  ASSERT_EQ(info["joint_names"].size(), 7u);
  EXPECT_EQ(info["joint_names"][0], "panda_joint1");
  EXPECT_EQ(info["joints"][3]["lower"].get<double>(), -3.0718);
  EXPECT_EQ(info["joints"][0]["effort"].get<double>(), 87.0);
  EXPECT_EQ(info["phi"].size(), 70u);
}

TEST(DynamicsCli, InfoPrintsTheSafetyController) {
  const Result r = run("dynamics --info --urdf " + kPanda, "");
  ASSERT_EQ(r.exit_code, 0);
  const json info = json::parse(r.out);
  const json& safety = info["joints"][3]["safety_controller"];
  ASSERT_TRUE(safety.is_object()) << info["joints"][3];
  EXPECT_EQ(safety["soft_lower_limit"].get<double>(), -3.0718);
  EXPECT_EQ(safety["soft_upper_limit"].get<double>(), -0.0698);
  EXPECT_EQ(safety["k_position"].get<double>(), 100.0);
  EXPECT_EQ(safety["k_velocity"].get<double>(), 40.0);
  // A robot without one prints null.
  const Result ur5 =
      run("dynamics --info --urdf " + std::string(RMC_SOURCE_DIR) + "/config/robots/ur5.urdf", "");
  ASSERT_EQ(ur5.exit_code, 0);
  EXPECT_TRUE(json::parse(ur5.out)["joints"][0]["safety_controller"].is_null());
}

TEST(DynamicsCli, InvalidNumberInTheUrdfExitsWithTheLoadersMessageOnStderr) {
  std::ifstream panda(kPanda);
  std::string xml((std::istreambuf_iterator<char>(panda)), std::istreambuf_iterator<char>());
  const std::string mass = "<mass value=\"3.228604\" />";
  xml.replace(xml.find(mass), mass.size(), "<mass value=\"NaN\" />");
  const std::string path = ::testing::TempDir() + "rmc_cli_nan_mass.urdf";
  std::ofstream(path) << xml;
  const std::string err_path = ::testing::TempDir() + "rmc_cli_nan_mass.txt";
  const Result r = rmc::test::runCommand(std::string(RMC_BINARY_DIR) + "/bin/rmc dynamics --info --urdf " +
                                         path + " 2>" + err_path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.out, "");
  std::ifstream err_file(err_path);
  const std::string err((std::istreambuf_iterator<char>(err_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find(path), std::string::npos) << err;
  EXPECT_NE(err.find("link 'panda_link3'"), std::string::npos) << err;
  EXPECT_NE(err.find("<mass value=\"NaN\">"), std::string::npos) << err;
}

TEST(DynamicsCli, BaseAndTipRestrictTheChain) {
  const Result r = run("dynamics --info --urdf " + kPanda + " --base panda_link3 --tip panda_link7", "");
  ASSERT_EQ(r.exit_code, 0);
  const json info = json::parse(r.out);
  ASSERT_EQ(info["dof"].get<int>(), 4);
  EXPECT_EQ(info["joint_names"][0], "panda_joint4");
}

// Issue 10, item 11: the loader's warnings (planar2: unknown effort and velocity limits; puma560: unknown
// limits and the triangle inequality of link 3) go to stderr; stdout carries only the JSON lines.
TEST(DynamicsCli, StdoutIsOnlyJsonLinesWhenTheLoaderWarns) {
  for (const std::string robot : {"planar2", "puma560"}) {
    const std::string urdf = std::string(RMC_SOURCE_DIR) + "/config/robots/" + robot + ".urdf";
    const rmc::dynamics::Model model = rmc::dynamics::buildModelFromUrdfFile(urdf);
    ASSERT_FALSE(model.warnings.empty()) << robot << " no longer has loader warnings: pick another robot";
    std::string vector = "[";
    for (int i = 0; i < model.dof(); ++i) vector += std::string(i ? "," : "") + "0";
    vector += "]";
    const std::string state = R"({"q":)" + vector + R"(,"qd":)" + vector + R"(,"qdd":)" + vector + "}";
    const std::string input_path = ::testing::TempDir() + "rmc_cli_stdout_" + robot + ".jsonl";
    const std::string stderr_path = ::testing::TempDir() + "rmc_cli_stderr_" + robot + ".txt";
    std::ofstream(input_path) << state << "\n" << state << "\n";
    for (const std::string& arguments :
         {std::string("dynamics --urdf ") + urdf, "dynamics --info --urdf " + urdf}) {
      const Result r = rmc::test::runCommand(std::string(RMC_BINARY_DIR) + "/bin/rmc " + arguments + " < " +
                                             input_path + " 2>" + stderr_path);
      ASSERT_EQ(r.exit_code, 0) << arguments;
      std::istringstream out(r.out);
      std::string line;
      int count = 0;
      while (std::getline(out, line)) {
        ++count;
        EXPECT_TRUE(json::accept(line)) << robot << ": stdout line " << count << " is not JSON: " << line;
      }
      EXPECT_EQ(count, arguments.find("--info") == std::string::npos ? 2 : 1) << r.out;
      std::ifstream err_file(stderr_path);
      const std::string err((std::istreambuf_iterator<char>(err_file)), std::istreambuf_iterator<char>());
      EXPECT_NE(err.find(model.warnings.front()), std::string::npos) << "warnings belong on stderr:\n" << err;
    }
  }
}

TEST(DynamicsCli, BadUrdfExitsNonZero) {
  const std::string path = ::testing::TempDir() + "rmc_cli_bad.urdf";
  std::ofstream(path) << "<robot name='x'><link name='a'></robot>";
  const Result r = run("dynamics --urdf " + path, "");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
