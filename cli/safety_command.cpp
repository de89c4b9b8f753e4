// `rmc safety enable|stop|estop|reset`: an operator's safety request to the bridge on rmc/<robot>/safety_request,
// then the supervisor transitions it causes (safety_event) for --wait seconds. Exit 0 when the bridge's reader
// acknowledged the request, 1 when no bridge reads the topic, 2 on bad input.
//   rmc safety stop --robot panda      controlled stop; the bridge stays in HOLD until `enable`
//   rmc safety enable --robot panda    re-arm after an operator stop, a limit trip, or with auto_enable: false
#include <unistd.h>

#include <chrono>
#include <iostream>
#include <map>
#include <thread>

#include "commands.hpp"
#include "operator_transport.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

namespace {

namespace tr = rmc::transport;

struct SafetyOptions {
  std::string request;
  std::string robot = "panda";
  OperatorTransportOptions transport;
  std::string detail;
  double wait_s = 2.0;
};

int runSafety(const SafetyOptions& o) {
  const std::map<std::string, std::uint8_t> kinds = {{"estop", tr::request::kEstop},
                                                      {"stop", tr::request::kStop},
                                                      {"reset", tr::request::kReset},
                                                      {"enable", tr::request::kEnable}};
  tr::SafetyRequest request;
  // The name becomes part of the topic names (rmc/<robot>/safety_request): the same rule as the services'.
  if (std::string error = tr::checkName("--robot", o.robot); !error.empty()) {
    std::cerr << "rmc safety: " << error << "\n";
    return 2;
  }
  request.robot.assign(o.robot);
  request.request = kinds.at(o.request);
  request.issuer.assign("rmc-safety-" + std::to_string(getpid()));
  request.request_id = 1;
  request.detail.assign(o.detail.empty() ? "operator: rmc safety " + o.request : o.detail);

  tr::ParticipantOptions options;
  std::unique_ptr<tr::Participant> participant;
  try {
    participant = makeOperatorParticipant(o.transport, "rmc-safety", "/rmc/cli", &options);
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
  addOperatorTransportOptions(*safety, o->transport, "/rmc/cli");
  safety->add_option("--detail", o->detail, "Text carried with the request (the bridge logs it)");
  safety->add_option("--wait", o->wait_s, "Seconds to print the safety events that follow (default 2)");
  safety->callback([o] {
    const int code = runSafety(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
