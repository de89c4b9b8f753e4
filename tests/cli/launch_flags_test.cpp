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

// `rmc goal`, `rmc switch`, `rmc payload set|clear` and `rmc record` check --robot as `rmc safety` and `rmc param`
// do (issue 10 item 16): before, each created its participant and its topic "rmc/pa nda/..." and printed the
// vendor's "Bad Parameter (-3)" (exit 1 or 2). Now: exit 2, the flag, the value and what is expected, and no
// participant (nothing else runs before the check that would need one).
TEST(CliMessages, GoalSwitchPayloadAndRecordRefuseARobotNameThatCannotBeATopicName) {
  const std::string out = ::testing::TempDir() + "rmc_cli_messages_" + std::to_string(getpid()) + ".mcap";
  const struct {
    const char* command;
    std::string args;
  } cases[] = {
      {"rmc goal", "goal --hold 0,0 --answer-timeout 0.5"},
      {"rmc switch", "switch pd_gravity --wait 0.5"},
      {"rmc payload set", "payload set --link panda_link8 --mass 1 --com 0,0,0.05 --wait 0.5"},
      {"rmc payload clear", "payload clear --wait 0.5"},
      {"rmc record", "record --out " + out + " --duration 0.5 --wait 0"},
  };
  for (const auto& c : cases) {
    const CommandResult r = rmc(c.args + " --robot 'pa nda' --loopback --domain 89");
    EXPECT_EQ(r.exit_code, 2) << c.args << ":\n" << r.out;
    EXPECT_TRUE(contains(r.out, std::string(c.command) + ": --robot: expected only [A-Za-z0-9_-], got \"pa nda\""))
        << c.args << ":\n" << r.out;
    EXPECT_FALSE(contains(r.out, "Bad Parameter")) << c.args << ":\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(out)) << "rmc record wrote " << out << " for a refused --robot";
  const CommandResult r = rmc("goal --hold 0,0 --robot " + std::string(65, 'r') + " --loopback --domain 89");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc goal: --robot: expected 1..64 characters of [A-Za-z0-9_-]")) << r.out;
}

// A required option or argument missing, a value outside its set or one that does not convert: CLI11's message
// and exit 2, the usage error of every rmc command (before: CLI11's own codes, 106 for `rmc replay` without its
// file and `rmc payload set` without --link, 105, 104).
TEST(CliMessages, UsageErrorsFoundByTheParserExit2WithItsMessage) {
  const struct {
    const char* args;
    const char* message;
  } cases[] = {
      {"replay", "file is required"},
      {"payload set --mass 1 --com 0,0,0", "--link is required"},
      {"payload set --link panda_link8 --com 0,0,0", "--mass is required"},
      {"param", "ACTION is required"},
      {"safety bogus", "REQUEST: bogus not in {enable,stop,estop,reset}"},
      {"goal --hold 0,0 --id abc", "Could not convert: --id = abc"},
      {"launch --standby abc", "Could not convert: --standby = abc"},
  };
  for (const auto& c : cases) {
    const CommandResult r = rmc(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ":\n" << r.out;
    EXPECT_TRUE(contains(r.out, c.message)) << c.args << ": expected \"" << c.message << "\" in:\n" << r.out;
  }
  // --help is not an error.
  const CommandResult help = rmc("replay --help");
  EXPECT_EQ(help.exit_code, 0) << help.out;
}

// A goal id given with --id is sent as given; 0 is refused by the trajectory generator, so rmc goal refuses it
// before sending (before: 0 silently became a clock-based id).
TEST(CliMessages, GoalRefusesId0) {
  const CommandResult r = rmc("goal --hold 0,0 --id 0 --loopback --domain 89");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc goal: --id: expected a goal id 1..4294967295")) << r.out;
  EXPECT_TRUE(contains(r.out, "got 0")) << r.out;
}

}  // namespace
