#include "kit.hpp"

#include <thread>

#include "rmc/rt/realtime.hpp"

namespace rmc::services {

ServiceKit::ServiceKit(const ServiceSetup& setup)
    : setup_(setup),
      participant_(tr::makeParticipant(setup.participant)),
      status_(std::make_unique<StatusReporter>(*participant_, setup)),
      board_(std::make_unique<StatusBoard>(*participant_, setup.robot, setup.qos[tr::TopicId::kStatus])) {}

ServiceKit::~ServiceKit() { ready_.store(false); }

void ServiceKit::countInput(const rmc::core::InputResult& result, std::int64_t now_ns) {
  status_->countReceived();
  if (result.accepted() || result.verdict == rmc::core::Verdict::kIgnored) return;
  status_->countRejected(result.why.view());
  RateLimitedLog& log = result.verdict == rmc::core::Verdict::kSecondWriter ? second_writer_log_ : rejected_log_;
  std::int64_t suppressed = 0;
  if (log.allow(now_ns, suppressed)) {
    if (suppressed > 0)
      spdlog::warn("rejected ({} in all, {} not logged since the last line): {}", log.total(), suppressed,
                   result.why.c_str());
    else
      spdlog::warn("rejected ({} in all): {}", log.total(), result.why.c_str());
  }
}

void ServiceKit::syncStatus(std::uint8_t state, const tr::Text& detail, std::uint64_t version) {
  if (version != status_version_) {
    status_version_ = version;
    status_->setState(state, detail.view());
  }
  status_->publish();
}

bool ServiceKit::waitUntil(const std::function<bool()>& ready, const char* what) {
  status_->setState(tr::service_state::kWaiting, what);
  while (!stopRequested()) {
    if (ready()) return true;
    status_->publish();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

void ServiceKit::drainMissed() {
  if (!missed_.exchange(false, std::memory_order_acq_rel)) return;
  for (const auto& handler : handlers_) {
    if (!handler->missed.exchange(false, std::memory_order_acq_rel)) continue;
    const std::lock_guard lock(mutex_);
    handler->run();
  }
}

void ServiceKit::run(std::chrono::milliseconds tick, const std::function<bool(std::int64_t)>& housekeeping) {
  std::int64_t next = tr::monotonicNs();
  const std::int64_t tick_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(tick).count();
  while (!stopRequested()) {
    drainMissed();
    if (!housekeeping(tr::monotonicNs())) break;
    next += tick_ns;
    const std::int64_t now = tr::monotonicNs();
    if (next < now) next = now;   // never catch up in a burst after a pause
    sleepUntilNs(next);
  }
}

int ServiceKit::shutdown(int code, const std::string& detail) {
  armShutdownWatchdog(6.0, code);   // the status flush and the transport teardown that follow end in time
  ready_.store(false, std::memory_order_release);
  {
    const std::lock_guard lock(mutex_);   // a callback still running finishes first
  }
  status_->setState(tr::service_state::kExited, detail);
  status_->flush();
  return code;
}

int serviceMain(int argc, char** argv, std::uint8_t role, const char* title,
                const std::function<void(CLI::App&)>& add_options, const std::function<int(const ServiceSetup&, const CommonOptions&)>& run,
                const SectionValidator& validate_section) {
  CLI::App app{title};
  CommonOptions options;
  addCommonOptions(app, options);
  if (add_options) add_options(app);
  CLI11_PARSE(app, argc, argv);
  installSignalHandlers();
  const std::string name = std::string("rmc-") + roleName(role);
  try {
    ServiceSetup setup = makeServiceSetup(options, role, validate_section);
    makeLogger(setup.instance, options.log_level);
    const rmc::rt::RealTimeReport report = applyServiceRealTime(options, role);
    for (const std::string& problem : report.problems) spdlog::warn("real-time set-up: {}", problem);
    if (report.scheduled || report.affinity_set) spdlog::info("real-time set-up: {}", report.describe());
    warnIfUnsecured(setup);
    armStopWatchdog(5.0);   // measured: a Fast DDS service at SCHED_FIFO that did not end on SIGTERM in 10 s
    const int code = run(setup, options);
    armShutdownWatchdog(3.0, code);
    return code;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
}

}  // namespace rmc::services
