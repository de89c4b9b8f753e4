#include "deployment_config.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace rmc::services {

const std::vector<DeploymentKey>& deploymentKeys() {
  static const std::vector<DeploymentKey> keys = {
      {"transport.dds", "cyclonedds", "cyclonedds | fastdds | inprocess (--dds; per service in rmc launch: --dds-bridge ...)"},
      {"transport.domain", "0", "DDS domain id 0..232 (--domain)"},
      {"transport.loopback_only", "false", "127.0.0.1 only (--loopback); all services on one host"},
      {"transport.fastdds_shared_memory", "false",
       "Fast DDS shared-memory transport + data sharing (off: kill -9 of a peer stalls 2.9 SHM ports)"},
      {"transport.estimate_deadline_periods", "10",
       "integer >= 1: the estimate is stale after N control periods -> controller DEGRADED (nominal model)"},
      {"transport.lockstep_step_timeout_s", "10",
       "[s] > 0, lockstep: a step that does not complete in this time ends the run with an error"},
      {"transport.peers", "[]", "unicast discovery: IPv4 address of every host (this one too); multicast off (--peer)"},
      {"transport.interface", "\"\"", "IPv4 address of the interface DDS uses, e.g. the robot network's (--interface)"},
      {"transport.fastdds_discovery_server", "\"\"",
       "Fast DDS only: IP:PORT of `fastdds discovery -i 0 -l IP -p PORT` (--discovery-server)"},
      {"transport.security.enabled", "false", "DDS Security (--security, env RMC_SECURITY_ENABLE=1); single-vendor only"},
      {"transport.security.keystore", "\"\"",
       "keystore from deploy/security/rmc-keystore create (relative: to this file) (--keystore)"},
      {"transport.security.enclave", "\"\"", "identity in the keystore; empty = /rmc/<role> (--enclave)"},
      {"transport.qos", "{}",
       "per-topic overrides of the QoS table (docs/transport-design.md (c)), e.g. {torque_command: {deadline_ms: 2}}: "
       "reliability, durability, history, depth, max_samples, deadline_ms, liveliness_ms, watchdog_ms, ownership, "
       "max_blocking_ms"},
      {"bridge.driver", "sim",
       "driver plugin: a name (lib/librmc_driver_NAME.so) or a path (--driver; else the robot file's driver.name)"},
      {"bridge.driver_options", "{}", "the driver's options, passed as YAML (else the robot file's driver.options)"},
      {"bridge.controllers", "[controller]", "controller ids whose commands are applied (--controllers; \"*\" = any)"},
      {"bridge.safety_requesters", "[operator, rmc-safety-*]",
       "issuers whose safety requests are accepted (--safety-requesters; a trailing * is a prefix; \"*\" = any)"},
      {"bridge.black_box_dir", "\"\"",
       "write the last 2 s before every protective stop and fault as CSV here (--black-box-dir; empty: none)"},
      {"bridge.supervisor.command_timeout_ms", "20",
       "[ms] > 0: no valid command this long in ACTIVE -> STOPPING (default 20 periods: 20 ms at 1 kHz)"},
      {"bridge.supervisor.max_torque_rate", "5000", "[N m/s] >= 0 per joint, real time (lockstep: off); 0 = off"},
      {"bridge.supervisor.effort_limits", "[]", "[N m] > 0, scalar or one per joint; empty: the URDF's"},
      {"bridge.supervisor.stop_deceleration", "10", "[rad/s^2] > 0 per joint (scalar or list) during STOPPING"},
      {"bridge.supervisor.stop_gain", "50", "[1/s] > 0, STOPPING: a = -clamp(stop_gain qd, stop_deceleration)"},
      {"bridge.supervisor.stop_velocity_tolerance", "0.001",
       "[rad/s] > 0: STOPPING -> HOLD below this (or after the stop time budget)"},
      {"bridge.supervisor.hold_kp", "400",
       "[1/s^2] >= 0, HOLD stiffness through the whole M(q_hold) (not its diagonal): tau = g(q) + M(q_hold) (hold_kp "
       "(q_hold - q) - hold_kd qd) - d (d: the momentum observer's estimate), every mode omega^2 = hold_kp"},
      {"bridge.supervisor.hold_kd", "40", "[1/s] >= 0, HOLD damping through M(q_hold): 2 zeta omega = hold_kd (critical)"},
      {"bridge.supervisor.fallback_effort", "1000", "[N m] > 0: limit of joints whose URDF has no effort limit (effort=\"0\")"},
      {"bridge.supervisor.check_position_limits", "true", "q outside the URDF limits -> STOPPING"},
      {"bridge.supervisor.position_limit_margin", "0", "[rad] >= 0 tolerance beyond the limits"},
      {"bridge.supervisor.check_velocity_limits", "true", "|qd| above velocity_limit_factor x the URDF limit -> STOPPING"},
      {"bridge.supervisor.velocity_limit_factor", "1.0", ">= 0"},
      {"bridge.supervisor.auto_enable", "true", "HOLD -> ACTIVE on the first valid command (false: needs an enable request)"},
      {"bridge.supervisor.reactivate_delay_ms", "100", "[ms] >= 0: after a controlled stop, time in HOLD before commands re-activate"},
      {"controller.strength", "100", "integer 0..100000: ownership strength of torque_command (--strength); hot standby: lower"},
  };
  return keys;
}

YAML::Node deploymentDefault(std::string_view path) {
  for (const DeploymentKey& key : deploymentKeys())
    if (key.path == path) return YAML::Load(key.default_yaml);
  throw std::out_of_range("deployment config: no key " + std::string(path) + " is declared");
}

std::vector<std::string> deploymentKeysUnder(std::string_view section) {
  std::vector<std::string> out;
  const std::string prefix = std::string(section) + ".";
  for (const DeploymentKey& key : deploymentKeys()) {
    if (key.path.rfind(prefix, 0) != 0) continue;
    const std::string rest = key.path.substr(prefix.size());
    const std::string first = rest.substr(0, rest.find('.'));
    if (std::find(out.begin(), out.end(), first) == out.end()) out.push_back(first);
  }
  return out;
}

std::string deploymentKeyList(std::string_view section) {
  const std::vector<std::string> keys = deploymentKeysUnder(section);
  std::string out;
  for (std::size_t i = 0; i < keys.size(); ++i)
    out += (i == 0 ? "" : i + 1 == keys.size() ? " or " : ", ") + keys[i];
  return out;
}

std::string deploymentReferenceYaml() {
  std::ostringstream out;
  out << "# Deployment config of the rmc services (--config config/rmc.yaml). Every key is optional; the values below\n"
         "# are the built-in defaults. Precedence: command-line flag > environment (RMC_DDS, RMC_DDS_DOMAIN,\n"
         "# RMC_DDS_LOOPBACK) > this file > default. Unknown keys are errors (named with their path).\n"
         "# Generated from services/common/deployment_config.cpp (the one declaration of every key; ctest\n"
         "# DeploymentConfig.* checks this file and the defaults against it).\n";
  std::vector<std::string> open;  // the sections written so far, outermost first
  for (const DeploymentKey& key : deploymentKeys()) {
    std::vector<std::string> parts;
    std::stringstream stream(key.path);
    for (std::string part; std::getline(stream, part, '.');) parts.push_back(part);
    std::size_t common = 0;
    while (common < open.size() && common + 1 < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t level = common; level + 1 < parts.size(); ++level) {
      out << std::string(2 * level, ' ') << parts[level] << ":\n";
      open.push_back(parts[level]);
    }
    constexpr std::size_t kColumn = 35, kWidth = 118;  // comments start at kColumn; lines end before kWidth
    std::string line = std::string(2 * (parts.size() - 1), ' ') + parts.back() + ": " + key.default_yaml;
    if (line.size() < kColumn) line.resize(kColumn, ' ');
    else line += ' ';
    // The comment, wrapped at word boundaries onto lines that start with "#   " at kColumn.
    std::string comment = "# ";
    std::stringstream words(key.comment);
    for (std::string word; words >> word;) {
      if (line.size() + comment.size() + word.size() + 1 > kWidth && comment.size() > 4) {
        out << line << comment.substr(0, comment.size() - 1) << "\n";
        line = std::string(kColumn, ' ');
        comment = "#   ";
      }
      comment += word + " ";
    }
    out << line << comment.substr(0, comment.size() - 1) << "\n";
  }
  return out.str();
}

}  // namespace rmc::services
