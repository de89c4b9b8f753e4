// Refused flag values and clear messages of `rmc launch`, `rmc topic` and `rmc safety` (issue 10, items 12,
// 14 and 16): every refused value exits 2 before anything starts, with a message naming the flag, what was
// given and what is expected. The launches carry --print, so nothing would start even if a value were
// accepted; nothing here opens a DDS participant (the `rmc safety` name is refused before its participant
// exists).
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;
using rmc::test::CommandResult;
using rmc::test::runCommand;

const std::string kRmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
const std::string kScenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/planar2_pd_gravity.yaml";

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
CommandResult rmc(const std::string& args) {
  return runCommand(kRmc + " " + args + " 2>&1");
}
CommandResult launch(const std::string& args) {
  return rmc("launch " + kScenario + " --loopback --print " +
             (contains(args, "--domain") ? "" : "--domain 89 ") + args);
}

TEST(LaunchFlags, AValidLaunchPrintsItsPlan) {
  const CommandResult r = launch("--lockstep --standby 15 --timeout 5 --start-order controller,bridge");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, "controller-standby-15:")) << r.out;
  EXPECT_TRUE(contains(r.out, "--name controller-standby-15 --strength 0")) << r.out;
  EXPECT_TRUE(contains(r.out, "--name controller-standby-5 --strength 10")) << r.out;
  EXPECT_TRUE(contains(r.out, "--name controller-standby-6 --strength 9")) << r.out;
}

struct Refusal {
  const char* flags;
  const char* message;
};

class LaunchRefuses : public ::testing::TestWithParam<Refusal> {};

TEST_P(LaunchRefuses, WithExitCode2AndAMessageNamingTheFlagTheValueAndTheRange) {
  const Refusal& c = GetParam();
  const CommandResult r = launch(c.flags);
  EXPECT_EQ(r.exit_code, 2) << c.flags << ":\n" << r.out;
  EXPECT_TRUE(contains(r.out, c.message)) << c.flags << ": expected \"" << c.message << "\" in:\n" << r.out;
  EXPECT_FALSE(contains(r.out, "bridge: /")) << "a plan was printed:\n" << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    Values,
    LaunchRefuses,
    ::testing::Values(
        Refusal{"--standby -1",
                "--standby: expected 0..15 extra controllers (the bridge binds at most 16 controller ids), "
                "got -1"},
        Refusal{"--standby 16", "--standby: expected 0..15"},
        Refusal{"--standby 1000", "got 1000"},
        Refusal{"--timeout 0", "--timeout: expected a finite number of seconds > 0, got 0"},
        Refusal{"--timeout inf", "--timeout: expected a finite number of seconds > 0, got inf"},
        Refusal{"--duration -1", "--duration: expected a finite number of seconds > 0, got -1"},
        Refusal{"--duration nan", "--duration: expected a finite number of seconds > 0, got nan"},
        Refusal{"--duration 0", "--duration: expected a finite number of seconds > 0, got 0"},
        Refusal{"--duration 0.0001", "is 0 steps: expected at least 1 step"},
        Refusal{"--start-delay -1", "--start-delay: expected seconds 0..60, got -1"},
        Refusal{"--domain 233",
                "--domain: expected a DDS domain id 0..232 (0..230 with --security), got 233"},
        Refusal{"--domain -1", "--domain: expected a DDS domain id 0..232 (0..230 with --security), got -1"},
        Refusal{"--start-order bridge,bridge",
                "--start-order: expected each service at most once, got bridge twice (bridge,bridge)"},
        Refusal{"--set duration_s=1e5",
                "duration_s"},  // the scenario loader may refuse it first, naming the key
        Refusal{"--duration 1e9", "expected at most 10000000 steps per run"},
        Refusal{"--set rate_hz=1e6 --duration 2",
                "rate_hz: 1e+06 Hz in real time: expected at most 10000 Hz"}));

TEST(LaunchFlags, EveryProblemIsReportedAtOnce) {
  const CommandResult r = launch("--standby -1 --timeout 0 --duration nan --start-order bridge,bridge");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  for (const char* flag : {"--standby:", "--timeout:", "--duration:", "--start-order:"})
    EXPECT_TRUE(contains(r.out, flag)) << flag << "\n" << r.out;
}

TEST(LaunchFlags, LockstepAtAHighRateIsWithinTheBounds) {
  // Lockstep has no real-time rate limit: 2 s at 1 MHz is 2 000 000 steps, within the bound of the run.
  const CommandResult r = launch("--lockstep --set rate_hz=1e6 --duration 2");
  EXPECT_EQ(r.exit_code, 0) << r.out;
}

TEST(LaunchFlags, AManifestThatDoesNotExistOrIsADirectoryIsNamed) {
  CommandResult r = rmc("launch --manifest /nonexistent/manifest.yaml --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(
      contains(r.out, "--manifest: /nonexistent/manifest.yaml: no such file (expected a deployment manifest"))
      << r.out;
  const std::string directory = std::string(RMC_SOURCE_DIR) + "/deploy/manifests";
  r = rmc("launch --manifest " + directory + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "--manifest: " + directory + " is a directory, expected a manifest file"))
      << r.out;
  EXPECT_FALSE(contains(r.out, "File is actually a directory")) << r.out;
}

TEST(CliMessages, AnUnknownSubcommandIsNamedWithTheChoices) {
  CommandResult r = rmc("topic bogus");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc topic: unknown subcommand \"bogus\", expected list, echo or hz")) << r.out;
  r = rmc("topic");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc topic: a subcommand is required: list, echo or hz")) << r.out;
}

TEST(CliMessages, SafetyRefusesARobotNameThatCannotBeATopicName) {
  const CommandResult r = rmc("safety stop --robot 'pa nda' --loopback --domain 89");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc safety: --robot: expected only [A-Za-z0-9_-], got \"pa nda\"")) << r.out;
  EXPECT_FALSE(contains(r.out, "Bad Parameter")) << r.out;
}

TEST(CliMessages, OperatorToolsRefuseADomainOutOfRange) {
  CommandResult r = rmc("safety stop --loopback --domain -1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "--domain: expected a DDS domain id 0..232, got -1")) << r.out;
  r = runCommand("RMC_DDS_DOMAIN=abc " + kRmc + " safety stop --loopback 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "RMC_DDS_DOMAIN: expected a DDS domain id 0..232, got \"abc\"")) << r.out;
}

}  // namespace
