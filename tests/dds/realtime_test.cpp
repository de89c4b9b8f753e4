// Real-time multi-process tests: the services run as separate processes over real DDS participants; this
// test process watches the topics (and writes garbage) with a participant of its own.
//   - kill -9 of the controller: controlled stop within the documented bound, velocities to zero, HOLD;
//     restart: ACTIVE again without a torque jump.
//   - hot standby: kill -9 of the strong controller: the bridge follows the standby without a stop.
//   - garbage on torque_command and joint_state: rejected, counted; nothing non-finite or out of limits
//     reaches the driver (joint_state.tau_measured is what the driver applied); a rogue setpoint writer is not
//     followed; a rogue's enable requests after an operator stop leave the robot stopped.
// Times are counted in bridge steps (1 ms), which the shared 2-core CI machine disturbs less than wall time.
#include <gtest/gtest.h>

#include <fstream>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "rmc/transport/qos.hpp"
#include "run_command.hpp"
#include "rmc/transport/transport.hpp"

namespace {

namespace tr = rmc::transport;
using namespace std::chrono_literals;

const std::string kBin = std::string(RMC_BINARY_DIR) + "/bin/";
// Pick and place: starts and ends at rest (a sine starts at full speed, whose start-up kick can trip the
// bridge's velocity limits on joint 7).
const std::string kScenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pick_and_place.yaml";
// panda URDF effort limits [N m]
const double kEffort[7] = {87, 87, 87, 87, 12, 12, 12};

class Process {
 public:
  Process() = default;
  Process(const std::string& service, std::vector<std::string> args) : name_(service) {
    args.insert(args.begin(), kBin + "rmc-" + service);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    static int started = 0;
    const std::string log = "/tmp/rmc-realtime-test-" + std::to_string(getpid()) + "-" + std::to_string(++started) +
                            "-" + service + ".log";
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (FILE* f = std::fopen(log.c_str(), "w")) {
        dup2(fileno(f), STDERR_FILENO);
        dup2(fileno(f), STDOUT_FILENO);
      }
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  Process(Process&& o) noexcept : name_(std::move(o.name_)), pid_(o.pid_) { o.pid_ = -1; }
  Process& operator=(Process&& o) noexcept {
    stop();
    name_ = std::move(o.name_);
    pid_ = o.pid_;
    o.pid_ = -1;
    return *this;
  }
  ~Process() { stop(); }
  void kill9() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  bool alive() const { return pid_ > 0 && waitpid(pid_, nullptr, WNOHANG) == 0; }
  // SIGTERM and wait (bounded); the exit code (-1 if it had to be killed).
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 500; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(10ms);
    }
    kill9();
    return -1;
  }

 private:
  std::string name_;
  pid_t pid_ = -1;
};

std::vector<std::string> serviceArgs(const std::string& dds, int domain, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {kScenario, "--realtime", "--dds", dds, "--domain", std::to_string(domain),
                                   "--loopback", "--duration", "150", "--log-level", "info"};
  if (const char* config = std::getenv("RMC_TEST_SERVICE_CONFIG")) args.insert(args.end(), {"--config", config});
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

// The test's own view of the topics.
class Observer {
 public:
  Observer(const std::string& dds, int domain)
      : participant_(tr::makeParticipant(options(dds, domain))),
        states_(*participant_, "panda", deepBestEffort(tr::TopicId::kJointState)),
        events_(*participant_, "panda", tr::qosFor(tr::TopicId::kSafetyEvent, tr::Mode::kRealTime)),
        statuses_(*participant_, "panda", tr::qosFor(tr::TopicId::kStatus, tr::Mode::kRealTime)) {}

  static tr::ParticipantOptions options(const std::string& dds, int domain) {
    tr::ParticipantOptions o;
    o.backend = dds;
    o.domain_id = domain;
    o.name = "test-observer";
    o.loopback_only = true;
    o.fastdds_shared_memory = std::getenv("RMC_TEST_OBSERVER_SHM") != nullptr;
    return o;
  }
  static tr::QosProfile deepBestEffort(tr::TopicId topic) {
    tr::QosProfile q = tr::qosFor(topic, tr::Mode::kRealTime);
    q.depth = 8192;
    q.deadline = tr::Nanoseconds(0);
    return q;
  }

  // Takes every new sample; states are appended to `history`.
  void poll() {
    while (states_.take(state_)) history.push_back(state_);
    while (events_.take(event_)) safety_events.push_back(event_);
    while (statuses_.take(status_)) {
      bool found = false;
      for (auto& s : statuses)
        if (s.service == status_.service) s = status_, found = true;
      if (!found) statuses.push_back(status_);
    }
  }
  // Polls until `condition` holds or `timeout` passes.
  bool waitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      poll();
      if (condition()) return true;
      std::this_thread::sleep_for(2ms);
    }
    poll();
    return condition();
  }
  bool activeFor(std::size_t steps) const {
    if (history.size() < steps) return false;
    for (std::size_t i = history.size() - steps; i < history.size(); ++i)
      if (history[i].supervisor_state != tr::supervisor::kActive) return false;
    return true;
  }
  const tr::ServiceStatus* status(std::string_view service) const {
    for (const auto& s : statuses)
      if (s.service.view() == service) return &s;
    return nullptr;
  }
  // Nothing non-finite or out of limits was ever applied.
  void expectEveryAppliedTorqueSafe() const {
    for (const tr::JointState& s : history) {
      ASSERT_EQ(s.tau_measured.size(), 7u);
      for (std::size_t i = 0; i < 7; ++i) {
        ASSERT_TRUE(std::isfinite(s.tau_measured[i])) << "step " << s.step << " joint " << i;
        ASSERT_LE(std::abs(s.tau_measured[i]), kEffort[i] * (1 + 1e-12)) << "step " << s.step << " joint " << i;
      }
    }
  }

  std::unique_ptr<tr::Participant> participant_;
  tr::Subscriber<tr::TopicId::kJointState> states_;
  tr::Subscriber<tr::TopicId::kSafetyEvent> events_;
  tr::Subscriber<tr::TopicId::kStatus> statuses_;
  tr::JointState state_;
  tr::SafetyEvent event_;
  tr::ServiceStatus status_;
  std::vector<tr::JointState> history;
  std::vector<tr::SafetyEvent> safety_events;
  std::vector<tr::ServiceStatus> statuses;
};

struct Vendor {
  const char* name;
  int domain_offset;
};

class RealTime : public ::testing::TestWithParam<Vendor> {
 protected:
  std::string dds() const { return GetParam().name; }
  int domain(int base) const { return base + GetParam().domain_offset; }
};

// Steps between two joint_state samples' first occurrence of a condition.
std::int64_t firstStep(const std::vector<tr::JointState>& history, std::size_t from,
                       const std::function<bool(const tr::JointState&)>& condition) {
  for (std::size_t i = from; i < history.size(); ++i)
    if (condition(history[i])) return history[i].step;
  return -1;
}

TEST_P(RealTime, KillControllerStopsWithinBoundAndRestartResumesWithoutJump) {
  const int d = domain(134);
  Observer observer(dds(), d);
  Process bridge("bridge", serviceArgs(dds(), d));
  Process trajectory("trajectory", serviceArgs(dds(), d));
  Process estimator("estimator", serviceArgs(dds(), d));
  Process controller("controller", serviceArgs(dds(), d));
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(500); }, 30s)) << "never ACTIVE for 0.5 s";

  const std::size_t before_kill = observer.history.size();
  const std::int64_t kill_step = observer.history.back().step;
  double speed = 0;
  for (std::size_t i = 0; i < 7; ++i) speed = std::max(speed, std::abs(observer.history.back().qd[i]));
  controller.kill9();
  // Stop bound (README): command timeout 20 T + one cycle + the deceleration time max|qd| / a_stop (10 rad/s^2)
  // + 5 / stop_gain (100 ms). The slack (50 steps) covers the delay of this observer's own view and scheduling
  // on 2 shared cores.
  const double stop_bound_steps = 21 + 1000.0 * speed / 10.0 + 100 + 50;
  ASSERT_TRUE(observer.waitFor(
      [&] { return firstStep(observer.history, before_kill, [](auto& s) { return s.supervisor_state == tr::supervisor::kHold; }) >= 0; },
      15s))
      << "no HOLD after the controller was killed";
  const std::int64_t stopping_step = firstStep(observer.history, before_kill,
                                               [](auto& s) { return s.supervisor_state == tr::supervisor::kStopping; });
  const std::int64_t hold_step = firstStep(observer.history, before_kill,
                                           [](auto& s) { return s.supervisor_state == tr::supervisor::kHold; });
  ASSERT_GE(stopping_step, 0);
  EXPECT_LE(stopping_step - kill_step, 21 + 50) << "STOPPING too late after kill -9 (steps)";
  EXPECT_LE(hold_step - kill_step, stop_bound_steps) << "controlled stop took too long (steps); max |qd| was " << speed;
  bool deadline_event = false;
  for (const auto& e : observer.safety_events)
    deadline_event |= e.to_state == tr::supervisor::kStopping &&
                      (e.reason == tr::reason::kCommandDeadlineMissed || e.reason == tr::reason::kControllerLivelinessLost);
  EXPECT_TRUE(deadline_event) << "no safety_event naming the missing command stream";
  // At rest in HOLD (its position loop settles in ~0.3 s; the payload is unknown to the bridge's model).
  observer.waitFor([] { return false; }, 1000ms);
  for (std::size_t i = 0; i < 7; ++i) EXPECT_LT(std::abs(observer.history.back().qd[i]), 0.02) << "joint " << i;
  EXPECT_EQ(observer.history.back().supervisor_state, tr::supervisor::kHold);

  // Restart: ACTIVE again; torque changes at most by the rate limit (5 N m per step) plus rounding.
  const std::size_t before_restart = observer.history.size();
  controller = Process("controller", serviceArgs(dds(), d));
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300); }, 30s)) << "did not resume after the restart";
  double largest_step_change = 0;
  for (std::size_t i = before_restart + 1; i < observer.history.size(); ++i) {
    if (observer.history[i].step != observer.history[i - 1].step + 1) continue;
    for (std::size_t j = 0; j < 7; ++j)
      largest_step_change = std::max(largest_step_change, std::abs(observer.history[i].tau_measured[j] -
                                                                   observer.history[i - 1].tau_measured[j]));
  }
  EXPECT_LE(largest_step_change, 5.0 + 1e-9) << "torque jump on resume [N m per step]";
  std::printf("[ measured ] %s: kill at step %lld, STOPPING +%lld steps, HOLD +%lld steps (bound %.0f), max |qd| %.3f "
              "rad/s, largest torque change after restart %.3f N m/step\n",
              dds().c_str(), static_cast<long long>(kill_step), static_cast<long long>(stopping_step - kill_step),
              static_cast<long long>(hold_step - kill_step), stop_bound_steps, speed, largest_step_change);
  observer.expectEveryAppliedTorqueSafe();
  EXPECT_TRUE(bridge.alive());
  EXPECT_EQ(controller.stop(), 0);
  EXPECT_EQ(estimator.stop(), 0);
  EXPECT_EQ(trajectory.stop(), 0);
  EXPECT_EQ(bridge.stop(), 0);
}

TEST_P(RealTime, HotStandbyTakesOverWithoutAStop) {
  const int d = domain(136);
  Observer observer(dds(), d);
  Process bridge("bridge", serviceArgs(dds(), d, {"--controllers", "controller-a,controller-b"}));
  Process trajectory("trajectory", serviceArgs(dds(), d));
  Process estimator("estimator", serviceArgs(dds(), d));
  Process primary("controller", serviceArgs(dds(), d, {"--name", "controller-a", "--strength", "100"}));
  Process standby("controller", serviceArgs(dds(), d, {"--name", "controller-b", "--strength", "50"}));
  ASSERT_TRUE(observer.waitFor([&] {
    const auto* b = observer.status("controller-b");
    return observer.activeFor(500) && b && b->state == tr::service_state::kRunning;
  }, 30s));
  const std::size_t events_before = observer.safety_events.size();
  const std::size_t before_kill = observer.history.size();
  primary.kill9();
  observer.waitFor([] { return false; }, 1500ms);
  for (std::size_t i = events_before; i < observer.safety_events.size(); ++i)
    EXPECT_NE(observer.safety_events[i].to_state, tr::supervisor::kStopping)
        << "stop during failover: " << observer.safety_events[i].detail.c_str();
  for (std::size_t i = before_kill; i < observer.history.size(); ++i)
    ASSERT_EQ(observer.history[i].supervisor_state, tr::supervisor::kActive) << "step " << observer.history[i].step;
  ASSERT_GT(observer.history.size(), before_kill + 500) << "joint_state stopped";
  observer.expectEveryAppliedTorqueSafe();
  EXPECT_TRUE(standby.alive());
  EXPECT_EQ(standby.stop(), 0);
  estimator.stop();
  trajectory.stop();
  EXPECT_EQ(bridge.stop(), 0);
}

// Hot standby with another scheme (issue 14 part 5): pd_gravity behind the adaptive primary takes over after a
// kill -9 without a stop.
TEST_P(RealTime, HotStandbyWithAnotherSchemeTakesOver) {
  const int d = domain(82);
  Observer observer(dds(), d);
  // The arm holds a pose under adaptive_slotine_li, without a payload. (During the pick and place motion with the
  // unknown 2 kg a PD law takes over with a much larger tracking error than the adaptive one: the arm's
  // accelerations change, and the bridge's collision observer, which runs on the adaptive estimate, sees up to
  // 20 N m and rightly stops: a standby with another law belongs where the two laws' torques are close.)
  const std::string scenario = std::string(RMC_BINARY_DIR) + "/tests/standby_hold.yaml";
  {
    std::ofstream out(scenario);
    out << "robot: " << RMC_SOURCE_DIR << "/config/robots/panda.urdf\nduration_s: 150\nrate_hz: 1000\n"
        << "plant:\n  initial_q: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]\n"
        << "trajectory:\n  hold:\n    target: [0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398]\n"
        << "controller:\n  scheme: adaptive_slotine_li\nestimator:\n  initial: nominal\n";
  }
  auto with = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = serviceArgs(dds(), d, extra);
    args[0] = scenario;
    return args;
  };
  Process bridge("bridge", with({"--controllers", "controller-a,controller-b"}));
  Process trajectory("trajectory", with({}));
  Process estimator("estimator", with({}));
  Process primary("controller", with({"--name", "controller-a", "--strength", "100"}));
  Process standby("controller", with({"--name", "controller-b", "--strength", "50", "--scheme", "pd_gravity"}));
  ASSERT_TRUE(observer.waitFor([&] {
    const auto* b = observer.status("controller-b");
    return observer.activeFor(500) && b && b->state == tr::service_state::kRunning;
  }, 30s));
  EXPECT_NE(std::string(observer.status("controller-b")->detail.c_str()).find("running pd_gravity"), std::string::npos)
      << observer.status("controller-b")->detail.c_str();
  const std::size_t events_before = observer.safety_events.size();
  const std::size_t before_kill = observer.history.size();
  primary.kill9();
  observer.waitFor([] { return false; }, 1500ms);
  for (std::size_t i = events_before; i < observer.safety_events.size(); ++i)
    EXPECT_NE(observer.safety_events[i].to_state, tr::supervisor::kStopping)
        << "stop during failover: " << observer.safety_events[i].detail.c_str();
  for (std::size_t i = before_kill; i < observer.history.size(); ++i)
    ASSERT_EQ(observer.history[i].supervisor_state, tr::supervisor::kActive) << "step " << observer.history[i].step;
  ASSERT_GT(observer.history.size(), before_kill + 500) << "joint_state stopped";
  observer.expectEveryAppliedTorqueSafe();
  EXPECT_TRUE(standby.alive());
  EXPECT_EQ(standby.stop(), 0);
  estimator.stop();
  trajectory.stop();
  EXPECT_EQ(bridge.stop(), 0);
}

// A hostile participant on the unsecured domain: garbage commands (NaN, +-inf, 1e300, wrong sizes, another
// robot) from an unknown id and from an impersonator of the running controller's id, and fake joint states
// with the bridge's own session. None of it reaches the driver, none of it stops the robot (it is not the
// commanding controller), every service stays up and counts the refused samples. Then a second setpoint writer
// (the controller does not follow it) and, after an operator stop, a flood of enable requests from an issuer
// not allowed (the robot stays in HOLD; a few safety events, not one per request).
TEST_P(RealTime, GarbageIsRejectedAndNeverReachesTheDriver) {
  const int d = domain(138);
  Observer observer(dds(), d);
  Process bridge("bridge", serviceArgs(dds(), d));
  Process trajectory("trajectory", serviceArgs(dds(), d));
  Process controller("controller", serviceArgs(dds(), d, {"--strength", "10"}));
  Process estimator("estimator", serviceArgs(dds(), d));
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300); }, 30s));

  tr::QosProfile command_qos = tr::qosFor(tr::TopicId::kTorqueCommand, tr::Mode::kRealTime);
  tr::Publisher<tr::TopicId::kTorqueCommand> fuzz_commands(*observer.participant_, "panda", command_qos);
  tr::Publisher<tr::TopicId::kJointState> fuzz_states(*observer.participant_, "panda",
                                                      tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime));
  // Discovery of new writers can take a while (Fast DDS): fuzz only once the services read us.
  ASSERT_TRUE(observer.waitFor([&] { return fuzz_commands.matched() >= 1 && fuzz_states.matched() >= 3; }, 10s))
      << "fuzz writers not matched: torque_command " << fuzz_commands.matched() << ", joint_state "
      << fuzz_states.matched();
  const std::size_t events_before = observer.safety_events.size();
  const std::size_t history_before = observer.history.size();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const double bad_values[] = {nan, inf, -inf, 1e300, 1e6, -500.0};
  std::mt19937 random(7);
  for (int round = 0; round < 300; ++round) {
    observer.poll();
    const tr::JointState& latest = observer.history.back();
    tr::TorqueCommand c;
    c.robot.assign(round % 10 == 9 ? "not_panda" : "panda");
    c.session = latest.session;
    c.step = latest.step + 1;
    c.strength = 1000;   // stronger than the real controller
    c.controller_id.assign(round % 2 ? "fuzzer" : "controller");   // unknown, and an impersonator
    std::vector<double> tau(round % 7 == 3 ? 5 : 7, 0.0);
    tau[random() % tau.size()] = bad_values[random() % 6];
    c.tau.assign(tau.data(), tau.size());
    fuzz_commands.write(c);
    tr::JointState s = latest;   // the bridge's own session: a second writer
    s.q[random() % 7] = round % 4 ? 0.3 : bad_values[random() % 3];
    if (round % 5 == 0) s.qd.resize(3);
    if (round % 11 == 0) s.robot.assign("other_robot");
    if (round % 13 == 0) s.period = round % 2 ? 0.0 : 1e6;
    fuzz_states.write(s);
    std::this_thread::sleep_for(2ms);
  }
  observer.waitFor([] { return false; }, 500ms);
  observer.expectEveryAppliedTorqueSafe();
  for (std::size_t i = events_before; i < observer.safety_events.size(); ++i)
    EXPECT_NE(observer.safety_events[i].to_state, tr::supervisor::kStopping)
        << "a hostile peer stopped the robot: " << observer.safety_events[i].detail.c_str();
  for (std::size_t i = history_before; i < observer.history.size(); ++i)
    ASSERT_EQ(observer.history[i].supervisor_state, tr::supervisor::kActive) << "step " << observer.history[i].step;
  ASSERT_TRUE(observer.waitFor([&] {
    const auto* b = observer.status("bridge");
    const auto* c = observer.status("controller");
    const auto* t = observer.status("trajectory");
    return b && c && t && b->samples_rejected > 0 && c->samples_rejected > 0 && t->samples_rejected > 0;
  }, 3s)) << "rejections not counted in the status";
  std::printf("[ measured ] %s: bridge rejected %u, controller rejected %u, trajectory rejected %u; %zu safety "
              "events, robot ACTIVE throughout\n",
              dds().c_str(), observer.status("bridge")->samples_rejected,
              observer.status("controller")->samples_rejected, observer.status("trajectory")->samples_rejected,
              observer.safety_events.size() - events_before);

  // A rogue setpoint writer (issue 10 item 5): setpoints of the bridge's session for the coming steps, joint 3
  // 1 rad from the trajectory (pick and place keeps it at 0). The controller follows the trajectory generator's
  // writer: no command answers the rogue's q_d (torque_command.q_d is the setpoint the command answers), the
  // robot stays ACTIVE, and the controller's status names the second setpoint writer.
  tr::Subscriber<tr::TopicId::kTorqueCommand> commands(*observer.participant_, "panda",
                                                       Observer::deepBestEffort(tr::TopicId::kTorqueCommand));
  tr::Publisher<tr::TopicId::kSetpoint> rogue_setpoints(*observer.participant_, "panda",
                                                        tr::qosFor(tr::TopicId::kSetpoint, tr::Mode::kRealTime));
  ASSERT_TRUE(observer.waitFor([&] { return rogue_setpoints.matched() >= 2 && commands.matched() >= 1; }, 10s))
      << "rogue setpoint writer matched " << rogue_setpoints.matched() << ", command reader " << commands.matched();
  observer.waitFor([] { return false; }, 200ms);
  const std::uint32_t controller_rejected = observer.status("controller")->samples_rejected;
  const std::size_t setpoint_phase = observer.history.size();
  tr::TorqueCommand seen{};
  double worst_q_d3 = 0;
  std::size_t answered = 0;
  bool named = false;
  auto drainCommands = [&] {
    while (commands.take(seen)) {
      if (seen.controller_id.view() != "controller" || seen.q_d.size() != 7) continue;   // the fuzzer's
      worst_q_d3 = std::max(worst_q_d3, std::abs(seen.q_d[2]));
      ++answered;
    }
  };
  for (int round = 0; round < 300; ++round) {
    observer.poll();
    drainCommands();
    if (const auto* c = observer.status("controller"))
      named |= std::string(c->detail.c_str()).find("second setpoint writer") != std::string::npos;
    const tr::JointState& latest = observer.history.back();
    for (std::int64_t ahead = 1; ahead <= 2; ++ahead) {
      tr::Setpoint sp{};
      sp.robot.assign("panda");
      sp.session = latest.session;
      sp.step = latest.step + ahead;
      sp.t = static_cast<double>(sp.step) * 1e-3;
      std::vector<double> q_d(latest.q.data(), latest.q.data() + 7), zero(7, 0.0);
      q_d[2] = 1.0;
      sp.q_d.assign(q_d.data(), 7);
      sp.qd_d.assign(zero.data(), 7);
      sp.qdd_d.assign(zero.data(), 7);
      rogue_setpoints.write(sp);
    }
    std::this_thread::sleep_for(2ms);
  }
  observer.waitFor([&] {
    drainCommands();
    const auto* c = observer.status("controller");
    if (c) named |= std::string(c->detail.c_str()).find("second setpoint writer") != std::string::npos;
    return c && named && c->samples_rejected > controller_rejected;
  }, 3s);
  drainCommands();
  EXPECT_GT(answered, 100u) << "the controller's commands were not seen";
  EXPECT_LT(worst_q_d3, 0.5) << "the controller answered the rogue's setpoint (joint 3 at 1 rad)";
  EXPECT_TRUE(named) << "the controller's status never named the second setpoint writer: "
                     << observer.status("controller")->detail.c_str();
  EXPECT_GT(observer.status("controller")->samples_rejected, controller_rejected);
  for (std::size_t i = setpoint_phase; i < observer.history.size(); ++i)
    ASSERT_EQ(observer.history[i].supervisor_state, tr::supervisor::kActive) << "step " << observer.history[i].step;

  // An operator stop, then a flood of enable requests from an issuer not in bridge.safety_requesters (issue 10
  // item 7): the robot stays stopped (HOLD); the refusals are counted, and raise a few safety events, not one each.
  tr::Publisher<tr::TopicId::kSafetyRequest> requests(*observer.participant_, "panda",
                                                      tr::qosFor(tr::TopicId::kSafetyRequest, tr::Mode::kRealTime));
  ASSERT_TRUE(observer.waitFor([&] { return requests.matched() >= 1; }, 10s)) << "safety_request writer not matched";
  tr::SafetyRequest request{};
  request.robot.assign("panda");
  request.issuer.assign("operator");
  request.request_id = 1;
  request.request = tr::request::kStop;
  request.detail.assign("test: operator stop");
  ASSERT_TRUE(requests.write(request));
  ASSERT_TRUE(observer.waitFor([&] { return observer.history.back().supervisor_state == tr::supervisor::kHold; }, 10s))
      << "no HOLD after the operator's stop";
  observer.waitFor([&] { return observer.status("bridge") != nullptr; }, 1500ms);   // a status after the stop
  const std::uint32_t bridge_rejected = observer.status("bridge")->samples_rejected;
  const std::size_t events_before_flood = observer.safety_events.size();
  const std::size_t history_before_flood = observer.history.size();
  request.issuer.assign("intruder");
  request.request = tr::request::kEnable;
  request.detail.assign("test: a rogue enable");
  // The writer's keep-all history holds 64 (max_samples): a write that finds it full of unacknowledged requests
  // fails after the vendor's blocking time (Fast DDS); the bridge must count every request that was written.
  // At most 3 s of writing, whatever a blocking write costs on a busy machine.
  constexpr int kRogueRequests = 500;
  std::uint32_t written = 0;
  const auto flood_end = std::chrono::steady_clock::now() + 3s;
  for (int i = 0; i < kRogueRequests && std::chrono::steady_clock::now() < flood_end; ++i) {
    request.request_id = static_cast<std::uint32_t>(2 + i);
    written += requests.write(request) ? 1 : 0;
    if (i % 10 == 9) observer.poll();
    std::this_thread::sleep_for(1ms);
  }
  EXPECT_GT(written, 64u);
  const bool all_counted = observer.waitFor([&] {
    return observer.status("bridge")->samples_rejected >= bridge_rejected + written;
  }, 10s);
  observer.waitFor([] { return false; }, 1500ms);   // the summary event a second after the last line
  EXPECT_TRUE(all_counted) << "the bridge counted " << observer.status("bridge")->samples_rejected - bridge_rejected
                           << " of " << written << " refused requests written";
  for (std::size_t i = history_before_flood; i < observer.history.size(); ++i)
    ASSERT_EQ(observer.history[i].supervisor_state, tr::supervisor::kHold)
        << "step " << observer.history[i].step << ": a rogue enable re-armed the robot after an operator stop";
  std::size_t refusal_events = 0;
  for (std::size_t i = events_before_flood; i < observer.safety_events.size(); ++i) {
    EXPECT_NE(observer.safety_events[i].to_state, tr::supervisor::kActive) << observer.safety_events[i].detail.c_str();
    if (observer.safety_events[i].reason == tr::reason::kRejectedPeer) ++refusal_events;
  }
  EXPECT_GE(refusal_events, 1u) << "no safety event for the refused requests";
  // 5 at once, then one per second (the flood lasts about 0.5-2 s here) and a summary after it.
  EXPECT_LE(refusal_events, 15u) << "a safety event per refused request";
  std::printf("[ measured ] %s: rogue setpoints: %zu commands, max |q_d[2]| %.3f rad; %u rogue enables written after "
              "an operator stop: %u counted, %zu safety events, HOLD throughout\n",
              dds().c_str(), answered, worst_q_d3, written,
              observer.status("bridge")->samples_rejected - bridge_rejected, refusal_events);
  // Nobody crashed.
  EXPECT_TRUE(bridge.alive());
  EXPECT_TRUE(controller.alive());
  EXPECT_TRUE(estimator.alive());
  EXPECT_TRUE(trajectory.alive());
  EXPECT_EQ(controller.stop(), 0);
  EXPECT_EQ(estimator.stop(), 0);
  EXPECT_EQ(trajectory.stop(), 0);
  EXPECT_EQ(bridge.stop(), 0);
}

TEST_P(RealTime, GoalsOutsideTheJointLimitsAreRefusedAndValidGoalsAreFollowed) {
  const int d = domain(124 + 100);   // 224/225: see tests/transport/README.md
  Observer observer(dds(), d);
  Process bridge("bridge", serviceArgs(dds(), d));
  Process trajectory("trajectory", serviceArgs(dds(), d));
  Process estimator("estimator", serviceArgs(dds(), d));
  Process controller("controller", serviceArgs(dds(), d));
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(300); }, 30s));
  const std::string goal = kBin + "rmc goal --robot panda --dds " + dds() + " --domain " + std::to_string(d) +
                           " --loopback --wait 10 ";
  // panda_joint4 must stay in [-3.0718, -0.0698] rad.
  const rmc::test::CommandResult refused = rmc::test::runCommand(goal + "--id 7 --duration 2 --quintic 0,0,0,0.5,0,1.5,0.8 2>&1");
  EXPECT_EQ(refused.exit_code, 3) << refused.out;
  EXPECT_NE(refused.out.find("goal 7 refused"), std::string::npos) << refused.out;
  EXPECT_NE(refused.out.find("panda_joint4"), std::string::npos) << refused.out;
  const double target[7] = {0.3, -0.5, 0.2, -2.0, 0.1, 1.8, 0.6};
  auto reached = [&] {
    double worst = 0;
    for (std::size_t i = 0; i < 7; ++i) worst = std::max(worst, std::abs(observer.history.back().q[i] - target[i]));
    return worst < 0.02;
  };
  // The arm arrives (quintic 1.5 s, possibly stretched to the limits) and settles near the target. A protective
  // stop on the way (a scheduling hiccup of this shared machine) drops the goal by design; the goal is then sent
  // again (at most 3 times in all).
  bool arrived = false;
  for (int attempt = 0; attempt < 3 && !arrived; ++attempt) {
    const rmc::test::CommandResult accepted = rmc::test::runCommand(
        goal + "--id " + std::to_string(8 + attempt) + " --duration 1.5 --quintic 0.3,-0.5,0.2,-2.0,0.1,1.8,0.6 2>&1");
    ASSERT_EQ(accepted.exit_code, 0) << accepted.out;
    arrived = observer.waitFor(reached, 8s);
  }
  ASSERT_TRUE(arrived) << "the arm did not reach the accepted goal";
  observer.expectEveryAppliedTorqueSafe();
  EXPECT_EQ(controller.stop(), 0);
  EXPECT_EQ(estimator.stop(), 0);
  EXPECT_EQ(trajectory.stop(), 0);
  EXPECT_EQ(bridge.stop(), 0);
}

// kill -9 leaves Fast DDS shared-memory segments and (rarely) aborts survivors (dds-facts.md): repeat it, with
// Fast DDS shared memory ON (not the default). The system must converge to a running or safe state every round:
// the bridge survives, stops the robot (HOLD), never applies an unsafe torque, and resumes when the restarted
// controller is heard. With Cyclone (and Fast DDS over UDP, the default) it must resume every round; Fast DDS
// 2.9 over shared memory sometimes never discovers the restarted controller (counted and printed: the robot
// then stays safely in HOLD).
TEST_P(RealTime, RepeatedKillOfTheControllerLeavesTheBridgeRunning) {
  const int d = domain(126 + 100);   // 226/227
  const bool fast_shm = dds() == "fastdds";
  const std::string config = "/tmp/rmc-realtime-test-shm-" + std::to_string(getpid()) + ".yaml";
  if (FILE* f = std::fopen(config.c_str(), "w")) {
    std::fputs("transport:\n  fastdds_shared_memory: true\n", f);
    std::fclose(f);
  }
  auto args = [&] { return serviceArgs(dds(), d, {"--config", config}); };
  Observer observer(dds(), d);
  Process bridge("bridge", args());
  Process trajectory("trajectory", args());
  Process controller("controller", args());
  Process estimator("estimator", args());
  ASSERT_TRUE(observer.waitFor([&] { return observer.activeFor(200); }, 30s));
  int resumed = 0;
  for (int round = 0; round < 5; ++round) {
    controller.kill9();
    ASSERT_TRUE(observer.waitFor([&] { return observer.history.back().supervisor_state == tr::supervisor::kHold; }, 10s))
        << "round " << round << ": no HOLD after kill -9";
    ASSERT_TRUE(bridge.alive()) << "round " << round;
    ASSERT_TRUE(trajectory.alive() && estimator.alive()) << "round " << round;
    controller = Process("controller", args());
    const std::size_t before = observer.history.size();
    if (observer.waitFor([&] { return observer.history.size() > before + 200 && observer.activeFor(200); }, 15s)) {
      ++resumed;
    } else if (fast_shm && observer.history.size() <= before + 1000) {
      // Fast DDS 2.9 over shared memory: after a kill -9 the survivors' ports can stall, and joint_state stops
      // reaching the observer (dds-facts.md; why shared memory is off by default). Measured, not asserted; the
      // bridge process must still be alive.
      ASSERT_TRUE(bridge.alive()) << "round " << round;
      std::printf("[ measured ] fastdds (shared memory on): round %d: joint_state stopped reaching the observer\n", round);
      break;
    } else {
      // Safe: the bridge is alive, publishing, and holds the robot.
      ASSERT_GT(observer.history.size(), before + 1000) << "round " << round << ": joint_state stopped";
      ASSERT_EQ(observer.history.back().supervisor_state, tr::supervisor::kHold) << "round " << round;
    }
  }
  std::printf("[ measured ] %s (shared memory on): resumed in %d of 5 rounds after kill -9 + restart\n",
              dds().c_str(), resumed);
  if (!fast_shm) {
    EXPECT_EQ(resumed, 5);
  }
  EXPECT_GE(resumed, 1);
  observer.expectEveryAppliedTorqueSafe();
  EXPECT_TRUE(bridge.alive());
  controller.stop();
  estimator.stop();
  trajectory.stop();
  // Fast DDS 2.9 over shared memory sometimes fails in its teardown after these kills (exit code 1 from the
  // vendor's exception); the bridge was alive until here, which is what this test is about.
  const int bridge_exit = bridge.stop();
  if (!fast_shm) {
    EXPECT_EQ(bridge_exit, 0);
  }
  std::remove(config.c_str());
}

INSTANTIATE_TEST_SUITE_P(Vendors, RealTime, ::testing::Values(Vendor{"cyclonedds", 0}, Vendor{"fastdds", 1}),
                         [](const auto& vendor) { return std::string(vendor.param.name); });

}  // namespace
