// The record covers every fault (issue 13, part 5): `rmc launch SCENARIO --realtime --out run.csv`, kill -9
// of rmc-controller mid-run (Cyclone DDS, loopback, domain 81, the services at SCHED_FIFO where allowed): the
// launch keeps recording the bridge's steps until the bridge's run ends, and then fails naming the controller
// and its log. The record reaches the end of the bridge's run, shows the controlled stop (the supervisor's
// transitions the launch logs from the record; the safety_state column where the record has it) and the robot
// at rest in its last rows.
// This test process watches joint_state with a participant of its own (to kill in mid-run, while ACTIVE).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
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

constexpr int kDomain = 81;
const std::string kRmc = std::string(RMC_BINARY_DIR) + "/bin/rmc";
const std::string kScenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pick_and_place.yaml";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// `rmc launch ...` as a child process; stdout and stderr into files.
class Launch {
 public:
  explicit Launch(std::vector<std::string> args) {
    const std::string base =
        (fs::temp_directory_path() / ("rmc-fault-record-" + std::to_string(getpid()))).string();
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
      for (int i = 0; i < 1500 && waitpid(pid_, nullptr, WNOHANG) == 0; ++i)
        std::this_thread::sleep_for(10ms);
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    const std::string text = output();
    const std::string marker = "service logs in ";
    if (const auto at = text.find(marker); at != std::string::npos) {
      const std::string dir = text.substr(at + marker.size(), text.find('\n', at) - at - marker.size());
      if (dir.rfind((fs::temp_directory_path() / "rmc-launch-").string(), 0) == 0) fs::remove_all(dir);
    }
    fs::remove(out_);
    fs::remove(err_);
  }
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

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  long column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<long>(i);
    return -1;
  }
};

// Numbers; the supervisor state names of a safety_state column (INIT, HOLD, ...) are read as their codes.
Csv readCsv(const std::string& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string cell;
    std::vector<std::string> cells;
    while (std::getline(fields, cell, ',')) cells.push_back(cell);
    if (first) {
      csv.header = cells;
      first = false;
      continue;
    }
    std::vector<double> row;
    for (const std::string& c : cells) {
      double v = std::nan("");
      if (c == "HOLD")
        v = tr::supervisor::kHold;
      else if (c == "ACTIVE")
        v = tr::supervisor::kActive;
      else if (c == "STOPPING")
        v = tr::supervisor::kStopping;
      else if (c == "FAULT")
        v = tr::supervisor::kFault;
      else if (c == "INIT")
        v = tr::supervisor::kInit;
      else if (!c.empty() &&
               (std::isdigit(static_cast<unsigned char>(c[0])) || c[0] == '-' || c[0] == 'n' || c[0] == 'i'))
        v = std::strtod(c.c_str(), nullptr);
      row.push_back(v);
    }
    csv.rows.push_back(row);
  }
  return csv;
}

TEST(LaunchFaultRecord, KilledControllerTheRecordReachesTheEndOfTheBridgesRunAndTheLaunchFails) {
  const double duration_s = 5.0;
  const long steps = std::lround(duration_s * 1000.0);
  const std::string csv_path =
      (fs::temp_directory_path() / ("rmc-fault-record-" + std::to_string(getpid()) + ".csv")).string();
  fs::remove(csv_path);

  tr::ParticipantOptions o;
  o.backend = "cyclonedds";
  o.domain_id = kDomain;
  o.name = "fault-record-test-observer";
  o.loopback_only = true;
  auto participant = tr::makeParticipant(o);
  tr::QosProfile state_qos = tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime);
  state_qos.depth = 8192;
  state_qos.deadline = tr::Nanoseconds(0);
  tr::Subscriber<tr::TopicId::kJointState> states(*participant, "panda", state_qos);
  tr::Subscriber<tr::TopicId::kStatus> statuses(*participant, "panda",
                                                tr::qosFor(tr::TopicId::kStatus, tr::Mode::kRealTime));

  const auto started = Clock::now();
  Launch launch({kScenario, "--realtime", "--dds", "cyclonedds", "--loopback", "--domain",
                 std::to_string(kDomain), "--duration", "5", "--out", csv_path});

  // Kill the controller once the bridge has been ACTIVE for 1 s.
  tr::JointState js;
  tr::ServiceStatus status;
  std::uint32_t controller_pid = 0;
  long active_steps = 0;
  std::int64_t kill_step = -1, last_step = -1;
  const auto give_up = Clock::now() + 30s;
  while (Clock::now() < give_up && kill_step < 0) {
    while (statuses.take(status))
      if (status.service.view() == "controller" && status.pid != 0) controller_pid = status.pid;
    while (states.take(js)) {
      last_step = js.step;
      active_steps = js.supervisor_state == tr::supervisor::kActive ? active_steps + 1 : 0;
    }
    if (active_steps >= 1000 && controller_pid != 0) {
      ASSERT_EQ(::kill(static_cast<pid_t>(controller_pid), SIGKILL), 0);
      kill_step = last_step;
    }
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_GE(kill_step, 0) << "the bridge was never ACTIVE for 1 s with a controller\n" << launch.output();

  const int code = launch.wait(60s);
  const double launch_s = std::chrono::duration<double>(Clock::now() - started).count();
  const std::string out = launch.output();
  // The launch fails naming the dead service and its log, after the bridge's run (5 s), not at the kill.
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("controller failed: killed by signal Killed (log: "), std::string::npos) << out;
  EXPECT_NE(out.find("the bridge's steps are recorded until its run ends"), std::string::npos) << out;
  EXPECT_NE(out.find("rmc launch: failed: controller failed: killed by signal Killed (log: /"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("bridge exited"), std::string::npos) << "the bridge's run ended by itself\n" << out;
  EXPECT_GE(launch_s, duration_s) << out;

  // The record: a row for every step of the bridge's run (real time: 0..steps-2, each with its next state).
  ASSERT_TRUE(fs::exists(csv_path)) << out;
  const Csv csv = readCsv(csv_path);
  fs::remove(csv_path);
  ASSERT_GT(csv.rows.size(), 100u) << out;
  const long t = csv.column("t");
  ASSERT_EQ(t, 0);
  const double last_t = csv.rows.back()[0];
  EXPECT_NEAR(last_t, static_cast<double>(steps - 2) * 1e-3, 1e-9)
      << "the record ends before the bridge's run: " << out;
  // Rows after the kill: every bridge step (a gap only where the recorder lost a sample, none on loopback
  // normally; allow a few).
  std::size_t after_kill = 0;
  for (const auto& row : csv.rows)
    if (row[0] > static_cast<double>(kill_step) * 1e-3) ++after_kill;
  const std::size_t expected_after = static_cast<std::size_t>(steps - 2 - kill_step);
  EXPECT_GE(after_kill + 20, expected_after)
      << "rows after the kill: " << after_kill << " of " << expected_after;
  std::printf(
      "[ measured ] kill -9 of the controller at step %lld; record: %zu rows (of %ld bridge steps), %zu "
      "after "
      "the kill, last t %.3f s; launch %.1f s\n",
      static_cast<long long>(kill_step), csv.rows.size(), steps - 1, after_kill, last_t, launch_s);

  // The controlled stop, from the launch's log of the record's supervisor states, and the rest.
  const std::regex stop_re(
      "record: supervisor .*ACTIVE -> STOPPING at step ([0-9]+) \\((command_deadline_missed|"
      "controller_liveliness_lost)\\)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, stop_re)) << out;
  const long stop_row = std::stol(m[1].str());
  EXPECT_GE(stop_row, kill_step - 50) << out;
  EXPECT_LE(stop_row, kill_step + 200) << out;
  EXPECT_NE(out.find("STOPPING -> HOLD at step"), std::string::npos) << out;
  if (const long state = csv.column("safety_state");
      state >= 0) {  // the record's own column, where it has one
    EXPECT_EQ(csv.rows.back()[static_cast<std::size_t>(state)], tr::supervisor::kHold);
  }
  // The robot at rest in the last 500 rows (0.5 s): no joint moves (position span), every |qd_i| small. (The
  // bridge's HOLD with gains scaled by M_ii alone limit-cycles on panda when panda_joint2 is near 0: joints 1
  // and 3 chatter at up to 0.1 rad/s in antiphase within 1 mrad; a hold through M(q_hold) is at rest.)
  double largest = 0.0, largest_span = 0.0;
  for (int i = 0; i < 7; ++i) {
    const long qd = csv.column("qd." + std::to_string(i)), q = csv.column("q." + std::to_string(i));
    ASSERT_GE(qd, 0);
    ASSERT_GE(q, 0);
    double low = INFINITY, high = -INFINITY;
    for (std::size_t r = csv.rows.size() - 500; r < csv.rows.size(); ++r) {
      largest = std::max(largest, std::fabs(csv.rows[r][static_cast<std::size_t>(qd)]));
      low = std::min(low, csv.rows[r][static_cast<std::size_t>(q)]);
      high = std::max(high, csv.rows[r][static_cast<std::size_t>(q)]);
    }
    largest_span = std::max(largest_span, high - low);
  }
  EXPECT_LT(largest_span, 5e-3) << "a joint moves at the end of the record";
  EXPECT_LT(largest, 1e-2) << "the robot is not at rest at the end of the record (|qd| up to " << largest
                           << " rad/s: a limit cycle in HOLD?)";
  std::printf(
      "[ measured ] controlled stop in the record at step %ld (kill at %lld); last 500 rows: max |qd| %.2e "
      "rad/s, largest position span %.2e rad\n",
      stop_row, static_cast<long long>(kill_step), largest, largest_span);
}

}  // namespace
