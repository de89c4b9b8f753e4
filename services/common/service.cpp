#include "service.hpp"

#include "deployment_config.hpp"
#include "rmc/config/yaml_check.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>
#include <sched.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace rmc::services {

namespace {

std::atomic<bool> g_stop{false};

extern "C" void onStopSignal(int) { g_stop.store(true); }

std::uint64_t fnv1a(std::string_view text, std::uint64_t hash = 1469598103934665603ull) {
  for (unsigned char c : text) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return hash;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

bool envFlag(const char* name, bool& out) {
  const char* value = std::getenv(name);
  if (!value || !*value) return false;
  out = std::string(value) != "0" && std::string(value) != "false";
  return true;
}

}  // namespace

void addCommonOptions(CLI::App& app, CommonOptions& o) {
  app.add_option("scenario", o.scenario,
                 "Scenario file: its robot sections are read (robot, trajectory, controller, estimator, safety), "
                 "never its plant")
      ->check(CLI::ExistingFile);
  app.add_option("--robot", o.robot_file, "Robot file (docs/robot.md) instead of a scenario: a real arm's configuration")
      ->check(CLI::ExistingFile);
  app.add_option("--set", o.sets, "Override a key of the scenario or robot file: key.path=value (repeatable)");
  app.add_option("--config", o.config, "Deployment config file (transport, QoS, per-service sections)")
      ->check(CLI::ExistingFile);
  app.add_option("--dds", o.dds, "Transport: fastdds, cyclonedds or inprocess (default: config, env RMC_DDS, cyclonedds)");
  app.add_option("--domain", o.domain, "DDS domain id 0..232 (default: config, env RMC_DDS_DOMAIN, 0)");
  app.add_flag("--lockstep", o.lockstep, "Lockstep mode: deterministic, reliable topics, faster than real time");
  app.add_flag("--realtime", o.realtime, "Real-time mode (default): the bridge clocks the loop at rate_hz");
  app.add_flag("--loopback", o.loopback, "Use the loopback interface only (tests; env RMC_DDS_LOOPBACK=1)");
  app.add_flag("--with-recorder", o.with_recorder, "Lockstep: wait for a recorder (rmc launch) before step 0");
  app.add_option("--name", o.name, "Instance name (status, controller id); default: the role");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error or off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  app.add_option("--duration", o.duration_s, "Run for this long [s] instead of the scenario's duration_s");
  app.add_option("--peer", o.peers, "Unicast discovery peer: IPv4 address of a host of the deployment (repeatable; "
                                     "list every host, this one too; or A,B); multicast discovery off")
      ->delimiter(',');
  app.add_option("--interface", o.interface_address, "IPv4 address of the network interface DDS uses");
  app.add_option("--discovery-server", o.discovery_server,
                 "Fast DDS: client of the discovery server at IP:PORT (fastdds discovery -i 0 -l IP -p PORT)");
  app.add_flag("--security", o.security, "DDS Security on (needs --keystore; env RMC_SECURITY_ENABLE=1)");
  app.add_option("--keystore", o.keystore, "DDS Security keystore (deploy/security/rmc-keystore create; env RMC_SECURITY_KEYSTORE)");
  app.add_option("--rt-priority", o.rt_priority,
                 "Real time: run the service SCHED_FIFO at this priority 1..99 (0 = off; needs CAP_SYS_NICE or "
                 "LimitRTPRIO; env RMC_RT_PRIORITY)")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpu", o.cpus, "Real time: CPU affinity of the service, e.g. 1 or 0,2-3 (env RMC_CPUS)");
  app.add_option("--enclave", o.enclave, "Security identity in the keystore, e.g. /rmc/bridge (default /rmc/<role>; env RMC_SECURITY_ENCLAVE)");
}

const char* roleName(std::uint8_t role) { return tr::role::name(role); }

std::uint8_t transportKind(std::string_view backend) {
  if (backend == "fastdds") return tr::transport_kind::kFastDds;
  if (backend == "cyclonedds") return tr::transport_kind::kCycloneDds;
  return tr::transport_kind::kInProcess;
}

std::string hostName() {
  char buffer[256] = {};
  if (gethostname(buffer, sizeof buffer - 1) != 0) return "unknown";
  return buffer;
}

ServiceSetup makeServiceSetup(const CommonOptions& options, std::uint8_t role,
                              const SectionValidator& validate_section, const rmc::robot::RobotConfig* loaded) {
  ServiceSetup setup;
  setup.role = role;
  setup.instance = options.name.empty() ? roleName(role) : options.name;
  std::vector<std::string> errors;
  if (std::string e = tr::checkName("--name", setup.instance); !e.empty()) errors.push_back(e);
  if (options.lockstep && options.realtime) errors.push_back("--lockstep and --realtime: choose one");
  setup.mode = options.lockstep ? tr::Mode::kLockstep : tr::Mode::kRealTime;
  setup.with_recorder = options.with_recorder;

  setup.from_scenario = !options.scenario.empty();
  setup.config_file = setup.from_scenario ? options.scenario : options.robot_file;
  bool robot_loaded = false;
  if (options.scenario.empty() == options.robot_file.empty()) {
    errors.push_back(options.scenario.empty()
                         ? std::string("expected a scenario file or --robot FILE (a robot file), got neither")
                         : "a scenario file and --robot " + options.robot_file + ": give one of them");
  } else if (loaded) {
    setup.robot_config = *loaded;
    robot_loaded = true;
  } else {
    try {
      // A scenario's plant is the sim driver's (the bridge hands it the file); the services read the robot only.
      setup.robot_config = rmc::robot::loadRobotFile(setup.config_file, rmc::robot::RobotOptions{options.sets, {}});
      robot_loaded = true;
    } catch (const rmc::config::ConfigError& e) {
      for (const std::string& line : e.errors()) errors.push_back(setup.config_file + ": " + line);
    } catch (const std::exception& e) {
      errors.push_back(setup.config_file + ": " + e.what());
    }
  }

  setup.config = YAML::Node(YAML::NodeType::Map);
  if (!options.config.empty()) {
    try {
      setup.config = YAML::LoadFile(options.config);
      if (setup.config.IsNull()) setup.config = YAML::Node(YAML::NodeType::Map);
      if (!setup.config.IsMap()) errors.push_back(options.config + ": expected a map at the top level");
    } catch (const YAML::Exception& e) {
      errors.push_back(options.config + ": " + e.what());
    }
  }
  const std::string config_name = options.config.empty() ? "config" : options.config;
  setup.config_name = config_name;
  YAML::Node transport = setup.config.IsMap() ? setup.config["transport"] : YAML::Node();
  if (setup.config.IsMap()) {
    for (const auto& entry : setup.config) {
      const std::string key = entry.first.as<std::string>();
      if (key != "transport" && key != "bridge" && key != "controller" && key != "estimator" && key != "trajectory" &&
          key != "launch")
        errors.push_back(config_name + ": " + key +
                         ": unknown section, expected transport, bridge, controller, estimator, trajectory or launch");
    }
    setup.section = setup.config[roleName(role)];
  }

  // transport: dds, domain, loopback_only, fastdds_shared_memory, estimate_deadline_periods,
  // lockstep_step_timeout_s, qos
  // The defaults are the deployment config's declarations (common/deployment_config.cpp): Cyclone DDS (lower
  // latency on every measurement here, README), Fast DDS shared memory off (after kill -9 of a peer, Fast DDS 2.9
  // SHM ports stalled the survivors or stopped discovering restarted participants, tests/dds).
  std::string backend = deploymentDefault("transport.dds").as<std::string>();
  int domain = deploymentDefault("transport.domain").as<int>();
  bool loopback = deploymentDefault("transport.loopback_only").as<bool>();
  bool shared_memory = deploymentDefault("transport.fastdds_shared_memory").as<bool>();
  setup.qos_settings.estimate_deadline_periods = deploymentDefault("transport.estimate_deadline_periods").as<int>();
  setup.qos_settings.lockstep_step_timeout_s = deploymentDefault("transport.lockstep_step_timeout_s").as<double>();
  std::vector<std::string> peers;
  std::string interface_address, discovery_server, keystore, enclave;
  bool security = false;
  // Paths in the config file are relative to the config file.
  const std::filesystem::path config_directory =
      options.config.empty() ? std::filesystem::path() : std::filesystem::path(options.config).parent_path();
  auto where = [&](const std::string& key) { return config_name + ": transport." + key; };
  if (transport && transport.IsMap()) {
    for (const auto& entry : transport) {
      const std::string key = entry.first.as<std::string>();
      const YAML::Node value = entry.second;
      try {
        if (key == "dds") backend = value.as<std::string>();
        else if (key == "domain") domain = value.as<int>();
        else if (key == "loopback_only") loopback = value.as<bool>();
        else if (key == "fastdds_shared_memory") shared_memory = value.as<bool>();
        else if (key == "estimate_deadline_periods") {
          setup.qos_settings.estimate_deadline_periods = value.as<int>();
          if (setup.qos_settings.estimate_deadline_periods < 1) errors.push_back(where(key) + ": expected an integer >= 1");
        } else if (key == "lockstep_step_timeout_s") {
          setup.qos_settings.lockstep_step_timeout_s = value.as<double>();
          if (!(setup.qos_settings.lockstep_step_timeout_s > 0)) errors.push_back(where(key) + ": expected a number > 0");
        } else if (key == "peers") {
          if (!value.IsSequence() && !value.IsNull()) errors.push_back(where(key) + ": expected a list of IPv4 addresses");
          else if (value.IsSequence())
            for (const auto& peer : value) peers.push_back(peer.as<std::string>());
        } else if (key == "interface") {
          interface_address = value.IsNull() ? "" : value.as<std::string>();
        } else if (key == "fastdds_discovery_server") {
          discovery_server = value.IsNull() ? "" : value.as<std::string>();
        } else if (key == "security") {
          if (!value.IsMap()) {
            errors.push_back(where(key) + ": expected a map with enabled, keystore, enclave");
          } else {
            for (const auto& item : value) {
              const std::string name = item.first.as<std::string>();
              try {
                if (name == "enabled") security = item.second.as<bool>();
                else if (name == "keystore") {
                  keystore = item.second.IsNull() ? "" : item.second.as<std::string>();
                  if (!keystore.empty() && std::filesystem::path(keystore).is_relative())
                    keystore = (config_directory / keystore).string();
                } else if (name == "enclave") enclave = item.second.IsNull() ? "" : item.second.as<std::string>();
                else errors.push_back(where("security." + name) + ": unknown key, expected " +
                                      deploymentKeyList("transport.security"));
              } catch (const YAML::Exception&) {
                errors.push_back(where("security." + name) + ": wrong type");
              }
            }
          }
        } else if (key != "qos")
          errors.push_back(where(key) + ": unknown key, expected " + deploymentKeyList("transport"));
      } catch (const YAML::Exception&) {
        errors.push_back(where(key) + ": wrong type (\"" + (value.IsScalar() ? value.Scalar() : "a map or list") + "\")");
      }
    }
  } else if (transport) {
    errors.push_back(where("") + ": expected a map");
  }
  if (const char* env = std::getenv("RMC_DDS"); env && *env) backend = env;
  if (const char* env = std::getenv("RMC_DDS_DOMAIN"); env && *env) {
    char* end = nullptr;
    const long value = std::strtol(env, &end, 10);
    if (*end != '\0') errors.push_back(std::string("RMC_DDS_DOMAIN=") + env + ": expected a domain id 0..232");
    else domain = static_cast<int>(std::clamp<long>(value, -1, 1000));
  }
  envFlag("RMC_DDS_LOOPBACK", loopback);
  if (!options.dds.empty()) backend = options.dds;
  if (options.domain >= 0) domain = options.domain;
  if (options.loopback) loopback = true;
  envFlag("RMC_SECURITY_ENABLE", security);
  if (const char* env = std::getenv("RMC_SECURITY_KEYSTORE"); env && *env) keystore = env;
  if (const char* env = std::getenv("RMC_SECURITY_ENCLAVE"); env && *env) enclave = env;
  if (!options.peers.empty()) peers = options.peers;
  if (!options.interface_address.empty()) interface_address = options.interface_address;
  if (!options.discovery_server.empty()) discovery_server = options.discovery_server;
  if (options.security) security = true;
  if (!options.keystore.empty()) keystore = options.keystore;
  if (!options.enclave.empty()) enclave = options.enclave;
  if (enclave.empty()) enclave = std::string("/rmc/") + roleName(role);
  setup.participant.backend = backend;
  setup.participant.loopback_only = loopback;
  setup.participant.peers = peers;
  setup.participant.interface_address = interface_address;
  setup.participant.fastdds_discovery_server = discovery_server;
  setup.participant.name = setup.instance;
  for (std::string& e : tr::checkNetworkOptions(setup.participant)) errors.push_back(e);
  if (security) {
    if (backend == "inprocess") {
      errors.push_back("--security: the inprocess transport has no DDS security; use --dds fastdds or cyclonedds");
    } else if (keystore.empty()) {
      errors.push_back("--security: no keystore; expected --keystore DIR, transport.security.keystore or "
                       "RMC_SECURITY_KEYSTORE (create one with deploy/security/rmc-keystore create DIR)");
    } else if (domain > 230) {
      errors.push_back("--security: domain " + std::to_string(domain) +
                       ": secured deployments use domain ids 0..230 (the keystore's governance covers 0..230)");
    } else {
      try {
        setup.participant.security = tr::securityFilesFromKeystore(keystore, enclave);
      } catch (const std::exception& e) {
        errors.push_back(e.what());
      }
    }
  }
  setup.security_enclave = security ? enclave : std::string();
  // The real-time set-up itself happens in applyServiceRealTime (after this, before the participant); here the
  // values are checked with the rest.
  {
    int rt_priority = options.rt_priority;
    if (const char* env = std::getenv("RMC_RT_PRIORITY"); rt_priority == 0 && !options.lockstep && env && *env)
      rt_priority = std::atoi(env);
    if (std::string e = rmc::rt::checkPriority("--rt-priority / RMC_RT_PRIORITY", rt_priority); !e.empty())
      errors.push_back(e);
    std::string cpus = options.cpus;
    if (const char* env = std::getenv("RMC_CPUS"); cpus.empty() && env && *env) cpus = env;
    if (!cpus.empty()) {
      try {
        rmc::rt::parseCpuList(cpus);
      } catch (const std::exception& e) {
        errors.push_back(std::string("--cpu / RMC_CPUS: ") + e.what());
      }
    }
  }
  bool valid_backend = false;
  std::string names;
  for (const std::string& b : tr::availableBackends()) {
    valid_backend |= b == backend;
    names += (names.empty() ? "" : ", ") + b;
  }
  if (!valid_backend) errors.push_back("--dds: unknown transport \"" + backend + "\", expected one of " + names);
  if (domain < 0 || domain > 232) errors.push_back("--domain: expected 0..232, got " + std::to_string(domain));

  if (errors.empty() && robot_loaded) {
    setup.robot = setup.robot_config.controller_model.robot_name;
    if (std::string e = tr::checkName("robot name (URDF <robot name>)", setup.robot); !e.empty()) errors.push_back(e);
    if (setup.robot_config.controller_model.dof() > static_cast<int>(tr::kMaxDof))
      errors.push_back(setup.config_file + ": robot: " + std::to_string(setup.robot_config.controller_model.dof()) +
                       " joints, the DDS messages carry at most " + std::to_string(tr::kMaxDof));
    setup.period_s = 1.0 / setup.robot_config.rate_hz;
    setup.steps = setup.robot_config.steps();
    // --duration: checked here with every other problem (rmc launch reports them all at once).
    const bool duration_given = options.duration_s >= 0 || !std::isfinite(options.duration_s);
    if (duration_given && !(std::isfinite(options.duration_s) && options.duration_s > 0 && options.duration_s <= 1e9))
      errors.push_back("--duration " + std::to_string(options.duration_s) + ": expected a finite time > 0 s");
    else if (duration_given)
      setup.steps = std::lround(options.duration_s * setup.robot_config.rate_hz);
    // The bound every run obeys (the recorder's kMaxRunSteps, the bridge's per-step latency record).
    constexpr long kMaxSteps = 10'000'000;
    if (!duration_given && setup.robot_config.duration_s <= 0.0) {
      // A robot file without duration_s: real time runs until stopped; lockstep needs a length.
      if (setup.mode == tr::Mode::kLockstep)
        errors.push_back(setup.config_file + ": duration_s: a lockstep run needs a length (duration_s or --duration)");
      setup.steps = kRunUntilStopped;
    } else if (setup.steps < 1 || setup.steps > kMaxSteps)
      errors.push_back("the run: duration x rate_hz is " + std::to_string(setup.steps) + " steps: expected " +
                       (setup.steps < 1 ? std::string("at least 1 step") : "at most " + std::to_string(kMaxSteps) + " steps per run") +
                       " (--duration, duration_s, rate_hz)");
    setup.qos_settings.period_s = setup.period_s;
    setup.qos = tr::qosTable(setup.mode, setup.qos_settings);
    if (transport && transport.IsMap() && transport["qos"])
      tr::applyQosOverrides(setup.qos, transport["qos"], config_name + ": transport.qos", errors);
  }
  if (validate_section && setup.robot_config.scheme) validate_section(setup, errors);
  if (!errors.empty()) throw std::runtime_error(rmc::config::joined(errors, "\n"));

  setup.participant.backend = backend;
  setup.participant.domain_id = domain;
  setup.participant.name = "rmc/" + setup.robot + "/" + setup.instance;
  setup.participant.loopback_only = loopback;
  setup.participant.fastdds_shared_memory = shared_memory;

  std::uint64_t hash = fnv1a(readFile(setup.config_file));
  for (const std::string& s : options.sets) hash = fnv1a(s, fnv1a("\n", hash));
  if (options.duration_s >= 0) hash = fnv1a(std::to_string(setup.steps), hash);
  setup.config_hash = hash;
  return setup;
}

rmc::rt::RealTimeReport applyServiceRealTime(const CommonOptions& options, std::uint8_t role) {
  rmc::rt::RealTimeOptions rt;
  rt.priority = options.rt_priority;
  // RMC_RT_PRIORITY is for real time: a lockstep run goes flat out and at SCHED_FIFO would starve everything
  // else on the machine (its recorder too); lockstep takes only an explicit --rt-priority.
  if (const char* env = std::getenv("RMC_RT_PRIORITY"); rt.priority == 0 && !options.lockstep && env && *env)
    rt.priority = std::atoi(env);
  std::string cpus = options.cpus;
  if (const char* env = std::getenv("RMC_CPUS"); cpus.empty() && env && *env) cpus = env;
  if (!cpus.empty()) rt.cpus = rmc::rt::parseCpuList(cpus);   // checked by makeServiceSetup
  if (role == tr::role::kRecorder) rt.priority = 0;           // the launcher's recorder is never real time
  rmc::rt::RealTimeReport report = rmc::rt::applyRealTime(rt);
  // Asked for real time and refused: the service runs, but says so loudly (tests/netns and CI run as root).
  return report;
}

void warnIfUnsecured(const ServiceSetup& setup) {
  if (setup.participant.backend == "inprocess" || setup.participant.security.enabled()) return;
  spdlog::warn("DDS Security is off: on this domain any participant can publish joint_state, setpoint, "
               "torque_command, goal, safety_request and parameter_request; the checks of rmc refuse invalid samples "
               "and unknown writers "
               "but cannot tell an impersonator from the real service (README \"Security\": --security)");
}

std::shared_ptr<spdlog::logger> makeLogger(const std::string& instance, const std::string& level) {
  auto logger = spdlog::stderr_color_mt(instance);
  logger->set_pattern("[%H:%M:%S.%e] [%n] [%^%l%$] %v");
  logger->set_level(spdlog::level::from_str(level));
  spdlog::set_default_logger(logger);
  return logger;
}

void installSignalHandlers() {
  struct sigaction action {};
  action.sa_handler = onStopSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}
bool stopRequested() { return g_stop.load(std::memory_order_relaxed); }
void requestStop() { g_stop.store(true); }

StatusReporter::StatusReporter(tr::Participant& participant, const ServiceSetup& setup)
    : publisher_(participant, setup.robot, [&] {
        tr::QosProfile q = setup.qos[tr::TopicId::kStatus];
        // Writers keep their last 8: a reliable keep-last-1 writer may replace a status before it is sent, and
        // `rmc goal` must see "goal N refused" even when the next status follows at once. Readers keep the
        // newest per service.
        q.depth = 8;
        return q;
      }()) {
  status_.robot.assign(setup.robot);
  status_.service.assign(setup.instance);
  status_.role = setup.role;
  status_.state = tr::service_state::kStarting;
  status_.transport = transportKind(participant.backend());
  status_.pid = static_cast<std::uint32_t>(getpid());
  status_.host.assignTruncated(hostName());
  status_.last_step = -1;
  status_.config_hash = setup.config_hash;
}

void StatusReporter::setState(std::uint8_t state, std::string_view detail) {
  const bool changed = state != status_.state || detail != status_.detail.view();
  status_.state = state;
  status_.detail.assignTruncated(detail);
  if (changed) {
    spdlog::info("status {}: {}", tr::service_state::name(state), detail);
    publish(true);
  }
}

void StatusReporter::countRejected(std::string_view why) {
  ++status_.samples_rejected;
  status_.last_error.assignTruncated(why);
}

void StatusReporter::reject(std::string_view why) {
  countRejected(why);
  if (status_.samples_rejected <= 10 || status_.samples_rejected % 1000 == 0)
    spdlog::warn("rejected ({} so far): {}", status_.samples_rejected, why);
}

bool takeJointState(tr::Subscriber<tr::TopicId::kJointState>& subscriber, const ServiceSetup& setup,
                    StatusReporter& status, tr::JointState& scratch, tr::JointState& state, bool one) {
  const std::size_t dof = static_cast<std::size_t>(setup.robot_config.controller_model.dof());
  std::string why;
  bool got = false;
  while (subscriber.take(scratch)) {
    status.countReceived();
    if (scratch.robot.view() != setup.robot) {
      status.reject("joint_state: robot \"" + scratch.robot.str() + "\", expected \"" + setup.robot + "\"");
      continue;
    }
    if (!tr::validate(scratch, dof, &why)) {
      status.reject("joint_state: " + why);
      continue;
    }
    state = scratch;
    got = true;
    if (one) break;
  }
  return got;
}

bool LockstepEnd::reached(StatusBoard& board, std::uint32_t session, std::int64_t last_step, long steps) {
  board.poll();
  const tr::ServiceStatus* bridge = board.find("bridge");
  if (!bridge || bridge->state != tr::service_state::kExited || session == 0 || bridge->session != session)
    return false;
  if (exit_seen_ns_ == 0) exit_seen_ns_ = tr::monotonicNs();
  return last_step >= steps - 1 || tr::monotonicNs() - exit_seen_ns_ > 2'000'000'000;
}

void StatusReporter::publish(bool force) {
  const std::int64_t now = tr::monotonicNs();
  if (!force && now - last_publish_ns_ < 1'000'000'000) return;
  last_publish_ns_ = now;
  status_.stamp_ns = tr::wallClockNs();
  publisher_.write(status_);
}

void StatusReporter::flush() { publisher_.waitForAcknowledgments(std::chrono::milliseconds(500)); }

StatusBoard::StatusBoard(tr::Participant& participant, const std::string& robot, const tr::QosProfile& qos)
    : subscriber_(participant, robot, qos) {
  statuses_.reserve(32);
}

void StatusBoard::poll() {
  while (subscriber_.take(scratch_)) {
    bool found = false;
    for (tr::ServiceStatus& s : statuses_) {
      if (s.service == scratch_.service) {
        s = scratch_;
        found = true;
      }
    }
    if (!found) statuses_.push_back(scratch_);
  }
}

const tr::ServiceStatus* StatusBoard::find(std::string_view service) const {
  for (const tr::ServiceStatus& s : statuses_)
    if (s.service.view() == service) return &s;
  return nullptr;
}

SafetyEventWriter::SafetyEventWriter(tr::Participant& participant, const ServiceSetup& setup)
    : publisher_(participant, setup.robot, setup.qos[tr::TopicId::kSafetyEvent]),
      robot_(setup.robot),
      source_(setup.instance) {}

bool SafetyEventWriter::write(tr::SafetyEvent& event) {
  event.robot.assign(robot_);
  event.source.assign(source_);
  event.event_id = next_id_++;
  event.stamp_ns = tr::wallClockNs();
  return publisher_.write(event);
}

void copyEstimate(const tr::Estimate& in, rmc::control::Estimate& out) {
  out.step = static_cast<long>(in.step);
  in.phi_hat.copyTo(out.phi_hat);
  in.delta_hat.copyTo(out.delta_hat);
  out.epsilon = in.epsilon;
  in.d_hat.copyTo(out.d_hat);
}

void fillEstimate(const rmc::control::Estimate& in, tr::Estimate& out) {
  out.step = in.step;
  out.phi_hat.assign(in.phi_hat);
  out.delta_hat.assign(in.delta_hat);
  out.epsilon = in.epsilon;
  out.d_hat.assign(in.d_hat);
}

void armShutdownWatchdog(double seconds, int code) {
  std::thread([seconds, code] {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::fprintf(stderr, "shutdown: the transport teardown took longer than %.1f s; exiting without it\n", seconds);
    std::_Exit(code);
  }).detach();
}

void armStopWatchdog(double seconds) {
  std::thread([seconds] {
    while (!stopRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    std::fprintf(stderr, "shutdown: still running %.1f s after SIGTERM / SIGINT (a transport teardown that hangs); "
                         "exiting without it\n", seconds);
    std::_Exit(0);
  }).detach();
}

void sleepUntilNs(std::int64_t deadline_ns) {
  timespec ts{};
  ts.tv_sec = deadline_ns / 1'000'000'000;
  ts.tv_nsec = deadline_ns % 1'000'000'000;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    if (stopRequested()) return;
  }
}

}  // namespace rmc::services
