#include "operator_transport.hpp"

#include <charconv>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace rmc::cli {

namespace tr = rmc::transport;

namespace {

const char* environment(const char* name) {
  const char* value = std::getenv(name);
  return value && *value ? value : nullptr;
}

bool environmentFlag(const char* name) {
  const char* value = environment(name);
  return value && std::string(value) != "0" && std::string(value) != "false";
}

}  // namespace

int resolveOperatorDomain(const OperatorTransportOptions& o) {
  constexpr int kHighest = 232;  // the highest domain id whose ports fit (secured deployments: 230)
  if (o.domain != OperatorTransportOptions::kDomainNotGiven) {
    if (o.domain < 0 || o.domain > kHighest)
      throw std::invalid_argument("--domain: expected a DDS domain id 0.." + std::to_string(kHighest) +
                                  ", got " + std::to_string(o.domain));
    return o.domain;
  }
  const char* env = environment("RMC_DDS_DOMAIN");
  if (!env) return 0;
  const std::string text(env);
  int domain = -1;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), domain);
  if (error != std::errc() || end != text.data() + text.size() || domain < 0 || domain > kHighest)
    throw std::invalid_argument("RMC_DDS_DOMAIN: expected a DDS domain id 0.." + std::to_string(kHighest) +
                                ", got \"" + text + "\"");
  return domain;
}

void addOperatorTransportOptions(CLI::App& command, OperatorTransportOptions& o, const std::string& default_enclave) {
  command.add_option("--dds", o.dds, "cyclonedds or fastdds (default: env RMC_DDS, else cyclonedds)");
  command.add_option("--domain", o.domain, "DDS domain id 0..232 (default: env RMC_DDS_DOMAIN, else 0)");
  command.add_flag("--loopback", o.loopback, "Loopback interface only (env RMC_DDS_LOOPBACK=1)");
  command.add_option("--peer", o.peers, "Unicast discovery peer IPv4 address (repeatable or A,B; every host)")->delimiter(',');
  command.add_option("--interface", o.interface_address, "IPv4 address of the network interface DDS uses");
  command.add_option("--discovery-server", o.discovery_server, "Fast DDS discovery server IP:PORT");
  command.add_flag("--security", o.security, "DDS Security on (env RMC_SECURITY_ENABLE=1)");
  command.add_option("--keystore", o.keystore, "Keystore directory (env RMC_SECURITY_KEYSTORE)");
  command.add_option("--enclave", o.enclave, "Identity in the keystore (default " + default_enclave + ")");
}

std::unique_ptr<tr::Participant> makeOperatorParticipant(const OperatorTransportOptions& o, const std::string& name,
                                                         const std::string& default_enclave,
                                                         tr::ParticipantOptions* resolved) {
  tr::ParticipantOptions options;
  const char* env_dds = environment("RMC_DDS");
  options.backend = !o.dds.empty() ? o.dds : (env_dds ? env_dds : "cyclonedds");
  options.domain_id = resolveOperatorDomain(o);
  options.loopback_only = o.loopback || environmentFlag("RMC_DDS_LOOPBACK");
  options.name = name;
  options.peers = o.peers;
  options.interface_address = o.interface_address;
  options.fastdds_discovery_server = o.discovery_server;
  if (o.security || environmentFlag("RMC_SECURITY_ENABLE")) {
    std::string keystore = o.keystore;
    if (const char* env = environment("RMC_SECURITY_KEYSTORE"); keystore.empty() && env) keystore = env;
    options.security = tr::securityFilesFromKeystore(keystore, o.enclave.empty() ? default_enclave : o.enclave);
  }
  if (resolved) *resolved = options;
  return tr::makeParticipant(options);
}

}  // namespace rmc::cli
