// The transport flags of the operator tools (`rmc goal`, `rmc safety`): vendor, domain, discovery and security,
// declared once, resolved with the same environment variables as the services (RMC_DDS, RMC_DDS_DOMAIN,
// RMC_DDS_LOOPBACK, RMC_SECURITY_ENABLE, RMC_SECURITY_KEYSTORE).
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

#include "rmc/transport/transport.hpp"

namespace rmc::cli {

struct OperatorTransportOptions {
  std::string dds;
  int domain = -1;
  bool loopback = false;
  std::vector<std::string> peers;
  std::string interface_address, discovery_server, keystore, enclave;
  bool security = false;
};

// Adds --dds --domain --loopback --peer --interface --discovery-server --security --keystore --enclave.
void addOperatorTransportOptions(CLI::App& command, OperatorTransportOptions& options, const std::string& default_enclave);

// A participant named `name`; the enclave defaults to `default_enclave`. Throws std::runtime_error /
// std::invalid_argument with the flag, file or value at fault.
std::unique_ptr<rmc::transport::Participant> makeOperatorParticipant(const OperatorTransportOptions& options,
                                                                     const std::string& name,
                                                                     const std::string& default_enclave,
                                                                     rmc::transport::ParticipantOptions* resolved = nullptr);

}  // namespace rmc::cli
