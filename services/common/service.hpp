// What every service shares: command-line and config-file options, the transport participant and QoS table,
// logging, the status topic with its counters, and SIGINT/SIGTERM handling. Services include this and the
// transport interface only (never a vendor header).
//
// Option precedence: command-line flag > environment (RMC_DDS, RMC_DDS_DOMAIN, RMC_DDS_LOOPBACK) > the
// config file (--config, keys under `transport:` and the service's own section) > built-in default.
#pragma once

#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "rmc/rt/realtime.hpp"
#include "rmc/robot/robot_config.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace spdlog {
class logger;
}

namespace rmc::services {

namespace tr = rmc::transport;

// Flags every service accepts.
struct CommonOptions {
  std::string scenario;               // positional: a scenario file (its robot sections are read, never its plant)
  std::string robot_file;             // --robot FILE: a robot file instead (docs/robot.md); one of the two
  std::vector<std::string> sets;      // --set key=value overrides of the scenario or robot file
  std::string config;                 // --config deployment file (transport, QoS, per-service sections)
  std::string dds;                    // --dds fastdds|cyclonedds|inprocess
  int domain = -1;                    // --domain
  bool lockstep = false;              // --lockstep (default: real time)
  bool realtime = false;              // --realtime
  bool loopback = false;              // --loopback: 127.0.0.1 only (tests)
  bool with_recorder = false;         // --with-recorder: lockstep waits for a recorder (rmc launch)
  std::string name;                   // --name instance name (default: the role)
  std::string log_level = "info";     // --log-level trace|debug|info|warn|error|off
  double duration_s = -1.0;           // --duration override of scenario.duration_s (real time)
  // Deployment across hosts (docs/deployment.md): flags override transport.* of the config file.
  std::vector<std::string> peers;     // --peer ADDR (repeatable): unicast discovery, multicast off
  std::string interface_address;      // --interface ADDR
  std::string discovery_server;       // --discovery-server IP:PORT (Fast DDS)
  bool security = false;              // --security (env RMC_SECURITY_ENABLE=1)
  std::string keystore;               // --keystore DIR (env RMC_SECURITY_KEYSTORE)
  std::string enclave;                // --enclave /rmc/NAME (env RMC_SECURITY_ENCLAVE); default /rmc/<role>
  int rt_priority = 0;                // --rt-priority N: SCHED_FIFO N (1..99) for the service (env RMC_RT_PRIORITY)
  std::string cpus;                   // --cpu LIST: CPU affinity, e.g. "1" or "0,2-3" (env RMC_CPUS)
};

void addCommonOptions(CLI::App& app, CommonOptions& options);

struct ServiceSetup {
  std::uint8_t role = 0;
  std::string instance;               // --name or the role name
  rmc::robot::RobotConfig robot_config;  // the robot file's, or the scenario's robot sections (no plant)
  std::string config_file;            // the scenario or robot file it came from (messages, the sim driver)
  bool from_scenario = false;         // config_file is a scenario (else a robot file)
  std::string robot;                  // topic prefix: the URDF's robot name
  tr::Mode mode = tr::Mode::kRealTime;
  bool with_recorder = false;
  tr::ParticipantOptions participant;
  tr::QosSettings qos_settings;
  tr::QosTable qos;
  YAML::Node config;                  // the whole config file (empty map when none)
  std::string config_name = "config"; // its path, for messages
  YAML::Node section;                 // the service's own section (config[role name])
  std::string security_enclave;       // the enclave when DDS Security is on (empty: off)
  std::uint64_t config_hash = 0;      // FNV-1a of scenario file text + overrides (lockstep: all must agree)
  double period_s = 1e-3;             // 1.0 / rate_hz
  long steps = 0;                     // duration_s x rate_hz (or --duration); kRunUntilStopped when neither is given
};

// Real time without a run length (a robot file without duration_s, no --duration): until SIGINT / SIGTERM.
inline constexpr long kRunUntilStopped = std::numeric_limits<long>::max();

// Loads and validates everything; throws std::runtime_error with every problem (one per line), naming the
// file and key. `validate_section` (optional) checks the service's own config section and appends its errors,
// so that one run reports the problems of the scenario, the transport and the section together.
using SectionValidator = std::function<void(const ServiceSetup& setup, std::vector<std::string>& errors)>;
// `loaded`: the robot configuration already loaded from options.scenario (rmc launch loads the whole scenario once
// for its recorder); else it is loaded here.
ServiceSetup makeServiceSetup(const CommonOptions& options, std::uint8_t role,
                              const SectionValidator& validate_section = {},
                              const rmc::robot::RobotConfig* loaded = nullptr);

// The real-time set-up of a service (rmc/rt/realtime.hpp): SCHED_FIFO at --rt-priority (env RMC_RT_PRIORITY),
// mlockall, --cpu affinity (env RMC_CPUS). Called before the participant exists, so the vendors' threads inherit
// it. The launcher's recorder never runs real time.
rmc::rt::RealTimeReport applyServiceRealTime(const CommonOptions& options, std::uint8_t role);

// On an unsecured domain any participant can publish on every topic: say so once at start (README "Security").
void warnIfUnsecured(const ServiceSetup& setup);

// spdlog logger named after the instance, on stderr, at the given level.
std::shared_ptr<spdlog::logger> makeLogger(const std::string& instance, const std::string& level);

// SIGINT / SIGTERM set this flag; services poll it and shut down cleanly.
void installSignalHandlers();
bool stopRequested();
void requestStop();

// The status topic of one service: state + counters, published on change and once per second.
class StatusReporter {
 public:
  StatusReporter(tr::Participant& participant, const ServiceSetup& setup);
  void setState(std::uint8_t state, std::string_view detail);
  std::uint8_t state() const { return status_.state; }
  void setSession(std::uint32_t session) { status_.session = session; }
  void setLastStep(std::int64_t step) { status_.last_step = step; }
  void countReceived(std::uint64_t n = 1) { status_.samples_received += n; }
  void countPublished(std::uint64_t n = 1) { status_.samples_published += n; }
  void countRejected(std::string_view why);
  // countRejected plus a warning in the log (the first 10, then every 1000th: garbage must not flood the log).
  void reject(std::string_view why);
  void setDeadlineMisses(std::uint32_t n) { status_.deadline_misses = n; }
  void setWatchdogTrips(std::uint32_t n) { status_.watchdog_trips = n; }
  void setError(std::string_view error) { status_.last_error.assignTruncated(error); }
  std::uint32_t rejected() const { return status_.samples_rejected; }
  // Publishes when due (once per second) or when `force`.
  void publish(bool force = false);
  // Waits (bounded) until the status has been acknowledged by the readers (before exiting).
  void flush();

 private:
  tr::Publisher<tr::TopicId::kStatus> publisher_;
  tr::ServiceStatus status_;
  std::int64_t last_publish_ns_ = 0;
};

// Readers of the status topic: the newest status of every service instance of the robot.
class StatusBoard {
 public:
  StatusBoard(tr::Participant& participant, const std::string& robot, const tr::QosProfile& qos);
  void poll();
  // The newest status of `service`, or nullptr.
  const tr::ServiceStatus* find(std::string_view service) const;
  const std::vector<tr::ServiceStatus>& all() const { return statuses_; }

 private:
  tr::Subscriber<tr::TopicId::kStatus> subscriber_;
  std::vector<tr::ServiceStatus> statuses_;
  tr::ServiceStatus scratch_;
};

// Takes the joint_state samples that arrived: rejects (counted, logged) those of another robot or with wrong
// sizes / non-finite values, copies the accepted one into `state`. `one`: stop at the first accepted sample
// (lockstep: every step, in order); else keep the newest (real time). True if a sample was accepted.
bool takeJointState(tr::Subscriber<tr::TopicId::kJointState>& subscriber, const ServiceSetup& setup,
                    StatusReporter& status, tr::JointState& scratch, tr::JointState& state, bool one);

// Lockstep end for the services that follow the bridge: true once the bridge has exited and this service has
// done the run's last step (or 2 s have passed since the bridge exited, e.g. when the run ended early), so the
// recorder gets every sample it is owed.
class LockstepEnd {
 public:
  bool reached(StatusBoard& board, std::uint32_t session, std::int64_t last_step, long steps);

 private:
  std::int64_t exit_seen_ns_ = 0;
};

// Writes safety events with increasing ids.
class SafetyEventWriter {
 public:
  SafetyEventWriter(tr::Participant& participant, const ServiceSetup& setup);
  bool write(tr::SafetyEvent& event);   // fills robot, source, event_id, stamp_ns

 private:
  tr::Publisher<tr::TopicId::kSafetyEvent> publisher_;
  std::string robot_, source_;
  std::uint32_t next_id_ = 1;
};

// Copies a received message into the control-law representation.
void copyEstimate(const tr::Estimate& in, rmc::control::Estimate& out);
void fillEstimate(const rmc::control::Estimate& in, tr::Estimate& out);

const char* roleName(std::uint8_t role);
std::uint8_t transportKind(std::string_view backend);
std::string hostName();

// After run() returns: if tearing down the participant (vendor code) takes longer than `seconds`, the process
// exits with `code` anyway (logged). Fast DDS 2.9 participants sometimes block in teardown while peers keep
// sending; a service must never hang on SIGTERM.
void armShutdownWatchdog(double seconds, int code);
// After SIGTERM / SIGINT, the process ends within `seconds` whatever hangs (exit code 0: the stop was asked for).
void armStopWatchdog(double seconds);

// Sleeps until an absolute CLOCK_MONOTONIC time [ns].
void sleepUntilNs(std::int64_t deadline_ns);

}  // namespace rmc::services
