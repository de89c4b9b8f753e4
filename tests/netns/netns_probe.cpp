// rmc_netns_probe: the test's eyes inside a network namespace (tests/netns/).
//
//   rmc_netns_probe record  SCENARIO [common service flags] --out run.csv [--timeout S]
//     The recorder of `rmc launch`, alone: announces itself (the lockstep bridge started with --with-recorder
//     waits for it), records the run from the topics and writes the run record (the columns of `rmc sim`)
//     once the bridge has exited. Exit 0 only for a complete lockstep run.
//   rmc_netns_probe monitor SCENARIO [common service flags] --dir DIR
//     Real time: writes what it sees, with the wall-clock receive time (ns; the harness marks fault times with
//     bash's $EPOCHREALTIME, the same clock), until SIGINT/SIGTERM:
//       DIR/states.csv    recv_ns,session,step,supervisor,clamped,q.i...,qd.i...,tau.i...   (every joint_state)
//       DIR/setpoints.csv recv_ns,session,step,q_d.i...
//       DIR/commands.csv  recv_ns,session,step,strength,tau.i...
//       DIR/events.csv    recv_ns,source,session,step,from,to,reason,detail        (safety_event)
//       DIR/status.csv    recv_ns,service,state,session,last_step,deadline_misses,watchdog_trips,pid,stamp_ns,detail
//                         (stamp_ns: when the service published it; the namespaces share the clock)
//   rmc_netns_probe now
//     Prints the wall clock in ns (for scripts without $EPOCHREALTIME).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>

#include "common/service.hpp"
#include "recorder/recorder.hpp"
#include "rmc/sim/run_record_csv.hpp"

namespace {

namespace svc = rmc::services;
namespace tr = rmc::transport;

// Deep best-effort history: the probe polls every millisecond and must not lose what reached it.
tr::QosProfile deep(const svc::ServiceSetup& setup, tr::TopicId topic) {
  tr::QosProfile q = setup.qos[topic];
  if (q.history == tr::History::kKeepLast) q.depth = std::max(q.depth, 4096);
  q.deadline = tr::Nanoseconds(0);
  q.watchdog = tr::Nanoseconds(0);
  return q;
}

std::string csvText(std::string_view s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? '\'' : (c == '\n' ? ' ' : c);
  return out + "\"";
}

int record(const svc::CommonOptions& common, const std::string& out, double timeout_s) {
  svc::CommonOptions options = common;
  options.name = "recorder";
  svc::RecorderSetup setup = svc::makeRecorderSetup(options);
  svc::makeLogger("netns-recorder", options.log_level);
  auto participant = tr::makeParticipant(setup.participant);
  std::ofstream csv(out);
  if (!csv) {
    spdlog::error("record: cannot write {}", out);
    return 1;
  }
  svc::Recorder recorder(*participant, setup, &csv);
  svc::StatusBoard board(*participant, setup.robot, setup.qos[tr::TopicId::kStatus]);
  const auto start = std::chrono::steady_clock::now();
  bool announced = false;
  std::int64_t exited_ns = 0;
  while (!svc::stopRequested()) {
    if (!announced && recorder.inputsMatched()) {
      recorder.announce();
      announced = true;
    }
    recorder.poll();
    board.poll();
    const tr::ServiceStatus* bridge = board.find("bridge");
    if (bridge && bridge->state == tr::service_state::kExited && recorder.session() != 0 &&
        bridge->session == recorder.session()) {
      if (exited_ns == 0) exited_ns = tr::monotonicNs();
      if (recorder.complete() || tr::monotonicNs() - exited_ns > 3'000'000'000) break;
    }
    if (std::chrono::steady_clock::now() - start > std::chrono::duration<double>(timeout_s)) {
      spdlog::error("record: timeout after {} s ({} rows)", timeout_s, recorder.rows());
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  recorder.finish();  // the last samples and every pending row, streamed into `out`
  csv.close();
  int code = csv.fail() ? 1 : 0;
  spdlog::info("run record: {} ({} rows)", out, recorder.rows());
  if (setup.mode == tr::Mode::kLockstep && !recorder.complete()) {
    spdlog::error("{}", recorder.assembler().incompleteReason());
    code = 1;
  }
  return code;
}

int monitor(const svc::CommonOptions& common, const std::string& dir) {
  svc::CommonOptions options = common;
  options.name = "netns-monitor";
  svc::ServiceSetup setup = svc::makeServiceSetup(options, tr::role::kCli);
  svc::makeLogger("netns-monitor", options.log_level);
  std::filesystem::create_directories(dir);
  auto participant = tr::makeParticipant(setup.participant);
  tr::Subscriber<tr::TopicId::kJointState> states(*participant, setup.robot, deep(setup, tr::TopicId::kJointState));
  tr::Subscriber<tr::TopicId::kSetpoint> setpoints(*participant, setup.robot, deep(setup, tr::TopicId::kSetpoint));
  tr::Subscriber<tr::TopicId::kTorqueCommand> commands(*participant, setup.robot,
                                                       deep(setup, tr::TopicId::kTorqueCommand));
  tr::QosProfile status_qos = setup.qos[tr::TopicId::kStatus];
  status_qos.depth = 64;
  tr::Subscriber<tr::TopicId::kStatus> statuses(*participant, setup.robot, status_qos);
  tr::Subscriber<tr::TopicId::kSafetyEvent> events(*participant, setup.robot, setup.qos[tr::TopicId::kSafetyEvent]);
  const int n = setup.robot_config.controller_model.dof();
  std::ofstream f_states(dir + "/states.csv"), f_setpoints(dir + "/setpoints.csv"), f_commands(dir + "/commands.csv"),
      f_events(dir + "/events.csv"), f_status(dir + "/status.csv");
  f_states << "recv_ns,session,step,supervisor,clamped";
  for (int i = 0; i < n; ++i) f_states << ",q." << i;
  for (int i = 0; i < n; ++i) f_states << ",qd." << i;
  for (int i = 0; i < n; ++i) f_states << ",tau." << i;
  f_states << "\n";
  f_setpoints << "recv_ns,session,step";
  for (int i = 0; i < n; ++i) f_setpoints << ",q_d." << i;
  f_setpoints << "\n";
  f_commands << "recv_ns,session,step,strength";
  for (int i = 0; i < n; ++i) f_commands << ",tau." << i;
  f_commands << "\n";
  f_events << "recv_ns,source,session,step,from,to,reason,detail\n";
  f_status << "recv_ns,service,state,session,last_step,deadline_misses,watchdog_trips,pid,stamp_ns,detail\n";
  char buffer[64];
  auto num = [&](double x) {
    std::snprintf(buffer, sizeof buffer, ",%.17g", x);
    return buffer;
  };
  tr::JointState s;
  tr::Setpoint sp;
  tr::TorqueCommand c;
  tr::ServiceStatus st;
  tr::SafetyEvent ev;
  spdlog::info("monitoring robot {} into {}", setup.robot, dir);
  std::int64_t last_flush = tr::monotonicNs();
  while (!svc::stopRequested()) {
    states.waitForData(std::chrono::milliseconds(1));
    const std::int64_t now = tr::wallClockNs();
    while (states.take(s)) {
      if (s.robot.view() != setup.robot || s.q.size() != static_cast<std::size_t>(n) ||
          s.qd.size() != static_cast<std::size_t>(n) ||
          s.tau_measured.size() != static_cast<std::size_t>(n))
        continue;
      f_states << now << "," << s.session << "," << s.step << "," << int(s.supervisor_state) << ","
               << int(s.tau_clamped);
      for (int i = 0; i < n; ++i) f_states << num(s.q.data()[i]);
      for (int i = 0; i < n; ++i) f_states << num(s.qd.data()[i]);
      for (int i = 0; i < n; ++i) f_states << num(s.tau_measured.data()[i]);
      f_states << "\n";
    }
    while (setpoints.take(sp)) {
      if (sp.q_d.size() != static_cast<std::size_t>(n)) continue;
      f_setpoints << now << "," << sp.session << "," << sp.step;
      for (int i = 0; i < n; ++i) f_setpoints << num(sp.q_d.data()[i]);
      f_setpoints << "\n";
    }
    while (commands.take(c)) {
      if (c.tau.size() != static_cast<std::size_t>(n)) continue;
      f_commands << now << "," << c.session << "," << c.step << "," << c.strength;
      for (int i = 0; i < n; ++i) f_commands << num(c.tau.data()[i]);
      f_commands << "\n";
    }
    while (events.take(ev)) {
      f_events << now << "," << csvText(ev.source.view()) << "," << ev.session << "," << ev.step << ","
               << tr::supervisor::name(ev.from_state) << "," << tr::supervisor::name(ev.to_state) << ","
               << tr::reason::name(ev.reason) << "," << csvText(ev.detail.view()) << "\n";
      f_events.flush();
    }
    while (statuses.take(st)) {
      f_status << now << "," << csvText(st.service.view()) << "," << tr::service_state::name(st.state) << ","
               << st.session << "," << st.last_step << "," << st.deadline_misses << "," << st.watchdog_trips << ","
               << st.pid << "," << st.stamp_ns << "," << csvText(st.detail.view()) << "\n";
      f_status.flush();
    }
    if (tr::monotonicNs() - last_flush > 200'000'000) {
      last_flush = tr::monotonicNs();
      for (std::ofstream* f : {&f_states, &f_setpoints, &f_commands}) f->flush();
    }
  }
  spdlog::info("monitor: stopped");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 2 && std::string(argv[1]) == "now") {
    std::printf("%lld\n", static_cast<long long>(tr::wallClockNs()));
    return 0;
  }
  CLI::App app{"rmc_netns_probe: recorder and monitor for the two-host tests"};
  app.require_subcommand(1);
  svc::CommonOptions record_options, monitor_options;
  std::string out, dir;
  double timeout_s = 120.0;
  CLI::App* rec = app.add_subcommand("record", "Record a run (the recorder of rmc launch) and write its CSV");
  svc::addCommonOptions(*rec, record_options);
  rec->add_option("--out", out, "Run record CSV")->required();
  rec->add_option("--timeout", timeout_s, "Give up after this many seconds");
  CLI::App* mon = app.add_subcommand("monitor", "Write every sample seen to CSV files until SIGTERM");
  svc::addCommonOptions(*mon, monitor_options);
  mon->add_option("--dir", dir, "Output folder")->required();
  CLI11_PARSE(app, argc, argv);
  svc::installSignalHandlers();
  try {
    int code = 0;
    if (rec->parsed()) code = record(record_options, out, timeout_s);
    else code = monitor(monitor_options, dir);
    svc::armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc_netns_probe: error: %s\n", e.what());
    return 1;
  }
}
