// The transport flags of the operator tools (`rmc goal`, `rmc safety`): vendor, domain, discovery and security,
// declared once, resolved with the same environment variables as the services (RMC_DDS, RMC_DDS_DOMAIN,
// RMC_DDS_LOOPBACK, RMC_SECURITY_ENABLE, RMC_SECURITY_KEYSTORE).
#pragma once

#include <CLI/CLI.hpp>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "rmc/transport/transport.hpp"

namespace rmc::cli {

struct OperatorTransportOptions {
  // --domain not given (then env RMC_DDS_DOMAIN, else 0). Any given value is checked, -1 included.
  static constexpr int kDomainNotGiven = std::numeric_limits<int>::min();
  std::string dds;
  int domain = kDomainNotGiven;
  bool loopback = false;
  std::vector<std::string> peers;
  std::string interface_address, discovery_server, keystore, enclave;
  bool security = false;
};

// Adds --dds --domain --loopback --peer --interface --discovery-server --security --keystore --enclave.
void addOperatorTransportOptions(CLI::App& command, OperatorTransportOptions& options, const std::string& default_enclave);

// The DDS domain: --domain, else env RMC_DDS_DOMAIN, else 0. Throws std::invalid_argument naming the flag or
// the variable unless it is 0..232.
int resolveOperatorDomain(const OperatorTransportOptions& options);

// A participant named `name`; the enclave defaults to `default_enclave`. Throws std::runtime_error /
// std::invalid_argument with the flag, file or value at fault.
std::unique_ptr<rmc::transport::Participant> makeOperatorParticipant(const OperatorTransportOptions& options,
                                                                     const std::string& name,
                                                                     const std::string& default_enclave,
                                                                     rmc::transport::ParticipantOptions* resolved = nullptr);

}  // namespace rmc::cli
