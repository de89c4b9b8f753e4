// `rmc topic list | echo TOPIC | hz TOPIC`: watches the DDS topics of a running system from the outside, on
// either vendor, with readers whose QoS matches whatever the services' writers offer (best effort, volatile,
// keep last, no deadline, no liveliness, shared ownership: the least a reader can request). docs/watching.md.
#include <nlohmann/json.hpp>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <type_traits>
#include <vector>

#include "commands.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

namespace {

namespace tr = rmc::transport;
using nlohmann::ordered_json;

constexpr int kUsageError = 2;      // bad flag value, unknown topic
constexpr int kNotEnoughData = 1;   // fewer samples / windows than asked for before --timeout or Ctrl-C
constexpr std::int64_t kWaitSliceNs = 100'000'000;  // longest block, so Ctrl-C and --timeout are seen promptly
constexpr std::int32_t kEchoDepth = 100;            // a slow terminal drops the oldest, never back-pressures writers

struct TopicOptions {
  std::string dds;     // empty: env RMC_DDS, else cyclonedds
  std::string domain;  // text, so that a bad value is our exit 2 and not a CLI11 conversion error
  std::string robot = "panda";
  bool robot_given = false;
  bool loopback = false;
  bool lockstep = false;
  bool json = false;
  std::string topic;         // echo, hz: key or full name
  int count = -1;            // echo: samples, hz: windows; -1 = until Ctrl-C or --timeout
  double timeout_s = -1.0;   // -1 = none
  double wait_s = 1.5;       // list: discovery time
  double window_s = 1.0;     // hz
  double deadline_ms = -1.0;  // hz: -1 = the real-time QoS table's deadline of the topic
  std::vector<std::string> peers;   // --peer: unicast discovery (docs/deployment.md)
  std::string interface_address;    // --interface
  std::string discovery_server;     // --discovery-server IP:PORT (Fast DDS)
  bool security = false;            // --security (env RMC_SECURITY_ENABLE)
  std::string keystore;             // --keystore (env RMC_SECURITY_KEYSTORE)
  std::string enclave;              // --enclave (env RMC_SECURITY_ENCLAVE), default /rmc/observer
};

// What the common flags and the environment resolve to.
struct WatchSetup {
  tr::ParticipantOptions participant;
  tr::Mode mode = tr::Mode::kRealTime;
  std::string robot;
  tr::TopicId topic = tr::TopicId::kJointState;
};

// ---- Ctrl-C ----------------------------------------------------------------------------------------------------
std::atomic<bool> g_interrupted{false};

extern "C" void onInterrupt(int) { g_interrupted.store(true); }

void installInterruptHandlers() {
  struct sigaction action {};
  action.sa_handler = onInterrupt;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_interrupted.load(std::memory_order_relaxed); }

// Monotonic end of the run (--timeout); "never" without one.
class RunClock {
 public:
  explicit RunClock(double timeout_s)
      : end_ns_(timeout_s > 0 ? tr::monotonicNs() + static_cast<std::int64_t>(std::llround(timeout_s * 1e9))
                              : std::numeric_limits<std::int64_t>::max()) {}
  bool expired(std::int64_t now_ns) const { return now_ns >= end_ns_; }
  // How long one wait may block: up to the end of the run, at most one slice.
  tr::Nanoseconds slice(std::int64_t now_ns,
                        std::int64_t other_end_ns = std::numeric_limits<std::int64_t>::max()) const {
    const std::int64_t until = std::min(end_ns_, other_end_ns);
    return tr::Nanoseconds(std::clamp<std::int64_t>(until - now_ns, 0, kWaitSliceNs));
  }

 private:
  std::int64_t end_ns_;
};

// ---- topics ----------------------------------------------------------------------------------------------------
template <class Visitor>
decltype(auto) withTopic(tr::TopicId topic, Visitor&& visitor) {
  using Id = tr::TopicId;
  switch (topic) {
    case Id::kJointState: return visitor.template operator()<Id::kJointState>();
    case Id::kSetpoint: return visitor.template operator()<Id::kSetpoint>();
    case Id::kEstimate: return visitor.template operator()<Id::kEstimate>();
    case Id::kTorqueCommand: return visitor.template operator()<Id::kTorqueCommand>();
    case Id::kGoal: return visitor.template operator()<Id::kGoal>();
    case Id::kStatus: return visitor.template operator()<Id::kStatus>();
    case Id::kSafetyEvent: return visitor.template operator()<Id::kSafetyEvent>();
    case Id::kSafetyRequest: return visitor.template operator()<Id::kSafetyRequest>();
    case Id::kDiagnostics: break;
  }
  return visitor.template operator()<Id::kDiagnostics>();
}

std::string validTopicKeys() {
  std::string keys;
  for (tr::TopicId topic : tr::kAllTopics) keys += (keys.empty() ? "" : ", ") + std::string(tr::topicKey(topic));
  return keys;
}

// "joint_state" (robot from --robot) or "rmc/<robot>/joint_state". Returns an error text, empty when valid.
std::string resolveTopic(const TopicOptions& o, WatchSetup& setup) {
  std::string_view key = o.topic;
  if (key.starts_with("rmc/")) {
    const std::string_view rest = key.substr(4);
    const std::size_t slash = rest.find('/');
    if (slash == std::string_view::npos)
      return "unknown topic \"" + o.topic + "\", expected rmc/<robot>/<key> or a key: " + validTopicKeys();
    const std::string robot(rest.substr(0, slash));
    if (std::string error = tr::checkName("robot of " + o.topic, robot); !error.empty()) return error;
    if (o.robot_given && robot != o.robot)
      return "topic \"" + o.topic + "\" names robot \"" + robot + "\" but --robot is \"" + o.robot + "\"";
    setup.robot = robot;
    key = rest.substr(slash + 1);
  }
  if (!tr::parseTopicKey(key, setup.topic))
    return "unknown topic \"" + o.topic + "\", expected one of " + validTopicKeys() +
           " (or the full name rmc/<robot>/<key>)";
  return {};
}

// Environment flag as the services read it: set and neither "0" nor "false".
bool envFlag(const char* name) {
  const char* value = std::getenv(name);
  return value && *value && std::string_view(value) != "0" && std::string_view(value) != "false";
}

// Common flags > environment > defaults. Returns an error text, empty when valid.
std::string resolveSetup(const TopicOptions& o, bool needs_topic, WatchSetup& setup) {
  std::string backend = o.dds;
  if (backend.empty()) {
    const char* env = std::getenv("RMC_DDS");
    backend = env && *env ? env : "cyclonedds";
  }
  std::string vendors;
  bool known = false;
  for (const std::string& name : tr::availableBackends()) {
    if (name == "inprocess") continue;  // sees nothing outside this process
    vendors += (vendors.empty() ? "" : ", ") + name;
    known |= name == backend;
  }
  const std::string backend_source = o.dds.empty() ? "RMC_DDS" : "--dds";
  if (!known) return backend_source + ": unknown DDS vendor \"" + backend + "\", expected one of " + vendors;

  std::string domain_text = o.domain;
  std::string domain_source = "--domain";
  if (domain_text.empty()) {
    const char* env = std::getenv("RMC_DDS_DOMAIN");
    domain_text = env && *env ? env : "0";
    domain_source = env && *env ? "RMC_DDS_DOMAIN" : "--domain";
  }
  int domain = -1;
  const auto [end, error] = std::from_chars(domain_text.data(), domain_text.data() + domain_text.size(), domain);
  if (error != std::errc() || end != domain_text.data() + domain_text.size() || domain < 0 || domain > 232)
    return domain_source + ": expected a DDS domain id 0..232, got \"" + domain_text + "\"";

  if (std::string e = tr::checkName("--robot", o.robot); !e.empty()) return e;
  setup.robot = o.robot;
  if (needs_topic) {
    if (std::string e = resolveTopic(o, setup); !e.empty()) return e;
  }
  setup.mode = o.lockstep ? tr::Mode::kLockstep : tr::Mode::kRealTime;
  setup.participant.backend = backend;
  setup.participant.domain_id = domain;
  setup.participant.loopback_only = o.loopback || envFlag("RMC_DDS_LOOPBACK");
  setup.participant.name = "rmc/" + setup.robot + "/rmc-topic";
  setup.participant.peers = o.peers;
  setup.participant.interface_address = o.interface_address;
  setup.participant.fastdds_discovery_server = o.discovery_server;
  bool security = o.security || envFlag("RMC_SECURITY_ENABLE");
  if (security) {
    std::string keystore = o.keystore, enclave = o.enclave;
    if (const char* env = std::getenv("RMC_SECURITY_KEYSTORE"); keystore.empty() && env) keystore = env;
    if (const char* env = std::getenv("RMC_SECURITY_ENCLAVE"); enclave.empty() && env) enclave = env;
    if (enclave.empty()) enclave = "/rmc/observer";
    if (keystore.empty()) return "--security: expected --keystore DIR (or RMC_SECURITY_KEYSTORE)";
    try {
      setup.participant.security = tr::securityFilesFromKeystore(keystore, enclave);
    } catch (const std::exception& e) {
      return e.what();
    }
  }
  if (const std::vector<std::string> errors = tr::checkNetworkOptions(setup.participant); !errors.empty())
    return errors.front();
  return {};
}

// The least a reader can request, so that it matches every writer (RxO: best effort <= reliable, volatile <=
// transient local, no deadline, no liveliness). With --lockstep: reliable, as every writer of a lockstep run is,
// so that no step is missed; keep-last still, so a slow watcher never blocks the run.
tr::QosProfile watcherQos(tr::TopicId topic, tr::Mode mode, std::int32_t depth) {
  tr::QosProfile qos;
  qos.reliability = mode == tr::Mode::kLockstep ? tr::qosFor(topic, mode).reliability : tr::Reliability::kBestEffort;
  qos.durability = tr::Durability::kVolatile;
  qos.history = tr::History::kKeepLast;
  qos.depth = depth;
  qos.deadline = tr::Nanoseconds(0);
  qos.liveliness_lease = tr::Nanoseconds(0);
  qos.ownership = tr::Ownership::kShared;
  qos.watchdog = tr::Nanoseconds(0);
  return qos;
}

// A hint when the reader saw writers it cannot match (the only way to get there is --lockstep against a
// real-time run, or a QoS override of the writers).
void reportIncompatible(const char* command, const std::string& topic_name, const tr::ReaderStatus& status,
                        tr::Mode mode) {
  if (status.incompatible_qos == 0) return;
  std::cerr << "rmc topic " << command << ": " << status.incompatible_qos << " incompatible writer QoS on "
            << topic_name
            << (mode == tr::Mode::kLockstep ? " (--lockstep requests reliable: is the run real-time? drop --lockstep)"
                                            : "")
            << "\n";
}

std::unique_ptr<tr::Participant> makeWatcherParticipant(const char* command, const WatchSetup& setup) {
  try {
    return tr::makeParticipant(setup.participant);
  } catch (const std::exception& e) {
    std::cerr << "rmc topic " << command << ": cannot join DDS domain " << setup.participant.domain_id << " with "
              << setup.participant.backend << ": " << e.what() << "\n";
    return nullptr;
  }
}

// ---- printing samples ------------------------------------------------------------------------------------------
template <class T>
concept StringField = requires(const T& v) { v.view(); };
template <class T>
concept VectorField = requires(const T& v) {
  v.size();
  v[0];
  v.data();
};

// Shortest text that reads back to the same double.
std::string numberText(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

// JSON has no NaN or infinity: non-finite numbers are null (docs/watching.md).
ordered_json numberJson(double value) { return std::isfinite(value) ? ordered_json(value) : ordered_json(nullptr); }

std::string quoted(std::string_view text) {
  return ordered_json(std::string(text)).dump(-1, ' ', false, ordered_json::error_handler_t::replace);
}

// Names of the enumerated octets, as YAML comments of the human-readable form.
std::string enumLabel(std::string_view field, std::uint64_t value) {
  if (field == "supervisor_state" || field == "from_state" || field == "to_state")
    return tr::supervisor::name(static_cast<std::uint8_t>(value));
  if (field == "role") return tr::role::name(static_cast<std::uint8_t>(value));
  if (field == "state") return tr::service_state::name(static_cast<std::uint8_t>(value));
  if (field == "reason") return tr::reason::name(static_cast<std::uint16_t>(value));
  if (field == "transport") {
    static constexpr const char* kNames[] = {"inprocess", "fastdds", "cyclonedds"};
    return value < 3 ? kNames[value] : "unknown";
  }
  if (field == "kind") {
    static constexpr const char* kNames[] = {"hold", "quintic", "sine"};
    return value < 3 ? kNames[value] : "unknown";
  }
  if (field == "request") {
    static constexpr const char* kNames[] = {"none", "estop", "stop", "reset", "enable"};
    return value < 5 ? kNames[value] : "unknown";
  }
  return {};
}

// One JSON object, keys = IDL field names in IDL order.
template <class Message>
ordered_json messageJson(const Message& message) {
  ordered_json out = ordered_json::object();
  forEachField(message, [&](const char* name, const auto& field) {
    using Field = std::remove_cvref_t<decltype(field)>;
    if constexpr (StringField<Field>) {
      out[name] = std::string(field.view());
    } else if constexpr (VectorField<Field>) {
      ordered_json values = ordered_json::array();
      for (std::size_t i = 0; i < field.size(); ++i) values.push_back(numberJson(field[i]));
      out[name] = std::move(values);
    } else if constexpr (std::is_floating_point_v<Field>) {
      out[name] = numberJson(field);
    } else {
      out[name] = field;  // bool or integer (octets as numbers, not characters)
    }
  });
  return out;
}

// YAML: a "---" document per sample, one "field: value" line per field.
template <class Message>
std::string messageText(const Message& message) {
  std::string out = "---\n";
  forEachField(message, [&](const char* name, const auto& field) {
    using Field = std::remove_cvref_t<decltype(field)>;
    out += name;
    out += ": ";
    if constexpr (StringField<Field>) {
      out += quoted(field.view());
    } else if constexpr (VectorField<Field>) {
      out += "[";
      for (std::size_t i = 0; i < field.size(); ++i) out += (i ? ", " : "") + numberText(field[i]);
      out += "]";
    } else if constexpr (std::is_same_v<Field, bool>) {
      out += field ? "true" : "false";
    } else if constexpr (std::is_floating_point_v<Field>) {
      out += numberText(field);
    } else {
      out += std::to_string(field);
      if constexpr (sizeof(Field) <= 2 && std::is_unsigned_v<Field>) {
        if (const std::string label = enumLabel(name, field); !label.empty()) out += "  # " + label;
      }
    }
    out += "\n";
  });
  return out;
}

// ---- rmc topic list --------------------------------------------------------------------------------------------
constexpr std::size_t kTypeWidth = 26;    // "rmc::msg::TorqueCommand" + 2
constexpr std::size_t kWritersWidth = 9;

std::string padded(std::string text, std::size_t width) {
  text.resize(std::max(width, text.size() + 1), ' ');
  return text;
}

int runList(const TopicOptions& o) {
  WatchSetup setup;
  if (std::string error = resolveSetup(o, false, setup); !error.empty()) {
    std::cerr << "rmc topic list: " << error << "\n";
    return kUsageError;
  }
  if (!(o.wait_s >= 0)) {
    std::cerr << "rmc topic list: --wait: expected seconds >= 0\n";
    return kUsageError;
  }
  installInterruptHandlers();
  auto participant = makeWatcherParticipant("list", setup);
  if (!participant) return 1;
  std::vector<std::unique_ptr<tr::RawReader>> readers;
  for (tr::TopicId topic : tr::kAllTopics)
    readers.push_back(participant->createReader(topic, tr::topicName(setup.robot, topic),
                                                watcherQos(topic, setup.mode, 1), {}));
  // Discovery has no "done": wait the whole --wait (cross-vendor matches can take ~1 s).
  const RunClock clock(o.wait_s);
  for (std::int64_t now = tr::monotonicNs(); !clock.expired(now) && !interrupted(); now = tr::monotonicNs())
    std::this_thread::sleep_for(clock.slice(now));

  std::size_t name_width = 0;
  for (tr::TopicId topic : tr::kAllTopics) name_width = std::max(name_width, tr::topicName(setup.robot, topic).size());
  if (!o.json) {
    std::cout << padded("TOPIC", name_width + 2) << padded("TYPE", kTypeWidth) << padded("WRITERS", kWritersWidth)
              << "QOS (" << (setup.mode == tr::Mode::kLockstep ? "lockstep" : "real-time, 1 kHz") << " table)\n";
  }
  for (std::size_t i = 0; i < tr::kTopicCount; ++i) {
    const tr::TopicId topic = tr::kAllTopics[i];
    const std::string name = tr::topicName(setup.robot, topic);
    const tr::ReaderStatus status = readers[i]->status();
    const std::string qos = tr::describe(tr::qosFor(topic, setup.mode));
    if (o.json) {
      ordered_json line = {{"name", name}, {"type", tr::typeName(topic)}, {"writers", status.matched}, {"qos", qos}};
      std::cout << line.dump() << "\n";
    } else {
      std::cout << padded(name, name_width + 2) << padded(tr::typeName(topic), kTypeWidth)
                << padded(std::to_string(status.matched), kWritersWidth) << qos << "\n";
    }
    reportIncompatible("list", name, status, setup.mode);
  }
  std::cout.flush();
  return 0;
}

// ---- rmc topic echo --------------------------------------------------------------------------------------------
template <tr::TopicId kTopic>
int echoTopic(tr::Participant& participant, const WatchSetup& setup, const TopicOptions& o) {
  const std::string name = tr::topicName(setup.robot, kTopic);
  auto reader = participant.createReader(kTopic, name, watcherQos(kTopic, setup.mode, kEchoDepth), {});
  tr::MessageOf<kTopic> message;
  const RunClock clock(o.timeout_s);
  const bool bounded = o.count > 0;
  int printed = 0;
  while (!interrupted() && (!bounded || printed < o.count)) {
    const std::int64_t now = tr::monotonicNs();
    if (clock.expired(now)) break;
    if (!reader->waitForData(clock.slice(now))) continue;
    while ((!bounded || printed < o.count) && reader->take(&message)) {
      if (o.json)
        std::cout << messageJson(message).dump(-1, ' ', false, ordered_json::error_handler_t::replace) << "\n";
      else
        std::cout << messageText(message);
      ++printed;
    }
    std::cout.flush();  // line by line, for pipes
  }
  const tr::ReaderStatus status = reader->status();
  reportIncompatible("echo", name, status, setup.mode);
  if (printed == 0 || (bounded && printed < o.count)) {
    std::cerr << "rmc topic echo: " << printed << (bounded ? " of " + std::to_string(o.count) : std::string())
              << " samples of " << name << " on " << setup.participant.backend << " domain "
              << setup.participant.domain_id << " (writers matched: " << status.matched << ")\n";
    return kNotEnoughData;
  }
  return 0;
}

int runEcho(const TopicOptions& o) {
  WatchSetup setup;
  std::string error = resolveSetup(o, true, setup);
  if (error.empty() && o.count != -1 && o.count < 1) error = "--count: expected a number of samples >= 1";
  if (error.empty() && o.timeout_s != -1.0 && !(o.timeout_s > 0)) error = "--timeout: expected seconds > 0";
  if (!error.empty()) {
    std::cerr << "rmc topic echo: " << error << "\n";
    return kUsageError;
  }
  installInterruptHandlers();
  auto participant = makeWatcherParticipant("echo", setup);
  if (!participant) return 1;
  return withTopic(setup.topic, [&]<tr::TopicId kTopic>() { return echoTopic<kTopic>(*participant, setup, o); });
}

// ---- rmc topic hz ----------------------------------------------------------------------------------------------
// Inter-arrival statistics of one window (Welford: no catastrophic cancellation).
class WindowStatistics {
 public:
  void addSample() { ++samples_; }
  void addInterval(double interval_us, bool over_deadline) {
    ++intervals_;
    const double delta = interval_us - mean_us_;
    mean_us_ += delta / static_cast<double>(intervals_);
    m2_ += delta * (interval_us - mean_us_);
    min_us_ = std::min(min_us_, interval_us);
    max_us_ = std::max(max_us_, interval_us);
    if (over_deadline) ++gaps_over_deadline_;
  }
  std::int64_t samples() const { return samples_; }
  std::int64_t intervals() const { return intervals_; }
  double meanUs() const { return mean_us_; }
  double minUs() const { return min_us_; }
  double maxUs() const { return max_us_; }
  double jitterUs() const { return intervals_ > 0 ? std::sqrt(m2_ / static_cast<double>(intervals_)) : 0.0; }
  std::int64_t gapsOverDeadline() const { return gaps_over_deadline_; }

 private:
  std::int64_t samples_ = 0;
  std::int64_t intervals_ = 0;
  double mean_us_ = 0.0;
  double m2_ = 0.0;
  double min_us_ = std::numeric_limits<double>::infinity();
  double max_us_ = 0.0;
  std::int64_t gaps_over_deadline_ = 0;
};

struct WindowReport {
  const WindowStatistics& statistics;
  double window_s;
  bool deadline_on;
  bool dds_deadline_counted;  // the deadline reader matched the writers
  std::int64_t dds_deadline_misses;
  std::int32_t writers;
};

std::string fixed(double value, int decimals) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(decimals);
  out << value;
  return out.str();
}

void printWindow(const WindowReport& r, bool json, const std::string& topic_name, double deadline_ms) {
  const WindowStatistics& s = r.statistics;
  const double rate_hz = static_cast<double>(s.samples()) / r.window_s;
  const bool has_periods = s.intervals() > 0;
  if (json) {
    auto orNull = [](bool present, double value) { return present ? ordered_json(value) : ordered_json(nullptr); };
    ordered_json line = {{"rate_hz", rate_hz},
                         {"mean_period_us", orNull(has_periods, s.meanUs())},
                         {"min_period_us", orNull(has_periods, s.minUs())},
                         {"max_period_us", orNull(has_periods, s.maxUs())},
                         {"jitter_us", orNull(has_periods, s.jitterUs())},
                         {"deadline_misses", r.dds_deadline_counted ? ordered_json(r.dds_deadline_misses)
                                                                    : ordered_json(nullptr)},
                         {"gaps_over_deadline", r.deadline_on ? ordered_json(s.gapsOverDeadline())
                                                              : ordered_json(nullptr)},
                         {"samples", s.samples()},
                         {"writers", r.writers}};
    std::cout << line.dump() << std::endl;
    return;
  }
  std::cout << topic_name << ": rate " << fixed(rate_hz, 1) << " Hz";
  if (has_periods) {
    std::cout << ", period mean " << fixed(s.meanUs(), 1) << " us, min " << fixed(s.minUs(), 1) << ", max "
              << fixed(s.maxUs(), 1) << ", jitter " << fixed(s.jitterUs(), 1) << " us";
  }
  if (r.deadline_on) {
    std::cout << ", deadline " << numberText(deadline_ms) << " ms: "
              << (r.dds_deadline_counted ? std::to_string(r.dds_deadline_misses) : std::string("-"))
              << " DDS misses, " << s.gapsOverDeadline() << " gaps over";
  }
  std::cout << ", " << s.samples() << " samples, " << r.writers << (r.writers == 1 ? " writer" : " writers")
            << std::endl;
}

template <tr::TopicId kTopic>
int hzTopic(tr::Participant& participant, const WatchSetup& setup, const TopicOptions& o) {
  const std::string name = tr::topicName(setup.robot, kTopic);
  const double table_deadline_ms = static_cast<double>(tr::qosFor(kTopic, setup.mode).deadline.count()) * 1e-6;
  const double deadline_ms = o.deadline_ms >= 0 ? o.deadline_ms : table_deadline_ms;
  const std::int64_t deadline_ns = static_cast<std::int64_t>(std::llround(deadline_ms * 1e6));
  // Samples come from a reader without deadline, which matches every writer. The DDS deadline count comes from
  // a second reader that requests the deadline: it matches only writers offering a deadline <= it (the
  // real-time services do), otherwise its misses are reported as unknown (null).
  auto reader = participant.createReader(kTopic, name, watcherQos(kTopic, setup.mode, kEchoDepth), {});
  std::unique_ptr<tr::RawReader> deadline_reader;
  if (deadline_ns > 0) {
    tr::QosProfile qos = watcherQos(kTopic, setup.mode, 1);
    qos.deadline = tr::Nanoseconds(deadline_ns);
    deadline_reader = participant.createReader(kTopic, name, qos, {});
  }
  const std::int64_t window_ns = static_cast<std::int64_t>(std::llround(o.window_s * 1e9));
  const RunClock clock(o.timeout_s);
  const bool bounded = o.count > 0;
  tr::MessageOf<kTopic> message;

  int windows_printed = 0;
  bool started = false;
  std::int64_t window_end_ns = std::numeric_limits<std::int64_t>::max();
  std::int64_t last_arrival_ns = 0;
  std::int64_t misses_at_window_start = 0;
  WindowStatistics statistics;
  auto done = [&] { return bounded && windows_printed >= o.count; };
  // Prints every window that ended by `now_ns` (also empty ones: a stalled stream shows as rate 0).
  auto closeWindowsUpTo = [&](std::int64_t now_ns) {
    while (started && now_ns >= window_end_ns && !done()) {
      std::int64_t misses = 0;
      bool dds_counted = false;
      if (deadline_reader) {
        const tr::ReaderStatus deadline_status = deadline_reader->status();
        dds_counted = deadline_status.matched > 0;
        misses = deadline_status.deadline_missed - misses_at_window_start;
        misses_at_window_start = deadline_status.deadline_missed;
      }
      printWindow(WindowReport{statistics, o.window_s, deadline_ns > 0, dds_counted, misses, reader->status().matched},
                  o.json, name, deadline_ms);
      ++windows_printed;
      statistics = WindowStatistics();
      window_end_ns += window_ns;
    }
  };

  while (!interrupted() && !done()) {
    std::int64_t now = tr::monotonicNs();
    closeWindowsUpTo(now);
    if (done() || clock.expired(now)) break;
    if (deadline_reader) {
      while (deadline_reader->take(&message)) {
      }
    }
    if (!reader->waitForData(clock.slice(now, window_end_ns))) continue;
    while (!done() && reader->take(&message)) {
      now = tr::monotonicNs();  // arrival as this reader sees it (after the middleware's wake-up)
      if (!started) {
        // Windows start at the first sample, so discovery time never counts as a gap.
        started = true;
        window_end_ns = now + window_ns;
        if (deadline_reader) misses_at_window_start = deadline_reader->status().deadline_missed;
      } else {
        closeWindowsUpTo(now);
        if (done()) break;
        const std::int64_t interval_ns = now - last_arrival_ns;
        statistics.addInterval(static_cast<double>(interval_ns) * 1e-3, deadline_ns > 0 && interval_ns > deadline_ns);
      }
      statistics.addSample();
      last_arrival_ns = now;
    }
  }
  const tr::ReaderStatus status = reader->status();
  reportIncompatible("hz", name, status, setup.mode);
  if (deadline_reader && started && deadline_reader->status().matched == 0 && status.matched > 0)
    std::cerr << "rmc topic hz: no writer of " << name << " offers a deadline <= " << numberText(deadline_ms)
              << " ms: DDS deadline misses are not counted (null), gaps over the deadline are\n";
  if (!started) {
    std::cerr << "rmc topic hz: no sample of " << name << " on " << setup.participant.backend << " domain "
              << setup.participant.domain_id << " (writers matched: " << status.matched << ")\n";
    return kNotEnoughData;
  }
  if (windows_printed == 0 || (bounded && windows_printed < o.count)) {
    std::cerr << "rmc topic hz: " << windows_printed << (bounded ? " of " + std::to_string(o.count) : std::string())
              << " windows of " << name << " completed\n";
    return kNotEnoughData;
  }
  return 0;
}

int runHz(const TopicOptions& o) {
  WatchSetup setup;
  std::string error = resolveSetup(o, true, setup);
  if (error.empty() && o.count != -1 && o.count < 1) error = "--count: expected a number of windows >= 1";
  if (error.empty() && !(o.window_s >= 0.01 && o.window_s <= 3600)) error = "--window: expected seconds in 0.01..3600";
  if (error.empty() && o.timeout_s != -1.0 && !(o.timeout_s > 0)) error = "--timeout: expected seconds > 0";
  if (error.empty() && o.deadline_ms != -1.0 && !(o.deadline_ms >= 0)) error = "--deadline-ms: expected ms >= 0";
  if (!error.empty()) {
    std::cerr << "rmc topic hz: " << error << "\n";
    return kUsageError;
  }
  installInterruptHandlers();
  auto participant = makeWatcherParticipant("hz", setup);
  if (!participant) return 1;
  return withTopic(setup.topic, [&]<tr::TopicId kTopic>() { return hzTopic<kTopic>(*participant, setup, o); });
}

// ---- registration ----------------------------------------------------------------------------------------------
void addCommonOptions(CLI::App& command, TopicOptions& o, std::vector<CLI::Option*>& robot_options) {
  command.add_option("--dds", o.dds, "DDS vendor: fastdds or cyclonedds (default: env RMC_DDS, else cyclonedds)");
  command.add_option("--domain", o.domain, "DDS domain id 0..232 (default: env RMC_DDS_DOMAIN, else 0)");
  robot_options.push_back(
      command.add_option("--robot", o.robot, "robot name of the topics rmc/<robot>/... (default panda)"));
  command.add_flag("--loopback", o.loopback, "loopback interface only, as the tests run (env RMC_DDS_LOOPBACK=1)");
  command.add_flag("--lockstep", o.lockstep,
                   "watch a lockstep run: reliable reader, lockstep QoS table (default: real-time table)");
  command.add_flag("--json", o.json, "one JSON object per line");
  command.add_option("--peer", o.peers, "unicast discovery peer IPv4 address (repeatable or A,B; every host)")
      ->delimiter(',');
  command.add_option("--interface", o.interface_address, "IPv4 address of the network interface DDS uses");
  command.add_option("--discovery-server", o.discovery_server, "Fast DDS discovery server IP:PORT");
  command.add_flag("--security", o.security, "DDS Security on (env RMC_SECURITY_ENABLE=1)");
  command.add_option("--keystore", o.keystore, "keystore directory (env RMC_SECURITY_KEYSTORE)");
  command.add_option("--enclave", o.enclave, "identity in the keystore (default /rmc/observer)");
}

}  // namespace

void registerTopicCommands(CLI::App& app) {
  auto options = std::make_shared<TopicOptions>();
  auto robot_options = std::make_shared<std::vector<CLI::Option*>>();
  CLI::App* topic = app.add_subcommand("topic", "Watch the DDS topics of a running system: list, echo, hz "
                                                "(either vendor; see docs/watching.md)");
  topic->require_subcommand(1);

  CLI::App* list = topic->add_subcommand("list", "The robot's 9 topics: type, matched writers, QoS of the table");
  addCommonOptions(*list, *options, *robot_options);
  list->add_option("--wait", options->wait_s, "discovery time before printing [s] (default 1.5)");

  const std::string topic_help = "topic key (" + validTopicKeys() + ") or full name rmc/<robot>/<key>";
  CLI::App* echo = topic->add_subcommand("echo", "Print each sample of a topic (YAML, or JSON lines with --json)");
  addCommonOptions(*echo, *options, *robot_options);
  echo->add_option("TOPIC", options->topic, topic_help)->required();
  echo->add_option("--count", options->count, "exit after N samples (exit 1 if fewer arrive before --timeout)");
  echo->add_option("--timeout", options->timeout_s, "stop after S seconds (default: none, Ctrl-C stops)");

  CLI::App* hz = topic->add_subcommand("hz", "Rate, period, jitter and deadline misses of a topic per window");
  addCommonOptions(*hz, *options, *robot_options);
  hz->add_option("TOPIC", options->topic, topic_help)->required();
  hz->add_option("--window", options->window_s, "window length [s] (default 1); windows start at the first sample");
  hz->add_option("--count", options->count, "exit after W windows (exit 1 if fewer complete before --timeout)");
  hz->add_option("--timeout", options->timeout_s, "stop after S seconds (default: none, Ctrl-C stops)");
  hz->add_option("--deadline-ms", options->deadline_ms,
                 "deadline for the miss counts [ms] (default: the real-time QoS table's, 2 ms at 1 kHz; 0 = off)");

  auto finish = [options, robot_options](int (*run)(const TopicOptions&)) {
    for (const CLI::Option* option : *robot_options) options->robot_given |= option->count() > 0;
    const int code = run(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  };
  list->callback([finish] { finish(runList); });
  echo->callback([finish] { finish(runEcho); });
  hz->callback([finish] { finish(runHz); });
}

}  // namespace rmc::cli
