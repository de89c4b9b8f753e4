// `rmc safety enable|stop|estop|reset`: an operator's safety request to the bridge on rmc/<robot>/safety_request,
// then the supervisor transitions it causes (safety_event) for --wait seconds. Exit 0 when the bridge's reader
// acknowledged the request, 1 when no bridge reads the topic, 2 on bad input.
//   rmc safety stop --robot panda      controlled stop; the bridge stays in HOLD until `enable`
//   rmc safety enable --robot panda    re-arm after an operator stop, a limit trip, or with auto_enable: false
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <thread>

#include "commands.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

namespace {

namespace tr = rmc::transport;

struct SafetyOptions {
  std::string request;
  std::string robot = "panda";
  std::string dds;
  int domain = -1;
  bool loopback = false;
  std::vector<std::string> peers;
  std::string interface_address, discovery_server, keystore, enclave, detail;
  bool security = false;
  double wait_s = 2.0;
};

int runSafety(const SafetyOptions& o) {
  const std::map<std::string, std::uint8_t> kinds = {{"estop", tr::request::kEstop},
                                                      {"stop", tr::request::kStop},
                                                      {"reset", tr::request::kReset},
                                                      {"enable", tr::request::kEnable}};
  tr::SafetyRequest request;
  if (!request.robot.assign(o.robot)) {
    std::cerr << "rmc safety: --robot: expected at most 64 characters\n";
    return 2;
  }
  request.request = kinds.at(o.request);
  request.issuer.assign("rmc-safety-" + std::to_string(getpid()));
  request.request_id = 1;
  request.detail.assign(o.detail.empty() ? "operator: rmc safety " + o.request : o.detail);

  tr::ParticipantOptions options;
  const char* env_dds = std::getenv("RMC_DDS");
  options.backend = !o.dds.empty() ? o.dds : (env_dds && *env_dds ? env_dds : "cyclonedds");
  const char* env_domain = std::getenv("RMC_DDS_DOMAIN");
  options.domain_id = o.domain >= 0 ? o.domain : (env_domain && *env_domain ? std::atoi(env_domain) : 0);
  const char* env_loopback = std::getenv("RMC_DDS_LOOPBACK");
  options.loopback_only = o.loopback || (env_loopback && std::string(env_loopback) != "0");
  options.name = "rmc-safety";
  options.peers = o.peers;
  options.interface_address = o.interface_address;
  options.fastdds_discovery_server = o.discovery_server;
  std::unique_ptr<tr::Participant> participant;
  try {
    const char* env_security = std::getenv("RMC_SECURITY_ENABLE");
    if (o.security || (env_security && *env_security && std::string(env_security) != "0")) {
      std::string keystore = o.keystore;
      if (const char* env = std::getenv("RMC_SECURITY_KEYSTORE"); keystore.empty() && env) keystore = env;
      options.security = tr::securityFilesFromKeystore(keystore, o.enclave.empty() ? "/rmc/cli" : o.enclave);
    }
    participant = tr::makeParticipant(options);
  } catch (const std::exception& e) {
    std::cerr << "rmc safety: " << e.what() << "\n";
    return 2;
  }
  tr::Publisher<tr::TopicId::kSafetyRequest> publisher(*participant, o.robot,
                                                        tr::qosFor(tr::TopicId::kSafetyRequest, tr::Mode::kRealTime));
  tr::Subscriber<tr::TopicId::kSafetyEvent> events(*participant, o.robot,
                                                    tr::qosFor(tr::TopicId::kSafetyEvent, tr::Mode::kRealTime));
  const auto matched_until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (publisher.matched() < 1 && std::chrono::steady_clock::now() < matched_until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (publisher.matched() < 1) {
    std::cerr << "rmc safety: no bridge reads rmc/" << o.robot << "/safety_request (domain " << options.domain_id
              << ", " << options.backend << ")\n";
    return 1;
  }
  // Events from before the request (transient local history) are not its answer.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  tr::SafetyEvent event;
  while (events.take(event)) {
  }
  request.stamp_ns = tr::wallClockNs();
  publisher.write(request);
  if (!publisher.waitForAcknowledgments(std::chrono::seconds(2))) {
    std::cerr << "rmc safety: the bridge did not acknowledge the " << o.request << " request within 2 s\n";
    return 1;
  }
  std::cout << o.request << " request delivered to rmc/" << o.robot << "/safety_request\n";
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  while (std::chrono::steady_clock::now() < until) {
    while (events.take(event))
      std::cout << event.source.str() << ": " << tr::supervisor::name(event.from_state) << " -> "
                << tr::supervisor::name(event.to_state) << " at step " << event.step << ": "
                << tr::reason::name(event.reason) << " (" << event.detail.str() << ")\n";
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return 0;
}

}  // namespace

void registerSafetyCommands(CLI::App& app) {
  auto o = std::make_shared<SafetyOptions>();
  CLI::App* safety = app.add_subcommand("safety", "Send an operator safety request to the bridge: enable, stop, estop, reset");
  safety->add_option("REQUEST", o->request, "enable (re-arm), stop (controlled stop, stays in HOLD), estop, reset (from FAULT)")
      ->required()
      ->check(CLI::IsMember({"enable", "stop", "estop", "reset"}));
  safety->add_option("--robot", o->robot, "Robot name (topic prefix)");
  safety->add_option("--dds", o->dds, "cyclonedds or fastdds (default: env RMC_DDS, else cyclonedds)");
  safety->add_option("--domain", o->domain, "DDS domain id (default: env RMC_DDS_DOMAIN, else 0)");
  safety->add_flag("--loopback", o->loopback, "Loopback interface only");
  safety->add_option("--peer", o->peers, "Unicast discovery peer IPv4 address (repeatable)")->delimiter(',');
  safety->add_option("--interface", o->interface_address, "IPv4 address of the network interface DDS uses");
  safety->add_option("--discovery-server", o->discovery_server, "Fast DDS discovery server IP:PORT");
  safety->add_flag("--security", o->security, "DDS Security on (env RMC_SECURITY_ENABLE=1)");
  safety->add_option("--keystore", o->keystore, "Keystore directory (env RMC_SECURITY_KEYSTORE)");
  safety->add_option("--enclave", o->enclave, "Identity in the keystore (default /rmc/cli)");
  safety->add_option("--detail", o->detail, "Text carried with the request (the bridge logs it)");
  safety->add_option("--wait", o->wait_s, "Seconds to print the safety events that follow (default 2)");
  safety->callback([o] {
    const int code = runSafety(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
