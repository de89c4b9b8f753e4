// `rmc launch --manifest M.yaml [--host H] --print`: every example manifest parses and yields the expected
// command lines; invalid manifests report every problem at once (file, key path, expected value); vendor
// combinations the DDS implementations cannot run (security across vendors, a Fast DDS discovery server with a
// Cyclone participant) are refused with exit code 2 before anything starts. Nothing here opens a DDS
// participant.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;
using rmc::test::CommandResult;
using rmc::test::runCommand;

const std::string kRmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
const std::string kManifests = std::string(RMC_SOURCE_DIR) + "/deploy/manifests/";
const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios/";

CommandResult launch(const std::string& args) { return runCommand(kRmc + " launch " + args + " 2>&1"); }

// The printed plan: instance -> command line (the text after "]: ").
std::map<std::string, std::string> commands(const std::string& printed) {
  std::map<std::string, std::string> result;
  std::istringstream in(printed);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto bracket = line.find(" [");
    const auto colon = line.find("]: ");
    if (bracket == std::string::npos || colon == std::string::npos) continue;
    result[line.substr(0, bracket)] = line.substr(colon + 3);
  }
  return result;
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

class TempManifest {
 public:
  explicit TempManifest(const std::string& text) {
    static int n = 0;
    path_ = (fs::temp_directory_path() / ("rmc-manifest-test-" + std::to_string(getpid()) + "-" +
                                          std::to_string(++n) + ".yaml")).string();
    std::ofstream(path_) << text;
  }
  ~TempManifest() { fs::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

TEST(LaunchManifest, EveryExampleManifestParsesAndPrintsACommandForEveryService) {
  int examples = 0;
  for (const auto& entry : fs::directory_iterator(kManifests)) {
    if (entry.path().extension() != ".yaml") continue;
    ++examples;
    const CommandResult r = launch("--manifest " + entry.path().string() + " --print");
    ASSERT_EQ(r.exit_code, 0) << entry.path() << ":\n" << r.out;
    const auto c = commands(r.out);
    for (const char* service : {"bridge", "trajectory", "estimator"})
      EXPECT_TRUE(c.count(service)) << entry.path() << ": no " << service << " command:\n" << r.out;
    bool controller = false;
    for (const auto& [instance, command] : c) controller |= contains(command, "/rmc-controller ");
    EXPECT_TRUE(controller) << entry.path() << ":\n" << r.out;
    EXPECT_TRUE(c.count("recorder")) << entry.path() << ":\n" << r.out;
  }
  EXPECT_GE(examples, 5) << "example manifests in " << kManifests;
}

TEST(LaunchManifest, OneHostRunsEverythingOnLoopbackWithMulticast) {
  const CommandResult r = launch("--manifest " + kManifests + "one_host.yaml --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto c = commands(r.out);
  ASSERT_EQ(c.size(), 5u) << r.out;
  for (const auto& [instance, command] : c) {
    EXPECT_TRUE(contains(command, kScenarios + "panda_pick_and_place.yaml")) << command;
    EXPECT_TRUE(contains(command, "--dds cyclonedds --domain 0 --realtime --loopback")) << command;
    EXPECT_FALSE(contains(command, "--peer")) << command;
    EXPECT_FALSE(contains(command, "--with-recorder")) << "real time: " << command;
    EXPECT_TRUE(contains(command, "--name " + instance)) << command;
  }
  EXPECT_TRUE(contains(c["bridge"], "/bin/rmc-bridge ")) << c["bridge"];
  EXPECT_TRUE(contains(c["bridge"], "--latency-out ")) << c["bridge"];
  EXPECT_TRUE(contains(c["controller"], "--strength 100")) << c["controller"];
  EXPECT_TRUE(contains(r.out, "controller [restart=on-failure max_restarts=3 restart_delay_ms=500]")) << r.out;
  EXPECT_TRUE(contains(r.out, "bridge [restart=never")) << r.out;
}

TEST(LaunchManifest, RobotAndWorkstationGetTheirOwnServicesWithUnicastPeers) {
  const CommandResult robot = launch("--manifest " + kManifests + "robot_workstation.yaml --host robot --print");
  ASSERT_EQ(robot.exit_code, 0) << robot.out;
  auto c = commands(robot.out);
  ASSERT_EQ(c.size(), 1u) << robot.out;   // the bridge only: no recorder, no status watcher (the bridge is here)
  ASSERT_TRUE(c.count("bridge")) << robot.out;
  EXPECT_TRUE(contains(c["bridge"], "--dds cyclonedds --domain 17 --realtime --peer 192.168.10.2 --peer 192.168.10.1 "
                                    "--interface 192.168.10.2 "))
      << c["bridge"];
  EXPECT_TRUE(c["bridge"].size() > 12 && c["bridge"].substr(c["bridge"].size() - 12) == "--driver sim") << c["bridge"];
  EXPECT_FALSE(contains(c["bridge"], "--loopback")) << c["bridge"];
  EXPECT_TRUE(contains(robot.out, "the run ends when the bridge exits")) << robot.out;

  const CommandResult ws = launch("--manifest " + kManifests + "robot_workstation.yaml --host workstation --print");
  ASSERT_EQ(ws.exit_code, 0) << ws.out;
  c = commands(ws.out);
  EXPECT_FALSE(c.count("bridge")) << ws.out;
  for (const char* instance : {"trajectory", "estimator", "controller", "recorder"}) {
    ASSERT_TRUE(c.count(instance)) << ws.out;
    EXPECT_TRUE(contains(c[instance], "--peer 192.168.10.2 --peer 192.168.10.1 --interface 192.168.10.1 ")) << c[instance];
  }
  EXPECT_TRUE(contains(ws.out, "the run ends when the bridge on host robot reports EXITED")) << ws.out;

  // Both hosts at once only with --print; to run, one host per launch.
  const CommandResult both = launch("--manifest " + kManifests + "robot_workstation.yaml --print");
  EXPECT_EQ(both.exit_code, 0) << both.out;
  EXPECT_TRUE(contains(both.out, "# host robot") && contains(both.out, "# host workstation")) << both.out;
  const CommandResult no_host = launch("--manifest " + kManifests + "robot_workstation.yaml");
  EXPECT_EQ(no_host.exit_code, 2) << no_host.out;
  EXPECT_TRUE(contains(no_host.out, "--host: required")) << no_host.out;
  EXPECT_FALSE(contains(no_host.out, "started")) << no_host.out;
  const CommandResult bad_host = launch("--manifest " + kManifests + "robot_workstation.yaml --host moon --print");
  EXPECT_EQ(bad_host.exit_code, 2) << bad_host.out;
  EXPECT_TRUE(contains(bad_host.out, "--host: expected one of the hosts")) << bad_host.out;
  EXPECT_TRUE(contains(bad_host.out, "robot, workstation")) << bad_host.out;
}

TEST(LaunchManifest, HotStandbyStartsTwoControllersWithTheirStrengths) {
  const CommandResult r = launch("--manifest " + kManifests + "hot_standby.yaml --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto c = commands(r.out);
  ASSERT_TRUE(c.count("controller-a") && c.count("controller-b")) << r.out;
  EXPECT_TRUE(contains(c["controller-a"], "--name controller-a --strength 100")) << c["controller-a"];
  EXPECT_TRUE(contains(c["controller-b"], "--name controller-b --strength 50")) << c["controller-b"];
  EXPECT_FALSE(c.count("controller")) << r.out;
}

TEST(LaunchManifest, DiscoveryServerVariantIsFastDdsOnlyAndStartsTheServerOnItsHost) {
  const CommandResult ws = launch("--manifest " + kManifests + "discovery_server.yaml --host workstation --print");
  ASSERT_EQ(ws.exit_code, 0) << ws.out;
  auto c = commands(ws.out);
  ASSERT_TRUE(c.count("discovery-server")) << ws.out;
  EXPECT_TRUE(contains(c["discovery-server"], "fast-discovery-server -i 0 -l 192.168.10.1 -p 11811")) << c["discovery-server"];
  for (const auto& [instance, command] : c) {
    if (instance == "discovery-server") continue;
    EXPECT_TRUE(contains(command, "--dds fastdds ")) << command;
    EXPECT_TRUE(contains(command, "--discovery-server 192.168.10.1:11811")) << command;
    EXPECT_FALSE(contains(command, "--peer")) << command;
  }
  const CommandResult robot = launch("--manifest " + kManifests + "discovery_server.yaml --host robot --print");
  ASSERT_EQ(robot.exit_code, 0) << robot.out;
  c = commands(robot.out);
  EXPECT_FALSE(c.count("discovery-server")) << robot.out;
  EXPECT_TRUE(contains(c["bridge"], "--discovery-server 192.168.10.1:11811")) << robot.out;
}

TEST(LaunchManifest, SecureVariantGivesEveryServiceItsEnclave) {
  const CommandResult r = launch("--manifest " + kManifests + "robot_workstation_secure.yaml --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto c = commands(r.out);
  for (const char* instance : {"bridge", "trajectory", "estimator", "controller", "recorder"})
    EXPECT_TRUE(contains(c[instance], std::string("--security --keystore /etc/rmc/keystore --enclave /rmc/") + instance))
        << instance << ": " << c[instance];
  // A host that watches a remote bridge without a recorder: the read-only observer identity.
  const TempManifest m("scenario: " + kScenarios + R"(planar2_pd_gravity.yaml
security: {enabled: true, keystore: /etc/rmc/keystore}
hosts: {robot: {address: 10.0.0.2}, ws: {address: 10.0.0.1}, spare: {address: 10.0.0.3}}
services:
  bridge: {host: robot}
  trajectory: {host: ws}
  controller: [{name: main, host: ws}, {name: standby, host: spare, strength: 10}]
  recorder: {host: ws}
)");
  const CommandResult spare = launch("--manifest " + m.path() + " --host spare --print");
  ASSERT_EQ(spare.exit_code, 0) << spare.out;
  c = commands(spare.out);
  EXPECT_TRUE(contains(c["status-watcher"], "--security --keystore /etc/rmc/keystore --enclave /rmc/observer"))
      << spare.out;
  EXPECT_TRUE(contains(c["standby"], "--enclave /rmc/controller --log-level info --name standby")) << spare.out;
}

TEST(LaunchManifest, LockstepExampleWaitsForTheRecorder) {
  const CommandResult r = launch("--manifest " + kManifests + "one_host_lockstep.yaml --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto c = commands(r.out);
  for (const auto& [instance, command] : c) {
    EXPECT_TRUE(contains(command, "--lockstep --loopback --with-recorder")) << command;
    EXPECT_FALSE(contains(command, "--latency-out")) << command;
  }
  EXPECT_TRUE(contains(c["trajectory"], "--dds fastdds")) << c["trajectory"];
  EXPECT_TRUE(contains(c["bridge"], "--dds cyclonedds")) << c["bridge"];
  // Command-line overrides the manifest allows: domain, overrides, duration.
  const CommandResult o = launch("--manifest " + kManifests + "one_host_lockstep.yaml --print --domain 231 "
                                 "--set duration_s=1 --duration 0.5");
  ASSERT_EQ(o.exit_code, 0) << o.out;
  c = commands(o.out);
  EXPECT_TRUE(contains(c["bridge"], "--set duration_s=1 ")) << c["bridge"];
  EXPECT_TRUE(contains(c["bridge"], "--domain 231 ")) << c["bridge"];
  EXPECT_TRUE(contains(c["bridge"], "--duration 0.5")) << c["bridge"];
}

TEST(LaunchManifest, InvalidManifestReportsEveryProblemAtOnce) {
  const TempManifest m(R"(scenario: no_such_scenario.yaml
mode: fast
domain: 300
colour: blue
discovery: {mode: broadcast}
hosts:
  robot: {address: 10.0.0.300}
  workstation: {address: 10.0.0.1, interface: eth0}
services:
  bridge: {host: robot, restart: sometimes, max_restarts: -1}
  trajectory: {host: workstation, colour: red}
  controller: {host: moon, strength: strong}
  recorder: {host: workstation, restart: always}
)");
  const CommandResult r = launch("--manifest " + m.path() + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  const std::string f = m.path() + ": ";
  for (const std::string& expected : {
           f + "scenario: expected an existing scenario file (relative to the manifest)",
           f + "mode: expected lockstep or realtime, got \"fast\"",
           f + "domain: expected an integer 0..232, got 300",
           f + "colour: unknown key, expected scenario, config,",
           f + "discovery.mode: expected multicast, unicast or server, got \"broadcast\"",
           f + "hosts.robot.address: expected an IPv4 address (a.b.c.d), got \"10.0.0.300\"",
           f + "hosts.workstation.interface: expected an IPv4 address (a.b.c.d), got \"eth0\"",
           f + "services.bridge.restart: expected never, on-failure or always, got \"sometimes\"",
           f + "services.bridge.max_restarts: expected an integer 0..1000000, got -1",
           f + "services.trajectory.colour: unknown key, expected host, dds, restart",
           f + "services.controller.host: expected one of the hosts (robot, workstation), got \"moon\"",
           f + "services.controller.strength: expected an integer 0..1000000, got \"strong\"",
           f + "services.recorder.restart: unknown key, expected host, dds or enclave",
       })
    EXPECT_TRUE(contains(r.out, expected)) << "missing: " << expected << "\nin:\n" << r.out;

  const TempManifest missing("mode: realtime\n");
  const CommandResult r2 = launch("--manifest " + missing.path() + " --print");
  EXPECT_EQ(r2.exit_code, 2) << r2.out;
  for (const char* key : {": scenario: required", ": hosts: required", ": services: required"})
    EXPECT_TRUE(contains(r2.out, missing.path() + key)) << key << "\n" << r2.out;
}

// Bounds of the work (issue 10, items 12-14): a run of a positive, finite duration, at most 16 controllers
// (the bridge binds 16 controller ids).
TEST(LaunchManifest, DurationMustBePositiveAndControllersAtMost16) {
  std::string text = "scenario: " + kScenarios +
                     "planar2_pd_gravity.yaml\nduration_s: 0\nhosts: {local: {address: "
                     "127.0.0.1}}\nservices:\n  bridge: {}\n  trajectory: {}\n  controller:\n";
  for (int i = 0; i < 17; ++i) text += "    - {name: c" + std::to_string(i) + "}\n";
  const TempManifest m(text);
  const CommandResult r = launch("--manifest " + m.path() + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, m.path() + ": duration_s: expected a finite number > 0, got \"0\"")) << r.out;
  EXPECT_TRUE(contains(r.out, m.path() +
                                  ": services.controller: expected at most 16 controllers (the bridge binds "
                                  "at most 16 controller ids), got 17"))
      << r.out;
  const TempManifest infinite("scenario: " + kScenarios +
                              "planar2_pd_gravity.yaml\nduration_s: .inf\n"
                              "hosts: {local: {address: 127.0.0.1}}\nservices: {bridge: {}, trajectory: {}, "
                              "controller: {}}\n");
  const CommandResult r2 = launch("--manifest " + infinite.path() + " --print");
  EXPECT_EQ(r2.exit_code, 2) << r2.out;
  EXPECT_TRUE(contains(r2.out, "duration_s: expected a finite number > 0, got \".inf\"")) << r2.out;
}

TEST(LaunchManifest, HostIsRequiredForServicesWhenThereAreSeveralHosts) {
  const TempManifest m("scenario: " + kScenarios + R"(planar2_pd_gravity.yaml
hosts: {a: {address: 10.0.0.1}, b: {address: 10.0.0.2}}
services:
  bridge: {host: a}
  trajectory: {}
  controller: [{name: c1, host: b}, {host: b}]
)");
  const CommandResult r = launch("--manifest " + m.path() + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, m.path() + ": services.trajectory.host: required: the manifest has more than one host"))
      << r.out;
  EXPECT_TRUE(contains(r.out, m.path() + ": services.controller[1].name: required when there are several controllers"))
      << r.out;
}

TEST(LaunchManifest, MissingEstimatorForASchemeThatNeedsOneIsAnError) {
  const TempManifest m("scenario: " + kScenarios + R"(planar2_adaptive_slotine_li.yaml
hosts: {local: {address: 127.0.0.1}}
services: {bridge: {}, trajectory: {}, controller: {}}
)");
  const CommandResult r = launch("--manifest " + m.path() + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, m.path() + ": services.estimator: required: the scenario's scheme has an estimation law"))
      << r.out;
}

TEST(LaunchManifest, FlagsTheManifestSetsAreRefusedOnTheCommandLine) {
  const CommandResult r = launch("--manifest " + kManifests + "one_host.yaml --dds fastdds --dds-bridge cyclonedds --lockstep");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "--dds: set by the manifest (key dds / services.<name>.dds)")) << r.out;
  EXPECT_TRUE(contains(r.out, "--dds-bridge: set by the manifest (key services.bridge.dds)")) << r.out;
  EXPECT_TRUE(contains(r.out, "--lockstep: set by the manifest (key mode)")) << r.out;
  EXPECT_FALSE(contains(r.out, "started")) << r.out;
}

// Security across vendors: the vendors' secure handshakes do not interoperate (../shared/design/dds-facts.md).
TEST(LaunchManifest, SecurityWithMixedVendorsIsRefusedBeforeAnythingStarts) {
  const TempManifest m("scenario: " + kScenarios + R"(planar2_pd_gravity.yaml
dds: cyclonedds
loopback: true
security: {enabled: true, keystore: /nonexistent/keystore}
hosts: {local: {address: 127.0.0.1}}
services:
  bridge: {dds: fastdds}
  trajectory: {}
  controller: {}
  recorder: {dds: fastdds}
)");
  for (const std::string& mode : {std::string(" --print"), std::string("")}) {
    const CommandResult r = launch("--manifest " + m.path() + mode);
    EXPECT_EQ(r.exit_code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, m.path() + ": DDS Security with more than one vendor (cyclonedds: trajectory, "
                                           "controller; fastdds: bridge, recorder): not supported"))
        << r.out;
    EXPECT_TRUE(contains(r.out, "dds-facts.md")) << r.out;
    EXPECT_FALSE(contains(r.out, "started")) << r.out;
  }
  // The same services on one vendor: accepted.
  const TempManifest ok("scenario: " + kScenarios + R"(planar2_pd_gravity.yaml
dds: fastdds
security: {enabled: true, keystore: /nonexistent/keystore}
hosts: {local: {address: 127.0.0.1}}
services: {bridge: {}, trajectory: {}, controller: {}, recorder: {}}
)");
  const CommandResult r = launch("--manifest " + ok.path() + " --print");
  EXPECT_EQ(r.exit_code, 0) << r.out;
}

TEST(LaunchManifest, DiscoveryServerWithACycloneServiceIsRefused) {
  const TempManifest m("scenario: " + kScenarios + R"(planar2_pd_gravity.yaml
dds: fastdds
discovery: {mode: server, server: {port: 11811}}
hosts: {local: {address: 127.0.0.1}}
services:
  bridge: {}
  trajectory: {dds: cyclonedds}
  controller: {}
)");
  const CommandResult r = launch("--manifest " + m.path() + " --print");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, m.path() + ": Fast DDS discovery server with Cyclone DDS participants (cyclonedds: "
                                         "trajectory): not supported"))
      << r.out;
}

// The classic flags (`rmc launch SCENARIO --security --dds X --dds-bridge Y`) get the same refusal.
TEST(LaunchManifest, ClassicLaunchRefusesSecurityAcrossVendorsAndDiscoveryServerWithCyclone) {
  const CommandResult help = runCommand(kRmc + " launch --help 2>&1");
  if (!contains(help.out, "--security") || !contains(help.out, "--discovery-server"))
    GTEST_SKIP() << "rmc launch has no --security / --discovery-server flags yet (services/common/service.cpp)";
  const std::string scenario = kScenarios + "planar2_pd_gravity.yaml";
  const CommandResult r = launch(scenario + " --loopback --domain 231 --security --keystore /nonexistent --dds cyclonedds "
                                            "--dds-bridge fastdds");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "DDS Security with more than one vendor (cyclonedds: trajectory, controller, recorder; "
                              "fastdds: bridge)"))
      << r.out;
  EXPECT_FALSE(contains(r.out, "started")) << r.out;
  const CommandResult d = launch(scenario + " --domain 231 --discovery-server 127.0.0.1:11811 --dds fastdds "
                                            "--dds-controller cyclonedds");
  EXPECT_EQ(d.exit_code, 2) << d.out;
  EXPECT_TRUE(contains(d.out, "Fast DDS discovery server with Cyclone DDS participants (cyclonedds: controller)")) << d.out;
}

// The network and security flags of the classic launch reach every service (each picks its own enclave).
TEST(LaunchManifest, ClassicLaunchForwardsNetworkAndSecurityFlagsToEveryService) {
  const CommandResult help = runCommand(kRmc + " launch --help 2>&1");
  if (!contains(help.out, "--peer") || !contains(help.out, "--security"))
    GTEST_SKIP() << "rmc launch has no --peer / --security flags yet (services/common/service.cpp)";
  const CommandResult r = launch(kScenarios + "planar2_pd_gravity.yaml --lockstep --domain 232 --peer 10.0.0.1 "
                                              "--peer 10.0.0.2 --interface 10.0.0.1 --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  int lines = 0;
  std::istringstream in(r.out);
  std::string line;
  while (std::getline(in, line)) {
    ++lines;
    EXPECT_TRUE(contains(line, "--peer 10.0.0.1 --peer 10.0.0.2 --interface 10.0.0.1 ")) << line;
    EXPECT_FALSE(contains(line, "--enclave")) << line;
  }
  EXPECT_EQ(lines, 3) << r.out;   // bridge, trajectory, controller (pd_gravity has no estimator)
}

// The classic launch keeps its flags: --standby, --start-order (printed, nothing started).
TEST(LaunchManifest, ClassicLaunchPrintsItsCommands) {
  const CommandResult r = launch(kScenarios + "planar2_adaptive_slotine_li.yaml --lockstep --loopback --domain 231 "
                                              "--dds fastdds --dds-estimator cyclonedds --standby 1 "
                                              "--start-order controller,bridge --print");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::istringstream in(r.out);
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) names.push_back(line.substr(0, line.find(':')));
  EXPECT_EQ(names, (std::vector<std::string>{"controller", "controller-standby-1", "bridge", "trajectory", "estimator"}))
      << r.out;
  EXPECT_TRUE(contains(r.out, "--name controller-standby-1 --strength 50")) << r.out;
  EXPECT_TRUE(contains(r.out, "rmc-estimator " + kScenarios + "planar2_adaptive_slotine_li.yaml --dds cyclonedds")) << r.out;
  EXPECT_TRUE(contains(r.out, "--lockstep --loopback --with-recorder")) << r.out;
}

}  // namespace
