// Supervised `rmc launch --manifest` (real DDS participants, domains 231 and 232, loopback):
//   - real time, kill -9 of the controller: the bridge goes to a controlled stop (STOPPING -> HOLD), the
//   launcher
//     restarts the controller per its policy, the bridge re-activates, the run completes with exit code 0 and
//     a run record. Restart-to-reactivation time is measured and printed.
//   - real time, more failures than max_restarts: the launch fails with a message naming the policy when the
//     bridge's run ends, and stops every service.
//   - lockstep, kill -9 of the controller: the run ends with an error (no restart: a restarted service cannot
//     rejoin the lockstep barrier).
// This test process watches the topics with a participant of its own and finds the services' pids in their
// status samples.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace {

namespace fs = std::filesystem;
namespace tr = rmc::transport;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kRmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios/";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `rmc launch ...` as a child process; its stdout and stderr go to files.
class Launch {
 public:
  explicit Launch(std::vector<std::string> args) {
    static int n = 0;
    const std::string base = (fs::temp_directory_path() / ("rmc-supervision-test-" + std::to_string(getpid()) + "-" +
                                                           std::to_string(++n))).string();
    out_ = base + ".out";
    err_ = base + ".err";
    args.insert(args.begin(), {kRmc, "launch"});
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (FILE* f = std::fopen(out_.c_str(), "w")) dup2(fileno(f), STDOUT_FILENO);
      if (FILE* f = std::fopen(err_.c_str(), "w")) dup2(fileno(f), STDERR_FILENO);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Launch() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      for (int i = 0; i < 1000 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i) std::this_thread::sleep_for(10ms);
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    // A failed launch keeps its service logs ("rmc launch: failed; service logs in DIR"): this test's are removed.
    const std::string text = output();
    const std::string marker = "service logs in ";
    if (const auto at = text.find(marker); at != std::string::npos) {
      const std::string dir = text.substr(at + marker.size(), text.find('\n', at) - at - marker.size());
      if (dir.rfind((fs::temp_directory_path() / "rmc-launch-").string(), 0) == 0) fs::remove_all(dir);
    }
    fs::remove(out_);
    fs::remove(err_);
  }
  // Exit code, or -1 if it did not exit within `timeout`.
  int wait(std::chrono::seconds timeout) {
    const auto end = Clock::now() + timeout;
    int status = 0;
    while (Clock::now() < end) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }
  std::string output() const { return readFile(out_) + readFile(err_); }

 private:
  pid_t pid_ = -1;
  std::string out_, err_;
};

class TempFile {
 public:
  TempFile(const std::string& suffix, const std::string& text) {
    static int n = 0;
    path_ = (fs::temp_directory_path() / ("rmc-supervision-" + std::to_string(getpid()) + "-" + std::to_string(++n) +
                                          suffix)).string();
    std::ofstream(path_) << text;
  }
  ~TempFile() { fs::remove(path_); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

class Observer {
 public:
  Observer(int domain, const std::string& robot, tr::Mode mode = tr::Mode::kRealTime)
      : participant_(tr::makeParticipant(options(domain))),
        states_(*participant_, robot, deepBestEffort(mode)),
        statuses_(*participant_, robot, tr::qosFor(tr::TopicId::kStatus, mode)) {}
  static tr::ParticipantOptions options(int domain) {
    tr::ParticipantOptions o;
    o.backend = "cyclonedds";
    o.domain_id = domain;
    o.name = "supervision-test-observer";
    o.loopback_only = true;
    return o;
  }
  static tr::QosProfile deepBestEffort(tr::Mode mode) {
    tr::QosProfile q = tr::qosFor(tr::TopicId::kJointState, mode);
    q.depth = 8192;
    q.deadline = tr::Nanoseconds(0);
    return q;
  }
  struct Sample {
    std::int64_t step;
    std::uint8_t supervisor_state;
    Clock::time_point seen;
    std::chrono::system_clock::time_point wall;
  };
  void poll() {
    while (states_.take(state_)) history.push_back({state_.step, state_.supervisor_state, Clock::now(), std::chrono::system_clock::now()});
    while (statuses_.take(status_)) {
      bool found = false;
      for (auto& s : statuses)
        if (s.service == status_.service) s = status_, found = true;
      if (!found) statuses.push_back(status_);
      if (status_.service.view() == "controller") controller_pids.push_back({status_.pid, Clock::now()});
    }
  }
  bool waitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      poll();
      if (condition()) return true;
      std::this_thread::sleep_for(2ms);
    }
    poll();
    return condition();
  }
  bool activeFor(std::size_t steps, std::size_t from = 0) const {
    if (history.size() < from + steps) return false;
    for (std::size_t i = history.size() - steps; i < history.size(); ++i)
      if (history[i].supervisor_state != tr::supervisor::kActive) return false;
    return true;
  }
  const tr::ServiceStatus* status(std::string_view service) const {
    for (const auto& s : statuses)
      if (s.service.view() == service) return &s;
    return nullptr;
  }
  std::unique_ptr<tr::Participant> participant_;
  tr::Subscriber<tr::TopicId::kJointState> states_;
  tr::Subscriber<tr::TopicId::kStatus> statuses_;
  tr::JointState state_;
  tr::ServiceStatus status_;
  std::vector<Sample> history;
  std::vector<tr::ServiceStatus> statuses;
  std::vector<std::pair<std::uint32_t, Clock::time_point>> controller_pids;   // every status of "controller"
};

std::string realTimeManifest(int domain, int max_restarts, double duration_s) {
  return "scenario: " + kScenarios + "panda_pick_and_place.yaml\n"
         "mode: realtime\n"
         "domain: " + std::to_string(domain) + "\n"
         "dds: cyclonedds\n"
         "loopback: true\n"
         "duration_s: " + std::to_string(duration_s) + "\n"
         "hosts: {local: {address: 127.0.0.1}}\n"
         "services:\n"
         "  bridge: {restart: never}\n"
         "  trajectory: {restart: on-failure}\n"
         "  estimator: {restart: on-failure}\n"
         "  controller: {restart: on-failure, max_restarts: " + std::to_string(max_restarts) +
         ", restart_delay_ms: 200}\n"
         "  recorder: {}\n";
}

bool alive(std::uint32_t pid) { return pid > 0 && ::kill(static_cast<pid_t>(pid), 0) == 0; }

TEST(LaunchSupervision, KilledControllerIsRestartedAndTheBridgeReactivates) {
  const int domain = 231;
  const TempFile manifest(".yaml", realTimeManifest(domain, 2, 14.0));
  const std::string csv = fs::temp_directory_path() / ("rmc-supervision-" + std::to_string(getpid()) + ".csv");
  Observer observer(domain, "panda");
  Launch launch({"--manifest", manifest.path(), "--out", csv});
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300); }, 30s)) << "never ACTIVE for 0.3 s\n"
                                                                              << launch.output();
  const tr::ServiceStatus* controller = observer.status("controller");
  ASSERT_NE(controller, nullptr);
  const std::uint32_t first_pid = controller->pid;
  ASSERT_TRUE(alive(first_pid));
  const std::size_t before_kill = observer.history.size();
  const auto killed_at = Clock::now();
  ASSERT_EQ(::kill(static_cast<pid_t>(first_pid), SIGKILL), 0);

  // Controlled stop: the bridge leaves ACTIVE (STOPPING, then HOLD).
  auto firstIndex = [&](std::size_t from, const std::function<bool(const Observer::Sample&)>& f) -> long {
    for (std::size_t i = from; i < observer.history.size(); ++i)
      if (f(observer.history[i])) return static_cast<long>(i);
    return -1;
  };
  ASSERT_TRUE(observer.waitFor([&] {
    return firstIndex(before_kill, [](auto& s) { return s.supervisor_state == tr::supervisor::kHold; }) >= 0;
  }, 10s)) << "no HOLD after kill -9 of the controller\n" << launch.output();
  const long stopping = firstIndex(before_kill, [](auto& s) { return s.supervisor_state == tr::supervisor::kStopping; });
  const long hold = firstIndex(before_kill, [](auto& s) { return s.supervisor_state == tr::supervisor::kHold; });
  ASSERT_GE(stopping, 0) << "HOLD without STOPPING";
  EXPECT_LT(stopping, hold);

  // The launcher restarts the controller (a new pid in its status) and the bridge becomes ACTIVE again.
  Clock::time_point restarted_seen{};
  ASSERT_TRUE(observer.waitFor([&] {
    for (const auto& [pid, when] : observer.controller_pids)
      if (pid != first_pid && alive(pid)) {
        restarted_seen = when;
        return true;
      }
    return false;
  }, 10s)) << "the controller was not restarted\n" << launch.output();
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300, static_cast<std::size_t>(hold)); }, 15s))
      << "the bridge did not re-activate after the restart\n" << launch.output();
  const long reactivated = firstIndex(static_cast<std::size_t>(hold), [](auto& s) {
    return s.supervisor_state == tr::supervisor::kActive;
  });
  ASSERT_GE(reactivated, 0);
  const auto& r = observer.history[static_cast<std::size_t>(reactivated)];
  const double kill_to_active_ms = std::chrono::duration<double, std::milli>(r.seen - killed_at).count();
  // The launcher logs "[HH:MM:SS.mmm] [launch] [info] restarted controller (pid N" in local time.
  const std::string log = launch.output();
  const auto at = log.find("] [launch] [info] restarted controller (pid");
  ASSERT_NE(at, std::string::npos) << log;
  const auto open = log.rfind('[', at);
  int hh = 0, mm = 0, ss = 0, ms = 0;
  ASSERT_EQ(std::sscanf(log.c_str() + open, "[%d:%d:%d.%d]", &hh, &mm, &ss, &ms), 4) << log.substr(open, 20);
  const std::time_t wall = std::chrono::system_clock::to_time_t(r.wall);
  std::tm local{};
  localtime_r(&wall, &local);
  const double active_ms_of_day =
      ((local.tm_hour * 60.0 + local.tm_min) * 60.0 + local.tm_sec) * 1000.0 +
      static_cast<double>(std::chrono::duration_cast<std::chrono::milliseconds>(r.wall.time_since_epoch()).count() % 1000);
  double restart_to_active_ms = active_ms_of_day - (((hh * 60.0 + mm) * 60.0 + ss) * 1000.0 + ms);
  if (restart_to_active_ms < -43200e3) restart_to_active_ms += 86400e3;   // across midnight
  (void)restarted_seen;
  const long steps_without_active = r.step - observer.history[before_kill].step;
  std::printf("[ measured ] kill -9 -> STOPPING %ld steps, -> HOLD %ld steps; controller restarted (launcher log) -> "
              "bridge ACTIVE %.0f ms; kill -> ACTIVE %.0f ms (%ld bridge steps)\n",
              static_cast<long>(observer.history[static_cast<std::size_t>(stopping)].step - observer.history[before_kill].step),
              static_cast<long>(observer.history[static_cast<std::size_t>(hold)].step - observer.history[before_kill].step),
              restart_to_active_ms, kill_to_active_ms, steps_without_active);
  // restart_delay_ms 200 + process start + discovery + the bridge's 100 ms in HOLD; generous for 2 shared cores.
  EXPECT_LT(kill_to_active_ms, 10000.0);
  EXPECT_GT(restart_to_active_ms, 0.0) << "ACTIVE before the restart?";
  EXPECT_GT(kill_to_active_ms, 200.0) << "ACTIVE again before restart_delay_ms passed?";

  // The run completes: exit 0, one restart reported, a run record.
  const int code = launch.wait(40s);
  const std::string out = launch.output();
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("controller failed: killed by signal Killed"), std::string::npos) << out;
  EXPECT_NE(out.find("restart policy on-failure: restarting in 200 ms (restart 1 of at most 2)"), std::string::npos) << out;
  EXPECT_NE(out.find("restarted controller (pid"), std::string::npos) << out;
  EXPECT_NE(out.find("restarts: 1 (controller 1)"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(csv) && fs::file_size(csv) > 1000) << out;
  EXPECT_FALSE(alive(first_pid));
  for (const auto& [pid, when] : observer.controller_pids) EXPECT_FALSE(alive(pid)) << "controller " << pid << " left running";
  fs::remove(csv);
}

// The restarts used up: the launch fails, naming the policy, once the bridge's run is over (the bridge holds
// the robot meanwhile and its steps are recorded: issue 13, part 5), and every service is stopped.
TEST(LaunchSupervision, MoreFailuresThanMaxRestartsFailTheLaunchAndStopEverything) {
  const int domain = 232;
  const double duration_s = 15.0;
  const TempFile manifest(".yaml", realTimeManifest(domain, 1, duration_s));
  Observer observer(domain, "panda");
  const auto started = Clock::now();
  Launch launch({"--manifest", manifest.path()});
  std::vector<std::uint32_t> killed;
  for (int round = 0; round < 2; ++round) {
    std::uint32_t pid = 0;
    ASSERT_TRUE(observer.waitFor([&] {
      const tr::ServiceStatus* c = observer.status("controller");
      if (!c || !alive(c->pid) || std::find(killed.begin(), killed.end(), c->pid) != killed.end()) return false;
      pid = c->pid;
      return true;
    }, 30s)) << "round " << round << ": no running controller\n" << launch.output();
    ASSERT_EQ(::kill(static_cast<pid_t>(pid), SIGKILL), 0);
    killed.push_back(pid);
  }
  const auto second_kill = Clock::now();
  const int code = launch.wait(90s);
  const double stop_s = std::chrono::duration<double>(Clock::now() - second_kill).count();
  const double launch_s = std::chrono::duration<double>(Clock::now() - started).count();
  const std::string out = launch.output();
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("controller failed: killed by signal Killed"), std::string::npos) << out;
  EXPECT_NE(
      out.find("restart policy on-failure: max_restarts 1 reached (1 restarts done): the launch fails; the "
               "bridge's steps are recorded until its run ends"),
      std::string::npos)
      << out;
  EXPECT_NE(out.find("rmc launch: failed: controller failed: killed by signal Killed"), std::string::npos)
      << out;
  EXPECT_NE(out.find("bridge exited"), std::string::npos) << "the bridge's run ended by itself\n" << out;
  EXPECT_GE(launch_s, duration_s) << out;
  // Every other service was stopped by the launcher.
  for (const char* service : {"bridge", "trajectory", "estimator"}) {
    const tr::ServiceStatus* s = observer.status(service);
    ASSERT_NE(s, nullptr) << service;
    EXPECT_FALSE(alive(s->pid)) << service << " still running";
  }
  std::printf("[ measured ] second kill -> launch exit %.2f s (the bridge's run: %.0f s)\n", stop_s,
              duration_s);
}

// The bridge restarted by the launcher starts a new session (in HOLD, then ACTIVE on the controller's commands);
// the other services follow it and the run (the new bridge's duration) completes.
TEST(LaunchSupervision, KilledBridgeIsRestartedAndTheServicesFollowItsNewSession) {
  const int domain = 232;
  std::string text = realTimeManifest(domain, 2, 15.0);
  text.replace(text.find("bridge: {restart: never}"), std::string("bridge: {restart: never}").size(),
               "bridge: {restart: on-failure, max_restarts: 1, restart_delay_ms: 300}");
  const TempFile manifest(".yaml", text);
  Observer observer(domain, "panda");
  Launch launch({"--manifest", manifest.path()});
  // 300 ACTIVE steps in a row (a loaded 2-core machine interrupts the loop now and then: controlled stops).
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300); }, 30s)) << launch.output();
  const tr::ServiceStatus* bridge = observer.status("bridge");
  ASSERT_NE(bridge, nullptr);
  const std::uint32_t first_pid = bridge->pid, first_session = bridge->session;
  const auto killed_at = Clock::now();
  ASSERT_EQ(::kill(static_cast<pid_t>(first_pid), SIGKILL), 0);
  const std::size_t before = observer.history.size();
  ASSERT_TRUE(observer.waitFor([&] {
    const tr::ServiceStatus* b = observer.status("bridge");
    return b && b->pid != first_pid && b->session != first_session && observer.activeFor(300, before);
  }, 30s)) << "the restarted bridge never became ACTIVE\n" << launch.output();
  std::printf("[ measured ] bridge kill -9 -> restarted bridge ACTIVE for 300 steps: %.0f ms\n",
              std::chrono::duration<double, std::milli>(Clock::now() - killed_at).count());
  const int code = launch.wait(40s);
  const std::string out = launch.output();
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("bridge failed: killed by signal Killed"), std::string::npos) << out;
  EXPECT_NE(out.find("restarts: 1 (bridge 1)"), std::string::npos) << out;
}

// Hot standby under supervision (like deploy/manifests/hot_standby.yaml): kill -9 of the strong controller: the
// launcher restarts it, the system converges to ACTIVE with controller-a back, and the run completes. The steps
// not ACTIVE while it is down and after its return are printed: a failover without a stop is the bridge's
// property (rmc_test_realtime HotStandbyTakesOverWithoutAStop); here, on a loaded 2-core machine, both the
// failover and the takeover by the just-started strong controller sometimes cost a controlled stop
// ("no command for 0.021 s").
TEST(LaunchSupervision, HotStandbyStrongControllerIsRestartedAndTheSystemConverges) {
  const int domain = 231;
  const TempFile manifest(".yaml", "scenario: " + kScenarios + "panda_pick_and_place.yaml\n"
                                   "mode: realtime\ndomain: 231\ndds: cyclonedds\nloopback: true\nduration_s: 12\n"
                                   "hosts: {local: {address: 127.0.0.1}}\n"
                                   "services:\n"
                                   "  bridge: {}\n  trajectory: {}\n  estimator: {}\n"
                                   "  controller:\n"
                                   "    - {name: controller-a, strength: 100, restart: on-failure, restart_delay_ms: 200}\n"
                                   "    - {name: controller-b, strength: 50, restart: on-failure, restart_delay_ms: 200}\n"
                                   "  recorder: {}\n");
  Observer observer(domain, "panda");
  Launch launch({"--manifest", manifest.path()});
  ASSERT_TRUE(observer.waitFor([&] {
    const tr::ServiceStatus* b = observer.status("controller-b");
    return observer.activeFor(300) && b && b->state == tr::service_state::kRunning && observer.status("controller-a");
  }, 30s)) << launch.output();
  const std::uint32_t strong = observer.status("controller-a")->pid;
  const std::size_t before = observer.history.size();
  ASSERT_EQ(::kill(static_cast<pid_t>(strong), SIGKILL), 0);
  // While controller-a is down (until the launcher logs its restart), the bridge follows controller-b: not one
  // step leaves ACTIVE.
  std::size_t back = 0;
  ASSERT_TRUE(observer.waitFor([&] {
    if (launch.output().find("restarted controller-a (pid") == std::string::npos) return false;
    back = observer.history.size();
    return true;
  }, 15s)) << "controller-a was not restarted\n" << launch.output();
  std::size_t not_active_while_down = 0;
  for (std::size_t i = before; i < back; ++i)
    not_active_while_down += observer.history[i].supervisor_state != tr::supervisor::kActive;
  EXPECT_GT(back, before + 100) << "controller-a back after fewer than 100 steps?";
  // Its return: the system converges to ACTIVE (its takeover may cost a short controlled stop: counted, printed).
  ASSERT_TRUE(observer.waitFor([&] {
    const tr::ServiceStatus* a = observer.status("controller-a");
    return a && alive(a->pid) && a->state == tr::service_state::kRunning && observer.activeFor(300, back);
  }, 15s)) << "not ACTIVE again after controller-a's return\n" << launch.output();
  std::size_t not_active_after = 0;
  for (std::size_t i = back; i < observer.history.size(); ++i)
    not_active_after += observer.history[i].supervisor_state != tr::supervisor::kActive;
  std::printf("[ measured ] hot standby: controller-a down %zu steps, of which not ACTIVE %zu; after its return "
              "%zu steps not ACTIVE\n",
              back - before, not_active_while_down, not_active_after);
  const int code = launch.wait(40s);
  const std::string out = launch.output();
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("restarts: 1 (controller-a 1)"), std::string::npos) << out;
}

TEST(LaunchSupervision, LockstepCrashEndsTheRunWithoutARestart) {
  const int domain = 231;
  const TempFile manifest(".yaml", "scenario: " + kScenarios + R"(planar2_adaptive_slotine_li.yaml
mode: lockstep
domain: 231
dds: cyclonedds
loopback: true
overrides: [duration_s=120]
hosts: {local: {address: 127.0.0.1}}
services:
  bridge: {}
  trajectory: {}
  estimator: {}
  controller: {restart: on-failure, max_restarts: 3, restart_delay_ms: 100}
  recorder: {}
)");
  (void)domain;
  Observer observer(231, "2dof_planar", tr::Mode::kLockstep);
  Launch launch({"--manifest", manifest.path()});
  std::uint32_t pid = 0;
  ASSERT_TRUE(observer.waitFor([&] {
    const tr::ServiceStatus* b = observer.status("bridge");
    const tr::ServiceStatus* c = observer.status("controller");
    if (!b || !c || b->state != tr::service_state::kRunning || b->last_step < 100) return false;
    pid = c->pid;
    return alive(pid);
  }, 60s)) << "the lockstep run did not start\n" << launch.output();
  ASSERT_EQ(::kill(static_cast<pid_t>(pid), SIGKILL), 0);
  const int code = launch.wait(30s);
  const std::string out = launch.output();
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("controller failed: killed by signal Killed"), std::string::npos) << out;
  EXPECT_NE(out.find("a restarted service cannot rejoin the lockstep barrier"), std::string::npos) << out;
  EXPECT_NE(out.find("restart policy on-failure applies in real time only"), std::string::npos) << out;
  EXPECT_EQ(out.find("restarted controller"), std::string::npos) << out;
}

}  // namespace
