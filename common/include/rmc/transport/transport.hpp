// The transport interface every service is written against: participant, typed publisher / subscriber, QoS
// profile, events. Implementations: in-process (inprocess.cpp), Fast DDS (fastdds/), Cyclone DDS
// (cyclonedds/); the choice is made at run time by name (makeParticipant, `--dds`). No vendor header appears
// here or in any service. docs/transport-design.md explains the choices.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rmc/transport/messages.hpp"

namespace rmc::transport {

// Every topic carries exactly one message type (TopicType below).
enum class TopicId : std::uint8_t {
  kJointState,
  kSetpoint,
  kEstimate,
  kTorqueCommand,
  kGoal,
  kStatus,
  kSafetyEvent,
  kSafetyRequest,
  kDiagnostics
};
inline constexpr std::size_t kTopicCount = 9;
inline constexpr TopicId kAllTopics[kTopicCount] = {
    TopicId::kJointState, TopicId::kSetpoint,      TopicId::kEstimate,
    TopicId::kTorqueCommand, TopicId::kGoal,       TopicId::kStatus,
    TopicId::kSafetyEvent, TopicId::kSafetyRequest, TopicId::kDiagnostics};

// "joint_state", "setpoint", ... (the config keys and the last part of the DDS topic name).
const char* topicKey(TopicId topic);
// Parses a topic key; false if unknown.
bool parseTopicKey(std::string_view key, TopicId& topic);
// The DDS topic name: "rmc/<robot>/<key>", e.g. "rmc/panda/joint_state": robots share a domain.
std::string topicName(std::string_view robot, TopicId topic);
// The registered DDS type name, identical on both vendors: "rmc::msg::JointState".
const char* typeName(TopicId topic);
// Robot and service names: [A-Za-z0-9_-]{1,64}. Returns an error text, empty when valid.
std::string checkName(std::string_view what, std::string_view name);

template <TopicId>
struct TopicType;
template <> struct TopicType<TopicId::kJointState> { using type = JointState; };
template <> struct TopicType<TopicId::kSetpoint> { using type = Setpoint; };
template <> struct TopicType<TopicId::kEstimate> { using type = Estimate; };
template <> struct TopicType<TopicId::kTorqueCommand> { using type = TorqueCommand; };
template <> struct TopicType<TopicId::kGoal> { using type = Goal; };
template <> struct TopicType<TopicId::kStatus> { using type = ServiceStatus; };
template <> struct TopicType<TopicId::kSafetyEvent> { using type = SafetyEvent; };
template <> struct TopicType<TopicId::kSafetyRequest> { using type = SafetyRequest; };
template <> struct TopicType<TopicId::kDiagnostics> { using type = Diagnostics; };
template <TopicId id>
using MessageOf = typename TopicType<id>::type;

// ---- QoS -------------------------------------------------------------------------------------------------------
enum class Reliability : std::uint8_t { kBestEffort, kReliable };
enum class Durability : std::uint8_t { kVolatile, kTransientLocal };
enum class History : std::uint8_t { kKeepLast, kKeepAll };
enum class Ownership : std::uint8_t { kShared, kExclusive };
using Nanoseconds = std::chrono::nanoseconds;

struct QosProfile {
  Reliability reliability = Reliability::kBestEffort;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepLast;
  std::int32_t depth = 1;               // KEEP_LAST depth (reader and writer)
  std::int32_t max_samples = 10000;     // KEEP_ALL resource limit
  Nanoseconds deadline{0};              // 0 = off (infinite)
  Nanoseconds liveliness_lease{0};      // 0 = off; AUTOMATIC liveliness
  Ownership ownership = Ownership::kShared;
  std::int32_t ownership_strength = 0;  // writers, exclusive ownership
  Nanoseconds max_blocking{100'000'000};  // reliable write: longest block when the history is full
  // Local watchdog of a subscriber (0 = same as deadline; 0 and no deadline = off). Unlike DDS deadlines it
  // also counts before the first sample (from subscription time).
  Nanoseconds watchdog{0};
};

// ---- events and statuses ---------------------------------------------------------------------------------------
enum class EventKind : std::uint8_t {
  kMatched,            // count = current matched peers
  kDeadlineMissed,     // count = total misses (requested on readers, offered on writers)
  kLivelinessChanged,  // count = alive writers; count2 = not-alive writers (readers)
  kLivelinessLost,     // writers: count = total
  kIncompatibleQos,    // count = total; a silent non-match otherwise
  kDataAvailable
};
struct Event {
  EventKind kind = EventKind::kMatched;
  TopicId topic = TopicId::kJointState;
  std::int32_t count = 0;
  std::int32_t count2 = 0;
};
// Called on middleware threads: must not block or allocate (store into atomics, notify a condition variable).
using EventCallback = std::function<void(const Event&)>;

struct ReaderStatus {
  std::int32_t matched = 0;            // matched writers now
  std::int32_t deadline_missed = 0;    // total requested-deadline misses (DDS)
  std::int32_t alive_writers = 0;      // liveliness: alive matched writers
  std::int32_t not_alive_writers = 0;  // liveliness: writers that lost liveliness
  std::int32_t incompatible_qos = 0;
  std::int64_t samples_taken = 0;      // valid samples returned by take()
  std::int64_t samples_rejected = 0;   // samples dropped by the backend (bounds exceeded, invalid data)
};
struct WriterStatus {
  std::int32_t matched = 0;  // matched readers now
  std::int32_t deadline_missed = 0;
  std::int32_t liveliness_lost = 0;
  std::int32_t incompatible_qos = 0;
  std::int64_t samples_written = 0;
  std::int64_t write_failures = 0;
};

// ---- the backend contract (type-erased; the typed classes below wrap it) -------------------------------------
class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // `message` points to MessageOf<topic>. Checks sequence bounds; false on a bound violation or vendor error.
  virtual bool write(const void* message) = 0;
  virtual WriterStatus status() const = 0;
  virtual bool waitForAcknowledgments(Nanoseconds timeout) = 0;  // reliable only; true if all acked
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  // Non-blocking: copies the oldest unread valid sample into *message (MessageOf<topic>); false if none.
  // `writer` (optional) receives an id of the writer that sent it, stable for the writer's lifetime and unique
  // among the reader's matched writers (services follow one writer and refuse a second one).
  virtual bool take(void* message, std::uint64_t* writer) = 0;
  bool take(void* message) { return take(message, nullptr); }
  // Blocks until take() would return a sample or the timeout passes; true if data is there.
  virtual bool waitForData(Nanoseconds timeout) = 0;
  virtual ReaderStatus status() const = 0;
};

// DDS Security (OMG DDS Security 1.1 builtin plugins: PKI-DH authentication, signed permissions, AES-GCM-GMAC).
// Absolute paths of one identity's files, e.g. from an SROS2-layout keystore (deploy/security/rmc-keystore):
// <keystore>/enclaves/<enclave>/{identity_ca.cert.pem,cert.pem,key.pem,permissions_ca.cert.pem,governance.p7s,
// permissions.p7s}. All empty = security off.
struct SecurityFiles {
  std::string identity_ca;
  std::string identity_certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;
  std::string permissions;
  bool enabled() const { return !identity_certificate.empty(); }
};

// The six files of `enclave` (e.g. "/rmc/bridge") in an SROS2-layout keystore. Throws std::runtime_error naming
// the keystore, the enclave and every missing file.
SecurityFiles securityFilesFromKeystore(const std::string& keystore, const std::string& enclave);

struct ParticipantOptions {
  std::string backend = "cyclonedds";  // cyclonedds | fastdds | inprocess
  int domain_id = 0;                // 0..232
  std::string name;                 // participant / service instance name
  bool loopback_only = false;       // tests: 127.0.0.1 only (Cyclone: lo with multicast)
  bool fastdds_shared_memory = false;  // Fast DDS shared-memory transport and data sharing (off: kill -9 of a peer stalls 2.9's SHM ports, README)
  std::uint32_t fastdds_initial_announcements = 20;
  std::string cyclonedds_config;    // XML; empty = built-in default (or CYCLONEDDS_URI)
  // Unicast discovery: IPv4 addresses of every host of the deployment (this one included). Non-empty: multicast
  // discovery is off and participants announce themselves to these addresses, on the well-known ports of
  // participant indices 0..kMaxParticipantsPerHost-1.
  std::vector<std::string> peers;
  std::string interface_address;    // IPv4 address of the interface DDS uses; empty = the vendor's choice
  std::string fastdds_discovery_server;  // "IP:PORT" of `fastdds discovery -i 0`: Fast DDS client mode
  SecurityFiles security;
};
inline constexpr int kMaxParticipantsPerHost = 32;  // per domain and host, for unicast discovery

// Checks the network options: IPv4 dotted quads, "IP:PORT" with port 1..65535, the discovery server only with
// fastdds, no peers together with loopback_only. Returns one message per problem (empty: valid).
std::vector<std::string> checkNetworkOptions(const ParticipantOptions& options);
// "A.B.C.D:PORT" -> host, port; false unless host is IPv4 and port 1..65535.
bool splitHostPort(const std::string& text, std::string& host, int& port);

class Participant {
 public:
  virtual ~Participant() = default;
  virtual std::string_view backend() const = 0;
  virtual int domainId() const = 0;
  // `topic_name` is the full DDS name (topicName()). Throws std::runtime_error naming the topic on failure.
  virtual std::unique_ptr<RawWriter> createWriter(TopicId topic, const std::string& topic_name,
                                                  const QosProfile& qos, EventCallback events) = 0;
  virtual std::unique_ptr<RawReader> createReader(TopicId topic, const std::string& topic_name,
                                                  const QosProfile& qos, EventCallback events) = 0;
};

// Backends by name: "inprocess", "fastdds", "cyclonedds" (those built in). Throws std::invalid_argument listing
// the valid names on an unknown backend, std::runtime_error when the vendor refuses to create the participant.
std::unique_ptr<Participant> makeParticipant(const ParticipantOptions& options);
std::vector<std::string> availableBackends();

// ---- typed publisher / subscriber ------------------------------------------------------------------------------
template <TopicId kTopic>
class Publisher {
 public:
  using Message = MessageOf<kTopic>;
  Publisher(Participant& participant, std::string_view robot, const QosProfile& qos, EventCallback events = {})
      : name_(::rmc::transport::topicName(robot, kTopic)), writer_(participant.createWriter(kTopic, name_, qos, std::move(events))) {}
  bool write(const Message& message) { return writer_->write(&message); }
  WriterStatus status() const { return writer_->status(); }
  std::int32_t matched() const { return status().matched; }
  bool waitForAcknowledgments(Nanoseconds timeout) { return writer_->waitForAcknowledgments(timeout); }
  const std::string& topicName() const { return name_; }

 private:
  std::string name_;
  std::unique_ptr<RawWriter> writer_;
};

// A subscriber with its local watchdog: `sinceLastSample()` counts from subscription time until the first
// sample, so "nothing ever arrived" is detected too (DDS deadlines never fire before the first sample).
template <TopicId kTopic>
class Subscriber {
 public:
  using Message = MessageOf<kTopic>;
  Subscriber(Participant& participant, std::string_view robot, const QosProfile& qos, EventCallback events = {})
      : name_(::rmc::transport::topicName(robot, kTopic)),
        reader_(participant.createReader(kTopic, name_, qos, std::move(events))),
        watchdog_ns_((qos.watchdog.count() ? qos.watchdog : qos.deadline).count()),
        last_sample_ns_(monotonicNs()) {}
  bool take(Message& out, std::uint64_t* writer = nullptr) {
    if (!reader_->take(&out, writer)) return false;
    last_sample_ns_ = monotonicNs();
    ever_received_ = true;
    return true;
  }
  bool waitForData(Nanoseconds timeout) { return reader_->waitForData(timeout); }
  ReaderStatus status() const { return reader_->status(); }
  std::int32_t matched() const { return status().matched; }
  const std::string& topicName() const { return name_; }

  bool everReceived() const { return ever_received_; }
  std::int64_t sinceLastSampleNs(std::int64_t now_ns = monotonicNs()) const { return now_ns - last_sample_ns_; }
  // True when a watchdog is configured and nothing arrived for longer than it. Counts each expiry once.
  bool watchdogExpired(std::int64_t now_ns = monotonicNs()) {
    const bool expired = watchdog_ns_ > 0 && sinceLastSampleNs(now_ns) > watchdog_ns_;
    if (expired && !expired_) ++watchdog_trips_;
    expired_ = expired;
    return expired;
  }
  std::int64_t watchdogTrips() const { return watchdog_trips_; }
  void restartWatchdog() { last_sample_ns_ = monotonicNs(); expired_ = false; }

 private:
  std::string name_;
  std::unique_ptr<RawReader> reader_;
  std::int64_t watchdog_ns_ = 0;
  std::int64_t last_sample_ns_ = 0;
  std::int64_t watchdog_trips_ = 0;
  bool ever_received_ = false;
  bool expired_ = false;
};

}  // namespace rmc::transport
