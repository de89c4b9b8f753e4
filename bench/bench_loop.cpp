// rmc_bench_loop: the multi-process control loop (`rmc launch`) at 1 kHz per DDS vendor and mixed, beside the
// raw DDS round trip of the same message size and vendor pairing measured in the same run, plus lockstep
// throughput. Prints a Markdown table and the goal verdicts (p99 <= 1.5 x raw, zero misses, lockstep >= 20x).
//   build/bin/rmc_bench_loop [--seconds 30] [--lockstep-seconds 10] [--configs fastdds,cyclonedds,mixed]
//                            [--scenario FILE] [--rounds 1] [--json FILE] [--rmc build/bin/rmc] [--domain 210]
// Not a test: numbers depend on the machine; docs/benchmarks-loop.md has the method and a measured table.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rmc/rt/realtime.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

extern char** environ;

namespace {

namespace tr = rmc::transport;
using Clock = std::chrono::steady_clock;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFirstDomain = 210;   // tests/transport/README.md: 210..232 are for allocation tests and benchmarks
constexpr int kLastDomain = 232;
constexpr int kJoints = 7;          // panda
constexpr std::int64_t kPeriodNs = 1'000'000;
// The serialized JointState of 7 joints as the bridge sends it (XCDR1: robot "panda", q, qd, tau_measured of 7,
// qdd empty, plus the 4-byte encapsulation header): the payload size given to ddsperf.
constexpr int kJointStateWireBytes = 260;
// Loopback-only Cyclone configuration, the same the transport uses for --loopback (ddsperf reads it from the
// environment).
constexpr const char* kCycloneLoopbackUri =
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces></General></Domain></CycloneDDS>";

std::atomic<bool> g_stop_requested{false};
extern "C" void onStopSignal(int) { g_stop_requested.store(true); }
bool stopRequested() { return g_stop_requested.load(); }

void installStopHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  signal(SIGPIPE, SIG_IGN);
}

std::string selfExecutable() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::string("rmc_bench_loop") : self.string();
}

// ---- child processes -------------------------------------------------------------------------------------------
// Each child gets its own process group, so one kill(-pgid) reaches `rmc launch` and the services it started;
// PR_SET_PDEATHSIG ends it even if this benchmark is killed with -9.
struct ChildProcess {
  std::string label;
  pid_t pid = -1;
  int output_fd = -1;
  std::string output;   // stdout and stderr
  Clock::time_point started;
  Clock::time_point ended;
  bool exited = false;
  int status = 0;
};

std::vector<ChildProcess*> g_live_children;   // main thread only (the signal handler only sets a flag)

void drainOutput(ChildProcess& child) {
  if (child.output_fd < 0) return;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(child.output_fd, buffer, sizeof buffer);
    if (n > 0) {
      child.output.append(buffer, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) {   // EOF
      close(child.output_fd);
      child.output_fd = -1;
    }
    return;
  }
}

bool spawnChild(ChildProcess& child, const std::vector<std::string>& args,
                const std::vector<std::string>& extra_environment = {}) {
  int pipe_fds[2];
  if (pipe2(pipe_fds, O_CLOEXEC) != 0) return false;
  // Everything the child needs is built before fork: between fork and exec only async-signal-safe calls.
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> environment_storage;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    const std::string key = entry.substr(0, entry.find('='));
    const bool overridden = std::any_of(extra_environment.begin(), extra_environment.end(),
                                        [&](const std::string& x) { return x.substr(0, x.find('=')) == key; });
    if (!overridden) environment_storage.push_back(entry);
  }
  environment_storage.insert(environment_storage.end(), extra_environment.begin(), extra_environment.end());
  std::vector<char*> envp;
  for (const std::string& e : environment_storage) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);

  const pid_t parent = getpid();
  child.started = Clock::now();
  const pid_t pid = fork();
  if (pid < 0) {
    close(pipe_fds[0]);
    close(pipe_fds[1]);
    return false;
  }
  if (pid == 0) {
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (getppid() != parent) _exit(127);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(pipe_fds[1], STDOUT_FILENO);
    dup2(pipe_fds[1], STDERR_FILENO);
    execvpe(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  setpgid(pid, pid);   // also here: no race with a kill(-pid) right after fork
  close(pipe_fds[1]);
  fcntl(pipe_fds[0], F_SETFL, fcntl(pipe_fds[0], F_GETFL) | O_NONBLOCK);
  child.pid = pid;
  child.output_fd = pipe_fds[0];
  child.exited = false;
  g_live_children.push_back(&child);
  return true;
}

bool reapIfExited(ChildProcess& child) {
  if (child.exited) return true;
  if (waitpid(child.pid, &child.status, WNOHANG) == child.pid) {
    child.ended = Clock::now();
    child.exited = true;
    drainOutput(child);
    if (child.output_fd >= 0) close(child.output_fd);
    child.output_fd = -1;
    std::erase(g_live_children, &child);
  }
  return child.exited;
}

// Waits for the child while reading its output; false on timeout or stop request (the child keeps running).
bool waitForExit(ChildProcess& child, double timeout_s) {
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (!reapIfExited(child)) {
    if (stopRequested() || Clock::now() > deadline) return false;
    if (child.output_fd >= 0) {
      pollfd entry{child.output_fd, POLLIN, 0};
      poll(&entry, 1, 2);   // 2 ms: also the resolution of the measured wall time
      drainOutput(child);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  return true;
}

// SIGTERM to the whole group, SIGKILL after the grace time; always reaped.
void stopChild(ChildProcess& child, double grace_s = 8.0) {
  if (child.pid <= 0 || child.exited) return;
  kill(-child.pid, SIGTERM);
  const auto deadline = Clock::now() + std::chrono::duration<double>(grace_s);
  while (!reapIfExited(child) && Clock::now() < deadline) {
    drainOutput(child);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (!child.exited) {
    std::fprintf(stderr, "rmc_bench_loop: %s (pid %d) ignored SIGTERM: killing its process group\n",
                 child.label.c_str(), child.pid);
    kill(-child.pid, SIGKILL);
    waitpid(child.pid, &child.status, 0);
    child.exited = true;
    child.ended = Clock::now();
    drainOutput(child);
    if (child.output_fd >= 0) close(child.output_fd);
    child.output_fd = -1;
    std::erase(g_live_children, &child);
  }
  kill(-child.pid, SIGKILL);   // grandchildren that outlived the group leader (ESRCH when none is left)
}

void stopAllChildren() {
  const std::vector<ChildProcess*> live = g_live_children;
  for (ChildProcess* child : live) stopChild(*child);
}

bool exitedCleanly(const ChildProcess& child) {
  return child.exited && WIFEXITED(child.status) && WEXITSTATUS(child.status) == 0;
}

std::string describeExit(const ChildProcess& child) {
  if (!child.exited) return "still running";
  if (WIFEXITED(child.status)) return "exit code " + std::to_string(WEXITSTATUS(child.status));
  if (WIFSIGNALED(child.status)) return std::string("killed by signal ") + strsignal(WTERMSIG(child.status));
  return "unknown status";
}

std::string lastLines(const std::string& text, int count) {
  std::size_t position = text.size();
  for (int i = 0; i < count && position > 0; ++i) {
    position = text.rfind('\n', position - 1);
    if (position == std::string::npos) return text;
  }
  return text.substr(position + 1);
}

// ---- statistics -----------------------------------------------------------------------------------------------
// The percentile definition of `rmc launch` (sorted, index floor(p n)), so both print the same numbers.
double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  return sorted[std::min(sorted.size() - 1, static_cast<std::size_t>(p * static_cast<double>(sorted.size())))];
}

double medianOf(std::vector<double> values) {
  std::erase_if(values, [](double v) { return std::isnan(v); });
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

struct LatencySummary {
  double median_us = kNaN, p99_us = kNaN, p999_us = kNaN, max_us = kNaN;
  double answered = 0;        // steps with a command (reply)
  double misses = kNaN;       // steps without one, counted from the first answered step on
  double startup_steps = 0;   // steps before the first answer (start-up, not a miss)
};

// `latency_ns[k]` < 0: no command for step k.
LatencySummary summarizeLatencies(const std::vector<std::int64_t>& latency_ns) {
  LatencySummary summary;
  std::vector<double> microseconds;
  long misses = 0, startup = 0;
  for (std::int64_t ns : latency_ns) {
    if (ns >= 0) microseconds.push_back(1e-3 * static_cast<double>(ns));
    else if (microseconds.empty()) ++startup;
    else ++misses;
  }
  std::sort(microseconds.begin(), microseconds.end());
  summary.median_us = percentile(microseconds, 0.5);
  summary.p99_us = percentile(microseconds, 0.99);
  summary.p999_us = percentile(microseconds, 0.999);
  summary.max_us = microseconds.empty() ? kNaN : microseconds.back();
  summary.answered = static_cast<double>(microseconds.size());
  summary.misses = microseconds.empty() ? kNaN : static_cast<double>(misses);
  summary.startup_steps = static_cast<double>(startup);
  return summary;
}

LatencySummary medianSummary(const std::vector<LatencySummary>& rounds) {
  auto field = [&](double LatencySummary::*member) {
    std::vector<double> values;
    for (const LatencySummary& s : rounds) values.push_back(s.*member);
    return medianOf(values);
  };
  LatencySummary m;
  m.median_us = field(&LatencySummary::median_us);
  m.p99_us = field(&LatencySummary::p99_us);
  m.p999_us = field(&LatencySummary::p999_us);
  m.max_us = field(&LatencySummary::max_us);
  m.answered = field(&LatencySummary::answered);
  m.misses = field(&LatencySummary::misses);
  m.startup_steps = field(&LatencySummary::startup_steps);
  return m;
}

// ---- configurations -------------------------------------------------------------------------------------------
struct BenchConfig {
  std::string name;
  std::vector<std::string> launch_dds_arguments;   // --dds and the per-service --dds-* flags
  std::string bridge_backend;                      // the two ends of the state -> command hop
  std::string controller_backend;
  int load = 0;                                    // busy loops at normal priority beside the loop ("+load": 2)
  std::string idle_name;                           // the config without the load (its p99 is the reference)
};

std::optional<BenchConfig> configByName(const std::string& name) {
  if (const auto plus = name.find("+load"); plus != std::string::npos && plus + 5 == name.size()) {
    auto idle = configByName(name.substr(0, plus));
    if (!idle) return std::nullopt;
    idle->idle_name = idle->name;
    idle->name = name;
    idle->load = 2;
    return idle;
  }
  if (name == "fastdds" || name == "cyclonedds") return BenchConfig{name, {"--dds", name}, name, name};
  if (name == "mixed")   // bridge + trajectory on Fast DDS; estimator, controller, recorder on Cyclone DDS
    return BenchConfig{name,
                       {"--dds", "fastdds", "--dds-bridge", "fastdds", "--dds-trajectory", "fastdds",
                        "--dds-estimator", "cyclonedds", "--dds-controller", "cyclonedds", "--dds-recorder",
                        "cyclonedds"},
                       "fastdds",
                       "cyclonedds"};
  return std::nullopt;
}

struct Options {
  double seconds = 30.0;
  double lockstep_seconds = 10.0;
  double lockstep_short_seconds = 0.1;   // the start-up estimate
  std::vector<std::string> configs = {"fastdds", "cyclonedds", "mixed"};
  std::string scenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_adaptive_slotine_li.yaml";
  std::string json;
  std::string rmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
  int rounds = 1;
  int first_domain = kFirstDomain;
  bool ddsperf = true;
  int rt_priority = -1;   // the loop's SCHED_FIFO priority (rmc launch --rt-priority); -1: 40 where allowed, else 0
  std::string command_line;
};

class DomainSequence {   // every run its own domain, cycling through the benchmark range
 public:
  explicit DomainSequence(int first) : next_(first) {}
  int next() {
    const int d = next_;
    next_ = next_ >= kLastDomain ? kFirstDomain : next_ + 1;
    return d;
  }

 private:
  int next_;
};

// ---- the loop: rmc launch --realtime ---------------------------------------------------------------------------
// CPU of one process over the measured part of a run [% of one core] (utime + stime of every thread).
struct ProcessCpu {
  std::string name;
  double percent = kNaN;
};

struct LoopResult {
  LatencySummary latency;
  std::string launch_summary_line;   // what rmc launch printed, as a cross-check
  std::vector<ProcessCpu> cpu;       // rmc-bridge, rmc-controller, rmc-estimator, rmc-trajectory, rmc (launcher)
  std::string error;
};

// ---- CPU per process (from /proc) --------------------------------------------------------------------------------
struct CpuSample {
  pid_t pid = 0;
  std::string name;
  double cpu_seconds = 0;
};

std::optional<CpuSample> readCpu(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!in || !std::getline(in, text)) return std::nullopt;
  const auto open = text.find('('), close = text.rfind(')');
  if (open == std::string::npos || close == std::string::npos) return std::nullopt;
  CpuSample sample;
  sample.pid = pid;
  sample.name = text.substr(open + 1, close - open - 1);
  std::istringstream rest(text.substr(close + 2));
  std::vector<std::string> fields;
  std::string f;
  while (rest >> f) fields.push_back(f);
  if (fields.size() < 13) return std::nullopt;   // fields[11], [12]: utime, stime (stat fields 14, 15)
  const double ticks = static_cast<double>(sysconf(_SC_CLK_TCK));
  sample.cpu_seconds = (std::stod(fields[11]) + std::stod(fields[12])) / ticks;
  return sample;
}

// The launcher and its children (the services).
std::vector<CpuSample> sampleLaunch(pid_t launch) {
  std::vector<CpuSample> samples;
  if (auto s = readCpu(launch)) samples.push_back(*s);
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    std::ifstream in(entry.path() / "stat");
    std::string text;
    if (!std::getline(in, text)) continue;
    const auto close = text.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(text.substr(close + 2));
    std::string state;
    pid_t ppid = 0;
    rest >> state >> ppid;
    if (ppid != launch) continue;
    if (auto s = readCpu(static_cast<pid_t>(std::stoi(name)))) samples.push_back(*s);
  }
  return samples;
}

// Busy loops at normal priority (the "+load" configurations): `sh -c 'while :; do :; done'`, as the project's
// guide runs them.
struct BusyLoops {
  std::vector<ChildProcess> children;
  explicit BusyLoops(int count) : children(static_cast<std::size_t>(count)) {
    for (ChildProcess& c : children) {
      c.label = "busy loop";
      spawnChild(c, {"sh", "-c", "while :; do :; done"});
    }
  }
  ~BusyLoops() {
    for (ChildProcess& c : children) stopChild(c, 1.0);
  }
};

std::optional<std::vector<std::int64_t>> readLatencyCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::string line;
  std::getline(in, line);   // step,latency_ns
  std::vector<std::int64_t> values;
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    if (comma == std::string::npos) continue;
    values.push_back(std::stoll(line.substr(comma + 1)));
  }
  return values;
}

std::string findLine(const std::string& text, const std::string& prefix) {
  const auto at = text.find(prefix);
  if (at == std::string::npos) return {};
  return text.substr(at, text.find('\n', at) - at);
}

LoopResult runRealTimeLoop(const Options& options, const BenchConfig& config, int domain,
                           const std::filesystem::path& work_dir) {
  LoopResult result;
  const std::string latency_csv =
      (work_dir / ("latency-" + config.name + "-" + std::to_string(domain) + ".csv")).string();
  std::filesystem::remove(latency_csv);
  std::vector<std::string> args = {options.rmc, "launch", options.scenario, "--realtime", "--duration",
                                   std::to_string(options.seconds), "--domain", std::to_string(domain), "--loopback",
                                   "--latency-out", latency_csv, "--timeout", std::to_string(options.seconds + 60),
                                   "--log-level", "warn", "--rt-priority", std::to_string(options.rt_priority)};
  args.insert(args.end(), config.launch_dds_arguments.begin(), config.launch_dds_arguments.end());
  std::unique_ptr<BusyLoops> load;
  if (config.load > 0) load = std::make_unique<BusyLoops>(config.load);
  ChildProcess launch;
  launch.label = "rmc launch --realtime (" + config.name + ")";
  if (!spawnChild(launch, args)) {
    result.error = "cannot start " + options.rmc;
    return result;
  }
  // CPU per process over the middle of the run: from 3 s after the start (discovery, start-up done) to 1 s
  // before the scheduled end.
  const double cpu_begin_s = std::min(3.0, options.seconds / 4);
  const double cpu_end_s = std::max(cpu_begin_s + 0.5, options.seconds - 1.0);
  std::vector<CpuSample> before, after;
  double before_wall = 0, after_wall = 0;
  const double deadline = options.seconds + 90;
  while (true) {
    if (!waitForExit(launch, 0.2)) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - launch.started).count();
      if (stopRequested() || elapsed > deadline) {
        result.error = stopRequested() ? "interrupted" : "timed out";
        stopChild(launch);
        break;
      }
      if (before.empty() && elapsed >= cpu_begin_s) {
        before = sampleLaunch(launch.pid);
        before_wall = elapsed;
      } else if (after.empty() && elapsed >= cpu_end_s) {   // 1 s before the end (+ the launch's start-up before t = 0)
        after = sampleLaunch(launch.pid);
        after_wall = elapsed;
      }
      continue;
    }
    break;
  }
  load.reset();
  for (const CpuSample& b : before)
    for (const CpuSample& a : after)
      if (a.pid == b.pid && after_wall > before_wall)
        result.cpu.push_back({a.name, 100.0 * (a.cpu_seconds - b.cpu_seconds) / (after_wall - before_wall)});
  result.launch_summary_line = findLine(launch.output, "state->command latency");
  if (result.error.empty() && !exitedCleanly(launch))
    result.error = "rmc launch: " + describeExit(launch) + ":\n" + lastLines(launch.output, 8);
  const auto latencies = readLatencyCsv(latency_csv);
  if (latencies) result.latency = summarizeLatencies(*latencies);
  else if (result.error.empty()) result.error = "no latency CSV written (" + latency_csv + ")";
  std::filesystem::remove(latency_csv);
  return result;
}

// ---- the raw DDS round trip: this process <-> an echo child, no control code ----------------------------------
tr::ParticipantOptions participantOptions(const std::string& backend, int domain, const std::string& name) {
  tr::ParticipantOptions p;
  p.backend = backend;
  p.domain_id = domain;
  p.name = name;
  p.loopback_only = true;   // what `rmc launch --loopback` gives the services
  return p;
}

// The hidden --echo mode (the controller's side of the hop): one TorqueCommand per JointState, same step.
// It answers in the data callback, on the vendor's receive thread, as rmc-controller does (and ddsperf's pong).
int runEcho(const std::string& backend, int domain, double max_seconds, int rt_priority) {
  try {
    rmc::rt::RealTimeOptions rt;
    rt.priority = rt_priority;
    rmc::rt::applyRealTime(rt);   // before the participant: its threads inherit it
    auto participant = tr::makeParticipant(participantOptions(backend, domain, "rmc/bench/echo"));
    tr::Publisher<tr::TopicId::kTorqueCommand> commands(
        *participant, "bench", tr::qosFor(tr::TopicId::kTorqueCommand, tr::Mode::kRealTime));
    std::mutex mutex;
    tr::JointState state;
    tr::TorqueCommand command;
    command.robot.assign("bench");
    command.controller_id.assign("echo");
    command.strength = 100;
    command.tau.resize(kJoints);
    for (int i = 0; i < kJoints; ++i) command.tau[static_cast<std::size_t>(i)] = 0.1 * i;
    std::unique_ptr<tr::Subscriber<tr::TopicId::kJointState>> states;
    std::atomic<bool> ready{false};
    states = std::make_unique<tr::Subscriber<tr::TopicId::kJointState>>(
        *participant, "bench", tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime), [&](const tr::Event& e) {
          if (e.kind != tr::EventKind::kDataAvailable || !ready.load()) return;
          const std::lock_guard lock(mutex);
          while (states->take(state)) {
            command.session = state.session;
            command.step = state.step;
            command.setpoint_step = state.step;
            command.estimate_step = state.step;
            command.state_stamp_ns = state.stamp_ns;
            command.stamp_ns = tr::wallClockNs();
            commands.write(command);
          }
        });
    ready.store(true);
    const auto deadline = Clock::now() + std::chrono::duration<double>(max_seconds);
    while (!stopRequested() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ready.store(false);
    const std::lock_guard lock(mutex);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc_bench_loop --echo: %s\n", e.what());
    return 1;
  }
  return 0;
}

struct RawResult {
  LatencySummary latency;
  double late = 0;   // replies that came after the answer window (counted in misses too)
  std::string error;
};

void sleepUntilMonotonicNs(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = deadline_ns / 1'000'000'000;
  ts.tv_nsec = deadline_ns % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !stopRequested()) {
  }
}

// The bridge's side: state every 1 ms (absolute clock), then wait for the command of the same step until 0.9
// of the period has passed, taking it in the data callback (exactly the bridge's cycle, so both numbers
// mean the same thing).
void rawSide(const Options& options, const BenchConfig& config, int domain, ChildProcess& echo, RawResult& result);

RawResult measureRawRoundTrip(const Options& options, const BenchConfig& config, int domain) {
  RawResult result;
  ChildProcess echo;
  echo.label = "echo (" + config.controller_backend + ")";
  if (!spawnChild(echo, {selfExecutable(), "--echo", "--echo-dds", config.controller_backend, "--echo-domain",
                         std::to_string(domain), "--echo-seconds", std::to_string(options.seconds + 60),
                         "--echo-rt-priority", std::to_string(options.rt_priority)})) {
    result.error = "cannot start the echo process";
    return result;
  }
  // The bridge's side runs on a thread of its own at the loop's priority (its participant's threads inherit it;
  // this process and the children it starts stay at normal priority).
  std::thread side([&] { rawSide(options, config, domain, echo, result); });
  side.join();
  stopChild(echo);
  if (stopRequested() && result.error.empty()) result.error = "interrupted";
  return result;
}

void rawSide(const Options& options, const BenchConfig& config, int domain, ChildProcess& echo, RawResult& result) {
  if (options.rt_priority > 0) {
    sched_param parameters{};
    parameters.sched_priority = options.rt_priority;
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &parameters);
  }
  try {
    auto participant = tr::makeParticipant(participantOptions(config.bridge_backend, domain, "rmc/bench/raw"));
    tr::Publisher<tr::TopicId::kJointState> states(*participant, "bench",
                                                     tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime));
    // The command is taken in the data callback the moment it arrives, as the bridge does.
    std::atomic<std::int64_t> current_step{-1}, published_ns{0}, latency_now{-1}, late{0};
    std::mutex take_mutex;
    bool open = true;   // take_mutex
    tr::TorqueCommand command;
    std::unique_ptr<tr::Subscriber<tr::TopicId::kTorqueCommand>> commands_holder;
    commands_holder = std::make_unique<tr::Subscriber<tr::TopicId::kTorqueCommand>>(
        *participant, "bench", tr::qosFor(tr::TopicId::kTorqueCommand, tr::Mode::kRealTime),
        [&](const tr::Event& e) {
          if (e.kind != tr::EventKind::kDataAvailable) return;
          const std::lock_guard lock(take_mutex);
          if (!open) return;
          while (commands_holder->take(command)) {
            const std::int64_t k = current_step.load();
            if (command.step == k && latency_now.load() < 0) latency_now.store(tr::monotonicNs() - published_ns.load());
            else if (command.step < k) late.fetch_add(1);
          }
        });
    auto& commands = *commands_holder;
    // Before the subscriber is destroyed (on every way out): no callback touches it any more.
    struct Close {
      std::mutex& mutex;
      bool& open;
      ~Close() {
        const std::lock_guard lock(mutex);
        open = false;
      }
    } close_first{take_mutex, open};
    tr::JointState state;
    state.robot.assign("panda");   // the size of the bridge's message (robot name included)
    state.session = 0x5eed;
    state.period = 1e-3;
    double values[kJoints];
    for (int i = 0; i < kJoints; ++i) values[i] = 0.01 * i;
    state.q.assign(values, kJoints);
    state.qd.assign(values, kJoints);
    state.tau_measured.assign(values, kJoints);
    state.supervisor_state = tr::supervisor::kActive;

    const auto match_deadline = Clock::now() + std::chrono::seconds(30);
    while (states.matched() < 1 || commands.matched() < 1) {
      if (stopRequested() || Clock::now() > match_deadline || reapIfExited(echo)) {
        drainOutput(echo);
        result.error = stopRequested() ? "interrupted" : "echo never matched (" + describeExit(echo) + ") " +
                                                              lastLines(echo.output, 4);
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }

    const std::int64_t answer_window_ns = kPeriodNs * 9 / 10;
    auto runCycles = [&](std::int64_t first_step, std::int64_t cycles, std::vector<std::int64_t>* latencies,
                         bool stop_at_first_reply) {
      const std::int64_t start_ns = tr::monotonicNs() + kPeriodNs;
      for (std::int64_t c = 0; c < cycles && !stopRequested(); ++c) {
        const std::int64_t k = first_step + c;
        const std::int64_t cycle_ns = start_ns + c * kPeriodNs;
        sleepUntilMonotonicNs(cycle_ns);
        state.step = k;
        state.t = 1e-3 * static_cast<double>(k);
        state.stamp_ns = tr::wallClockNs();
        latency_now.store(-1);
        published_ns.store(tr::monotonicNs());
        current_step.store(k);
        states.write(state);
        // The window closes 0.9 T after the cycle start; the callback has recorded the arrival by then.
        sleepUntilMonotonicNs(cycle_ns + answer_window_ns);
        const std::int64_t latency = latency_now.load();
        if (latencies) latencies->push_back(latency);
        if (stop_at_first_reply && latency >= 0) return k + 1;
      }
      return first_step + cycles;
    };
    // Warm-up until the first reply (at most 10 s): the start-up of the echo is not a miss, as in the loop.
    const std::int64_t next_step = runCycles(0, 10'000, nullptr, true);
    std::vector<std::int64_t> latencies;
    const auto cycles = static_cast<std::int64_t>(std::llround(options.seconds * 1e9 / static_cast<double>(kPeriodNs)));
    latencies.reserve(static_cast<std::size_t>(cycles));
    runCycles(next_step, cycles, &latencies, false);
    result.latency = summarizeLatencies(latencies);
    result.latency.startup_steps = static_cast<double>(next_step);
    result.late = static_cast<double>(late.load());
    if (result.latency.answered == 0) result.error = "no reply from the echo";

  } catch (const std::exception& e) {
    result.error = e.what();
  }
}

// ---- ddsperf (Cyclone pairing only): its own ping/pong, same payload size, best effort ------------------------
struct DdsperfResult {
  bool ran = false;
  // Per-second lines of `ddsperf ping` (it prints half the round trip): medians of the per-second 50% and 99%,
  // max of max, sum of cnt.
  double median_us = kNaN, p99_us = kNaN, max_us = kNaN, count = 0;
  std::string sample_line;
  std::string error;
};

DdsperfResult runDdsperf(const Options& options, int domain) {
  DdsperfResult result;
  const std::vector<std::string> environment = {std::string("CYCLONEDDS_URI=") + kCycloneLoopbackUri};
  const std::string duration = std::to_string(static_cast<int>(std::ceil(options.seconds)));
  const std::string pong_duration = std::to_string(static_cast<int>(std::ceil(options.seconds)) + 5);
  ChildProcess pong, ping;
  pong.label = "ddsperf pong";
  ping.label = "ddsperf ping";
  // The same scheduling as the loop's processes (SCHED_FIFO at its priority), so both are measured alike.
  std::vector<std::string> prefix;
  if (options.rt_priority > 0) prefix = {"chrt", "-f", std::to_string(options.rt_priority)};
  auto command = [&](std::vector<std::string> args) {
    args.insert(args.begin(), prefix.begin(), prefix.end());
    return args;
  };
  if (!spawnChild(pong, command({"ddsperf", "-i", std::to_string(domain), "-u", "-D", pong_duration, "pong"}),
                  environment)) {
    result.error = "cannot start ddsperf";
    return result;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  if (reapIfExited(pong) && !exitedCleanly(pong)) {
    result.error = "ddsperf pong: " + describeExit(pong) + " " + lastLines(pong.output, 3);
    return result;
  }
  if (!spawnChild(ping, command({"ddsperf", "-i", std::to_string(domain), "-u", "-D", duration, "ping", "1kHz", "size",
                                 std::to_string(kJointStateWireBytes)}),
                  environment)) {
    result.error = "cannot start ddsperf ping";
    stopChild(pong);
    return result;
  }
  if (!waitForExit(ping, options.seconds + 20)) {
    result.error = stopRequested() ? "interrupted" : "ddsperf ping timed out";
    stopChild(ping);
  }
  stopChild(pong);
  result.ran = true;
  // "[pid] 1.000  host:pid size 247 mean 82.070us min 20.469us 50% 45.401us 90% 66.806us 99% 1118.769us
  //  max 2030.243us cnt 748"
  const std::regex line_pattern(R"(size \d+ mean ([\d.]+)us min ([\d.]+)us 50% ([\d.]+)us 90% ([\d.]+)us )"
                                R"(99% ([\d.]+)us max ([\d.]+)us cnt (\d+))");
  std::vector<double> medians, p99s;
  double max_us = kNaN;
  std::istringstream lines(ping.output);
  std::string line;
  while (std::getline(lines, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, line_pattern)) continue;
    medians.push_back(std::stod(m[3]));
    p99s.push_back(std::stod(m[5]));
    const double line_max = std::stod(m[6]);
    max_us = std::isnan(max_us) ? line_max : std::max(max_us, line_max);
    result.count += std::stod(m[7]);
    if (result.sample_line.empty()) result.sample_line = line.substr(line.find("size"));
  }
  result.median_us = medianOf(medians);
  result.p99_us = medianOf(p99s);
  result.max_us = max_us;
  if (medians.empty() && result.error.empty())
    result.error = "no latency lines from ddsperf ping (" + describeExit(ping) + "): " + lastLines(ping.output, 3);
  return result;
}

// ---- lockstep throughput ----------------------------------------------------------------------------------------
struct LockstepRun {
  double wall_s = kNaN;
  double steps = kNaN;
  std::string error;
};

LockstepRun runLockstep(const Options& options, const BenchConfig& config, double duration_s, int domain) {
  LockstepRun run;
  std::vector<std::string> args = {options.rmc, "launch", options.scenario, "--lockstep", "--duration",
                                   std::to_string(duration_s), "--domain", std::to_string(domain), "--loopback",
                                   "--timeout", std::to_string(duration_s * 10 + 60), "--log-level", "warn"};
  args.insert(args.end(), config.launch_dds_arguments.begin(), config.launch_dds_arguments.end());
  ChildProcess launch;
  launch.label = "rmc launch --lockstep (" + config.name + ")";
  if (!spawnChild(launch, args)) {
    run.error = "cannot start " + options.rmc;
    return run;
  }
  if (!waitForExit(launch, duration_s * 10 + 90)) {
    run.error = stopRequested() ? "interrupted" : "timed out";
    stopChild(launch);
    return run;
  }
  run.wall_s = std::chrono::duration<double>(launch.ended - launch.started).count();
  // "run: adaptive_slotine_li, lockstep, 10000 steps"
  std::smatch m;
  const std::regex steps_pattern(R"(run: [^,]+, lockstep, (\d+) steps)");
  if (std::regex_search(launch.output, m, steps_pattern)) run.steps = std::stod(m[1]);
  if (!exitedCleanly(launch)) run.error = "rmc launch: " + describeExit(launch) + ":\n" + lastLines(launch.output, 8);
  else if (std::isnan(run.steps)) run.error = "rmc launch printed no step count";
  return run;
}

struct LockstepResult {
  double wall_s = kNaN, startup_wall_s = kNaN;
  double steps = kNaN, startup_steps = kNaN;
  double steps_per_second = kNaN;       // steps / wall time from spawn to exit
  double net_steps_per_second = kNaN;   // start-up (the short run) subtracted
  std::string error;
};

// ---- one configuration, one round --------------------------------------------------------------------------------
struct RoundResult {
  LoopResult loop;
  RawResult raw;
  DdsperfResult ddsperf;
  LockstepResult lockstep;
};

double scenarioRateHz(const std::string& scenario) {
  std::ifstream in(scenario);
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, std::regex(R"(^rate_hz:\s*([\d.eE+-]+))"))) return std::stod(m[1]);
  }
  return 1000.0;
}

RoundResult runRound(const Options& options, const BenchConfig& config, DomainSequence& domains, double rate_hz) {
  RoundResult r;
  std::fprintf(stderr, "[%s] real-time loop, %.0f s ...\n", config.name.c_str(), options.seconds);
  r.loop = runRealTimeLoop(options, config, domains.next(), std::filesystem::temp_directory_path());
  if (!r.loop.launch_summary_line.empty())
    std::fprintf(stderr, "  rmc launch: %s\n", r.loop.launch_summary_line.c_str());
  if (!r.loop.error.empty()) std::fprintf(stderr, "  loop: %s\n", r.loop.error.c_str());
  if (stopRequested()) return r;

  std::fprintf(stderr, "[%s] raw round trip %s -> %s, %.0f s ...\n", config.name.c_str(), config.bridge_backend.c_str(),
               config.controller_backend.c_str(), options.seconds);
  r.raw = measureRawRoundTrip(options, config, domains.next());
  if (!r.raw.error.empty()) std::fprintf(stderr, "  raw: %s\n", r.raw.error.c_str());
  if (stopRequested()) return r;

  if (options.ddsperf && config.bridge_backend == "cyclonedds" && config.controller_backend == "cyclonedds") {
    std::fprintf(stderr, "[%s] ddsperf ping/pong, %.0f s ...\n", config.name.c_str(), options.seconds);
    r.ddsperf = runDdsperf(options, domains.next());
    if (!r.ddsperf.error.empty()) std::fprintf(stderr, "  ddsperf: %s\n", r.ddsperf.error.c_str());
    if (stopRequested()) return r;
  }

  std::fprintf(stderr, "[%s] lockstep %.1f s and %.1f s ...\n", config.name.c_str(), options.lockstep_seconds,
               options.lockstep_short_seconds);
  const LockstepRun full = runLockstep(options, config, options.lockstep_seconds, domains.next());
  const LockstepRun startup =
      stopRequested() ? LockstepRun{} : runLockstep(options, config, options.lockstep_short_seconds, domains.next());
  LockstepResult& l = r.lockstep;
  l.wall_s = full.wall_s;
  l.steps = full.steps;
  l.startup_wall_s = startup.wall_s;
  l.startup_steps = startup.steps;
  l.error = full.error.empty() ? startup.error : full.error;
  if (full.error.empty()) l.steps_per_second = options.lockstep_seconds * rate_hz / full.wall_s;
  if (full.error.empty() && startup.error.empty() && full.wall_s > startup.wall_s)
    l.net_steps_per_second = (full.steps - startup.steps) / (full.wall_s - startup.wall_s);
  if (!l.error.empty()) std::fprintf(stderr, "  lockstep: %s\n", l.error.c_str());
  return r;
}

// ---- reporting ------------------------------------------------------------------------------------------------
struct ConfigReport {
  BenchConfig config;
  std::vector<RoundResult> rounds;
  LatencySummary loop, raw;
  double raw_late = kNaN;
  double ddsperf_median_us = kNaN, ddsperf_p99_us = kNaN, ddsperf_max_us = kNaN;
  std::string ddsperf_sample_line;
  double lockstep_steps_per_second = kNaN, lockstep_net_steps_per_second = kNaN;
  double lockstep_wall_s = kNaN, lockstep_startup_wall_s = kNaN;
  std::vector<ProcessCpu> cpu;   // medians over rounds
  std::vector<std::string> errors;
};

void aggregate(ConfigReport& report) {
  std::vector<LatencySummary> loops, raws;
  std::vector<double> late, dp50, dp99, dmax, sps, net, wall, startup;
  for (const RoundResult& r : report.rounds) {
    if (r.loop.error.empty()) loops.push_back(r.loop.latency);
    else report.errors.push_back("loop: " + r.loop.error);
    if (r.raw.error.empty()) {
      raws.push_back(r.raw.latency);
      late.push_back(r.raw.late);
    } else {
      report.errors.push_back("raw: " + r.raw.error);
    }
    if (r.ddsperf.ran) {
      dp50.push_back(r.ddsperf.median_us);
      dp99.push_back(r.ddsperf.p99_us);
      dmax.push_back(r.ddsperf.max_us);
      if (report.ddsperf_sample_line.empty()) report.ddsperf_sample_line = r.ddsperf.sample_line;
      if (!r.ddsperf.error.empty()) report.errors.push_back("ddsperf: " + r.ddsperf.error);
    }
    if (!r.lockstep.error.empty()) report.errors.push_back("lockstep: " + r.lockstep.error);
    sps.push_back(r.lockstep.steps_per_second);
    net.push_back(r.lockstep.net_steps_per_second);
    wall.push_back(r.lockstep.wall_s);
    startup.push_back(r.lockstep.startup_wall_s);
  }
  std::map<std::string, std::vector<double>> cpu;
  for (const RoundResult& r : report.rounds)
    for (const ProcessCpu& c : r.loop.cpu) cpu[c.name].push_back(c.percent);
  for (const char* name : {"rmc-bridge", "rmc-controller", "rmc-estimator", "rmc-trajectory", "rmc"})
    if (cpu.count(name)) report.cpu.push_back({name, medianOf(cpu[name])});
  if (!loops.empty()) report.loop = medianSummary(loops);
  if (!raws.empty()) report.raw = medianSummary(raws);
  report.raw_late = medianOf(late);
  report.ddsperf_median_us = medianOf(dp50);
  report.ddsperf_p99_us = medianOf(dp99);
  report.ddsperf_max_us = medianOf(dmax);
  report.lockstep_steps_per_second = medianOf(sps);
  report.lockstep_net_steps_per_second = medianOf(net);
  report.lockstep_wall_s = medianOf(wall);
  report.lockstep_startup_wall_s = medianOf(startup);
}

std::string format(double value, int decimals = 0) {
  if (std::isnan(value)) return "–";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

std::string fourNumbers(const LatencySummary& s) {
  return format(s.median_us) + " / " + format(s.p99_us) + " / " + format(s.p999_us) + " / " + format(s.max_us);
}

const char* verdict(bool pass) { return pass ? "PASS" : "FAIL"; }

double cpuOf(const ConfigReport& r, const std::string& name) {
  for (const ProcessCpu& c : r.cpu)
    if (c.name == name) return c.percent;
  return kNaN;
}
double loopCpu(const ConfigReport& r) {   // the four services (the loop); the launcher's recorder apart
  double sum = 0;
  for (const char* name : {"rmc-bridge", "rmc-controller", "rmc-estimator", "rmc-trajectory"}) sum += cpuOf(r, name);
  return sum;
}
const ConfigReport* reportNamed(const std::vector<ConfigReport>& reports, const std::string& name) {
  for (const ConfigReport& r : reports)
    if (r.config.name == name) return &r;
  return nullptr;
}

void printReport(const Options& options, const std::vector<ConfigReport>& reports, double rate_hz) {
  // ddsperf of the Cyclone pairing is the floor of every config (the same host, the same size): its round trip is
  // twice what it prints.
  const ConfigReport* floor = nullptr;
  for (const ConfigReport& r : reports)
    if (!std::isnan(r.ddsperf_median_us) && (!floor || r.config.load == 0)) floor = &r;
  const double rtt_median = floor ? 2 * floor->ddsperf_median_us : kNaN;
  const double rtt_p99 = floor ? 2 * floor->ddsperf_p99_us : kNaN;
  std::printf("\n| config | loop median / p99 / p99.9 / max [us] | loop / ddsperf RTT (median, p99) | steps without "
              "a command (per 1000) | raw RTT median / p99 [us] | CPU bridge + controller + estimator + trajectory "
              "[%% of a core] (launcher) | lockstep x real time (net) |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const ConfigReport& r : reports) {
    const std::string pairing = r.config.bridge_backend == r.config.controller_backend
                                    ? r.config.name
                                    : r.config.name + " (" + r.config.bridge_backend + " -> " +
                                          r.config.controller_backend + ")";
    const double per_1000 = r.loop.answered > 0 ? 1000.0 * r.loop.misses / (r.loop.answered + r.loop.misses) : kNaN;
    std::printf("| %s | %s | %s, %s | %s (%s) | %s / %s | %s + %s + %s + %s = %s (%s) | %s (%s) |\n", pairing.c_str(),
                fourNumbers(r.loop).c_str(), format(r.loop.median_us / rtt_median, 2).c_str(),
                format(r.loop.p99_us / rtt_p99, 2).c_str(), format(r.loop.misses).c_str(), format(per_1000, 2).c_str(),
                format(r.raw.median_us).c_str(), format(r.raw.p99_us).c_str(), format(cpuOf(r, "rmc-bridge"), 1).c_str(),
                format(cpuOf(r, "rmc-controller"), 1).c_str(), format(cpuOf(r, "rmc-estimator"), 1).c_str(),
                format(cpuOf(r, "rmc-trajectory"), 1).c_str(), format(loopCpu(r), 1).c_str(),
                format(cpuOf(r, "rmc"), 1).c_str(), format(r.lockstep_steps_per_second / rate_hz, 1).c_str(),
                format(r.lockstep_net_steps_per_second / rate_hz, 1).c_str());
  }
  if (floor)
    std::printf("\nddsperf round trip (%s, ping 1 kHz, size %d, best effort, %s): median %s us, p99 %s us "
                "(twice what it prints: %s / %s us half round trip)\n",
                floor->config.name.c_str(), kJointStateWireBytes,
                options.rt_priority > 0 ? ("SCHED_FIFO " + std::to_string(options.rt_priority)).c_str() : "normal priority",
                format(rtt_median, 1).c_str(), format(rtt_p99, 1).c_str(), format(floor->ddsperf_median_us, 1).c_str(),
                format(floor->ddsperf_p99_us, 1).c_str());
  std::printf("\nGoals: loop median and p99 <= 2 x ddsperf's round trip; <= 1 step in 1000 without a command; under two "
              "busy loops <= 1 in 1000 and p99 <= 1.5 x the idle p99; lockstep >= 10 x real time; the loop's services "
              "< 30 %% of one core.\n");
  for (const ConfigReport& r : reports) {
    const double per_1000 = r.loop.answered > 0 ? 1000.0 * r.loop.misses / (r.loop.answered + r.loop.misses) : kNaN;
    const double round_trip_bound = 1e6 / r.raw.median_us / rate_hz;
    std::printf("- %s: median %s x RTT %s, p99 %s x RTT %s; %s per 1000 without a command %s; CPU %s %% %s",
                r.config.name.c_str(), format(r.loop.median_us / rtt_median, 2).c_str(),
                verdict(r.loop.median_us <= 2 * rtt_median), format(r.loop.p99_us / rtt_p99, 2).c_str(),
                verdict(r.loop.p99_us <= 2 * rtt_p99), format(per_1000, 2).c_str(), verdict(per_1000 <= 1.0),
                format(loopCpu(r), 1).c_str(), verdict(loopCpu(r) < 30.0));
    if (r.config.load > 0) {
      const ConfigReport* idle = reportNamed(reports, r.config.idle_name);
      const double ratio = idle ? r.loop.p99_us / idle->loop.p99_us : kNaN;
      std::printf("; under %d busy loops p99 %s x the idle p99 %s", r.config.load, format(ratio, 2).c_str(),
                  verdict(ratio <= 1.5));
    }
    if (!std::isnan(r.lockstep_steps_per_second))
      std::printf("; lockstep %s x (net %s x) real time %s, one raw round trip per step bounds it to %s x",
                  format(r.lockstep_steps_per_second / rate_hz, 1).c_str(),
                  format(r.lockstep_net_steps_per_second / rate_hz, 1).c_str(),
                  verdict(r.lockstep_net_steps_per_second / rate_hz >= 10), format(round_trip_bound, 1).c_str());
    std::printf("\n");
  }
  for (const ConfigReport& r : reports) {
    if (!std::isnan(r.lockstep_wall_s))
      std::printf("\nlockstep %s: %.1f s in %.2f s wall (spawn to exit), %.1f s in %.2f s (start-up estimate)\n",
                  r.config.name.c_str(), options.lockstep_seconds, r.lockstep_wall_s, options.lockstep_short_seconds,
                  r.lockstep_startup_wall_s);
    for (const std::string& e : r.errors) std::printf("\n%s: ERROR %s\n", r.config.name.c_str(), e.c_str());
  }
  std::printf("\nloop: %s s real time per config (rmc launch --rt-priority %d), misses counted from the first command; "
              "CPU from /proc over the middle of the run; raw: the same hop (JointState -> TorqueCommand, 7 joints) "
              "between this process and an echo process, %s s; %d round(s), medians over rounds.\n",
              format(options.seconds).c_str(), options.rt_priority, format(options.seconds).c_str(), options.rounds);
}

std::string jsonNumber(double v) { return std::isnan(v) || std::isinf(v) ? "null" : format(v, 3); }

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += std::string("\\") + c;
    else if (c == '\n') out += "\\n";
    else if (static_cast<unsigned char>(c) < 0x20) out += ' ';
    else out += c;
  }
  return out + "\"";
}

std::string jsonLatency(const LatencySummary& s) {
  return "{\"median_us\": " + jsonNumber(s.median_us) + ", \"p99_us\": " + jsonNumber(s.p99_us) +
         ", \"p999_us\": " + jsonNumber(s.p999_us) + ", \"max_us\": " + jsonNumber(s.max_us) +
         ", \"answered\": " + jsonNumber(s.answered) + ", \"misses\": " + jsonNumber(s.misses) +
         ", \"startup_steps\": " + jsonNumber(s.startup_steps) + "}";
}

bool writeJson(const std::string& path, const Options& options, const std::vector<ConfigReport>& reports,
               double rate_hz, const std::string& date) {
  std::ofstream out(path);
  if (!out) return false;
  out << "{\n  \"date\": " << jsonString(date) << ",\n  \"command\": " << jsonString(options.command_line)
      << ",\n  \"seconds\": " << jsonNumber(options.seconds) << ",\n  \"lockstep_seconds\": "
      << jsonNumber(options.lockstep_seconds) << ",\n  \"rate_hz\": " << jsonNumber(rate_hz)
      << ",\n  \"rounds\": " << options.rounds << ",\n  \"scenario\": " << jsonString(options.scenario)
      << ",\n  \"configs\": [\n";
  for (std::size_t i = 0; i < reports.size(); ++i) {
    const ConfigReport& r = reports[i];
    const double ratio = r.loop.p99_us / r.raw.p99_us;
    out << "    {\"name\": " << jsonString(r.config.name) << ", \"bridge\": " << jsonString(r.config.bridge_backend)
        << ", \"controller\": " << jsonString(r.config.controller_backend) << ",\n     \"loop\": "
        << jsonLatency(r.loop) << ",\n     \"raw\": " << jsonLatency(r.raw) << ", \"raw_late\": "
        << jsonNumber(r.raw_late) << ",\n     \"ddsperf_half_rtt\": {\"median_us\": " << jsonNumber(r.ddsperf_median_us)
        << ", \"p99_us\": " << jsonNumber(r.ddsperf_p99_us) << ", \"max_us\": " << jsonNumber(r.ddsperf_max_us)
        << "},\n     \"p99_ratio\": " << jsonNumber(ratio) << ",\n     \"lockstep\": {\"steps_per_second\": "
        << jsonNumber(r.lockstep_steps_per_second) << ", \"net_steps_per_second\": "
        << jsonNumber(r.lockstep_net_steps_per_second) << ", \"x_real_time\": "
        << jsonNumber(r.lockstep_steps_per_second / rate_hz) << ", \"net_x_real_time\": "
        << jsonNumber(r.lockstep_net_steps_per_second / rate_hz) << ", \"wall_s\": " << jsonNumber(r.lockstep_wall_s)
        << ", \"startup_wall_s\": " << jsonNumber(r.lockstep_startup_wall_s) << "},\n     \"goals\": {\"p99_ratio\": "
        << (ratio <= 1.5 ? "true" : "false") << ", \"zero_misses\": " << (r.loop.misses == 0 ? "true" : "false")
        << ", \"lockstep_20x\": " << (r.lockstep_steps_per_second / rate_hz >= 20 ? "true" : "false")
        << ", \"lockstep_20x_net\": " << (r.lockstep_net_steps_per_second / rate_hz >= 20 ? "true" : "false")
        << "},\n     \"rounds\": [";
    for (std::size_t k = 0; k < r.rounds.size(); ++k) {
      const RoundResult& round = r.rounds[k];
      out << (k ? ",\n       " : "\n       ") << "{\"loop\": " << jsonLatency(round.loop.latency)
          << ", \"raw\": " << jsonLatency(round.raw.latency) << ", \"lockstep_wall_s\": "
          << jsonNumber(round.lockstep.wall_s) << ", \"lockstep_startup_wall_s\": "
          << jsonNumber(round.lockstep.startup_wall_s) << "}";
    }
    out << "],\n     \"errors\": [";
    for (std::size_t k = 0; k < r.errors.size(); ++k) out << (k ? ", " : "") << jsonString(r.errors[k]);
    out << "]}" << (i + 1 < reports.size() ? "," : "") << "\n";
  }
  out << "  ]\n}\n";
  return static_cast<bool>(out);
}

// Killed Fast DDS processes leave /dev/shm segments behind (dds-facts.md); `fastdds shm clean` removes those
// whose owners are gone.
void cleanFastDdsSharedMemory() {
  ChildProcess clean;
  clean.label = "fastdds shm clean";
  if (!spawnChild(clean, {"fastdds", "shm", "clean"})) return;
  if (!waitForExit(clean, 30)) stopChild(clean, 2);
}

// ---- command line -----------------------------------------------------------------------------------------------
void printUsage() {
  std::printf(
      "rmc_bench_loop: the rmc control loop at 1 kHz per DDS configuration beside the raw DDS round trip, and\n"
      "lockstep throughput.\n"
      "  --seconds S            real-time seconds per config for the loop and for the raw round trip (30)\n"
      "  --lockstep-seconds L   simulated seconds of the lockstep run (10)\n"
      "  --configs LIST         fastdds,cyclonedds,mixed (mixed: bridge+trajectory on fastdds, the rest cyclonedds)\n"
      "  --scenario FILE        (config/scenarios/panda_adaptive_slotine_li.yaml)\n"
      "  --rounds R             rounds, configs interleaved round-robin; medians over rounds (1)\n"
      "  --json FILE            machine-readable results\n"
      "  --rmc PATH             the rmc executable (%s/bin/rmc)\n"
      "  --domain D             first DDS domain id, 210..232 (210); each run takes the next one\n"
      "  --no-ddsperf           skip the ddsperf ping/pong of the Cyclone pairing\n",
      RMC_BINARY_DIR);
}

std::vector<std::string> splitComma(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream stream(text);
  std::string part;
  while (std::getline(stream, part, ','))
    if (!part.empty()) parts.push_back(part);
  return parts;
}

}  // namespace

int main(int argc, char** argv) {
  installStopHandlers();
  std::vector<std::string> args(argv + 1, argv + argc);
  // Hidden: the echo child of the raw round trip.
  if (!args.empty() && args[0] == "--echo") {
    std::string backend = "fastdds";
    int domain = kFirstDomain;
    double seconds = 90;
    int priority = 0;
    for (std::size_t i = 1; i + 1 < args.size(); i += 2) {
      if (args[i] == "--echo-dds") backend = args[i + 1];
      else if (args[i] == "--echo-domain") domain = std::stoi(args[i + 1]);
      else if (args[i] == "--echo-seconds") seconds = std::stod(args[i + 1]);
      else if (args[i] == "--echo-rt-priority") priority = std::stoi(args[i + 1]);
    }
    return runEcho(backend, domain, seconds, priority);
  }

  Options options;
  options.command_line = "rmc_bench_loop";
  for (const std::string& a : args) options.command_line += " " + a;
  try {
    for (std::size_t i = 0; i < args.size(); ++i) {
      const std::string& flag = args[i];
      auto value = [&]() -> const std::string& {
        if (i + 1 >= args.size()) throw std::invalid_argument(flag + ": missing value");
        return args[++i];
      };
      if (flag == "--help" || flag == "-h") {
        printUsage();
        return 0;
      } else if (flag == "--seconds") options.seconds = std::stod(value());
      else if (flag == "--lockstep-seconds") options.lockstep_seconds = std::stod(value());
      else if (flag == "--configs") options.configs = splitComma(value());
      else if (flag == "--scenario") options.scenario = value();
      else if (flag == "--rounds") options.rounds = std::stoi(value());
      else if (flag == "--json") options.json = value();
      else if (flag == "--rmc") options.rmc = value();
      else if (flag == "--domain") options.first_domain = std::stoi(value());
      else if (flag == "--no-ddsperf") options.ddsperf = false;
      else if (flag == "--rt-priority") options.rt_priority = std::stoi(value());
      else throw std::invalid_argument("unknown option " + flag + " (--help lists them)");
    }
    if (!(options.seconds > 0) || !(options.lockstep_seconds > options.lockstep_short_seconds))
      throw std::invalid_argument("--seconds must be > 0 and --lockstep-seconds > 0.1");
    if (options.rounds < 1) throw std::invalid_argument("--rounds must be >= 1");
    if (options.rt_priority < 0) options.rt_priority = rmc::rt::realTimeAllowed(40) ? 40 : 0;
    if (options.rt_priority > 99) throw std::invalid_argument("--rt-priority: expected 0..99");
    if (options.first_domain < kFirstDomain || options.first_domain > kLastDomain)
      throw std::invalid_argument("--domain: expected 210..232 (tests/transport/README.md)");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc_bench_loop: %s\n", e.what());
    return 2;
  }
  std::vector<BenchConfig> configs;
  for (const std::string& name : options.configs) {
    const auto config = configByName(name);
    if (!config) {
      std::fprintf(stderr, "rmc_bench_loop: --configs: unknown \"%s\", expected fastdds, cyclonedds or mixed, each "
                           "optionally with +load (two busy loops beside it)\n",
                   name.c_str());
      return 2;
    }
    configs.push_back(*config);
  }
  if (access(options.rmc.c_str(), X_OK) != 0 || !std::filesystem::exists(options.scenario)) {
    std::fprintf(stderr, "rmc_bench_loop: need %s (ninja rmc) and %s\n", options.rmc.c_str(), options.scenario.c_str());
    return 2;
  }

  const std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  const double rate_hz = scenarioRateHz(options.scenario);
  std::fprintf(stderr, "rmc_bench_loop %s: %s, %zu config(s) x %d round(s)\n", date, options.scenario.c_str(),
               configs.size(), options.rounds);

  std::vector<ConfigReport> reports;
  for (const BenchConfig& c : configs) {
    ConfigReport report;
    report.config = c;
    reports.push_back(report);
  }
  DomainSequence domains(options.first_domain);
  // Round-robin: one round of every config before the next round, so slow drifts of the machine spread evenly.
  for (int round = 0; round < options.rounds && !stopRequested(); ++round)
    for (ConfigReport& report : reports) {
      if (stopRequested()) break;
      report.rounds.push_back(runRound(options, report.config, domains, rate_hz));
    }
  stopAllChildren();
  cleanFastDdsSharedMemory();
  if (stopRequested()) {
    std::fprintf(stderr, "rmc_bench_loop: interrupted; children stopped\n");
    return 130;
  }
  for (ConfigReport& report : reports) aggregate(report);
  std::printf("rmc_bench_loop, %s: %s\n", date, options.command_line.c_str());
  printReport(options, reports, rate_hz);
  if (!options.json.empty() && !writeJson(options.json, options, reports, rate_hz, date)) {
    std::fprintf(stderr, "rmc_bench_loop: cannot write %s\n", options.json.c_str());
    return 1;
  }
  return 0;
}
