// Fast DDS 2.9 backend: participant, writers, readers, listeners. docs/transport-design.md (b) and (c).
#include "participant.hpp"

#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>

#include "../backends.hpp"
#include "qos_mapping.hpp"

namespace rmc::transport {

namespace fastdds {

namespace {

using eprosima::fastrtps::types::ReturnCode_t;

std::string domainText(int domain_id) { return "Fast DDS (domain " + std::to_string(domain_id) + ")"; }

// Fast DDS logs through a StdoutConsumer by default: its warnings would land in a program's output (JSON lines,
// CSV) on stdout, and a peer sending oversize samples makes it log one "Deserialization of data failed" per
// sample. Every vendor log line goes to stderr, rate-limited per category: the first 5, then one per second with
// the count of those not shown. Installed once, before the first participant.
class RateLimitedStderrConsumer final : public eprosima::fastdds::dds::LogConsumer {
 public:
  void Consume(const eprosima::fastdds::dds::Log::Entry& entry) override {
    const std::lock_guard lock(mutex_);
    const std::string key = std::string(entry.context.category ? entry.context.category : "") + "/" +
                            std::to_string(static_cast<int>(entry.kind));
    Counter& c = counters_[key];
    const auto now = std::chrono::steady_clock::now();
    ++c.total;
    if (c.shown >= 5 && now - c.last < std::chrono::seconds(1)) {
      ++c.suppressed;
      return;
    }
    static const char* const kKinds[] = {"error", "warning", "info"};
    const int kind = static_cast<int>(entry.kind);
    std::fprintf(stderr, "[fastdds] [%s] %s: %s", kinds(kind, kKinds), key.substr(0, key.rfind('/')).c_str(),
                 entry.message.c_str());
    if (c.suppressed > 0) std::fprintf(stderr, " (%lld more like it not shown)", static_cast<long long>(c.suppressed));
    std::fputc('\n', stderr);
    c.suppressed = 0;
    ++c.shown;
    c.last = now;
  }

 private:
  static const char* kinds(int kind, const char* const* names) { return kind >= 0 && kind <= 2 ? names[kind] : "log"; }
  struct Counter {
    long long total = 0, shown = 0, suppressed = 0;
    std::chrono::steady_clock::time_point last{};
  };
  std::mutex mutex_;
  std::map<std::string, Counter> counters_;
};

void sendVendorLogToStderr() {
  static const bool done = [] {
    namespace log = eprosima::fastdds::dds;
    log::Log::ClearConsumers();
    log::Log::RegisterConsumer(std::make_unique<RateLimitedStderrConsumer>());
    return true;
  }();
  (void)done;
}

}  // namespace

// ---- ParticipantCore ---------------------------------------------------------------------------------------
ParticipantCore::ParticipantCore(const ParticipantOptions& options)
    : factory_(fdds::DomainParticipantFactory::get_shared_instance()),
      domain_id_(options.domain_id),
      data_sharing_(options.fastdds_shared_memory),
      permissions_file_(options.security.enabled() ? options.security.permissions : std::string()) {
  sendVendorLogToStderr();
  // Fast DDS 2.9 calls exit() when a domain's ports overflow (domain > 232): refuse here instead.
  if (options.domain_id < 0 || options.domain_id > 232)
    throw std::runtime_error(domainText(domain_id_) + ": domain id must be 0..232");
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  if (!options.name.empty()) qos.name(options.name);
  qos.wire_protocol().builtin.discovery_config.initial_announcements.count = options.fastdds_initial_announcements;
  const bool unicast = !options.peers.empty();
  if (options.loopback_only || !options.fastdds_shared_memory || unicast || !options.interface_address.empty()) {
    // Builtin transports are UDPv4 on every interface plus shared memory: replace them by what is asked for.
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    if (options.loopback_only) udp->interfaceWhiteList.emplace_back("127.0.0.1");
    if (!options.interface_address.empty()) {
      udp->interfaceWhiteList.emplace_back(options.interface_address);
      // Participants on this host reach each other through loopback when peers name this host.
      if (unicast) udp->interfaceWhiteList.emplace_back("127.0.0.1");
    }
    // A peer locator without a port stands for the well-known ports of participant ids 0..range-1; Cyclone picks
    // its participant index from the same port formula, so both vendors are covered.
    udp->maxInitialPeersRange = static_cast<std::uint32_t>(kMaxParticipantsPerHost);
    qos.transport().user_transports.push_back(udp);
    if (options.fastdds_shared_memory)
      qos.transport().user_transports.push_back(
          std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  }
  if (unicast) {
    auto& builtin = qos.wire_protocol().builtin;
    for (const std::string& peer : options.peers) {
      eprosima::fastrtps::rtps::Locator_t locator;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, peer);
      builtin.initialPeersList.push_back(locator);
    }
    // Multicast off: listen for discovery on a unicast locator only (port 0 = the well-known port of the
    // participant id Fast DDS picks).
    eprosima::fastrtps::rtps::Locator_t listen;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(listen, options.interface_address.empty() ? "0.0.0.0" : options.interface_address);
    listen.port = 0;
    builtin.metatrafficUnicastLocatorList.push_back(listen);
    builtin.metatrafficMulticastLocatorList.clear();
  }
  if (!options.fastdds_discovery_server.empty()) {
    std::string host;
    int port = 0;
    splitHostPort(options.fastdds_discovery_server, host, port);  // checked by checkNetworkOptions
    eprosima::fastdds::rtps::RemoteServerAttributes server;
    server.ReadguidPrefix(eprosima::fastdds::rtps::DEFAULT_ROS2_SERVER_GUIDPREFIX);  // `fastdds discovery -i 0`
    eprosima::fastrtps::rtps::Locator_t locator;
    eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, host);
    locator.port = static_cast<std::uint32_t>(port);
    server.metatrafficUnicastLocatorList.push_back(locator);
    auto& discovery = qos.wire_protocol().builtin.discovery_config;
    discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    discovery.m_DiscoveryServers.push_back(server);
  }
  if (options.security.enabled()) {
    // Builtin plugins (dds-facts.md): URIs are file:// + absolute path.
    auto& properties = qos.properties().properties();
    auto add = [&](const char* name, const std::string& value) { properties.emplace_back(name, value); };
    auto file = [](const std::string& path) { return "file://" + path; };
    add("dds.sec.auth.plugin", "builtin.PKI-DH");
    add("dds.sec.auth.builtin.PKI-DH.identity_ca", file(options.security.identity_ca));
    add("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(options.security.identity_certificate));
    add("dds.sec.auth.builtin.PKI-DH.private_key", file(options.security.private_key));
    add("dds.sec.access.plugin", "builtin.Access-Permissions");
    add("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(options.security.permissions_ca));
    add("dds.sec.access.builtin.Access-Permissions.governance", file(options.security.governance));
    add("dds.sec.access.builtin.Access-Permissions.permissions", file(options.security.permissions));
    add("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }

  participant_ = factory_->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos);
  if (participant_ == nullptr)
    throw std::runtime_error(domainText(domain_id_) + ": create_participant failed (participant \"" + options.name +
                             "\")" +
                             (options.security.enabled()
                                  ? "; security is on: check the identity " + options.security.identity_certificate +
                                        " (signed by " + options.security.identity_ca + ", not expired) and that " +
                                        options.security.permissions + " grants its subject on this domain"
                                  : std::string()));
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    participant_->delete_contained_entities();
    factory_->delete_participant(participant_);
    throw std::runtime_error(domainText(domain_id_) + ": cannot create the publisher / subscriber");
  }
}

ParticipantCore::~ParticipantCore() {
  // Every writer and reader has already deleted its own entity (they hold this object); what remains are the
  // publisher, subscriber and topics.
  participant_->delete_contained_entities();
  if (factory_->delete_participant(participant_) != ReturnCode_t::RETCODE_OK)
    std::fprintf(stderr, "rmc: %s: delete_participant failed\n", domainText(domain_id_).c_str());
}

void ParticipantCore::registerTypeLocked(TopicId topic) {
  bool& registered = type_registered_[static_cast<std::size_t>(topic)];
  if (registered) return;
  dispatchTopic(topic, [&]<TopicId kTopic>() {
    fdds::TypeSupport type(new typename FastTypes<kTopic>::PubSub());
    // Cyclone registers "rmc::msg::X" too; a different name would be a silent non-match across vendors.
    if (type.get_type_name() != typeName(kTopic))
      throw std::runtime_error(domainText(domain_id_) + ": generated type name \"" + type.get_type_name() +
                               "\" differs from \"" + typeName(kTopic) + "\"");
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
      throw std::runtime_error(domainText(domain_id_) + ": cannot register type " + type.get_type_name());
  });
  registered = true;
}

fdds::Topic* ParticipantCore::topicLocked(TopicId topic, const std::string& topic_name) {
  if (auto found = topics_.find(topic_name); found != topics_.end()) {
    if (found->second.id != topic)
      throw std::runtime_error(domainText(domain_id_) + ": topic \"" + topic_name + "\" already carries " +
                               typeName(found->second.id) + ", not " + typeName(topic));
    return found->second.topic;
  }
  registerTypeLocked(topic);
  fdds::Topic* created = participant_->create_topic(topic_name, typeName(topic), fdds::TOPIC_QOS_DEFAULT);
  if (created == nullptr)
    throw std::runtime_error(domainText(domain_id_) + ": cannot create topic \"" + topic_name + "\"");
  topics_.emplace(topic_name, TopicEntry{topic, created});
  return created;
}

// ---- WriterBase --------------------------------------------------------------------------------------------
WriterBase::WriterBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
                       const QosProfile& qos, EventCallback events)
    : core_(std::move(core)), topic_(topic), topic_name_(topic_name), events_(std::move(events)) {
  const fdds::DataWriterQos writer_qos = makeWriterQos(qos, core_->dataSharing(), topic_name_);
  const fdds::StatusMask mask = fdds::StatusMask::publication_matched() << fdds::StatusMask::offered_deadline_missed()
                                << fdds::StatusMask::offered_incompatible_qos() << fdds::StatusMask::liveliness_lost();
  std::lock_guard lock(core_->entityMutex());
  fdds::Topic* dds_topic = core_->topicLocked(topic_, topic_name_);
  writer_ = core_->publisher()->create_datawriter(dds_topic, writer_qos, this, mask);
  if (writer_ == nullptr)
    throw std::runtime_error(domainText(core_->domainId()) + ": cannot create a writer on topic \"" + topic_name_ +
                             "\" (" + core_->endpointFailureHint(describeProfile(qos)) + ")");
}

WriterBase::~WriterBase() {
  std::lock_guard lock(core_->entityMutex());
  writer_->set_listener(nullptr);
  if (core_->publisher()->delete_datawriter(writer_) != ReturnCode_t::RETCODE_OK)
    std::fprintf(stderr, "rmc: %s: delete_datawriter failed on topic \"%s\"\n", domainText(core_->domainId()).c_str(),
                 topic_name_.c_str());
}

bool WriterBase::writeSample(void* fast_sample) {
  if (writer_->write(fast_sample)) {
    samples_written_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  write_failures_.fetch_add(1, std::memory_order_relaxed);
  return false;
}

WriterStatus WriterBase::status() const {
  WriterStatus status;
  status.matched = matched_.load();
  status.deadline_missed = deadline_missed_.load();
  status.liveliness_lost = liveliness_lost_.load();
  status.incompatible_qos = incompatible_qos_.load();
  status.samples_written = samples_written_.load();
  status.write_failures = write_failures_.load();
  return status;
}

bool WriterBase::waitForAcknowledgments(Nanoseconds timeout) {
  return writer_->wait_for_acknowledgments(durationOf(timeout)) == ReturnCode_t::RETCODE_OK;
}

void WriterBase::notify(EventKind kind, std::int32_t count, std::int32_t count2) const {
  if (events_) events_(Event{kind, topic_, count, count2});
}

void WriterBase::on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& info) {
  matched_.store(info.current_count);
  notify(EventKind::kMatched, info.current_count);
}

void WriterBase::on_offered_deadline_missed(fdds::DataWriter*, const fdds::OfferedDeadlineMissedStatus& status) {
  deadline_missed_.store(status.total_count);
  notify(EventKind::kDeadlineMissed, status.total_count);
}

void WriterBase::on_offered_incompatible_qos(fdds::DataWriter*, const fdds::OfferedIncompatibleQosStatus& status) {
  incompatible_qos_.store(status.total_count);
  if (!incompatible_logged_.exchange(true))
    std::fprintf(stderr, "rmc: Fast DDS writer of \"%s\": incompatible QoS with a reader (policy %u: %s)\n",
                 topic_name_.c_str(), static_cast<unsigned>(status.last_policy_id),
                 qosPolicyName(status.last_policy_id));
  notify(EventKind::kIncompatibleQos, status.total_count);
}

void WriterBase::on_liveliness_lost(fdds::DataWriter*, const fdds::LivelinessLostStatus& status) {
  liveliness_lost_.store(status.total_count);
  notify(EventKind::kLivelinessLost, status.total_count);
}

// ---- ReaderBase --------------------------------------------------------------------------------------------
ReaderBase::ReaderBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
                       const QosProfile& qos, EventCallback events)
    : core_(std::move(core)), topic_(topic), topic_name_(topic_name), events_(std::move(events)) {
  const fdds::DataReaderQos reader_qos = makeReaderQos(qos, core_->dataSharing(), topic_name_);
  const fdds::StatusMask mask =
      fdds::StatusMask::subscription_matched() << fdds::StatusMask::requested_deadline_missed()
      << fdds::StatusMask::liveliness_changed() << fdds::StatusMask::requested_incompatible_qos()
      << fdds::StatusMask::data_available();
  std::lock_guard lock(core_->entityMutex());
  fdds::Topic* dds_topic = core_->topicLocked(topic_, topic_name_);
  reader_ = core_->subscriber()->create_datareader(dds_topic, reader_qos, this, mask);
  if (reader_ == nullptr)
    throw std::runtime_error(domainText(core_->domainId()) + ": cannot create a reader on topic \"" + topic_name_ +
                             "\" (" + core_->endpointFailureHint(describeProfile(qos)) + ")");
}

ReaderBase::~ReaderBase() {
  std::lock_guard lock(core_->entityMutex());
  reader_->set_listener(nullptr);
  if (core_->subscriber()->delete_datareader(reader_) != ReturnCode_t::RETCODE_OK)
    std::fprintf(stderr, "rmc: %s: delete_datareader failed on topic \"%s\"\n", domainText(core_->domainId()).c_str(),
                 topic_name_.c_str());
}

bool ReaderBase::takeAcceptableLocked() {
  fdds::SampleInfo info;
  while (reader_->take_next_sample(fastSample(), &info) == ReturnCode_t::RETCODE_OK) {
    if (!info.valid_data) continue;  // instance state notification (writer gone), not data
    if (fastSampleFitsBounds()) {
      // The writer's GUID (prefix + entity id) folded to 64 bits: FNV-1a over its 16 bytes.
      std::uint64_t id = 1469598103934665603ull;
      const std::uint8_t* bytes = static_cast<const std::uint8_t*>(info.publication_handle.value);
      for (std::size_t i = 0; i < 16; ++i) id = (id ^ bytes[i]) * 1099511628211ull;
      pending_writer_ = id;
      return true;
    }
    samples_rejected_.fetch_add(1, std::memory_order_relaxed);
  }
  return false;
}

bool ReaderBase::take(void* message, std::uint64_t* writer) {
  std::lock_guard lock(take_mutex_);
  if (!has_pending_ && !takeAcceptableLocked()) return false;
  has_pending_ = false;
  if (writer) *writer = pending_writer_;
  convertFastSample(message);
  samples_taken_.fetch_add(1, std::memory_order_relaxed);
  return true;
}

bool ReaderBase::waitForData(Nanoseconds timeout) {
  // Samples that take() would skip (invalid, out of bounds) must not end the wait: take ahead into the
  // preallocated sample and keep it for the next take().
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    std::uint64_t seen = 0;
    {
      // Read the event count before trying to take: a sample arriving after the attempt bumps it, so the wait
      // below cannot miss it.
      std::lock_guard lock(data_mutex_);
      seen = data_events_;
    }
    {
      std::lock_guard lock(take_mutex_);
      if (has_pending_) return true;
      if (takeAcceptableLocked()) {
        has_pending_ = true;
        return true;
      }
    }
    std::unique_lock lock(data_mutex_);
    if (!data_ready_.wait_until(lock, deadline, [&] { return data_events_ != seen; })) return false;
  }
}

ReaderStatus ReaderBase::status() const {
  ReaderStatus status;
  status.matched = matched_.load();
  status.deadline_missed = deadline_missed_.load();
  status.alive_writers = alive_writers_.load();
  status.not_alive_writers = not_alive_writers_.load();
  status.incompatible_qos = incompatible_qos_.load();
  status.samples_taken = samples_taken_.load();
  status.samples_rejected = samples_rejected_.load();
  return status;
}

void ReaderBase::notify(EventKind kind, std::int32_t count, std::int32_t count2) const {
  if (events_) events_(Event{kind, topic_, count, count2});
}

void ReaderBase::on_data_available(fdds::DataReader*) {
  {
    std::lock_guard lock(data_mutex_);
    ++data_events_;
  }
  data_ready_.notify_all();
  notify(EventKind::kDataAvailable, 0);
}

void ReaderBase::on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& info) {
  matched_.store(info.current_count);
  notify(EventKind::kMatched, info.current_count);
}

void ReaderBase::on_requested_deadline_missed(fdds::DataReader*, const fdds::RequestedDeadlineMissedStatus& status) {
  deadline_missed_.store(status.total_count);
  notify(EventKind::kDeadlineMissed, status.total_count);
}

void ReaderBase::on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& status) {
  alive_writers_.store(status.alive_count);
  not_alive_writers_.store(status.not_alive_count);
  notify(EventKind::kLivelinessChanged, status.alive_count, status.not_alive_count);
}

void ReaderBase::on_requested_incompatible_qos(fdds::DataReader*,
                                               const fdds::RequestedIncompatibleQosStatus& status) {
  incompatible_qos_.store(status.total_count);
  if (!incompatible_logged_.exchange(true))
    std::fprintf(stderr, "rmc: Fast DDS reader of \"%s\": incompatible QoS with a writer (policy %u: %s)\n",
                 topic_name_.c_str(), static_cast<unsigned>(status.last_policy_id),
                 qosPolicyName(status.last_policy_id));
  notify(EventKind::kIncompatibleQos, status.total_count);
}

// ---- FastDdsParticipant ------------------------------------------------------------------------------------
FastDdsParticipant::FastDdsParticipant(const ParticipantOptions& options)
    : core_(std::make_shared<ParticipantCore>(options)) {}

std::unique_ptr<RawWriter> FastDdsParticipant::createWriter(TopicId topic, const std::string& topic_name,
                                                            const QosProfile& qos, EventCallback events) {
  return dispatchTopic(topic, [&]<TopicId kTopic>() -> std::unique_ptr<RawWriter> {
    return std::make_unique<FastDdsWriter<kTopic>>(core_, topic_name, qos, std::move(events));
  });
}

std::unique_ptr<RawReader> FastDdsParticipant::createReader(TopicId topic, const std::string& topic_name,
                                                            const QosProfile& qos, EventCallback events) {
  return dispatchTopic(topic, [&]<TopicId kTopic>() -> std::unique_ptr<RawReader> {
    return std::make_unique<FastDdsReader<kTopic>>(core_, topic_name, qos, std::move(events));
  });
}

}  // namespace fastdds

std::unique_ptr<Participant> makeFastDdsParticipant(const ParticipantOptions& options) {
  return std::make_unique<fastdds::FastDdsParticipant>(options);
}

}  // namespace rmc::transport
