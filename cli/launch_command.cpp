// `rmc launch SCENARIO.yaml [--dds ...] [--lockstep|--realtime] [--out run.csv]`: starts the four services as
// separate processes (build/bin/rmc-<service>), waits until they are matched, runs the scenario, records the
// run record from the topics (the columns of `rmc sim`), stops everything and exits non-zero if a service
// failed. Per-service transports (--dds-bridge, --dds-controller, ...) give mixed-vendor deployments.
#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <thread>

#include "commands.hpp"
#include "common/service.hpp"
#include "recorder/recorder.hpp"
#include "rmc/sim/run_record_csv.hpp"

namespace rmc::cli {

namespace {

namespace svc = rmc::services;
namespace tr = rmc::transport;

struct LaunchOptions {
  svc::CommonOptions common;
  std::map<std::string, std::string> dds_per_service;   // --dds-bridge etc.
  std::string out;
  std::string plot;
  std::string latency_out;
  double timeout_s = 0.0;          // 0: duration + 60 s (real time) or 600 s (lockstep)
  int standby = 0;                 // extra controller instances (hot standby), strengths 50, 40, ...
  std::vector<std::string> start_order;   // --start-order: services in this order (tests: any order works)
  double start_delay_s = 0.0;             // --start-delay between two starts
};

std::filesystem::path executableDirectory() {
  std::error_code error;
  auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::current_path() : self.parent_path();
}

struct Child {
  std::string name;
  pid_t pid = -1;
  int status = 0;
  bool exited = false;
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

int runLaunch(const LaunchOptions& o) {
  svc::installSignalHandlers();
  // Validate everything once, here, before starting anything.
  svc::CommonOptions recorder_options = o.common;
  recorder_options.name = "recorder";
  svc::ServiceSetup setup;
  try {
    setup = svc::makeServiceSetup(recorder_options, tr::role::kRecorder);
  } catch (const std::exception& e) {
    std::cerr << "rmc launch: error:\n" << e.what() << "\n";
    return 2;
  }
  const bool lockstep = setup.mode == tr::Mode::kLockstep;
  const bool with_estimator = static_cast<bool>(setup.scenario.scheme->make_estimation_law);
  auto logger = spdlog::get("launch") ? spdlog::get("launch") : svc::makeLogger("launch", o.common.log_level);

  const std::filesystem::path bin = executableDirectory();
  const std::string run_id = std::to_string(getpid());
  const std::filesystem::path log_dir = std::filesystem::temp_directory_path() / ("rmc-launch-" + run_id);
  std::filesystem::create_directories(log_dir);
  std::string latency_path = o.latency_out;
  if (latency_path.empty() && !lockstep) latency_path = (log_dir / "latency.csv").string();

  auto argsFor = [&](const std::string& service, const std::string& instance) {
    std::vector<std::string> args = {(bin / ("rmc-" + service)).string(), o.common.scenario};
    for (const std::string& s : o.common.sets) args.insert(args.end(), {"--set", s});
    if (!o.common.config.empty()) args.insert(args.end(), {"--config", o.common.config});
    const auto per = o.dds_per_service.find(service);
    const std::string dds = per != o.dds_per_service.end() && !per->second.empty() ? per->second : setup.participant.backend;
    args.insert(args.end(), {"--dds", dds, "--domain", std::to_string(setup.participant.domain_id)});
    args.push_back(lockstep ? "--lockstep" : "--realtime");
    if (setup.participant.loopback_only) args.push_back("--loopback");
    if (lockstep) args.push_back("--with-recorder");
    args.insert(args.end(), {"--log-level", o.common.log_level, "--name", instance});
    if (o.common.duration_s >= 0) args.insert(args.end(), {"--duration", std::to_string(o.common.duration_s)});
    if (service == "bridge" && !latency_path.empty()) args.insert(args.end(), {"--latency-out", latency_path});
    return args;
  };

  std::vector<Child> children;
  auto start = [&](const std::string& service, const std::string& instance, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = argsFor(service, instance);
    args.insert(args.end(), extra.begin(), extra.end());
    Child child;
    child.name = instance;
    child.log = (log_dir / (instance + ".log")).string();
    child.pid = spawn(args, child.log);
    logger->info("started {} (pid {}, --dds {}), log {}", instance, child.pid, args[std::find(args.begin(), args.end(), "--dds") - args.begin() + 1], child.log);
    children.push_back(child);
  };
  std::vector<std::string> order = o.start_order;
  if (order.empty()) order = {"bridge", "trajectory", "estimator", "controller"};
  for (const char* service : {"bridge", "trajectory", "estimator", "controller"})
    if (std::find(order.begin(), order.end(), service) == order.end()) order.push_back(service);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::string& service = order[i];
    if (service == "estimator" && !with_estimator) continue;
    if (i > 0 && o.start_delay_s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(o.start_delay_s));
    if (service == "controller") {
      start("controller", "controller", {"--strength", "100"});
      for (int s = 0; s < o.standby; ++s)
        start("controller", "controller-standby-" + std::to_string(s + 1), {"--strength", std::to_string(50 - 10 * s)});
    } else {
      start(service, service);
    }
  }

  const auto per = o.dds_per_service.find("recorder");
  if (per != o.dds_per_service.end() && !per->second.empty()) setup.participant.backend = per->second;
  std::unique_ptr<tr::Participant> participant;
  std::unique_ptr<svc::Recorder> recorder;
  int failures = 0;
  try {
    participant = tr::makeParticipant(setup.participant);
    recorder = std::make_unique<svc::Recorder>(*participant, setup);
  } catch (const std::exception& e) {
    logger->error("recorder: {}", e.what());
    ++failures;
  }

  const double timeout_s = o.timeout_s > 0 ? o.timeout_s
                                           : (lockstep ? 600.0 : static_cast<double>(setup.steps) * setup.period_s + 60.0);
  const auto started = std::chrono::steady_clock::now();
  bool bridge_done = false, timed_out = false;
  auto reap = [&] {
    for (Child& c : children) {
      if (c.exited) continue;
      if (waitpid(c.pid, &c.status, WNOHANG) == c.pid) {
        c.exited = true;
        const bool ok = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0;
        if (!ok) {
          logger->error("{} failed: {} (log: {})", c.name, describeExit(c.status), c.log);
          ++failures;
        } else {
          logger->info("{} exited", c.name);
        }
        if (c.name == "bridge") bridge_done = true;
      }
    }
  };
  bool announced = false;
  while (failures == 0 && !svc::stopRequested()) {
    if (recorder && !announced && recorder->inputsMatched()) {
      recorder->announce();
      announced = true;
    }
    if (recorder) recorder->poll();
    reap();
    if (bridge_done && (!lockstep || !recorder || recorder->complete())) break;
    if (bridge_done && lockstep) {
      // The bridge is done; give the last samples a moment to arrive.
      for (int i = 0; i < 200 && !recorder->complete(); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        recorder->poll();
      }
      break;
    }
    if (std::chrono::steady_clock::now() - started > std::chrono::duration<double>(timeout_s)) {
      logger->error("timeout after {} s", timeout_s);
      timed_out = true;
      ++failures;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(lockstep ? 2 : 10));
  }
  // Stop every service still running: SIGTERM, then SIGKILL after 5 s.
  for (Child& c : children)
    if (!c.exited) kill(c.pid, SIGTERM);
  const auto term_sent = std::chrono::steady_clock::now();
  while (std::any_of(children.begin(), children.end(), [](const Child& c) { return !c.exited; })) {
    reap();
    if (std::chrono::steady_clock::now() - term_sent > std::chrono::seconds(5)) {
      for (Child& c : children)
        if (!c.exited) {
          logger->error("{} did not stop on SIGTERM: killing it", c.name);
          kill(c.pid, SIGKILL);
          waitpid(c.pid, &c.status, 0);
          c.exited = true;
          ++failures;
        }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (recorder) recorder->poll();

  int code = failures ? 1 : 0;
  if (svc::stopRequested() && !bridge_done) code = 130;
  if (recorder) {
    try {
      const rmc::sim::RunRecord record = recorder->record();
      if (!o.out.empty()) {
        const std::filesystem::path parent = std::filesystem::path(o.out).parent_path();
        if (!parent.empty()) std::filesystem::create_directories(parent);
        rmc::sim::writeRunRecordCsvFile(o.out, record);
        logger->info("run record: {} ({} rows)", o.out, record.size());
      }
      const rmc::sim::RunSummary summary = rmc::sim::summarizeRunRecord(record);
      std::printf("run: %s, %s, %zu steps%s\n", setup.scenario.scheme->id.c_str(), lockstep ? "lockstep" : "real time",
                  summary.steps, timed_out ? " (timed out)" : "");
      std::printf("tracking error [rad]: final %.3g, max %.3g, rms %.3g; saturated steps %zu\n", summary.final_error,
                  summary.max_error, summary.rms_error, summary.saturated_steps);
      recorder->finish();
    } catch (const std::exception& e) {
      logger->error("{}", e.what());
      code = code ? code : 1;
    }
  }
  if (!lockstep && !latency_path.empty() && std::filesystem::exists(latency_path)) {
    std::ifstream in(latency_path);
    std::string line;
    std::getline(in, line);
    std::vector<double> us;
    long missing = 0;
    while (std::getline(in, line)) {
      const auto comma = line.find(',');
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
  if (!o.plot.empty() && !o.out.empty() && code == 0) {
    const std::string script = std::string(RMC_SOURCE_DIR) + "/scripts/plot_run.py";
    const std::string command = "python3 '" + script + "' '" + o.out + "' '" + o.plot + "'";
    if (std::system(command.c_str()) != 0) logger->warn("plot failed: {}", command);
    else logger->info("plot: {}", o.plot);
  }
  if (code == 0) std::filesystem::remove_all(log_dir);
  else std::fprintf(stderr, "rmc launch: failed; service logs in %s\n", log_dir.c_str());
  return code;
}

}  // namespace

void registerLaunchCommands(CLI::App& app) {
  auto options = std::make_shared<LaunchOptions>();
  CLI::App* launch = app.add_subcommand("launch", "Run a scenario on the four services as separate processes");
  svc::addCommonOptions(*launch, options->common);
  for (const char* service : {"bridge", "controller", "estimator", "trajectory", "recorder"}) {
    launch->add_option(std::string("--dds-") + service, options->dds_per_service[service],
                       std::string("Transport of the ") + service + " (default: --dds)");
  }
  launch->add_option("--out", options->out, "Write the run record (CSV, the columns of rmc sim)");
  launch->add_option("--plot", options->plot, "Write a plot of the run (PNG; needs --out and python3-matplotlib)");
  launch->add_option("--latency-out", options->latency_out, "Real time: per-step state->command latency (CSV)");
  launch->add_option("--timeout", options->timeout_s, "Give up after this many seconds (default: duration + 60 s; lockstep 600 s)");
  launch->add_option("--standby", options->standby, "Extra controller instances as hot standby (strengths 50, 40, ...)");
  launch->add_option("--start-order", options->start_order,
                     "Start the services in this order (bridge, trajectory, estimator, controller); any order works")
      ->delimiter(',')
      ->check(CLI::IsMember({"bridge", "trajectory", "estimator", "controller"}));
  launch->add_option("--start-delay", options->start_delay_s, "Seconds between two service starts (default 0)");
  launch->callback([options] {
    const int code = runLaunch(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
