// `rmc launch SCENARIO.yaml [--dds ...] [--lockstep|--realtime] [--out run.csv]`: starts the four services as
// separate processes (build/bin/rmc-<service>), waits until they are matched, runs the scenario, records the
// run record from the topics (the columns of `rmc sim`), stops everything and exits non-zero if a service
// failed. Per-service transports (--dds-bridge, --dds-controller, ...) give mixed-vendor deployments.
//
// `rmc launch --manifest M.yaml [--host NAME] [--print]`: the deployment manifest (cli/manifest.hpp,
// deploy/README.md) says which service runs on which host with which flags; this starts the services of one host
// (--print: prints their command lines instead) and supervises them: in real time a service that fails (or, with
// restart: always, exits) is restarted after restart_delay_ms, at most max_restarts times. In lockstep a failed
// service ends the run (a restarted service cannot rejoin the lockstep barrier).
//
// End of a run: the bridge on this host exits; or, with the bridge on another host, the recorder has the whole
// (lockstep) run or the remote bridge reports EXITED on the status topic. In real time a failed service (no
// restart left) does not end the run: the bridge's steps are recorded to its end, then the launch fails naming
// it (the record covers every fault). In lockstep a failure ends the run at once.
//
// Exit codes: 0 run complete, 1 a service failed / timeout / incomplete record, 2 invalid input (nothing was
// started), 130 interrupted.
#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "rmc/control/scheme.hpp"
#include "common/service.hpp"
#include "manifest.hpp"
#include "recorder/recorder.hpp"
#include "resources.hpp"
#include "rmc/rt/realtime.hpp"
#include "rmc/sim/run_record_csv.hpp"

namespace rmc::cli {

namespace {

namespace svc = rmc::services;
namespace tr = rmc::transport;
using Clock = std::chrono::steady_clock;

// Hot standby: the bridge binds at most 16 controller ids (services/bridge/src/bridge_core.cpp), the main
// controller and 15 standbys.
constexpr int kMaxStandby = 15;
// Strength of standby s (0-based): 50, 40, 30, 20, 10, then 9 down to 0 (distinct, never negative).
int standbyStrength(int s) {
  return s < 5 ? 50 - 10 * s : 14 - s;
}

struct LaunchOptions {
  svc::CommonOptions common;
  std::map<std::string, std::string> dds_per_service;   // --dds-bridge etc.
  std::string out;
  std::string plot;
  std::string latency_out;
  double timeout_s = 0.0;          // not given: duration + 60 s (real time) or 600 s (lockstep); given: > 0
  int standby = 0;                 // extra controller instances (hot standby): standbyStrength()
  std::string standby_scheme;      // --standby-scheme: the standbys' scheme (default: the scenario's)
  std::vector<std::string> start_order;   // --start-order: services in this order (tests: any order works)
  double start_delay_s = 0.0;             // --start-delay between two starts
  std::string manifest;                   // --manifest
  bool ros2 = false;                      // --ros2: also start rmc-ros2, the ROS 2 mirror (docs/ros2.md)
  int ros2_subscribers = 0;               // --ros2-subscribers N: the mirror waits for N ROS 2 subscribers
  std::string host;                       // --host
  bool print = false;                     // --print
  bool keep_logs = false;                 // --keep-logs: keep the services' logs after a successful run too
};

// The network and security flags of addCommonOptions that `rmc launch` forwards to the services as given (each
// service picks its own enclave, so --enclave is not forwarded).
const char* const kForwardedValueFlags[] = {"--peer", "--interface", "--discovery-server", "--keystore", "--cpu"};
const char* const kForwardedBoolFlags[] = {"--security"};

// Real-time scheduling of the loop's services (rmc/rt/realtime.hpp): `--rt-priority N` (0 = off) or, in real time,
// SCHED_FIFO 40 by default wherever this process is allowed it (root, CAP_SYS_NICE, an rtprio limit); in lockstep
// only an explicit --rt-priority (the environment's RMC_RT_PRIORITY is for real time). The bridge
// and the controllers run at N (they are the loop), the estimator and the trajectory generator at N - 1 (their
// outputs are used a step later), the recorder inside `rmc launch` at normal priority.
constexpr int kDefaultRtPriority = 40;
int loopPriority(const CLI::App& app, int given, bool lockstep) {
  const CLI::Option* option = app.get_option_no_throw("--rt-priority");
  if (option && option->count() > 0) return given;
  if (lockstep) return 0;   // lockstep runs flat out: at SCHED_FIFO it would starve the recorder on a small machine
  if (const char* env = std::getenv("RMC_RT_PRIORITY"); env && *env) return std::atoi(env);
  return rmc::rt::realTimeAllowed(kDefaultRtPriority) ? kDefaultRtPriority : 0;
}
int servicePriority(int loop_priority, const std::string& service) {
  if (loop_priority <= 0) return 0;
  if (service == "bridge" || service == "controller") return loop_priority;
  if (service == "estimator" || service == "trajectory") return std::max(1, loop_priority - 1);
  // Tools beside the loop (the ROS 2 mirror): the lowest real-time priority, so they keep up with a 1 kHz
  // stream beside non-real-time load, and never delay the loop's processes above them.
  if (service == "ros2") return 1;
  return 0;
}

// The participant's security and discovery-server settings (transport.hpp); false / empty with a transport
// layer that has none.
template <class Options>
bool securityEnabled(const Options& options) {
  if constexpr (requires { options.security.enabled(); }) return options.security.enabled();
  else return false;
}
template <class Options>
bool usesDiscoveryServer(const Options& options) {
  if constexpr (requires { options.fastdds_discovery_server.empty(); }) return !options.fastdds_discovery_server.empty();
  else return false;
}

// One process this launch starts, with its restart policy.
struct ProcessPlan {
  std::string instance;             // --name, log file name
  std::string service;              // bridge | trajectory | estimator | controller | discovery-server
  std::vector<std::string> args;    // argv (args[0]: absolute path of the executable)
  RestartPolicy restart = RestartPolicy::kNever;
  int max_restarts = 0;
  int restart_delay_ms = 0;
  bool ignore_stop_status = false;  // its exit status after our SIGTERM does not count (discovery server)
};

// What one `rmc launch` runs: its processes, and the recorder / status watcher inside it.
struct HostPlan {
  std::string host;                          // manifest host (empty: the classic one-host launch)
  std::vector<ProcessPlan> processes;
  bool recorder = false;                     // the recorder runs inside this launch
  std::vector<std::string> launcher_args;    // common flags of this launch's own participant (without argv[0])
  bool bridge_local = true;                  // the bridge is one of `processes`
  std::string end_condition;                 // for --print and the log
  std::vector<std::string> controllers;  // the deployment's controller ids (the recorder counts only theirs)
};

struct Child {
  ProcessPlan plan;
  pid_t pid = -1;
  int status = 0;
  bool running = false;
  bool restart_pending = false;
  int restarts = 0;
  Clock::time_point restart_at;
  std::string log;
};

// fork + exec with PR_SET_PDEATHSIG: the services die with the launcher even if it is killed with -9.
pid_t spawn(const std::vector<std::string>& args, const std::string& log_path) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    if (!log_path.empty()) {
      const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        dup2(fd, STDERR_FILENO);
        dup2(fd, STDOUT_FILENO);
        close(fd);
      }
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

std::string describeExit(int status) {
  if (WIFEXITED(status)) return "exit code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + strsignal(WTERMSIG(status));
  return "unknown";
}

double percentile(std::vector<double>& v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

std::string shellQuote(const std::string& word) {
  if (!word.empty() && word.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789"
                                              "-_./=:,+@%") == std::string::npos)
    return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string commandLine(const std::vector<std::string>& args) {
  std::string line;
  for (const std::string& a : args) line += (line.empty() ? "" : " ") + shellQuote(a);
  return line;
}

std::string findInPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/local/bin:/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::filesystem::path candidate = std::filesystem::path(dir.empty() ? "." : dir) / name;
    if (access(candidate.c_str(), X_OK) == 0) return candidate.string();
  }
  return "";
}

// Parses common flags (as a service would) into CommonOptions: the launcher's own participant gets exactly the
// flags its services get.
svc::CommonOptions parseCommonOptions(const std::vector<std::string>& args) {
  CLI::App app("launcher participant");
  svc::CommonOptions options;
  svc::addCommonOptions(app, options);
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw std::runtime_error("the flags for this launch's participant (" + commandLine(args) + "): " + e.what());
  }
  return options;
}

// The text a flag was given as (for messages: "nan", "-1", "1e9" as typed), empty when it was not given.
std::string givenText(const CLI::App& app, const char* flag) {
  const CLI::Option* option = app.get_option_no_throw(flag);
  if (!option || option->count() == 0) return {};
  std::string text;
  for (const std::string& r : option->results()) text += (text.empty() ? "" : ",") + r;
  return text.empty() ? std::string("(empty)") : text;
}

// Flag values `rmc launch` refuses before anything starts (exit 2), every problem at once. A flag's default
// ("not given") is never an error; a given value must be meaningful.
std::vector<std::string> launchFlagProblems(const LaunchOptions& o, const CLI::App& app) {
  std::vector<std::string> problems;
  auto given = [&](const char* flag) { return !givenText(app, flag).empty(); };
  if (given("--standby-scheme") && !rmc::control::findScheme(o.standby_scheme))
    problems.push_back("--standby-scheme: unknown scheme \"" + o.standby_scheme + "\" (rmc sim --list-schemes lists them)");
  if (given("--standby") && (o.standby < 0 || o.standby > kMaxStandby))
    problems.push_back("--standby: expected 0.." + std::to_string(kMaxStandby) +
                       " extra controllers (the bridge binds at most 16 controller ids), got " +
                       givenText(app, "--standby"));
  if (given("--timeout") && !(std::isfinite(o.timeout_s) && o.timeout_s > 0))
    problems.push_back("--timeout: expected a finite number of seconds > 0, got " +
                       givenText(app, "--timeout"));
  if (given("--duration") && !(std::isfinite(o.common.duration_s) && o.common.duration_s > 0))
    problems.push_back("--duration: expected a finite number of seconds > 0, got " +
                       givenText(app, "--duration"));
  if (given("--start-delay") &&
      !(std::isfinite(o.start_delay_s) && o.start_delay_s >= 0 && o.start_delay_s <= 60))
    problems.push_back("--start-delay: expected seconds 0..60, got " + givenText(app, "--start-delay"));
  if (given("--domain") && (o.common.domain < 0 || o.common.domain > 232))
    problems.push_back("--domain: expected a DDS domain id 0..232 (0..230 with --security), got " +
                       givenText(app, "--domain"));
  std::set<std::string> seen;
  for (const std::string& service : o.start_order)
    if (!seen.insert(service).second)
      problems.push_back("--start-order: expected each service at most once, got " + service + " twice (" +
                         givenText(app, "--start-order") + ")");
  if (!o.manifest.empty()) {
    std::error_code error;
    const auto status = std::filesystem::status(o.manifest, error);
    if (!std::filesystem::exists(status))
      problems.push_back("--manifest: " + o.manifest +
                         ": no such file (expected a deployment manifest, e.g. "
                         "deploy/manifests/one_host.yaml)");
    else if (std::filesystem::is_directory(status))
      problems.push_back("--manifest: " + o.manifest + " is a directory, expected a manifest file (e.g. " +
                         (std::filesystem::path(o.manifest) / "one_host.yaml").string() + ")");
  }
  return problems;
}

bool scenarioHasEstimator(const std::string& scenario, const std::vector<std::string>& sets, std::string& error) {
  try {
    const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(scenario, rmc::sim::ScenarioOptions{sets, {}});
    return static_cast<bool>(s.scheme->make_estimation_law);
  } catch (const rmc::sim::ScenarioError& e) {
    for (const std::string& line : e.errors()) error += (error.empty() ? "" : "\n") + scenario + ": " + line;
  } catch (const std::exception& e) {
    error = scenario + ": " + e.what();
  }
  return false;
}

// ---- the plan of a manifest host ----------------------------------------------------------------------------

struct CommandLineOverrides {   // flags of `rmc launch --manifest` that win over the manifest
  int domain = -1;
  bool loopback = false;
  std::vector<std::string> sets;
  double duration_s = -1;
  std::string log_level = "info";
  std::string latency_out;
  int rt_priority = 0;
};

std::vector<std::string> manifestCommonArgs(const Manifest& m, const std::string& host, const std::string& dds,
                                            const std::string& enclave, const std::string& name,
                                            const CommandLineOverrides& c, bool with_security = true) {
  std::vector<std::string> args = {m.scenario};
  for (const std::string& s : m.overrides) args.insert(args.end(), {"--set", s});
  for (const std::string& s : c.sets) args.insert(args.end(), {"--set", s});
  if (!m.config.empty()) args.insert(args.end(), {"--config", m.config});
  args.insert(args.end(), {"--dds", dds, "--domain", std::to_string(c.domain >= 0 ? c.domain : m.domain)});
  args.push_back(m.lockstep ? "--lockstep" : "--realtime");
  if (m.loopback || c.loopback) args.push_back("--loopback");
  if (m.lockstep && m.recorder.present) args.push_back("--with-recorder");
  if (m.discovery == Discovery::kUnicast)
    for (const ManifestHost& h : m.hosts) args.insert(args.end(), {"--peer", h.address});
  if (const ManifestHost* h = m.host(host); h && !h->interface_address.empty())
    args.insert(args.end(), {"--interface", h->interface_address});
  if (m.discovery == Discovery::kServer) args.insert(args.end(), {"--discovery-server", m.discoveryServerAddress()});
  if (m.security && with_security) args.insert(args.end(), {"--security", "--keystore", m.keystore, "--enclave", enclave});
  args.insert(args.end(), {"--log-level", c.log_level, "--name", name});
  const double duration = c.duration_s >= 0 ? c.duration_s : m.duration_s;
  if (duration >= 0) args.insert(args.end(), {"--duration", std::to_string(duration)});
  return args;
}

HostPlan manifestPlan(const Manifest& m, const std::string& host, const std::filesystem::path& bin, bool with_estimator,
                      const CommandLineOverrides& c, const std::string& latency_path) {
  HostPlan plan;
  plan.host = host;
  if (m.discovery == Discovery::kServer && m.server_start && m.server_host == host) {
    ProcessPlan p;
    p.instance = p.service = "discovery-server";
    const ManifestHost* h = m.host(host);
    // `fastdds discovery` is a Python wrapper that leaves its `fast-discovery-server` child running when it is
    // terminated: start the server itself (same arguments), so SIGTERM and PR_SET_PDEATHSIG reach it.
    std::string server = findInPath("fast-discovery-server");
    p.args = {server.empty() ? "fast-discovery-server" : server, "-i", "0", "-l", h->address, "-p",
              std::to_string(m.server_port)};
    p.restart = RestartPolicy::kOnFailure;
    p.max_restarts = 3;
    p.restart_delay_ms = 500;
    p.ignore_stop_status = true;
    plan.processes.push_back(p);
  }
  plan.bridge_local = false;
  for (const ManifestService& s : m.services) {
    if (s.host != host) continue;
    if (s.service == "estimator" && !with_estimator) continue;
    ProcessPlan p;
    p.instance = s.instance;
    p.service = s.service;
    p.args = {(bin / ("rmc-" + s.service)).string()};
    const std::vector<std::string> common = manifestCommonArgs(m, host, s.dds, s.enclave, s.instance, c);
    p.args.insert(p.args.end(), common.begin(), common.end());
    if (s.service == "controller") p.args.insert(p.args.end(), {"--strength", std::to_string(s.strength)});
    if (s.service == "controller" && !s.scheme.empty()) p.args.insert(p.args.end(), {"--scheme", s.scheme});
    if (s.service == "bridge" && !latency_path.empty()) p.args.insert(p.args.end(), {"--latency-out", latency_path});
    if (s.service == "bridge") {   // the bridge applies only the manifest's controllers
      std::string names;
      for (const ManifestService& other : m.services)
        if (other.service == "controller") names += (names.empty() ? "" : ",") + other.instance;
      if (!names.empty()) p.args.insert(p.args.end(), {"--controllers", names});
    }
    const int priority = m.lockstep ? 0 : servicePriority(c.rt_priority, s.service);
    if (priority > 0) p.args.insert(p.args.end(), {"--rt-priority", std::to_string(priority)});
    p.args.insert(p.args.end(), s.args.begin(), s.args.end());
    p.restart = s.restart;
    p.max_restarts = s.max_restarts;
    p.restart_delay_ms = s.restart_delay_ms;
    plan.bridge_local |= s.service == "bridge";
    plan.processes.push_back(p);
  }
  plan.recorder = m.recorder.present && m.recorder.host == host;
  for (const ManifestService& s : m.services)
    if (s.service == "controller") plan.controllers.push_back(s.instance);
  // The status watcher (no recorder here) uses the vendor of a service of this host: never a vendor of its own.
  std::string dds = m.dds;
  for (const ManifestService& s : m.services)
    if (s.host == host) {
      dds = s.dds;
      break;
    }
  if (plan.recorder) dds = m.recorder.dds;
  // The launch's own participant: the recorder (enclave of services.recorder), or a read-only status watcher
  // (enclave /rmc/observer) when the bridge is elsewhere, or none (a host with the bridge and no recorder: it
  // then needs no enclave but its services').
  const bool participant = plan.recorder || !plan.bridge_local;
  plan.launcher_args = manifestCommonArgs(m, host, dds, plan.recorder ? m.recorder.enclave : "/rmc/observer",
                                          plan.recorder ? "recorder" : "launch-" + host, c, participant);
  const ManifestService* bridge = m.bridge();
  if (plan.bridge_local) plan.end_condition = "when the bridge exits";
  else if (plan.recorder && m.lockstep)
    plan.end_condition = "when the recorder has the whole run or the bridge on host " + bridge->host +
                         " reports EXITED";
  else plan.end_condition = "when the bridge on host " + bridge->host + " reports EXITED (status topic)";
  return plan;
}

void printPlan(const HostPlan& plan, const Manifest& m, bool lockstep) {
  const ManifestHost* h = m.host(plan.host);
  std::printf("# host %s (%s): processes %zu, %s, the run ends %s\n", plan.host.c_str(), h ? h->address.c_str() : "?",
              plan.processes.size() + (plan.recorder ? 1 : 0), lockstep ? "lockstep" : "real time",
              plan.end_condition.c_str());
  for (const ProcessPlan& p : plan.processes)
    std::printf("%s [restart=%s max_restarts=%d restart_delay_ms=%d]: %s\n", p.instance.c_str(),
                restartPolicyName(p.restart), p.max_restarts, p.restart_delay_ms, commandLine(p.args).c_str());
  if (plan.recorder || !plan.bridge_local)
    std::printf("%s [inside rmc launch]: %s\n", plan.recorder ? "recorder" : "status-watcher",
                commandLine(plan.launcher_args).c_str());
}

// ---- running a plan -------------------------------------------------------------------------------------------

int fail2(const std::string& message) {
  std::cerr << "rmc launch: error:\n" << message << "\n";
  return 2;
}

// Where the run's length came from, for the message of checkRunBounds.
std::string durationSource(const svc::CommonOptions& options, const svc::ServiceSetup& setup) {
  std::ostringstream text;
  if (options.duration_s >= 0)
    text << "--duration " << options.duration_s << " s";
  else
    text << "duration_s " << setup.robot_config.duration_s << " s of " << options.scenario;
  return text.str();
}

// The run record goes to `<out>.part` while the run lasts and becomes `<out>` at its end (lockstep: only when
// complete), so a file named --out is always a whole record.
class RecordFile {
 public:
  // Empty `path`: no file. Throws std::runtime_error naming the file when it cannot be written.
  explicit RecordFile(std::string path) : path_(std::move(path)) {
    if (path_.empty()) return;
    const std::filesystem::path parent = std::filesystem::path(path_).parent_path();
    std::error_code error;
    if (!parent.empty()) std::filesystem::create_directories(parent, error);
    part_ = path_ + ".part";
    out_.open(part_);
    if (!out_) throw std::runtime_error("--out: cannot write " + part_ + ": " + std::strerror(errno));
  }
  ~RecordFile() {
    if (!part_.empty()) discard();
  }
  std::ostream* stream() { return path_.empty() ? nullptr : &out_; }
  // Throws std::runtime_error when the file could not be written completely.
  void keep() {
    out_.close();
    if (out_.fail()) throw std::runtime_error("--out: error writing " + part_);
    std::filesystem::rename(part_, path_);
    part_.clear();
  }
  void discard() {
    out_.close();
    std::error_code error;
    std::filesystem::remove(part_, error);
    part_.clear();
  }

 private:
  std::string path_, part_;
  std::ofstream out_;
};

int runPlan(const LaunchOptions& o, HostPlan plan, svc::CommonOptions launcher_options,
            const std::filesystem::path& log_dir, const std::string& latency_path) {
  auto logger = spdlog::get("launch") ? spdlog::get("launch") : svc::makeLogger("launch", o.common.log_level);
  if (plan.recorder) launcher_options.name = "recorder";
  svc::RecorderSetup setup;
  try {
    setup = svc::makeRecorderSetup(launcher_options);
  } catch (const std::exception& e) {
    std::filesystem::remove_all(log_dir);
    return fail2(e.what());
  }
  if (std::string bound = svc::checkRunBounds(setup, durationSource(launcher_options, setup));
      !bound.empty()) {
    std::filesystem::remove_all(log_dir);
    return fail2(bound);
  }
  const bool lockstep = setup.mode == tr::Mode::kLockstep;
  if (!plan.host.empty()) logger->info("host {}: {} processes; the run ends {}", plan.host, plan.processes.size(), plan.end_condition);

  // This launch's own participant first: if it cannot be created (network, security), nothing is started.
  std::unique_ptr<RecordFile> record_file;
  std::unique_ptr<tr::Participant> participant;
  std::unique_ptr<svc::Recorder> recorder;
  std::unique_ptr<svc::StatusBoard> board;
  if (plan.recorder) {
    try {
      record_file = std::make_unique<RecordFile>(o.out);
    } catch (const std::exception& e) {
      std::filesystem::remove_all(log_dir);
      return fail2(e.what());
    }
  }
  if (plan.recorder || !plan.bridge_local) {
    try {
      participant = tr::makeParticipant(setup.participant);
      if (plan.recorder) {
        svc::RecorderOptions recorder_options;
        recorder_options.controllers = plan.controllers;
        recorder =
            std::make_unique<svc::Recorder>(*participant, setup, record_file->stream(), recorder_options);
      }
      if (!plan.bridge_local) board = std::make_unique<svc::StatusBoard>(*participant, setup.robot, setup.qos[tr::TopicId::kStatus]);
    } catch (const std::exception& e) {
      logger->error("{}: {}; nothing was started", plan.recorder ? "recorder" : "status watcher", e.what());
      std::filesystem::remove_all(log_dir);
      return 1;
    }
  }

  std::vector<Child> children;
  children.reserve(plan.processes.size());
  auto start = [&](Child& c) {
    c.log = (log_dir / (c.plan.instance + (c.restarts ? ".restart-" + std::to_string(c.restarts) : "") + ".log")).string();
    c.pid = spawn(c.plan.args, c.log);
    c.running = true;
    c.restart_pending = false;
    const auto dds = std::find(c.plan.args.begin(), c.plan.args.end(), "--dds");
    logger->info("{} {} (pid {}{}), log {}", c.restarts ? "restarted" : "started", c.plan.instance, c.pid,
                 dds != c.plan.args.end() && dds + 1 != c.plan.args.end() ? ", --dds " + *(dds + 1) : "", c.log);
  };
  for (std::size_t i = 0; i < plan.processes.size(); ++i) {
    if (i > 0 && o.start_delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(o.start_delay_s));
    Child child;
    child.plan = plan.processes[i];
    children.push_back(child);
    start(children.back());
  }

  const double timeout_s = o.timeout_s > 0 ? o.timeout_s
                                           : (lockstep ? 600.0 : static_cast<double>(setup.steps) * setup.period_s + 60.0);
  const auto started = Clock::now();
  bool bridge_done = false, timed_out = false, stopping = false;
  // Why the launch fails: each failed service with its exit and its log (or the timeout).
  std::vector<std::string> failed;
  // Real time: a failed service fails the launch, but the bridge's steps are still recorded until its run
  // ends (the controlled stop and the robot at rest are in the record). Lockstep: a failure ends the run at
  // once.
  const std::string recording_note = lockstep   ? ""
                                     : recorder ? "; the bridge's steps are recorded until its run ends"
                                                : "; the launch ends with the bridge's run";
  auto fail = [&](const Child& c, const std::string& what) {
    failed.push_back(c.plan.instance + " " + what + " (log: " + c.log + ")");
  };
  auto reap = [&] {
    for (Child& c : children) {
      if (!c.running) continue;
      if (waitpid(c.pid, &c.status, WNOHANG) != c.pid) continue;
      c.running = false;
      const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
      if (stopping) {
        if (WIFSIGNALED(c.status) && WTERMSIG(c.status) == SIGTERM) {
          logger->info("{} stopped (our SIGTERM came before it had set up its handlers)", c.plan.instance);
        } else if (!ok && !c.plan.ignore_stop_status) {
          logger->error("{} failed: {} (log: {})", c.plan.instance, describeExit(c.status), c.log);
          fail(c, "failed when stopped: " + describeExit(c.status));
        } else {
          logger->info("{} exited", c.plan.instance);
        }
        continue;
      }
      if (c.plan.service == "bridge" && ok) {   // the bridge's clean exit is the end of the run
        logger->info("{} exited", c.plan.instance);
        bridge_done = true;
        continue;
      }
      const bool wants_restart = c.plan.restart == RestartPolicy::kAlways ||
                                 (c.plan.restart == RestartPolicy::kOnFailure && !ok);
      const std::string what = ok ? "exited" : "failed: " + describeExit(c.status);
      if (lockstep && !ok) {
        logger->error("{} {} (log: {}); lockstep: the run ends{} (a restarted service cannot rejoin the lockstep "
                      "barrier: the steps it missed are gone from the other services)",
                      c.plan.instance, what, c.log,
                      c.plan.restart != RestartPolicy::kNever
                          ? std::string(", restart policy ") + restartPolicyName(c.plan.restart) + " applies in real time only"
                          : "");
        fail(c, what);
      } else if (lockstep || !wants_restart) {
        if (ok) {
          logger->info("{} exited", c.plan.instance);
        } else {
          logger->error("{} {} (log: {}); restart policy {}: the launch fails{}", c.plan.instance, what,
                        c.log, restartPolicyName(c.plan.restart),
                        c.plan.service == "bridge" ? "" : recording_note);
          fail(c, what);
        }
        if (c.plan.service == "bridge") bridge_done = true;
      } else if (c.restarts >= c.plan.max_restarts) {
        logger->error(
            "{} {} (log: {}); restart policy {}: max_restarts {} reached ({} restarts done): the launch "
            "fails{}",
            c.plan.instance, what, c.log, restartPolicyName(c.plan.restart), c.plan.max_restarts, c.restarts,
            c.plan.service == "bridge" ? "" : recording_note);
        fail(c, what + ", max_restarts " + std::to_string(c.plan.max_restarts) + " reached");
        if (c.plan.service == "bridge") bridge_done = true;
      } else {
        ++c.restarts;
        c.restart_pending = true;
        c.restart_at = Clock::now() + std::chrono::milliseconds(c.plan.restart_delay_ms);
        logger->warn("{} {} (log: {}); restart policy {}: restarting in {} ms (restart {} of at most {})",
                     c.plan.instance, what, c.log, restartPolicyName(c.plan.restart), c.plan.restart_delay_ms,
                     c.restarts, c.plan.max_restarts);
      }
    }
  };
  bool announced = false, remote_bridge_seen = false, remote_bridge_exited = false;
  Clock::time_point end_seen{};
  while (!svc::stopRequested() && !(lockstep && !failed.empty())) {
    if (recorder && !announced && recorder->inputsMatched()) {
      recorder->announce();
      announced = true;
    }
    if (recorder) recorder->poll();
    reap();
    for (Child& c : children)
      if (c.restart_pending && Clock::now() >= c.restart_at) start(c);
    if (plan.bridge_local) {
      if (bridge_done && (!lockstep || !recorder || recorder->complete())) break;
      if (bridge_done && lockstep) {
        // The bridge is done; give the last samples a moment to arrive.
        for (int i = 0; i < 200 && !recorder->complete(); ++i) {
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
          recorder->poll();
        }
        break;
      }
    } else if (board) {
      board->poll();
      if (const tr::ServiceStatus* b = board->find("bridge")) {
        // A transient-local EXITED of an earlier run counts only after this launch has seen the bridge alive.
        if (b->state != tr::service_state::kExited) remote_bridge_seen = true;
        else if (remote_bridge_seen && !remote_bridge_exited) {
          remote_bridge_exited = true;
          if (b->detail.view().rfind("exited with an error", 0) == 0) {
            logger->error("the bridge on another host ({}) failed: {}", b->host.c_str(), b->detail.c_str());
            failed.push_back("the bridge on host " + std::string(b->host.c_str()) + " (" + b->detail.str() +
                             ")");
          } else {
            logger->info("the bridge on another host ({}) reports EXITED", b->host.c_str());
          }
        }
      }
      const bool complete = recorder && lockstep && recorder->complete();
      if ((complete || remote_bridge_exited) && end_seen == Clock::time_point{}) end_seen = Clock::now();
      // Lockstep: the recorder complete and the bridge exited, or either plus 2 s for the rest to drain.
      if (lockstep && recorder) {
        if ((complete && remote_bridge_exited) ||
            (end_seen != Clock::time_point{} && Clock::now() - end_seen > std::chrono::seconds(2)))
          break;
      } else if (remote_bridge_exited) {
        bridge_done = true;
        break;
      }
    }
    if (Clock::now() - started > std::chrono::duration<double>(timeout_s)) {
      logger->error("timeout after {} s", timeout_s);
      timed_out = true;
      failed.push_back("timeout after " + std::to_string(timeout_s) + " s (--timeout)");
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(lockstep ? 2 : 10));
  }
  if (!plan.bridge_local && (remote_bridge_exited || (recorder && recorder->complete()))) bridge_done = true;
  // Stop every service still running: SIGTERM, then SIGKILL after 10 s (a bridge waits up to 4 s for its EXITED
  // status to be acknowledged, then up to 3 s for the transport teardown).
  stopping = true;
  for (Child& c : children)
    if (c.running) kill(c.pid, SIGTERM);
  const auto term_sent = Clock::now();
  while (std::any_of(children.begin(), children.end(), [](const Child& c) { return c.running; })) {
    reap();
    if (recorder) recorder->poll();
    if (Clock::now() - term_sent > std::chrono::seconds(10)) {
      for (Child& c : children)
        if (c.running) {
          logger->error("{} did not stop on SIGTERM: killing it", c.plan.instance);
          kill(c.pid, SIGKILL);
          waitpid(c.pid, &c.status, 0);
          c.running = false;
          fail(c, "did not stop on SIGTERM (killed)");
        }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (const Child& c : children)
    if (c.restart_pending) logger->error("{}: restart pending when the launch ended", c.plan.instance);

  int code = failed.empty() ? 0 : 1;
  if (svc::stopRequested() && !bridge_done) code = 130;
  if (recorder) {
    recorder->finish();  // the last samples, every pending row, status EXITED
    const svc::RecordAssembler& record = recorder->assembler();
    const bool whole = !lockstep || record.complete();
    try {
      if (!o.out.empty()) {
        if (whole) {
          record_file->keep();
          logger->info("run record: {} ({} rows)", o.out, record.rows());
        } else {
          record_file->discard();
        }
      }
    } catch (const std::exception& e) {
      logger->error("{}", e.what());
      code = code ? code : 1;
    }
    if (!whole) {
      logger->error("{}", record.incompleteReason());
      code = code ? code : 1;
    }
    if (record.refused() > 0)
      logger->warn(
          "recorder: refused {} samples (invalid, of another writer or session, or beyond the run); the "
          "first: {}",
          record.refused(), record.firstRefusal());
    if (!record.supervisorChanges().empty()) {
      std::string changes;
      for (const svc::SupervisorChange& c : record.supervisorChanges())
        changes += (changes.empty() ? "" : "; ") + std::string(tr::supervisor::name(c.from)) + " -> " +
                   tr::supervisor::name(c.to) + " at step " + std::to_string(c.row) + " (" +
                   tr::reason::name(c.reason) + ")";
      if (record.supervisorChangeCount() > record.supervisorChanges().size())
        changes += "; ... " +
                   std::to_string(record.supervisorChangeCount() - record.supervisorChanges().size()) +
                   " more";
      logger->info("record: supervisor {}", changes);
    }
    const rmc::sim::RunSummary& summary = record.summary();
    std::printf("run: %s, %s, %zu steps%s\n", setup.scenario.scheme->id.c_str(),
                lockstep ? "lockstep" : "real time", summary.steps, timed_out ? " (timed out)" : "");
    std::printf("tracking error [rad]: final %.3g, max %.3g, rms %.3g; saturated steps %zu\n",
                summary.final_error, summary.max_error, summary.rms_error, summary.saturated_steps);
  }
  int total_restarts = 0;
  for (const Child& c : children) total_restarts += c.restarts;
  if (total_restarts > 0) {
    std::string which;
    for (const Child& c : children)
      if (c.restarts) which += (which.empty() ? "" : ", ") + c.plan.instance + " " + std::to_string(c.restarts);
    std::printf("restarts: %d (%s)\n", total_restarts, which.c_str());
  }
  if (!lockstep && !latency_path.empty() && std::filesystem::exists(latency_path)) {
    std::ifstream in(latency_path);
    std::string line;
    std::getline(in, line);
    std::vector<double> us;
    long missing = 0;
    while (std::getline(in, line)) {
      const auto comma = line.find(',');
      if (comma == std::string::npos) continue;
      const double ns = std::stod(line.substr(comma + 1));
      // Steps before the first command are start-up (controller not yet matched), not misses.
      if (ns < 0) {
        if (!us.empty()) ++missing;
      } else {
        us.push_back(ns * 1e-3);
      }
    }
    const double p50 = percentile(us, 0.5), p99 = percentile(us, 0.99), p999 = percentile(us, 0.999);
    std::printf("state->command latency [us]: median %.1f, p99 %.1f, p99.9 %.1f, max %.1f; steps without a command "
                "(after the first) %ld\n",
                p50, p99, p999, us.empty() ? std::nan("") : us.back(), missing);
  }
  std::fflush(stdout);
  if (!o.plot.empty() && !o.out.empty() && code == 0) {
    // <prefix>/share/rmc/scripts/plot_run.py beside <prefix>/bin/rmc (a build tree links it to scripts/).
    const std::filesystem::path script = dataFile("scripts/plot_run.py");
    std::error_code missing;
    if (!std::filesystem::is_regular_file(script, missing)) {
      logger->warn("plot failed: {} does not exist (expected the plotting script of this rmc in share/rmc/scripts/ "
                   "beside its bin/; reinstall with `cmake --install BUILD --prefix PREFIX`, or reconfigure the build "
                   "tree with cmake)",
                   script.string());
    } else {
      const std::string command = "python3 " + shellQuote(script.string()) + " " + shellQuote(o.out) + " " +
                                  shellQuote(o.plot);
      if (std::system(command.c_str()) != 0) logger->warn("plot failed: {}", command);
      else logger->info("plot: {}", o.plot);
    }
  }
  if (code == 0 && o.keep_logs) {
    std::fprintf(stderr, "rmc launch: service logs in %s\n", log_dir.c_str());
  } else if (code == 0) {
    std::filesystem::remove_all(log_dir);
  } else {
    for (const std::string& f : failed) std::fprintf(stderr, "rmc launch: failed: %s\n", f.c_str());
    std::fprintf(stderr, "rmc launch: failed; service logs in %s\n", log_dir.c_str());
  }
  return code;
}

// ---- rmc launch --manifest ------------------------------------------------------------------------------------

int runManifestLaunch(const LaunchOptions& o, CLI::App& app) {
  // Flags the manifest sets: refuse them rather than guess which wins.
  std::vector<std::string> errors;
  auto given = [&](const std::string& name) {
    const CLI::Option* option = app.get_option_no_throw(name);
    return option && option->count() > 0;
  };
  if (!o.common.scenario.empty()) errors.push_back("SCENARIO: the scenario comes from the manifest (key scenario)");
  const std::map<std::string, std::string> manifest_keys = {
      {"--dds", "dds / services.<name>.dds"}, {"--lockstep", "mode"}, {"--realtime", "mode"},
      {"--config", "config"}, {"--with-recorder", "services.recorder"}, {"--name", "services.<name>"},
      {"--standby", "services.controller (a list)"}, {"--start-order", "the order of services"},
      {"--peer", "discovery.mode: unicast and hosts"}, {"--interface", "hosts.<name>.interface"},
      {"--discovery-server", "discovery.mode: server"}, {"--security", "security.enabled"},
      {"--keystore", "security.keystore"}, {"--enclave", "services.<name>.enclave"}};
  for (const auto& [flag, key] : manifest_keys)
    if (given(flag)) errors.push_back(flag + ": set by the manifest (key " + key + "), not on the command line");
  for (const auto& [service, dds] : o.dds_per_service)
    if (!dds.empty()) errors.push_back("--dds-" + service + ": set by the manifest (key services." + service + ".dds)");
  if (!errors.empty()) {
    std::string text;
    for (const std::string& e : errors) text += (text.empty() ? "" : "\n") + e;
    return fail2(text);
  }

  Manifest m;
  try {
    m = loadManifest(o.manifest);
  } catch (const ManifestError& e) {
    return fail2(e.what());
  }
  std::set<std::string> used_hosts;
  for (const ManifestService& s : m.services) used_hosts.insert(s.host);
  if (m.recorder.present) used_hosts.insert(m.recorder.host);
  std::vector<std::string> hosts;
  if (!o.host.empty()) {
    if (!m.host(o.host)) {
      std::string names;
      for (const ManifestHost& h : m.hosts) names += (names.empty() ? "" : ", ") + h.name;
      return fail2("--host: expected one of the hosts of " + o.manifest + " (" + names + "), got \"" + o.host + "\"");
    }
    hosts.push_back(o.host);
  } else if (used_hosts.size() <= 1) {
    hosts.push_back(used_hosts.empty() ? m.hosts.front().name : *used_hosts.begin());
  } else if (o.print) {
    for (const ManifestHost& h : m.hosts)
      if (used_hosts.count(h.name)) hosts.push_back(h.name);
  } else {
    std::string names;
    for (const std::string& h : used_hosts) names += (names.empty() ? "" : ", ") + h;
    return fail2("--host: required: " + o.manifest + " runs services on more than one host (" + names +
                 "); start one rmc launch per host with --host NAME");
  }

  std::string scenario_error;
  std::vector<std::string> sets = m.overrides;
  sets.insert(sets.end(), o.common.sets.begin(), o.common.sets.end());
  const bool with_estimator = scenarioHasEstimator(m.scenario, sets, scenario_error);
  if (!scenario_error.empty()) return fail2(scenario_error);
  const bool has_estimator = std::any_of(m.services.begin(), m.services.end(), [](auto& s) { return s.service == "estimator"; });
  if (with_estimator && !has_estimator)
    return fail2(o.manifest + ": services.estimator: required: the scenario's scheme has an estimation law (" +
                 m.scenario + ")");

  CommandLineOverrides c;
  c.domain = o.common.domain;
  c.loopback = o.common.loopback;
  c.sets = o.common.sets;
  c.duration_s = o.common.duration_s;
  c.log_level = o.common.log_level;
  c.rt_priority = loopPriority(app, o.common.rt_priority, false);   // lockstep manifests: none (manifestPlan)
  const std::filesystem::path bin = executableDirectory();
  const std::filesystem::path log_dir = std::filesystem::temp_directory_path() / ("rmc-launch-" + std::to_string(getpid()));
  if (o.print) {
    for (const std::string& h : hosts) {
      const ManifestService* b = m.bridge();
      const std::string latency = o.latency_out.empty() && !m.lockstep && b && b->host == h
                                      ? (log_dir / "latency.csv").string() : o.latency_out;
      printPlan(manifestPlan(m, h, bin, with_estimator, c, m.lockstep ? "" : latency), m, m.lockstep);
    }
    return 0;
  }
  if (!o.out.empty() && !(m.recorder.present && m.recorder.host == hosts.front()))
    return fail2("--out: the run record needs the recorder on this host (services.recorder.host is " +
                 (m.recorder.present ? "\"" + m.recorder.host + "\"" : std::string("not set: no recorder")) + ")");
  const ManifestService* b = m.bridge();
  std::string latency_path = o.latency_out;
  if (latency_path.empty() && !m.lockstep && b && b->host == hosts.front()) latency_path = (log_dir / "latency.csv").string();
  HostPlan plan = manifestPlan(m, hosts.front(), bin, with_estimator, c, m.lockstep ? "" : latency_path);
  for (const ProcessPlan& p : plan.processes)
    if (p.service == "discovery-server" && !std::filesystem::path(p.args[0]).is_absolute())
      return fail2(o.manifest + ": discovery.server.start: `fast-discovery-server` (package fastdds-tools) is not on "
                                "PATH; install it, or start `fastdds discovery` yourself and set discovery.server.start: false");
  svc::CommonOptions launcher;
  try {
    launcher = parseCommonOptions(plan.launcher_args);
  } catch (const std::exception& e) {
    return fail2(e.what());
  }
  launcher.log_level = o.common.log_level;
  std::filesystem::create_directories(log_dir);
  return runPlan(o, plan, launcher, log_dir, m.lockstep ? "" : latency_path);
}

// ---- the classic one-host launch ---------------------------------------------------------------------------

int runLaunch(const LaunchOptions& o, CLI::App& app) {
  svc::installSignalHandlers();
  if (const std::vector<std::string> problems = launchFlagProblems(o, app); !problems.empty()) {
    std::string text;
    for (const std::string& p : problems) text += (text.empty() ? "" : "\n") + p;
    return fail2(text);
  }
  if (!o.manifest.empty()) return runManifestLaunch(o, app);
  if (o.common.scenario.empty()) return fail2("SCENARIO: required (or --manifest M.yaml)");
  if (!o.host.empty()) return fail2("--host: only with --manifest");
  // Vendor combinations that cannot work: refuse before starting anything (and before the keystore is read).
  auto vendorOf = [&](const std::string& service, const std::string& default_vendor) {
    const auto per = o.dds_per_service.find(service);
    return per != o.dds_per_service.end() && !per->second.empty() ? per->second : default_vendor;
  };
  auto checkVendors = [&](const std::string& default_vendor, bool security, bool discovery_server, bool with_estimator) {
    std::vector<std::pair<std::string, std::string>> vendors;
    for (const char* service : {"bridge", "trajectory", "estimator", "controller", "recorder"})
      if (std::string(service) != "estimator" || with_estimator)
        vendors.emplace_back(service, vendorOf(service, default_vendor));
    std::string text;
    for (const std::string& p : vendorProblems(vendors, security, discovery_server))
      text += (text.empty() ? "" : "\n") + p;
    return text;
  };
  {
    auto given = [&](const char* flag) {
      const CLI::Option* option = app.get_option_no_throw(flag);
      return option && option->count() > 0;
    };
    const char* env_security = std::getenv("RMC_SECURITY_ENABLE");
    const bool security = given("--security") || (env_security && *env_security && std::string(env_security) != "0" &&
                                                  std::string(env_security) != "false");
    const char* env_dds = std::getenv("RMC_DDS");
    // The default vendor is known without the config file when --dds or RMC_DDS sets it (or there is no config).
    std::string default_vendor = !o.common.dds.empty() ? o.common.dds : env_dds && *env_dds ? env_dds : "";
    if (default_vendor.empty() && o.common.config.empty()) default_vendor = "cyclonedds";
    if (!default_vendor.empty() && (security || given("--discovery-server"))) {
      std::string scenario_error;
      const bool estimator = scenarioHasEstimator(o.common.scenario, o.common.sets, scenario_error);
      if (std::string text = checkVendors(default_vendor, security, given("--discovery-server"), estimator);
          !text.empty())
        return fail2(text);
    }
  }
  // Validate everything once, here, before starting anything.
  svc::CommonOptions recorder_options = o.common;
  recorder_options.name = "recorder";
  svc::RecorderSetup setup;
  try {
    setup = svc::makeRecorderSetup(recorder_options);
  } catch (const std::exception& e) {
    return fail2(e.what());
  }
  if (std::string bound = svc::checkRunBounds(setup, durationSource(recorder_options, setup)); !bound.empty())
    return fail2(bound);
  const bool lockstep = setup.mode == tr::Mode::kLockstep;
  const bool with_estimator = static_cast<bool>(setup.scenario.scheme->make_estimation_law);
  if (std::string text = checkVendors(setup.participant.backend, securityEnabled(setup.participant),
                                      usesDiscoveryServer(setup.participant), with_estimator);
      !text.empty())
    return fail2(text);
  auto vendorOfService = [&](const std::string& service) { return vendorOf(service, setup.participant.backend); };

  const std::filesystem::path bin = executableDirectory();
  const std::filesystem::path log_dir = std::filesystem::temp_directory_path() / ("rmc-launch-" + std::to_string(getpid()));
  std::string latency_path = o.latency_out;
  if (latency_path.empty() && !lockstep) latency_path = (log_dir / "latency.csv").string();

  // The network and security flags given to rmc launch go to every service as given.
  std::vector<std::string> forwarded;
  for (const char* flag : kForwardedValueFlags)
    if (const CLI::Option* option = app.get_option_no_throw(flag))
      for (const std::string& value : option->results()) forwarded.insert(forwarded.end(), {flag, value});
  for (const char* flag : kForwardedBoolFlags)
    if (const CLI::Option* option = app.get_option_no_throw(flag); option && option->count() > 0) forwarded.push_back(flag);

  const int loop_priority = loopPriority(app, o.common.rt_priority, lockstep);
  if (loop_priority > 0) spdlog::info("real time: SCHED_FIFO {} for the bridge and the controller, {} for the estimator and the trajectory generator (--rt-priority 0: off)", loop_priority, servicePriority(loop_priority, "estimator"));
  auto argsFor = [&](const std::string& service, const std::string& instance) {
    std::vector<std::string> args = {(bin / ("rmc-" + service)).string(), o.common.scenario};
    for (const std::string& s : o.common.sets) args.insert(args.end(), {"--set", s});
    if (!o.common.config.empty()) args.insert(args.end(), {"--config", o.common.config});
    args.insert(args.end(), {"--dds", vendorOfService(service), "--domain", std::to_string(setup.participant.domain_id)});
    args.push_back(lockstep ? "--lockstep" : "--realtime");
    if (setup.participant.loopback_only) args.push_back("--loopback");
    if (lockstep) args.push_back("--with-recorder");
    args.insert(args.end(), forwarded.begin(), forwarded.end());
    args.insert(args.end(), {"--log-level", o.common.log_level, "--name", instance});
    if (o.common.duration_s >= 0) args.insert(args.end(), {"--duration", std::to_string(o.common.duration_s)});
    if (service == "bridge" && !latency_path.empty()) args.insert(args.end(), {"--latency-out", latency_path});
    if (const int priority = servicePriority(loop_priority, service); priority > 0)
      args.insert(args.end(), {"--rt-priority", std::to_string(priority)});
    if (service == "bridge") {   // the bridge applies only the controllers this launch starts
      std::string names = "controller";
      for (int s = 0; s < o.standby; ++s) names += ",controller-standby-" + std::to_string(s + 1);
      args.insert(args.end(), {"--controllers", names});
      if (o.ros2 && lockstep) args.insert(args.end(), {"--wait-for", "ros2"});   // every step reaches the mirror
    }
    return args;
  };

  HostPlan plan;
  plan.end_condition = "when the bridge exits";
  plan.recorder = true;
  plan.controllers.push_back("controller");
  for (int s = 0; s < o.standby; ++s)
    plan.controllers.push_back("controller-standby-" + std::to_string(s + 1));
  std::vector<std::string> order = o.start_order;
  if (order.empty()) order = {"bridge", "trajectory", "estimator", "controller"};
  for (const char* service : {"bridge", "trajectory", "estimator", "controller"})
    if (std::find(order.begin(), order.end(), service) == order.end()) order.push_back(service);
  for (const std::string& service : order) {
    if (service == "estimator" && !with_estimator) continue;
    auto add = [&](const std::string& instance, std::vector<std::string> extra) {
      ProcessPlan p;
      p.instance = instance;
      p.service = service;
      p.args = argsFor(service, instance);
      p.args.insert(p.args.end(), extra.begin(), extra.end());
      plan.processes.push_back(p);
    };
    if (service == "controller") {
      add("controller", {"--strength", "100"});
      for (int s = 0; s < o.standby; ++s) {
        std::vector<std::string> extra = {"--strength", std::to_string(standbyStrength(s))};
        if (!o.standby_scheme.empty()) extra.insert(extra.end(), {"--scheme", o.standby_scheme});
        add("controller-standby-" + std::to_string(s + 1), extra);
      }
    } else {
      add(service, {});
    }
  }
  if (o.ros2) {   // the ROS 2 mirror: a reader of the loop's topics, started after the four services
    ProcessPlan p;
    p.instance = p.service = "ros2";
    p.args = argsFor("ros2", "ros2");
    if (o.ros2_subscribers > 0) p.args.insert(p.args.end(), {"--wait-subscribers", std::to_string(o.ros2_subscribers)});
    plan.processes.push_back(p);
  }
  if (o.print) {
    for (const ProcessPlan& p : plan.processes) std::printf("%s: %s\n", p.instance.c_str(), commandLine(p.args).c_str());
    return 0;
  }
  const auto per = o.dds_per_service.find("recorder");
  if (per != o.dds_per_service.end() && !per->second.empty()) recorder_options.dds = per->second;
  std::filesystem::create_directories(log_dir);
  return runPlan(o, plan, recorder_options, log_dir, latency_path);
}

}  // namespace

void registerLaunchCommands(CLI::App& app) {
  auto options = std::make_shared<LaunchOptions>();
  CLI::App* launch = app.add_subcommand("launch", "Run a scenario on the four services as separate processes");
  svc::addCommonOptions(*launch, options->common);
  // With --manifest the scenario comes from the manifest.
  if (CLI::Option* scenario = launch->get_option_no_throw("scenario")) scenario->required(false);
  for (const char* service : {"bridge", "controller", "estimator", "trajectory", "recorder"}) {
    launch->add_option(std::string("--dds-") + service, options->dds_per_service[service],
                       std::string("Transport of the ") + service + " (default: --dds)");
  }
  launch->add_option("--out", options->out, "Write the run record (CSV, the columns of rmc sim)");
  launch->add_option("--plot", options->plot, "Write a plot of the run (PNG; needs --out and python3-matplotlib)");
  launch->add_option("--latency-out", options->latency_out, "Real time: per-step state->command latency (CSV)");
  launch->add_option("--timeout", options->timeout_s,
                     "Give up after this many seconds, > 0 (default: duration + 60 s; lockstep 600 s)");
  launch->add_option(
      "--standby", options->standby,
      "Extra controller instances as hot standby, 0..15 (strengths 50, 40, 30, 20, 10, then 9 down to 0)");
  launch->add_option("--standby-scheme", options->standby_scheme,
                     "The standbys run this scheme with its default gains (e.g. pd_gravity behind an adaptive "
                     "primary; default: the scenario's)");
  launch
      ->add_option(
          "--start-order", options->start_order,
          "Start the services in this order (bridge, trajectory, estimator, controller; each at most once); "
          "any order works")
      ->delimiter(',')
      ->check(CLI::IsMember({"bridge", "trajectory", "estimator", "controller"}));
  launch->add_option("--start-delay", options->start_delay_s,
                     "Seconds between two service starts, 0..60 (default 0)");
  launch->add_option(
      "--manifest", options->manifest,
      "Deployment manifest (deploy/README.md): start the services of one host and supervise them");
  launch->add_option("--host", options->host, "With --manifest: the host whose services to start (default: the only one)");
  launch->add_flag("--keep-logs", options->keep_logs, "Keep the services' logs (printed path) after a run that succeeded");
  launch->add_option("--ros2-subscribers", options->ros2_subscribers,
                     "With --ros2: the run starts once this many ROS 2 subscribers of rt/<robot>/joint_states matched "
                     "(lockstep: a recording gets every step)")
      ->check(CLI::Range(0, 64));
  launch->add_flag("--ros2", options->ros2, "Also start rmc-ros2, the ROS 2 mirror on the same domain (docs/ros2.md)");
  launch->add_flag("--print", options->print, "Print the command lines of the services instead of starting them");
  launch->callback([options, launch] {
    const int code = runLaunch(*options, *launch);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
