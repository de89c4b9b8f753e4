// `rmc goal`: publishes a goal for the trajectory generator on rmc/<robot>/goal and reports what the
// trajectory generator said (its status detail: "following goal N" or "goal N refused: <reason>").
//   rmc goal --robot panda --quintic 0,0.2,0,-2,0,2,0.8 --duration 2
//   rmc goal --robot panda --hold 0,-0.785,0,-2.356,0,1.571,0.785
//   rmc goal --robot panda --sine-center ... --sine-amplitude ... --sine-frequency ...
// With --wait the command follows the goal like a FollowJointTrajectory action: it prints progress and ends with
// SUCCEEDED (the setpoint reached the target and the arm is within --tolerance of it) or ABORTED: <reason>
// (a protective stop, the path tolerance exceeded, preempted by a newer goal, the timeout); exit 0 or 1.
//   rmc goal --quintic 0,0.2,0,-2,0,2,0.8 --duration 2 --wait --tolerance 0.01
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <sstream>
#include <thread>

#include "commands.hpp"
#include "goal_id.hpp"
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
  std::uint32_t goal_id = 0;      // --id (given: goal_id_given)
  bool goal_id_given = false;
  double answer_s = 3.0;          // --answer-timeout (and --wait's old meaning)
  bool follow = false;            // --wait given: follow the goal to its outcome
  double follow_s = 0.0;          // --wait S: longest follow [s] (0: the goal's duration + 30 s)
  double tolerance = 0.01;        // --tolerance: goal tolerance [rad]
  double path_tolerance = 0.25;   // --path-tolerance: largest |q_d - q| while moving [rad] (0: off)
};

// Follows an accepted goal (issue 14 part 4): SUCCEEDED / ABORTED with the reason.
int followGoal(const GoalOptions& o, const tr::Goal& goal, tr::Subscriber<tr::TopicId::kSetpoint>& setpoints,
               tr::Subscriber<tr::TopicId::kJointState>& states) {
  using Clock = std::chrono::steady_clock;
  const bool has_target = goal.kind != tr::goal_kind::kSine;
  const double limit_s = o.follow_s > 0 ? o.follow_s : goal.duration + 30.0;
  const auto until = Clock::now() + std::chrono::duration<double>(limit_s);
  auto next_print = Clock::now();
  tr::Setpoint sp{};
  tr::JointState js{};
  bool followed = false, have_state = false, have_setpoint = false;
  std::uint32_t stops = 0;
  bool stops_known = false;
  double initial_distance = -1.0, worst_path = 0.0;
  int settled = 0;
  auto distance = [&](const tr::DofVector& v) {
    double d = 0.0;
    for (std::size_t i = 0; i < goal.target.size() && i < v.size(); ++i) d = std::max(d, std::fabs(goal.target[i] - v[i]));
    return d;
  };
  auto aborted = [&](const std::string& why) {
    std::cout << "goal " << goal.goal_id << " ABORTED: " << why << std::endl;
    return 1;
  };
  while (Clock::now() < until) {
    bool new_state = false;
    while (setpoints.take(sp)) have_setpoint = true;
    while (states.take(js)) new_state = have_state = true;
    if (have_setpoint) {
      if (sp.goal_id == goal.goal_id) {
        followed = true;
        if (initial_distance < 0 && has_target) initial_distance = distance(sp.q_d);
      } else if (followed) {
        return aborted("preempted by goal " + std::to_string(sp.goal_id));
      }
    }
    if (have_state && new_state) {
      if (!stops_known) {
        stops = js.protective_stops;
        stops_known = true;
      }
      if (js.protective_stops != stops || (followed && js.supervisor_state != tr::supervisor::kActive))
        return aborted(std::string("protective stop (") + tr::reason::name(js.safety_reason) + ", bridge " +
                       tr::supervisor::name(js.supervisor_state) + " at step " + std::to_string(js.step) + ")");
      if (followed && have_setpoint && sp.session == js.session) {
        double path = 0.0;
        for (std::size_t i = 0; i < js.q.size() && i < sp.q_d.size(); ++i)
          path = std::max(path, std::fabs(sp.q_d[i] - js.q[i]));
        worst_path = std::max(worst_path, path);
        if (o.path_tolerance > 0 && path > o.path_tolerance) {
          std::ostringstream why;
          why << "path tolerance exceeded: |q_d - q| = " << path << " rad > " << o.path_tolerance << " rad at step "
              << js.step;
          return aborted(why.str());
        }
        if (has_target) {
          const bool setpoint_there = distance(sp.q_d) < 1e-9;
          settled = setpoint_there && distance(js.q) <= o.tolerance ? settled + 1 : 0;
          if (settled >= 10) {
            std::cout << "goal " << goal.goal_id << " SUCCEEDED: within " << distance(js.q) << " rad of the target at step "
                      << js.step << " (tolerance " << o.tolerance << " rad; largest path error " << worst_path << " rad)"
                      << std::endl;
            return 0;
          }
        }
      }
    }
    if (Clock::now() >= next_print && followed && have_state) {
      next_print = Clock::now() + std::chrono::milliseconds(500);
      std::cout << "goal " << goal.goal_id << ": t " << js.t << " s";
      if (has_target && initial_distance > 0)
        std::cout << ", progress " << std::lround(100.0 * std::clamp(1.0 - distance(sp.q_d) / initial_distance, 0.0, 1.0))
                  << " %, " << distance(js.q) << " rad from the target";
      std::cout << std::endl;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return aborted(has_target ? "timeout: not within the tolerance after " + std::to_string(limit_s) + " s"
                            : "a sine goal does not end: followed for " + std::to_string(limit_s) + " s");
}

int runGoal(const GoalOptions& o) {
  tr::Goal goal;
  // The name becomes part of the topic names (rmc/<robot>/goal): the same rule as the services' (checked before
  // the participant exists, instead of the vendor's "Bad Parameter").
  if (std::string error = tr::checkName("--robot", o.robot); !error.empty()) {
    std::cerr << "rmc goal: " << error << "\n";
    return 2;
  }
  goal.robot.assign(o.robot);
  if (o.goal_id_given && o.goal_id == 0) {
    std::cerr << "rmc goal: --id: expected a goal id 1..4294967295 (the trajectory generator refuses 0; without "
                 "--id: a random id), got 0\n";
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
  // Without --id a random id (goal_id.hpp): the trajectory generator follows a goal whatever its id (it only
  // refuses 0), and its answer and the setpoints tell goals apart by their ids alone, so two invocations of
  // rmc goal must not pick the same one, within the same millisecond included.
  goal.goal_id = o.goal_id_given ? o.goal_id : defaultGoalId();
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
  // --wait: the setpoint and joint_state readers exist before the goal is sent (matched by the time it runs).
  tr::Subscriber<tr::TopicId::kSetpoint> setpoints(*participant, o.robot, tr::qosFor(tr::TopicId::kSetpoint, tr::Mode::kRealTime));
  tr::Subscriber<tr::TopicId::kJointState> states(*participant, o.robot, tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime));
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.answer_s);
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
  // "following goal 12" must not be taken for goal 123's answer (the status is transient local: the answer to an
  // earlier goal is the first status this reader gets).
  auto answers = [](const std::string& detail, const std::string& prefix) {
    return detail.rfind(prefix, 0) == 0 &&
           (detail.size() == prefix.size() || !std::isdigit(static_cast<unsigned char>(detail[prefix.size()])));
  };
  const std::string refused = "goal " + std::to_string(goal.goal_id) + " refused";
  tr::ServiceStatus s;
  while (std::chrono::steady_clock::now() < until) {
    while (status.take(s)) {
      if (s.role != tr::role::kTrajectory) continue;
      const std::string detail = s.detail.str();
      if (answers(detail, accepted)) {
        std::cout << "goal " << goal.goal_id << " accepted by " << s.service.str() << std::endl;
        return o.follow ? followGoal(o, goal, setpoints, states) : 0;
      }
      if (answers(detail, refused)) {
        std::cout << detail << "\n";
        return 3;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::cerr << "rmc goal: goal " << goal.goal_id << " sent; no answer from the trajectory generator within "
            << o.answer_s << " s\n";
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
  goal->add_option("--id", o->goal_id, "Goal id 1..4294967295 (default: a random even id in [65536, 2^31))");
  goal->add_option("--answer-timeout", o->answer_s, "Seconds to wait for the trajectory generator's answer (default 3)");
  goal->add_option("--wait", o->follow_s,
                   "Follow the goal to its outcome: progress, then SUCCEEDED (exit 0) or ABORTED: reason (exit 1); "
                   "an optional value is the longest follow [s] (default: the goal's duration + 30 s)")
      ->expected(0, 1)
      ->default_str("");
  goal->add_option("--tolerance", o->tolerance, "--wait: goal tolerance, largest |target - q| [rad] (default 0.01)");
  goal->add_option("--path-tolerance", o->path_tolerance,
                   "--wait: largest |q_d - q| on the way [rad] (default 0.25; 0: off)");
  goal->callback([o, goal] {
    o->follow = goal->count("--wait") > 0;
    o->goal_id_given = goal->count("--id") > 0;
    const int code = runGoal(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
