// Network and security options of a participant, checked before any vendor sees them (vendors fail late and
// vaguely: Fast DDS logs a parse warning and discovers nothing; Cyclone refuses the whole domain).
#include <arpa/inet.h>

#include <filesystem>
#include <stdexcept>

#include "rmc/transport/transport.hpp"

namespace rmc::transport {

namespace {

bool isIpv4(const std::string& text) {
  in_addr address{};
  return inet_pton(AF_INET, text.c_str(), &address) == 1;
}

}  // namespace

bool splitHostPort(const std::string& text, std::string& host, int& port) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos) return false;
  host = text.substr(0, colon);
  const std::string port_text = text.substr(colon + 1);
  if (port_text.empty() || port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos)
    return false;
  port = std::stoi(port_text);
  return isIpv4(host) && port >= 1 && port <= 65535;
}

std::vector<std::string> checkNetworkOptions(const ParticipantOptions& options) {
  std::vector<std::string> errors;
  for (const std::string& peer : options.peers)
    if (!isIpv4(peer))
      errors.push_back("transport.peers: \"" + peer + "\" is not an IPv4 address (expected e.g. 192.168.10.2)");
  if (!options.interface_address.empty() && !isIpv4(options.interface_address))
    errors.push_back("transport.interface: \"" + options.interface_address +
                     "\" is not an IPv4 address (expected the address of this host on the robot network)");
  if (!options.fastdds_discovery_server.empty()) {
    std::string host;
    int port = 0;
    if (!splitHostPort(options.fastdds_discovery_server, host, port))
      errors.push_back("transport.fastdds_discovery_server: \"" + options.fastdds_discovery_server +
                       "\" is not IPv4:PORT (expected e.g. 192.168.10.1:11811)");
    if (options.backend != "fastdds")
      errors.push_back("transport.fastdds_discovery_server: the discovery server is a Fast DDS protocol; participant \"" +
                       options.name + "\" uses " + options.backend + " (use transport.peers for Cyclone DDS)");
  }
  if (options.loopback_only && (!options.peers.empty() || !options.interface_address.empty()))
    errors.push_back("transport.loopback_only: cannot be combined with transport.peers / transport.interface "
                     "(loopback is one host; peers and interfaces are for several)");
  // Cyclone 0.10 refuses governance files whose domain ranges go past 230 (its secured domain ids end there).
  if (options.security.enabled() && options.domain_id > 230)
    errors.push_back("transport.security: domain " + std::to_string(options.domain_id) +
                     ": secured deployments use domain ids 0..230 (the keystore's governance covers 0..230)");
  if (options.security.enabled() && options.backend == "inprocess")
    errors.push_back("transport.security: the inprocess transport has no DDS security; use fastdds or cyclonedds");
  return errors;
}

SecurityFiles securityFilesFromKeystore(const std::string& keystore, const std::string& enclave) {
  namespace fs = std::filesystem;
  if (keystore.empty())
    throw std::runtime_error("transport.security.keystore: empty; expected the keystore directory made by "
                             "deploy/security/rmc-keystore create");
  if (enclave.empty() || enclave.front() != '/')
    throw std::runtime_error("transport.security.enclave: \"" + enclave + "\": expected an absolute enclave path like /rmc/bridge");
  std::error_code error;
  const fs::path root = fs::absolute(keystore, error);
  const fs::path directory = root / "enclaves" / enclave.substr(1);
  SecurityFiles files;
  std::string missing;
  auto need = [&](std::string& field, const char* name) {
    const fs::path path = directory / name;
    if (!fs::is_regular_file(path)) missing += (missing.empty() ? "" : ", ") + path.string();
    field = path.lexically_normal().string();
  };
  need(files.identity_ca, "identity_ca.cert.pem");
  need(files.identity_certificate, "cert.pem");
  need(files.private_key, "key.pem");
  need(files.permissions_ca, "permissions_ca.cert.pem");
  need(files.governance, "governance.p7s");
  need(files.permissions, "permissions.p7s");
  if (!missing.empty())
    throw std::runtime_error("transport.security: keystore " + root.string() + ", enclave " + enclave +
                             ": missing " + missing + " (create the enclave with deploy/security/rmc-keystore)");
  return files;
}

}  // namespace rmc::transport
