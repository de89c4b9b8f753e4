// Operating a running robot (issue 14): live parameters, bumpless scheme switching and the payload, over
// parameter_request / parameter_reply (services/kit/live_parameters.hpp answers them in the controller and the
// estimator).
//   rmc param list                                   every live key with its value, unit, range and description
//   rmc param get controller.kv                      the value (the last line of output)
//   rmc param set "controller.kv=[50,50,50,50,5,5,1.5]"   checked, applied at a step boundary (exit 0), or
//                                                    refused with the reason, nothing changed (exit 1)
//   rmc switch pd_gravity [--set kp=...]             the new law at a step boundary, torque blended (exit 0)
//   rmc payload set --link panda_link8 --mass 2 --com 0,0,0.05 [--inertia ...] | rmc payload clear
// Exit codes: 0 done, 1 refused / no service answered, 2 bad input.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "commands.hpp"
#include "operator_transport.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

namespace {

namespace tr = rmc::transport;
namespace p = tr::parameter;
using Clock = std::chrono::steady_clock;

struct ParamOptions {
  std::string robot = "panda";
  std::string service;              // --service: only this instance answers
  OperatorTransportOptions transport;
  double wait_s = 10.0;             // --wait: longest wait for the services' answers [s]
  double delay_s = 0.05;            // --delay: the change takes effect this long after the newest joint_state [s]
  // param
  std::string action, key;          // list | get KEY | set KEY=VALUE
  // switch
  std::string scheme;
  std::vector<std::string> sets;
  // payload
  std::string link;
  double mass = 0.0;
  std::vector<double> com, inertia;
};

bool isLiveRole(std::uint8_t role) {
  return role == tr::role::kController || role == tr::role::kEstimator || role == tr::role::kBridge ||
         role == tr::role::kTrajectory;
}

class ParameterClient {
 public:
  ParameterClient(const ParamOptions& o, const char* command) : o_(o), command_(command) {
    participant_ = makeOperatorParticipant(o.transport, "rmc-param", "/rmc/cli", &options_);
    requests_ = std::make_unique<tr::Publisher<tr::TopicId::kParameterRequest>>(
        *participant_, o.robot, tr::qosFor(tr::TopicId::kParameterRequest, tr::Mode::kRealTime));
    replies_ = std::make_unique<tr::Subscriber<tr::TopicId::kParameterReply>>(
        *participant_, o.robot, tr::qosFor(tr::TopicId::kParameterReply, tr::Mode::kRealTime));
    status_ = std::make_unique<tr::Subscriber<tr::TopicId::kStatus>>(
        *participant_, o.robot, tr::qosFor(tr::TopicId::kStatus, tr::Mode::kRealTime));
    states_ = std::make_unique<tr::Subscriber<tr::TopicId::kJointState>>(
        *participant_, o.robot, tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime));
  }

  // The services that answer (controllers and estimators, or --service), once the request and reply topics are
  // matched with each of them. False (with a message) when none is found within --wait.
  bool discover() {
    const auto until = Clock::now() + std::chrono::duration<double>(o_.wait_s);
    const auto settle = Clock::now() + std::chrono::milliseconds(500);
    tr::ServiceStatus s;
    while (Clock::now() < until) {
      while (status_->take(s)) {
        if (!(s.robot == o_.robot)) continue;
        const std::string name = s.service.str();
        if (s.state == tr::service_state::kExited) {
          services_.erase(name);
          continue;
        }
        if (!o_.service.empty() ? name == o_.service : isLiveRole(s.role)) services_[name] = s.role;
        // "running <scheme>, ...": a scheme with an estimation law has an estimator beside it.
        const std::string detail = s.detail.str();
        if (s.role == tr::role::kController && detail.rfind("running ", 0) == 0) {
          const std::string id = detail.substr(8, detail.find_first_of(", ", 8) - 8);
          const rmc::control::SchemeDefinition* scheme = rmc::control::findScheme(id);
          if (scheme && scheme->make_estimation_law) estimator_expected_ = true;
        }
      }
      // A service whose status has not arrived yet would miss the request (it is volatile): wait for the bridge
      // and a controller, and for an estimator when the controller runs a scheme with an estimation law (DDS
      // Security's handshakes make them appear seconds apart), unless --service names one.
      const std::size_t n = services_.size();
      bool controller = !o_.service.empty(), bridge = !o_.service.empty(), estimator = !o_.service.empty(),
           trajectory = !o_.service.empty();
      for (const auto& [name, role] : services_) {
        controller |= role == tr::role::kController;
        bridge |= role == tr::role::kBridge;
        estimator |= role == tr::role::kEstimator;
        trajectory |= role == tr::role::kTrajectory;
      }
      controller = controller && bridge && trajectory && (estimator || !estimator_expected_);
      // ... and nothing new for 300 ms (statuses and matches of the other services arrive one by one).
      const auto seen = std::make_tuple(n, requests_->matched(), replies_->matched());
      if (seen != last_seen_) {
        last_seen_ = seen;
        last_change_ = Clock::now();
      }
      if (n > 0 && controller && Clock::now() > settle && Clock::now() - last_change_ > std::chrono::milliseconds(300) &&
          requests_->matched() >= static_cast<int>(n) && replies_->matched() >= static_cast<int>(n))
        return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (services_.empty())
      std::cerr << command_ << ": no " << (o_.service.empty() ? "service with live parameters" : "service " + o_.service)
                << " of robot " << o_.robot << " announces itself on rmc/" << o_.robot << "/status (domain "
                << options_.domain_id << ", " << options_.backend << ")\n";
    else
      std::cerr << command_ << ": " << services_.size() << " service(s) found, but rmc/" << o_.robot
                << "/parameter_request is read by " << requests_->matched() << " and parameter_reply written by "
                << replies_->matched() << " within " << o_.wait_s << " s\n";
    return false;
  }

  bool hasRole(std::uint8_t role) const {
    for (const auto& [name, r] : services_)
      if (r == role) return true;
    return false;
  }

  // The step a change should take effect at: the newest joint_state's step plus --delay (-1: none seen).
  std::int64_t atStep() {
    tr::JointState js;
    std::int64_t step = -1;
    double period = 1e-3;
    const auto until = Clock::now() + std::chrono::milliseconds(300);
    while (Clock::now() < until) {
      while (states_->take(js)) {
        step = std::max<std::int64_t>(step, js.step);
        if (js.period > 0) period = js.period;
      }
      if (step >= 0) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (step < 0) return -1;
    return step + std::max<std::int64_t>(1, std::llround(o_.delay_s / period));
  }

  // Sends one request and collects one reply per service (or until --wait). For `list` a service sends several.
  std::vector<tr::ParameterReply> ask(std::uint8_t kind, const std::string& key, const std::string& value,
                                      std::int64_t at_step) {
    tr::ParameterRequest r;
    r.robot.assign(o_.robot);
    r.issuer.assign("rmc-param-" + std::to_string(getpid()));
    r.request_id = 1;
    r.kind = kind;
    r.service.assign(o_.service);
    r.key.assignTruncated(key);
    r.value.assignTruncated(value);
    r.at_step = at_step;
    r.stamp_ns = tr::wallClockNs();
    requests_->write(r);
    std::vector<tr::ParameterReply> out;
    std::set<std::string> answered;
    std::map<std::string, int> list_counts;
    const auto until = Clock::now() + std::chrono::duration<double>(o_.wait_s);
    auto quiet_since = Clock::now();
    tr::ParameterReply reply;
    while (Clock::now() < until) {
      bool got = false;
      while (replies_->take(reply)) {
        if (!(reply.issuer == r.issuer.view()) || reply.request_id != r.request_id) continue;
        out.push_back(reply);
        answered.insert(reply.service.str());
        got = true;
      }
      if (got) quiet_since = Clock::now();
      bool all = true;
      for (const auto& [name, role] : services_) all &= answered.count(name) > 0;
      // A list: every service answered and nothing more came for 200 ms.
      if (all && (kind != p::kList || Clock::now() - quiet_since > std::chrono::milliseconds(200))) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    for (const auto& [name, role] : services_)
      if (!answered.count(name))
        std::cerr << command_ << ": " << name << " did not answer within " << o_.wait_s << " s\n";
    missing_ = answered.size() < services_.size();
    return out;
  }
  bool missing() const { return missing_; }
  const std::map<std::string, std::uint8_t>& services() const { return services_; }

 private:
  const ParamOptions& o_;
  const char* command_;
  tr::ParticipantOptions options_;
  std::unique_ptr<tr::Participant> participant_;
  std::unique_ptr<tr::Publisher<tr::TopicId::kParameterRequest>> requests_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kParameterReply>> replies_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kStatus>> status_;
  std::unique_ptr<tr::Subscriber<tr::TopicId::kJointState>> states_;
  std::map<std::string, std::uint8_t> services_;
  std::tuple<std::size_t, int, int> last_seen_{0, -1, -1};
  bool estimator_expected_ = false;
  Clock::time_point last_change_ = Clock::now();
  bool missing_ = false;
};

// --robot becomes part of the topic names (rmc/<robot>/parameter_request): the services' rule, checked before any
// participant exists (the vendor's own answer is "Bad Parameter (-3)"). False (with the message) when refused.
bool checkRobot(const ParamOptions& o, const char* command) {
  if (std::string error = tr::checkName("--robot", o.robot); !error.empty()) {
    std::cerr << command << ": " << error << "\n";
    return false;
  }
  return true;
}

// The client, once the services that answer were found: 0; 2 when the participant cannot be made (bad flags,
// keystore), 1 when no service answers.
int connect(const ParamOptions& o, const char* command, std::unique_ptr<ParameterClient>& client) {
  try {
    client = std::make_unique<ParameterClient>(o, command);
  } catch (const std::exception& e) {
    std::cerr << command << ": " << e.what() << "\n";
    return 2;
  }
  return client->discover() ? 0 : 1;
}

// Prints the replies of a change (set, switch, payload); 0 when every service applied it.
int reportChange(const char* command, const std::vector<tr::ParameterReply>& replies, bool missing,
                 const std::string& what) {
  int ok = 0, refused = 0;
  std::string steps;
  for (const auto& r : replies) {
    if (r.result == p::kOk) {
      ++ok;
      steps += (steps.empty() ? "" : ", ") + r.service.str() + " at step " + std::to_string(r.step);
    } else if (r.result == p::kRefused) {
      ++refused;
      std::cerr << command << ": " << r.service.str() << " refused: " << r.detail.str() << "\n";
    }
  }
  if (refused > 0 || ok == 0 || missing) {
    if (ok == 0 && refused == 0)
      std::cerr << command << ": no service has " << what << "\n";
    else if (ok > 0)
      std::cerr << command << ": applied by " << steps << " only\n";
    return 1;
  }
  std::string value;
  for (const auto& r : replies)
    if (r.result == p::kOk) value = r.key.str() + " = " + r.value.str();
  std::cout << value << ": applied (" << steps << ")\n";
  return 0;
}

int runParam(const ParamOptions& o) {
  const char* command = "rmc param";
  if (!checkRobot(o, command)) return 2;
  std::string key = o.key, value;
  if (o.action == "set") {
    const std::size_t eq = o.key.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::cerr << command << " set: expected KEY=VALUE (for example \"controller.kv=[50,50,50,50,5,5,1.5]\"), got '"
                << o.key << "'\n";
      return 2;
    }
    key = o.key.substr(0, eq);
    value = o.key.substr(eq + 1);
  } else if (o.action == "get" && key.empty()) {
    std::cerr << command << " get: expected a KEY (rmc param list shows them)\n";
    return 2;
  }
  if (key.size() > tr::Name::kCapacity || value.size() > tr::ValueText::kCapacity) {
    std::cerr << command << ": the key (at most 64 characters) or the value (at most 1024) is too long\n";
    return 2;
  }
  std::unique_ptr<ParameterClient> client;
  if (const int code = connect(o, command, client); code != 0) return code;
  if (o.action == "list") {
    const auto replies = client->ask(p::kList, "", "", -1);
    // One table: the first controller's view (the estimator shows the same keys); others only where they differ.
    std::map<std::string, std::pair<std::string, std::string>> first;
    std::vector<std::string> order;
    for (const auto& r : replies) {
      const std::string k = r.key.str();
      if (!first.count(k)) {
        first[k] = {r.value.str(), r.detail.str()};
        order.push_back(k);
      } else if (first[k].first != r.value.str()) {
        std::cerr << command << ": " << r.service.str() << " has " << k << " = " << r.value.str() << "\n";
      }
    }
    for (const std::string& k : order) std::cout << k << " = " << first[k].first << "    # " << first[k].second << "\n";
    return order.empty() ? 1 : 0;
  }
  if (o.action == "get") {
    const auto replies = client->ask(p::kGet, key, "", -1);
    std::string answer;
    bool found = false;
    for (const auto& r : replies) {
      if (r.result == p::kOk) {
        std::cerr << r.service.str() << ": " << key << " = " << r.value.str() << "\n";
        if (!found || client->services().at(r.service.str()) == tr::role::kController) answer = r.value.str();
        found = true;
      }
    }
    if (!found) {
      for (const auto& r : replies) std::cerr << command << ": " << r.service.str() << ": " << r.detail.str() << "\n";
      return 1;
    }
    std::cout << answer << "\n";
    return 0;
  }
  // set
  if (key == "controller.scheme") {
    if (!rmc::control::findScheme(value)) {
      std::cerr << command << ": controller.scheme: unknown scheme \"" << value << "\"\n";
      return 1;
    }
  }
  const auto replies = client->ask(p::kSet, key, value, client->atStep());
  return reportChange(command, replies, client->missing(), key);
}

int runSwitch(const ParamOptions& o) {
  const char* command = "rmc switch";
  if (!checkRobot(o, command)) return 2;
  const rmc::control::SchemeDefinition* scheme = rmc::control::findScheme(o.scheme);
  if (!scheme) {
    std::string ids;
    for (const auto& s : rmc::control::schemes()) ids += (ids.empty() ? "" : ", ") + s.id;
    std::cerr << command << ": unknown scheme \"" << o.scheme << "\" (valid: " << ids << "); nothing changed\n";
    return 1;
  }
  std::string value;
  for (const std::string& s : o.sets) {
    if (s.find('=') == std::string::npos) {
      std::cerr << command << ": --set " << s << ": expected key=value\n";
      return 2;
    }
    if (s.find(';') != std::string::npos) {
      std::cerr << command << ": --set " << s << ": ';' is not allowed in a value\n";
      return 2;
    }
    value += (value.empty() ? "" : ";") + s;
  }
  if (value.size() > tr::ValueText::kCapacity) {
    std::cerr << command << ": the --set values are longer than 1024 characters together\n";
    return 2;
  }
  std::unique_ptr<ParameterClient> client;
  if (const int code = connect(o, command, client); code != 0) return code;
  if (scheme->make_estimation_law && !client->hasRole(tr::role::kEstimator)) {
    std::cerr << command << ": scheme " << scheme->id << " has an estimation law, and no estimator of robot " << o.robot
              << " runs: start one (rmc launch starts it when the scenario's scheme has one); nothing changed\n";
    return 1;
  }
  const auto replies = client->ask(p::kSwitch, scheme->id, value, client->atStep());
  return reportChange(command, replies, client->missing(), "controller.scheme");
}

int runPayload(const ParamOptions& o, bool set) {
  const char* command = set ? "rmc payload set" : "rmc payload clear";
  if (!checkRobot(o, command)) return 2;
  std::string value;
  if (set) {
    if (o.link.empty()) {
      std::cerr << command << ": --link LINK is required\n";
      return 2;
    }
    if (!std::isfinite(o.mass) || o.mass < 0) {
      std::cerr << command << ": --mass: expected a number >= 0 [kg], got " << o.mass << "\n";
      return 2;
    }
    if (o.com.size() != 3) {
      std::cerr << command << ": --com: expected 3 numbers X,Y,Z [m] in the link's frame, got " << o.com.size() << "\n";
      return 2;
    }
    if (!o.inertia.empty() && o.inertia.size() != 6) {
      std::cerr << command << ": --inertia: expected 6 numbers IXX,IXY,IXZ,IYY,IYZ,IZZ [kg m^2] about the COM, got "
                << o.inertia.size() << "\n";
      return 2;
    }
    std::ostringstream text;
    text.precision(17);
    text << o.mass << ";" << o.com[0] << "," << o.com[1] << "," << o.com[2];
    if (!o.inertia.empty()) {
      text << ";";
      for (std::size_t i = 0; i < 6; ++i) text << (i ? "," : "") << o.inertia[i];
    }
    value = text.str();
  }
  std::unique_ptr<ParameterClient> client;
  if (const int code = connect(o, command, client); code != 0) return code;
  const auto replies = client->ask(set ? p::kPayloadSet : p::kPayloadClear, o.link, value, client->atStep());
  return reportChange(command, replies, client->missing(), "payload");
}

void addCommon(CLI::App& command, ParamOptions& o) {
  command.add_option("--robot", o.robot, "Robot name (topic prefix)");
  command.add_option("--service", o.service, "Only this service instance answers (default: every controller and estimator)");
  addOperatorTransportOptions(command, o.transport, "/rmc/cli");
  command.add_option("--wait", o.wait_s, "Longest wait for the services' answers [s] (default 10)");
}

}  // namespace

void registerParamCommands(CLI::App& app) {
  auto o = std::make_shared<ParamOptions>();
  CLI::App* param = app.add_subcommand("param", "Live parameters of the running controller, estimator and bridge: list, get KEY, set KEY=VALUE");
  param->add_option("ACTION", o->action, "list | get | set")->required()->check(CLI::IsMember({"list", "get", "set"}));
  param->add_option("KEY", o->key,
                    "get: KEY (controller.<gain>, controller.scheme, safety.collision.threshold, "
                    "safety.max_tracking_error, trajectory.max_velocity, trajectory.max_acceleration, payload); "
                    "set: KEY=VALUE");
  param->add_option("--delay", o->delay_s, "set: take effect this long after the newest joint_state [s] (default 0.05)");
  addCommon(*param, *o);
  param->callback([o] {
    const int code = runParam(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });

  auto s = std::make_shared<ParamOptions>();
  CLI::App* sw = app.add_subcommand("switch", "Replace the running control scheme (and its estimation law) at a step boundary, bumpless");
  sw->add_option("SCHEME", s->scheme, "The new scheme id (rmc sim --list-schemes)")->required();
  sw->add_option("--set", s->sets, "key=value parameters of the new scheme (default: its defaults); repeatable");
  sw->add_option("--delay", s->delay_s, "Take effect this long after the newest joint_state [s] (default 0.05)");
  addCommon(*sw, *s);
  sw->callback([s] {
    const int code = runSwitch(*s);
    if (code != 0) throw CLI::RuntimeError(code);
  });

  auto l = std::make_shared<ParamOptions>();
  CLI::App* payload = app.add_subcommand("payload", "Set or clear the payload the controller, estimator (and bridge) models carry");
  payload->require_subcommand(1);
  CLI::App* set = payload->add_subcommand("set", "A payload on LINK: mass, centre of mass, inertia about the COM");
  set->add_option("--link", l->link, "The link carrying it (URDF link name, e.g. panda_link8)")->required();
  set->add_option("--mass", l->mass, "Mass [kg]")->required();
  set->add_option("--com", l->com, "Centre of mass X,Y,Z [m] in the link's frame")->delimiter(',')->required();
  set->add_option("--inertia", l->inertia, "IXX,IXY,IXZ,IYY,IYZ,IZZ [kg m^2] about the COM (default: a point mass)")
      ->delimiter(',');
  set->add_option("--delay", l->delay_s, "Take effect this long after the newest joint_state [s] (default 0.05)");
  addCommon(*set, *l);
  set->callback([l] {
    const int code = runPayload(*l, true);
    if (code != 0) throw CLI::RuntimeError(code);
  });
  CLI::App* clear = payload->add_subcommand("clear", "Back to the model without a payload");
  addCommon(*clear, *l);
  clear->callback([l] {
    const int code = runPayload(*l, false);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
