// `rmc goal`: publishes a goal for the trajectory generator on rmc/<robot>/goal and reports what the
// trajectory generator said (its status detail: "following goal N" or "goal N refused: <reason>").
//   rmc goal --robot panda --quintic 0,0.2,0,-2,0,2,0.8 --duration 2
//   rmc goal --robot panda --hold 0,-0.785,0,-2.356,0,1.571,0.785
//   rmc goal --robot panda --sine-center ... --sine-amplitude ... --sine-frequency ...
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "operator_transport.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

namespace {

namespace tr = rmc::transport;

struct GoalOptions {
  std::string robot = "panda";
  OperatorTransportOptions transport;
  std::vector<double> hold, quintic, start, center, amplitude, frequency;
  double duration = 0.0;
  double start_time = 0.0;
  unsigned goal_id = 0;
  double wait_s = 3.0;
};

int runGoal(const GoalOptions& o) {
  tr::Goal goal;
  if (!goal.robot.assign(o.robot)) {
    std::cerr << "rmc goal: --robot: expected at most 64 characters\n";
    return 2;
  }
  const int kinds = !o.hold.empty() + !o.quintic.empty() + !o.center.empty();
  if (kinds != 1) {
    std::cerr << "rmc goal: expected exactly one of --hold, --quintic, --sine-center\n";
    return 2;
  }
  auto fill = [](tr::DofVector& out, const std::vector<double>& v, const char* flag) {
    if (!out.assign(v.data(), v.size())) {
      std::cerr << "rmc goal: " << flag << ": at most " << tr::kMaxDof << " values\n";
      return false;
    }
    return true;
  };
  bool ok = true;
  if (!o.hold.empty()) {
    goal.kind = tr::goal_kind::kHold;
    ok &= fill(goal.target, o.hold, "--hold");
  } else if (!o.quintic.empty()) {
    goal.kind = tr::goal_kind::kQuintic;
    ok &= fill(goal.target, o.quintic, "--quintic") && fill(goal.start, o.start, "--start");
    goal.duration = o.duration;
    if (!(o.duration > 0)) {
      std::cerr << "rmc goal: --duration: expected > 0 s for --quintic\n";
      return 2;
    }
  } else {
    goal.kind = tr::goal_kind::kSine;
    ok &= fill(goal.center, o.center, "--sine-center") && fill(goal.amplitude, o.amplitude, "--sine-amplitude") &&
          fill(goal.frequency, o.frequency, "--sine-frequency");
  }
  if (!ok) return 2;
  goal.start_time = o.start_time;
  goal.goal_id = o.goal_id ? o.goal_id : static_cast<std::uint32_t>(std::time(nullptr) & 0x7fffffff);
  goal.issuer.assign("rmc-goal-" + std::to_string(getpid()));
  goal.stamp_ns = tr::wallClockNs();

  tr::ParticipantOptions options;
  std::unique_ptr<tr::Participant> participant;
  try {
    participant = makeOperatorParticipant(o.transport, "rmc-goal", "/rmc/cli", &options);
  } catch (const std::exception& e) {
    std::cerr << "rmc goal: " << e.what() << "\n";
    return 2;
  }
  tr::Publisher<tr::TopicId::kGoal> publisher(*participant, o.robot, tr::qosFor(tr::TopicId::kGoal, tr::Mode::kRealTime));
  tr::Subscriber<tr::TopicId::kStatus> status(*participant, o.robot, tr::qosFor(tr::TopicId::kStatus, tr::Mode::kRealTime));
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  while (publisher.matched() < 1 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (publisher.matched() < 1) {
    std::cerr << "rmc goal: no trajectory generator reads rmc/" << o.robot << "/goal (domain " << options.domain_id
              << ", " << options.backend << ")\n";
    return 1;
  }
  publisher.write(goal);
  publisher.waitForAcknowledgments(std::chrono::seconds(1));
  const std::string accepted = "following goal " + std::to_string(goal.goal_id);
  const std::string refused = "goal " + std::to_string(goal.goal_id) + " refused";
  tr::ServiceStatus s;
  while (std::chrono::steady_clock::now() < until) {
    while (status.take(s)) {
      if (s.role != tr::role::kTrajectory) continue;
      const std::string detail = s.detail.str();
      if (detail.rfind(accepted, 0) == 0) {
        std::cout << "goal " << goal.goal_id << " accepted by " << s.service.str() << "\n";
        return 0;
      }
      if (detail.rfind(refused, 0) == 0) {
        std::cout << detail << "\n";
        return 3;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::cerr << "rmc goal: goal " << goal.goal_id << " sent; no answer from the trajectory generator within "
            << o.wait_s << " s\n";
  return 1;
}

}  // namespace

void registerGoalCommands(CLI::App& app) {
  auto o = std::make_shared<GoalOptions>();
  CLI::App* goal = app.add_subcommand("goal", "Send a goal to the trajectory generator (exit 0 accepted, 3 refused)");
  goal->add_option("--robot", o->robot, "Robot name (topic prefix)");
  addOperatorTransportOptions(*goal, o->transport, "/rmc/cli");
  goal->add_option("--hold", o->hold, "Hold this position [rad], one value per joint")->delimiter(',');
  goal->add_option("--quintic", o->quintic, "Quintic to this position [rad] in --duration")->delimiter(',');
  goal->add_option("--start", o->start, "Quintic start [rad] (default: the current setpoint)")->delimiter(',');
  goal->add_option("--duration", o->duration, "Quintic duration [s] (stretched if it violates the limits)");
  goal->add_option("--sine-center", o->center, "Sine center [rad]")->delimiter(',');
  goal->add_option("--sine-amplitude", o->amplitude, "Sine amplitude [rad]")->delimiter(',');
  goal->add_option("--sine-frequency", o->frequency, "Sine frequency per joint [Hz]")->delimiter(',');
  goal->add_option("--start-time", o->start_time, "Control time t at which the goal starts [s] (past: now)");
  goal->add_option("--id", o->goal_id, "Goal id (default: from the clock)");
  goal->add_option("--wait", o->wait_s, "Seconds to wait for the trajectory generator's answer");
  goal->callback([o] {
    const int code = runGoal(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
