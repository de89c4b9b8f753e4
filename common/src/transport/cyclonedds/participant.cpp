// Cyclone DDS backend (C API of Cyclone DDS 0.10): participant, readers and writers behind transport.hpp.
// docs/transport-design.md (b) and (c) describe the mapping; this file follows it.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include <dds/dds.h>

#include "../backends.hpp"
#include "convert.hpp"
#include "qos_mapping.hpp"

namespace rmc::transport {
namespace cyclonedds {
namespace {

// Loopback-only configuration for tests. multicast="true" is required: without it, Fast DDS participants that
// join later are never discovered (dds-facts.md).
constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>"
    "<NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces></General></Domain></CycloneDDS>";

// Unicast discovery / a chosen interface. Peers: multicast off, a fixed participant index per process so peers
// can be probed on the well-known ports of indices 0..kMaxParticipantsPerHost-1 (Fast DDS uses the same ports).
std::string networkConfig(const ParticipantOptions& options) {
  std::string xml = "<CycloneDDS><Domain Id=\"any\"><General>";
  if (!options.interface_address.empty()) {
    xml += "<Interfaces><NetworkInterface address=\"" + options.interface_address + "\"";
    if (!options.peers.empty()) xml += " multicast=\"false\"";
    xml += "/></Interfaces>";
  }
  if (!options.peers.empty()) xml += "<AllowMulticast>false</AllowMulticast>";
  xml += "</General>";
  if (!options.peers.empty()) {
    xml += "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>" +
           std::to_string(kMaxParticipantsPerHost - 1) + "</MaxAutoParticipantIndex><Peers>";
    for (const std::string& peer : options.peers) xml += "<Peer address=\"" + peer + "\"/>";
    xml += "</Peers></Discovery>";
  }
  return xml + "</Domain></CycloneDDS>";
}

// Builtin security plugins of the Debian build, per participant through QoS properties (dds-facts.md).
void setSecurityProperties(dds_qos_t* qos, const SecurityFiles& files) {
  const std::string libraries = "/usr/lib/x86_64-linux-gnu/libddsc0debian/";
  auto file = [](const std::string& path) { return "file:" + path; };
  const std::pair<const char*, std::string> properties[] = {
      {"dds.sec.auth.library.path", libraries + "libdds_security_auth.so"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", libraries + "libdds_security_crypto.so"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", libraries + "libdds_security_ac.so"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", file(files.identity_ca)},
      {"dds.sec.auth.identity_certificate", file(files.identity_certificate)},
      {"dds.sec.auth.private_key", file(files.private_key)},
      {"dds.sec.access.permissions_ca", file(files.permissions_ca)},
      {"dds.sec.access.governance", file(files.governance)},
      {"dds.sec.access.permissions", file(files.permissions)},
  };
  for (const auto& [name, value] : properties) dds_qset_prop(qos, name, value.c_str());
}

[[noreturn]] void throwDdsError(const std::string& what, dds_return_t code) {
  throw std::runtime_error("Cyclone DDS: " + what + ": " + dds_strretcode(code) + " (" + std::to_string(code) + ")");
}

std::string describeTopic(const std::string& topic_name, int domain_id) {
  return "topic \"" + topic_name + "\" (domain " + std::to_string(domain_id) + ")";
}

// Deletes a Cyclone entity (and everything it contains) when it goes out of scope.
class EntityHandle {
 public:
  EntityHandle() = default;
  explicit EntityHandle(dds_entity_t entity) : entity_(entity) {}
  EntityHandle(const EntityHandle&) = delete;
  EntityHandle& operator=(const EntityHandle&) = delete;
  ~EntityHandle() { reset(); }
  void reset(dds_entity_t entity = 0) {
    if (entity_ > 0) dds_delete(entity_);
    entity_ = entity;
  }
  dds_entity_t get() const { return entity_; }

 private:
  dds_entity_t entity_ = 0;
};

struct ListenerDeleter {
  void operator()(dds_listener_t* listener) const { dds_delete_listener(listener); }
};
using ListenerPointer = std::unique_ptr<dds_listener_t, ListenerDeleter>;

// ---- domains ----------------------------------------------------------------------------------------------
// dds_create_domain fails with PRECONDITION_NOT_MET when the domain already exists in this process, so explicit
// domains are created once and shared by all our participants of that id; the last one deletes the domain.
class DomainRegistry {
 public:
  static DomainRegistry& instance() {
    static DomainRegistry* registry = new DomainRegistry;  // never destroyed: participants may outlive statics
    return *registry;
  }

  // `config` empty: Cyclone's default (CYCLONEDDS_URI). Returns the participant entity; throws on failure.
  dds_entity_t createParticipant(int domain_id, const std::string& config, const dds_qos_t* qos) {
    const std::lock_guard lock(mutex_);
    auto [it, inserted] = domains_.try_emplace(domain_id);
    Domain& domain = it->second;
    if (inserted) {
      domain.config = config;
      if (!config.empty()) {
        // Cyclone binds a random unicast port; on a busy machine it is occasionally taken by another process
        // ("failed to bind ... address in use"): try again a few times before giving up.
        dds_entity_t created = dds_create_domain(static_cast<dds_domainid_t>(domain_id), config.c_str());
        for (int attempt = 1; attempt < 5 && created < 0 && created != DDS_RETCODE_PRECONDITION_NOT_MET; ++attempt) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20 * attempt));
          created = dds_create_domain(static_cast<dds_domainid_t>(domain_id), config.c_str());
        }
        if (created > 0) {
          domain.handle = created;
        } else if (created == DDS_RETCODE_PRECONDITION_NOT_MET) {
          // Created by someone else in this process (e.g. implicitly, without our configuration).
          std::fprintf(stderr,
                       "rmc cyclonedds: domain %d already exists in this process; its existing configuration is "
                       "used, not the requested one\n",
                       domain_id);
        } else {
          domains_.erase(it);
          throwDdsError("creating domain " + std::to_string(domain_id) + " from the configuration", created);
        }
      }
    } else if (domain.config != config && !domain.mismatch_reported) {
      domain.mismatch_reported = true;
      std::fprintf(stderr,
                   "rmc cyclonedds: domain %d was created in this process with another configuration; a new "
                   "participant uses the existing one\n",
                   domain_id);
    }
    const dds_entity_t participant = dds_create_participant(static_cast<dds_domainid_t>(domain_id), qos, nullptr);
    if (participant < 0) {
      if (domain.participants == 0) releaseDomainLocked(it);
      throwDdsError("creating the participant on domain " + std::to_string(domain_id), participant);
    }
    ++domain.participants;
    return participant;
  }

  void deleteParticipant(int domain_id, dds_entity_t participant) {
    const std::lock_guard lock(mutex_);
    dds_delete(participant);
    const auto it = domains_.find(domain_id);
    if (it == domains_.end()) return;
    if (--it->second.participants == 0) releaseDomainLocked(it);
  }

 private:
  struct Domain {
    dds_entity_t handle = 0;  // > 0 when we created it explicitly (then we delete it)
    int participants = 0;
    std::string config;
    bool mismatch_reported = false;
  };
  using DomainMap = std::map<int, Domain>;

  void releaseDomainLocked(DomainMap::iterator it) {
    if (it->second.handle > 0) dds_delete(it->second.handle);
    domains_.erase(it);
  }

  std::mutex mutex_;
  DomainMap domains_;
};

// ---- participant core: shared by the Participant object and every reader/writer it created ---------------
class ParticipantCore {
 public:
  explicit ParticipantCore(const ParticipantOptions& options) : domain_id_(options.domain_id) {
    std::string config = options.cyclonedds_config;
    if (config.empty() && options.loopback_only) config = kLoopbackConfig;
    if (config.empty() && (!options.peers.empty() || !options.interface_address.empty()))
      config = networkConfig(options);
    QosPointer qos(dds_create_qos());
    if (!options.name.empty()) dds_qset_entity_name(qos.get(), options.name.c_str());
    if (options.security.enabled()) setSecurityProperties(qos.get(), options.security);
    participant_ = DomainRegistry::instance().createParticipant(domain_id_, config, qos.get());
  }
  ParticipantCore(const ParticipantCore&) = delete;
  ParticipantCore& operator=(const ParticipantCore&) = delete;
  // Deletes topics, waitsets and anything left below the participant.
  ~ParticipantCore() { DomainRegistry::instance().deleteParticipant(domain_id_, participant_); }

  dds_entity_t participant() const { return participant_; }
  int domainId() const { return domain_id_; }

  // One topic entity per name per participant; a name is bound to one TopicId for good.
  dds_entity_t topic(TopicId topic_id, const std::string& topic_name) {
    const std::lock_guard lock(topics_mutex_);
    if (const auto it = topics_.find(topic_name); it != topics_.end()) {
      if (it->second.topic_id != topic_id)
        throw std::runtime_error("Cyclone DDS: " + describeTopic(topic_name, domain_id_) +
                                 " already exists with type " + typeName(it->second.topic_id) + ", requested " +
                                 typeName(topic_id));
      return it->second.entity;
    }
    const dds_topic_descriptor_t* descriptor = descriptorOf(topic_id);
    // The registered type name must be identical on both vendors, or endpoints silently never match.
    if (descriptor == nullptr || std::string_view(descriptor->m_typename) != typeName(topic_id))
      throw std::runtime_error("Cyclone DDS: generated type name \"" +
                               std::string(descriptor ? descriptor->m_typename : "(none)") + "\" differs from \"" +
                               typeName(topic_id) + "\" for " + describeTopic(topic_name, domain_id_));
    const dds_entity_t entity = dds_create_topic(participant_, descriptor, topic_name.c_str(), nullptr, nullptr);
    if (entity < 0) throwDdsError("creating " + describeTopic(topic_name, domain_id_), entity);
    topics_.emplace(topic_name, TopicEntry{topic_id, entity});
    return entity;
  }

 private:
  struct TopicEntry {
    TopicId topic_id;
    dds_entity_t entity;
  };
  int domain_id_;
  dds_entity_t participant_ = 0;
  std::mutex topics_mutex_;
  std::map<std::string, TopicEntry, std::less<>> topics_;
};

void emit(const EventCallback& events, EventKind kind, TopicId topic, std::int32_t count, std::int32_t count2 = 0) {
  if (events) events(Event{kind, topic, count, count2});
}

std::int32_t toInt32(std::uint32_t value) {
  return value > 0x7fffffffu ? 0x7fffffff : static_cast<std::int32_t>(value);
}

dds_duration_t toDuration(Nanoseconds timeout) { return timeout.count() < 0 ? 0 : timeout.count(); }

// ---- readers --------------------------------------------------------------------------------------------------
// The non-template part: entity, listener, status counters, waitset. Listener callbacks only touch this part
// (it is fully constructed before the reader entity exists and destroyed after it).
class ReaderBase : public RawReader {
 public:
  ReaderStatus status() const override {
    ReaderStatus status;
    status.matched = matched_.load(std::memory_order_relaxed);
    status.deadline_missed = deadline_missed_.load(std::memory_order_relaxed);
    status.alive_writers = alive_writers_.load(std::memory_order_relaxed);
    status.not_alive_writers = not_alive_writers_.load(std::memory_order_relaxed);
    status.incompatible_qos = incompatible_qos_.load(std::memory_order_relaxed);
    status.samples_taken = samples_taken_.load(std::memory_order_relaxed);
    status.samples_rejected = samples_rejected_.load(std::memory_order_relaxed);
    return status;
  }

 protected:
  ReaderBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
             const QosProfile& profile, EventCallback events)
      : core_(std::move(core)), topic_(topic), topic_name_(topic_name), events_(std::move(events)) {
    const dds_entity_t topic_entity = core_->topic(topic, topic_name);
    const QosPointer qos = makeEndpointQos(profile, EndpointKind::kReader, topic_name);
    const ListenerPointer listener(dds_create_listener(static_cast<ReaderBase*>(this)));
    dds_lset_subscription_matched(listener.get(), &ReaderBase::onSubscriptionMatched);
    dds_lset_requested_deadline_missed(listener.get(), &ReaderBase::onRequestedDeadlineMissed);
    dds_lset_liveliness_changed(listener.get(), &ReaderBase::onLivelinessChanged);
    dds_lset_requested_incompatible_qos(listener.get(), &ReaderBase::onRequestedIncompatibleQos);
    // Data-available only when someone listens: it costs a callback per sample on the delivery thread.
    if (events_) dds_lset_data_available(listener.get(), &ReaderBase::onDataAvailable);

    reader_.reset(dds_create_reader(core_->participant(), topic_entity, qos.get(), listener.get()));
    if (reader_.get() < 0) throwDdsError("creating a reader on " + describe(), reader_.get());
    // Any sample present, valid or not: waitForData takes invalid ones (writer-gone notices) out of the way.
    const dds_entity_t condition = dds_create_readcondition(reader_.get(), DDS_ANY_STATE);
    if (condition < 0) throwDdsError("creating the read condition on " + describe(), condition);
    waitset_.reset(dds_create_waitset(core_->participant()));
    if (waitset_.get() < 0) throwDdsError("creating the waitset on " + describe(), waitset_.get());
    const dds_return_t attached = dds_waitset_attach(waitset_.get(), condition, 0);
    if (attached != DDS_RETCODE_OK) throwDdsError("attaching the read condition on " + describe(), attached);
  }

  ~ReaderBase() override {
    waitset_.reset();
    reader_.reset();  // waits for running listener callbacks; deletes the read condition
  }

  std::string describe() const { return describeTopic(topic_name_, core_->domainId()); }

  // Waits on the read condition: > 0 if it triggered, 0 on timeout, < 0 on a vendor error.
  dds_return_t waitForAnySample(dds_duration_t timeout) {
    return dds_waitset_wait(waitset_.get(), nullptr, 0, timeout);
  }

  dds_entity_t reader() const { return reader_.get(); }
  void countTaken() { samples_taken_.fetch_add(1, std::memory_order_relaxed); }
  void countRejected() { samples_rejected_.fetch_add(1, std::memory_order_relaxed); }

 private:
  static ReaderBase& self(void* arg) { return *static_cast<ReaderBase*>(arg); }

  static void onSubscriptionMatched(dds_entity_t, const dds_subscription_matched_status_t status, void* arg) {
    ReaderBase& reader = self(arg);
    reader.matched_.store(toInt32(status.current_count), std::memory_order_relaxed);
    emit(reader.events_, EventKind::kMatched, reader.topic_, toInt32(status.current_count));
  }
  static void onRequestedDeadlineMissed(dds_entity_t, const dds_requested_deadline_missed_status_t status,
                                        void* arg) {
    ReaderBase& reader = self(arg);
    reader.deadline_missed_.store(toInt32(status.total_count), std::memory_order_relaxed);
    emit(reader.events_, EventKind::kDeadlineMissed, reader.topic_, toInt32(status.total_count));
  }
  static void onLivelinessChanged(dds_entity_t, const dds_liveliness_changed_status_t status, void* arg) {
    ReaderBase& reader = self(arg);
    reader.alive_writers_.store(toInt32(status.alive_count), std::memory_order_relaxed);
    reader.not_alive_writers_.store(toInt32(status.not_alive_count), std::memory_order_relaxed);
    emit(reader.events_, EventKind::kLivelinessChanged, reader.topic_, toInt32(status.alive_count),
         toInt32(status.not_alive_count));
  }
  static void onRequestedIncompatibleQos(dds_entity_t, const dds_requested_incompatible_qos_status_t status,
                                         void* arg) {
    ReaderBase& reader = self(arg);
    reader.incompatible_qos_.store(toInt32(status.total_count), std::memory_order_relaxed);
    std::fprintf(stderr, "rmc cyclonedds: incompatible QoS on topic \"%s\" (reader): policy %s (id %u), total %u\n",
                 reader.topic_name_.c_str(), policyName(status.last_policy_id), status.last_policy_id,
                 status.total_count);
    emit(reader.events_, EventKind::kIncompatibleQos, reader.topic_, toInt32(status.total_count));
  }
  static void onDataAvailable(dds_entity_t, void* arg) {
    ReaderBase& reader = self(arg);
    emit(reader.events_, EventKind::kDataAvailable, reader.topic_, 0);
  }

  // Declaration order matters: the entities (last) are deleted before what their callbacks use.
  std::shared_ptr<ParticipantCore> core_;
  TopicId topic_;
  std::string topic_name_;
  EventCallback events_;
  std::atomic<std::int32_t> matched_{0};
  std::atomic<std::int32_t> deadline_missed_{0};
  std::atomic<std::int32_t> alive_writers_{0};
  std::atomic<std::int32_t> not_alive_writers_{0};
  std::atomic<std::int32_t> incompatible_qos_{0};
  std::atomic<std::int64_t> samples_taken_{0};
  std::atomic<std::int64_t> samples_rejected_{0};
  EntityHandle reader_;
  EntityHandle waitset_;
};

template <class Message>
class Reader final : public ReaderBase {
 public:
  Reader(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
         const QosProfile& profile, EventCallback events)
      : ReaderBase(std::move(core), topic, topic_name, profile, std::move(events)) {}

  bool take(void* message, std::uint64_t* writer) override {
    const std::lock_guard lock(mutex_);
    if (!has_pending_ && !fetchLocked()) return false;
    *static_cast<Message*>(message) = pending_;
    if (writer) *writer = pending_writer_;
    has_pending_ = false;
    countTaken();
    return true;
  }

  bool waitForData(Nanoseconds timeout) override {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      {
        const std::lock_guard lock(mutex_);
        if (has_pending_ || fetchLocked()) return true;
      }
      const auto remaining = std::chrono::duration_cast<Nanoseconds>(deadline - std::chrono::steady_clock::now());
      if (remaining.count() <= 0) return false;
      if (waitForAnySample(toDuration(remaining)) < 0) return false;
    }
  }

 private:
  // Takes samples until a valid, convertible one is in pending_. Cyclone deserialises into sample_ (non-null
  // samples[0]: no loan), whose sequences point at storage of their bound, so nothing is allocated here.
  bool fetchLocked() {
    for (;;) {
      void* samples[1] = {&sample_.sample()};
      dds_sample_info_t info;
      const dds_return_t taken = dds_take(reader(), samples, &info, 1, 1);
      if (taken <= 0) return false;
      if (!info.valid_data) continue;  // writer unregistered/disposed: no data
      if (CycloneType<Message>::fromCyclone(sample_.sample(), pending_)) {
        pending_writer_ = info.publication_handle;
        has_pending_ = true;
        return true;
      }
      countRejected();
    }
  }

  std::mutex mutex_;
  BoundSample<Message> sample_;
  Message pending_{};
  std::uint64_t pending_writer_ = 0;
  bool has_pending_ = false;
};

// ---- writers --------------------------------------------------------------------------------------------------
class WriterBase : public RawWriter {
 public:
  WriterStatus status() const override {
    WriterStatus status;
    status.matched = matched_.load(std::memory_order_relaxed);
    status.deadline_missed = deadline_missed_.load(std::memory_order_relaxed);
    status.liveliness_lost = liveliness_lost_.load(std::memory_order_relaxed);
    status.incompatible_qos = incompatible_qos_.load(std::memory_order_relaxed);
    status.samples_written = samples_written_.load(std::memory_order_relaxed);
    status.write_failures = write_failures_.load(std::memory_order_relaxed);
    return status;
  }

  bool waitForAcknowledgments(Nanoseconds timeout) override {
    return dds_wait_for_acks(writer_.get(), toDuration(timeout)) == DDS_RETCODE_OK;
  }

 protected:
  WriterBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
             const QosProfile& profile, EventCallback events)
      : core_(std::move(core)), topic_(topic), topic_name_(topic_name), events_(std::move(events)) {
    const dds_entity_t topic_entity = core_->topic(topic, topic_name);
    const QosPointer qos = makeEndpointQos(profile, EndpointKind::kWriter, topic_name);
    const ListenerPointer listener(dds_create_listener(static_cast<WriterBase*>(this)));
    dds_lset_publication_matched(listener.get(), &WriterBase::onPublicationMatched);
    dds_lset_offered_deadline_missed(listener.get(), &WriterBase::onOfferedDeadlineMissed);
    dds_lset_liveliness_lost(listener.get(), &WriterBase::onLivelinessLost);
    dds_lset_offered_incompatible_qos(listener.get(), &WriterBase::onOfferedIncompatibleQos);
    writer_.reset(dds_create_writer(core_->participant(), topic_entity, qos.get(), listener.get()));
    if (writer_.get() < 0) throwDdsError("creating a writer on " + describeTopic(topic_name_, core_->domainId()),
                                         writer_.get());
  }

  ~WriterBase() override { writer_.reset(); }

  // Writes a C sample; counts the outcome.
  bool writeSample(const void* sample) {
    if (dds_write(writer_.get(), sample) != DDS_RETCODE_OK) return countFailure();
    samples_written_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  bool countFailure() {
    write_failures_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

 private:
  static WriterBase& self(void* arg) { return *static_cast<WriterBase*>(arg); }

  static void onPublicationMatched(dds_entity_t, const dds_publication_matched_status_t status, void* arg) {
    WriterBase& writer = self(arg);
    writer.matched_.store(toInt32(status.current_count), std::memory_order_relaxed);
    emit(writer.events_, EventKind::kMatched, writer.topic_, toInt32(status.current_count));
  }
  static void onOfferedDeadlineMissed(dds_entity_t, const dds_offered_deadline_missed_status_t status, void* arg) {
    WriterBase& writer = self(arg);
    writer.deadline_missed_.store(toInt32(status.total_count), std::memory_order_relaxed);
    emit(writer.events_, EventKind::kDeadlineMissed, writer.topic_, toInt32(status.total_count));
  }
  static void onLivelinessLost(dds_entity_t, const dds_liveliness_lost_status_t status, void* arg) {
    WriterBase& writer = self(arg);
    writer.liveliness_lost_.store(toInt32(status.total_count), std::memory_order_relaxed);
    emit(writer.events_, EventKind::kLivelinessLost, writer.topic_, toInt32(status.total_count));
  }
  static void onOfferedIncompatibleQos(dds_entity_t, const dds_offered_incompatible_qos_status_t status,
                                       void* arg) {
    WriterBase& writer = self(arg);
    writer.incompatible_qos_.store(toInt32(status.total_count), std::memory_order_relaxed);
    std::fprintf(stderr, "rmc cyclonedds: incompatible QoS on topic \"%s\" (writer): policy %s (id %u), total %u\n",
                 writer.topic_name_.c_str(), policyName(status.last_policy_id), status.last_policy_id,
                 status.total_count);
    emit(writer.events_, EventKind::kIncompatibleQos, writer.topic_, toInt32(status.total_count));
  }

  std::shared_ptr<ParticipantCore> core_;
  TopicId topic_;
  std::string topic_name_;
  EventCallback events_;
  std::atomic<std::int32_t> matched_{0};
  std::atomic<std::int32_t> deadline_missed_{0};
  std::atomic<std::int32_t> liveliness_lost_{0};
  std::atomic<std::int32_t> incompatible_qos_{0};
  std::atomic<std::int64_t> samples_written_{0};
  std::atomic<std::int64_t> write_failures_{0};
  EntityHandle writer_;
};

template <class Message>
class Writer final : public WriterBase {
 public:
  Writer(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
         const QosProfile& profile, EventCallback events)
      : WriterBase(std::move(core), topic, topic_name, profile, std::move(events)) {}

  bool write(const void* message) override {
    const std::lock_guard lock(mutex_);  // one staging sample per writer
    if (!CycloneType<Message>::toCyclone(*static_cast<const Message*>(message), sample_.sample()))
      return countFailure();
    return writeSample(&sample_.sample());
  }

 private:
  std::mutex mutex_;
  BoundSample<Message> sample_;
};

// ---- participant -------------------------------------------------------------------------------------------
template <class Function>
auto withMessageType(TopicId topic, Function&& function) {
  switch (topic) {
    case TopicId::kJointState: return function(std::type_identity<JointState>{});
    case TopicId::kSetpoint: return function(std::type_identity<Setpoint>{});
    case TopicId::kEstimate: return function(std::type_identity<Estimate>{});
    case TopicId::kTorqueCommand: return function(std::type_identity<TorqueCommand>{});
    case TopicId::kGoal: return function(std::type_identity<Goal>{});
    case TopicId::kStatus: return function(std::type_identity<ServiceStatus>{});
    case TopicId::kSafetyEvent: return function(std::type_identity<SafetyEvent>{});
    case TopicId::kSafetyRequest: return function(std::type_identity<SafetyRequest>{});
    case TopicId::kDiagnostics: return function(std::type_identity<Diagnostics>{});
  }
  throw std::invalid_argument("Cyclone DDS: unknown topic id " + std::to_string(static_cast<int>(topic)));
}

class CycloneParticipant final : public Participant {
 public:
  explicit CycloneParticipant(const ParticipantOptions& options)
      : core_(std::make_shared<ParticipantCore>(options)) {}

  std::string_view backend() const override { return "cyclonedds"; }
  int domainId() const override { return core_->domainId(); }

  std::unique_ptr<RawWriter> createWriter(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override {
    return withMessageType(topic, [&](auto type) -> std::unique_ptr<RawWriter> {
      using Message = typename decltype(type)::type;
      return std::make_unique<Writer<Message>>(core_, topic, topic_name, qos, std::move(events));
    });
  }

  std::unique_ptr<RawReader> createReader(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override {
    return withMessageType(topic, [&](auto type) -> std::unique_ptr<RawReader> {
      using Message = typename decltype(type)::type;
      return std::make_unique<Reader<Message>>(core_, topic, topic_name, qos, std::move(events));
    });
  }

 private:
  std::shared_ptr<ParticipantCore> core_;  // readers and writers hold it too: they may outlive this object
};

}  // namespace
}  // namespace cyclonedds

std::unique_ptr<Participant> makeCycloneDdsParticipant(const ParticipantOptions& options) {
  return std::make_unique<cyclonedds::CycloneParticipant>(options);
}

}  // namespace rmc::transport
