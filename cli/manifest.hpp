// Deployment manifests (deploy/README.md): which service runs on which host, with which vendor, restart policy,
// discovery and security settings. `rmc launch --manifest M.yaml [--host NAME]` reads one and starts the
// services of one host. loadManifest() checks everything and reports every problem at once, each naming the
// manifest file, the key path and the expected value.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace rmc::cli {

enum class RestartPolicy { kNever, kOnFailure, kAlways };
const char* restartPolicyName(RestartPolicy policy);

enum class Discovery { kMulticast, kUnicast, kServer };
const char* discoveryName(Discovery discovery);

struct ManifestHost {
  std::string name;
  std::string address;             // IPv4: unicast peer / discovery-server address of the host
  std::string interface_address;   // IPv4 of the interface DDS binds to on that host (empty: vendor's choice)
};

struct ManifestService {
  std::string service;             // bridge | trajectory | estimator | controller
  std::string instance;            // --name: the service, or the controller's name
  std::string host;
  std::string dds;                 // fastdds | cyclonedds
  RestartPolicy restart = RestartPolicy::kNever;
  int max_restarts = 3;
  int restart_delay_ms = 1000;
  int strength = -1;               // controllers only (--strength)
  std::string enclave;             // security enclave (default /rmc/<service>)
  std::vector<std::string> args;   // extra arguments, appended last
};

struct ManifestRecorder {
  bool present = false;
  std::string host;
  std::string dds;
  std::string enclave;             // default /rmc/recorder
};

struct Manifest {
  std::string path;                // as given (for messages)
  std::string directory;           // absolute directory of the manifest (relative paths start here)
  std::string scenario;            // absolute
  std::string config;              // absolute or empty
  std::vector<std::string> overrides;   // --set key=value for every service
  double duration_s = -1.0;             // --duration; < 0: the scenario's
  bool lockstep = false;
  int domain = 0;
  std::string dds = "cyclonedds";  // default vendor
  bool loopback = false;
  Discovery discovery = Discovery::kMulticast;
  std::string server_host;         // discovery server (Fast DDS): host name, port, and whether rmc launch starts it
  int server_port = 11811;
  bool server_start = true;
  bool security = false;
  std::string keystore;            // absolute
  std::vector<ManifestHost> hosts;
  std::vector<ManifestService> services;   // bridge, trajectory, estimator (optional), controllers
  ManifestRecorder recorder;

  const ManifestHost* host(const std::string& name) const;
  const ManifestService* bridge() const;
  // "IP:PORT" of the discovery server (empty unless discovery is kServer).
  std::string discoveryServerAddress() const;
};

// Every problem of a manifest, one per line (what() joins them).
class ManifestError : public std::runtime_error {
 public:
  explicit ManifestError(std::vector<std::string> errors);
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

// Reads and checks a manifest; throws ManifestError with every problem.
Manifest loadManifest(const std::string& path);

// The vendor combinations the DDS implementations cannot run (../shared/design/dds-facts.md): DDS Security across
// Fast DDS and Cyclone DDS (their secure handshakes do not interoperate), and a Fast DDS discovery server with a
// Cyclone DDS participant (Cyclone has no discovery-server client). `vendors`: instance -> vendor of every
// participant of the deployment. One message per problem (empty: fine), naming the instances and their vendors.
std::vector<std::string> vendorProblems(const std::vector<std::pair<std::string, std::string>>& vendors,
                                        bool security, bool discovery_server);

// True for a dotted-quad IPv4 address.
bool isIpv4(const std::string& text);

}  // namespace rmc::cli
