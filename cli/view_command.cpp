// `rmc view [--port 8080]`: a live view of the running robot in the browser. One participant with best-effort
// readers of deep history (the loop's writers never wait for it), a thread that condenses the 1 kHz samples
// into 30 frames per second (cli/view/view_state.hpp: min/max per frame, no spike lost), and an HTTP server
// (cpp-httplib) with the page (cli/view/page/index.html, built into the binary: no file, CDN or network
// needed), the frames as server-sent events (/events) and the newest frame for polling (/api/frame).
//
// Exit codes: 0 stopped with Ctrl-C / SIGTERM or after --duration, 1 DDS or socket error, 2 invalid input.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include "commands.hpp"
#include "operator_transport.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/qos.hpp"
#include "view/view_state.hpp"
// After Eigen (through the rmc headers): httplib.h brings <resolv.h>, whose `_res` macro breaks Eigen's headers.
#include <httplib.h>

namespace rmc::cli {

const char* viewPage();   // view_page_resource.cpp, generated from cli/view/page/index.html

namespace {

namespace tr = rmc::transport;

struct ViewOptions {
  std::string robot = "panda";
  std::string scenario, urdf;
  std::string bind = "127.0.0.1";
  int port = 8080;
  double duration_s = 0;
  double frame_hz = 30;
  OperatorTransportOptions transport;
};

std::atomic<bool> g_stop{false};
httplib::Server* g_server = nullptr;
void onSignal(int) {
  g_stop = true;
}

class FrameHub {
 public:
  void publish(std::string frame) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      frame_ = std::move(frame);
      ++sequence_;
    }
    changed_.notify_all();
  }
  // Waits (bounded) for a frame newer than `seen`.
  bool next(std::uint64_t& seen, std::string& out, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!changed_.wait_for(lock, timeout, [&] { return sequence_ != seen || g_stop; }) || g_stop) return false;
    seen = sequence_;
    out = frame_;
    return true;
  }
  std::string latest() {
    std::lock_guard<std::mutex> lock(mutex_);
    return frame_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::string frame_ = "{}";
  std::uint64_t sequence_ = 0;
};

tr::QosProfile watcher(tr::TopicId topic) {
  tr::QosProfile q = tr::qosFor(topic, tr::Mode::kRealTime);
  q.reliability = topic == tr::TopicId::kStatus || topic == tr::TopicId::kSafetyEvent ? tr::Reliability::kReliable
                                                                                       : tr::Reliability::kBestEffort;
  if (q.history == tr::History::kKeepLast) q.depth = std::max(q.depth, 1024);
  q.deadline = q.watchdog = q.liveliness_lease = tr::Nanoseconds(0);
  return q;
}

int runView(const ViewOptions& o) {
  // Joint names and limits: the scenario's robot, or a URDF, or config/robots/<robot>.urdf of this source tree.
  view::ViewConfig config;
  config.robot = o.robot;
  config.frame_ns = static_cast<std::int64_t>(1e9 / o.frame_hz);
  try {
    rmc::dynamics::Model model;
    if (!o.scenario.empty()) {
      const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(o.scenario);
      model = s.controller_model;
      config.rate_hz = s.rate_hz;
    } else {
      std::string urdf = o.urdf;
      if (urdf.empty()) {
        urdf = std::string(RMC_SOURCE_DIR) + "/config/robots/" + o.robot + ".urdf";
        if (!std::filesystem::exists(urdf)) {
          std::cerr << "rmc view: --urdf or --scenario: required for robot \"" << o.robot << "\" (" << urdf
                    << " does not exist)\n";
          return 2;
        }
      }
      model = rmc::dynamics::buildModelFromUrdfFile(urdf);
    }
    config.joint_names = model.joint_names;
    const Eigen::VectorXd effort = model.effortLimits(), lower = model.lowerPositionLimits(),
                          upper = model.upperPositionLimits();
    config.effort_limits.assign(effort.data(), effort.data() + effort.size());
    config.lower.assign(lower.data(), lower.data() + lower.size());
    config.upper.assign(upper.data(), upper.data() + upper.size());
  } catch (const std::exception& e) {
    std::cerr << "rmc view: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<tr::Participant> participant;
  try {
    participant = makeOperatorParticipant(o.transport, "rmc-view", "/rmc/observer");
  } catch (const std::exception& e) {
    std::cerr << "rmc view: " << e.what() << "\n";
    return 1;
  }
  tr::Subscriber<tr::TopicId::kJointState> states(*participant, o.robot, watcher(tr::TopicId::kJointState));
  tr::Subscriber<tr::TopicId::kSetpoint> setpoints(*participant, o.robot, watcher(tr::TopicId::kSetpoint));
  tr::Subscriber<tr::TopicId::kTorqueCommand> commands(*participant, o.robot, watcher(tr::TopicId::kTorqueCommand));
  tr::Subscriber<tr::TopicId::kStatus> statuses(*participant, o.robot, watcher(tr::TopicId::kStatus));
  tr::Subscriber<tr::TopicId::kSafetyEvent> events(*participant, o.robot, watcher(tr::TopicId::kSafetyEvent));

  view::ViewState state(config);
  const std::string config_json = state.configJson();
  FrameHub hub;
  std::thread reader([&] {
    tr::JointState js;
    tr::Setpoint sp;
    tr::TorqueCommand tc;
    tr::ServiceStatus st;
    tr::SafetyEvent ev;
    std::string frame;
    while (!g_stop) {
      states.waitForData(std::chrono::milliseconds(5));
      const std::int64_t now = tr::wallClockNs();
      while (setpoints.take(sp)) state.addSetpoint(sp);
      while (states.take(js)) state.addJointState(js, now);
      while (commands.take(tc)) state.addTorqueCommand(tc, now);
      while (statuses.take(st)) state.addStatus(st);
      while (events.take(ev)) state.addSafetyEvent(ev);
      if (state.takeFrame(now, frame)) hub.publish(frame);
    }
  });

  httplib::Server server;
  g_server = &server;
  server.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(viewPage(), "text/html; charset=utf-8"); });
  server.Get("/api/config", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(config_json, "application/json");
  });
  server.Get("/api/frame", [&](const httplib::Request&, httplib::Response& res) {
    res.set_content(hub.latest(), "application/json");
  });
  server.Get("/events", [&](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    auto seen = std::make_shared<std::uint64_t>(0);
    res.set_chunked_content_provider("text/event-stream", [&hub, seen](std::size_t, httplib::DataSink& sink) {
      std::string frame;
      if (!hub.next(*seen, frame, std::chrono::milliseconds(1000))) {
        if (g_stop) return false;
        const std::string ping = ": keep-alive\n\n";
        return sink.write(ping.data(), ping.size());
      }
      const std::string event = "data: " + frame + "\n\n";
      return sink.write(event.data(), event.size());
    });
  });
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::signal(SIGPIPE, SIG_IGN);
  if (!server.bind_to_port(o.bind.c_str(), o.port)) {
    g_stop = true;
    reader.join();
    std::cerr << "rmc view: cannot listen on " << o.bind << ":" << o.port << " (in use? try --port)\n";
    return 1;
  }
  std::thread http([&] { server.listen_after_bind(); });
  std::fprintf(stderr, "rmc view: http://%s:%d/ (robot %s, %zu joints)\n", o.bind.c_str(), o.port, o.robot.c_str(),
               config.joint_names.size());
  const auto start = std::chrono::steady_clock::now();
  while (!g_stop) {
    if (o.duration_s > 0 && std::chrono::steady_clock::now() - start > std::chrono::duration<double>(o.duration_s))
      g_stop = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  server.stop();
  http.join();
  reader.join();
  return 0;
}

}  // namespace

void registerViewCommands(CLI::App& app) {
  auto o = std::make_shared<ViewOptions>();
  CLI::App* view = app.add_subcommand("view", "Live view of the running robot in the browser (http://127.0.0.1:8080/)");
  view->add_option("--port", o->port, "HTTP port (default 8080)");
  view->add_option("--bind", o->bind, "Address to listen on (default 127.0.0.1; 0.0.0.0 for other hosts)");
  view->add_option("--robot", o->robot, "Robot name (topic prefix; default panda)");
  view->add_option("--scenario", o->scenario, "Scenario of the run (its robot's joints and limits, its rate)");
  view->add_option("--urdf", o->urdf, "URDF of the robot (default config/robots/<robot>.urdf)");
  view->add_option("--frame-rate", o->frame_hz, "Frames per second sent to the page (default 30)")
      ->check(CLI::Range(1.0, 200.0));
  view->add_option("--duration", o->duration_s, "Stop after this many seconds (default: at Ctrl-C)");
  addOperatorTransportOptions(*view, o->transport, "/rmc/observer");
  view->callback([o] {
    const int code = runView(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
