// Fast DDS 2.9 backend of the serialized-sample endpoints (rmc/raw_dds/raw_dds.hpp).
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include "serialized_backends.hpp"

namespace rmc::raw_dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

// What a write hands to serialize(): the caller's bytes.
struct ByteView {
  const std::uint8_t* data = nullptr;
  std::uint32_t size = 0;
};

// Any type under its registered name: the payload is the sample (encapsulation header included).
class SerializedType : public fdds::TopicDataType {
 public:
  explicit SerializedType(const std::string& name) {
    setName(name.c_str());
    m_typeSize = kMaxSampleBytes;   // the largest payload this type accepts (dynamic memory: not preallocated)
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, SerializedPayload_t* payload) override {
    const ByteView& view = *static_cast<const ByteView*>(data);
    if (view.size < 4 || view.size > payload->max_size) return false;
    std::memcpy(payload->data, view.data, view.size);
    payload->length = view.size;
    payload->encapsulation = view.data[1] == 0x01 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(SerializedPayload_t* payload, void* data) override {
    auto& out = *static_cast<std::vector<std::uint8_t>*>(data);
    out.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    const ByteView view = *static_cast<const ByteView*>(data);
    return [view] { return view.size; };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }

  static constexpr std::uint32_t kMaxSampleBytes = 1u << 20;
};

Duration_t duration(tr::Nanoseconds ns) {
  if (ns.count() <= 0) return eprosima::fastrtps::c_TimeInfinite;
  return Duration_t(static_cast<std::int32_t>(ns.count() / 1'000'000'000),
                    static_cast<std::uint32_t>(ns.count() % 1'000'000'000));
}

template <class Q>
void applyCommon(Q& q, const tr::QosProfile& p) {
  q.reliability().kind = p.reliability == tr::Reliability::kReliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                       : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = duration(p.max_blocking);
  q.durability().kind = p.durability == tr::Durability::kTransientLocal ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                          : fdds::VOLATILE_DURABILITY_QOS;
  if (p.history == tr::History::kKeepAll) {
    q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    q.resource_limits().max_samples = p.max_samples;
    q.resource_limits().max_samples_per_instance = p.max_samples;
    q.resource_limits().allocated_samples = std::min(p.max_samples, 64);
  } else {
    q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    q.history().depth = p.depth;
    q.resource_limits().max_samples = std::max(p.depth, 1);
    q.resource_limits().max_samples_per_instance = std::max(p.depth, 1);
    q.resource_limits().allocated_samples = std::min(std::max(p.depth, 1), 64);
  }
  q.deadline().period = duration(p.deadline);
  q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = duration(p.liveliness_lease);
  q.ownership().kind = fdds::SHARED_OWNERSHIP_QOS;
  q.data_sharing().off();   // the payload is not a plain type
  // Sizes vary (unbounded ROS strings and sequences): allocate per sample instead of m_typeSize per slot.
  q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
}

class Writer final : public SerializedWriter {
 public:
  Writer(fdds::Publisher* publisher, fdds::DataWriter* writer) : publisher_(publisher), writer_(writer) {}
  ~Writer() override {
    publisher_->delete_datawriter(writer_);
  }
  bool write(const std::uint8_t* cdr, std::size_t size) override {
    if (size < 4 || size > SerializedType::kMaxSampleBytes) return false;
    ByteView view{cdr, static_cast<std::uint32_t>(size)};
    return writer_->write(&view);
  }
  std::int32_t matched() const override {
    fdds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  bool waitForAcknowledgments(tr::Nanoseconds timeout) override {
    return writer_->wait_for_acknowledgments(duration(timeout)) == ReturnCode_t::RETCODE_OK;
  }

 private:
  fdds::Publisher* publisher_;
  fdds::DataWriter* writer_;
};

class Reader final : public SerializedReader {
 public:
  Reader(fdds::Subscriber* subscriber, fdds::DataReader* reader) : subscriber_(subscriber), reader_(reader) {}
  ~Reader() override { subscriber_->delete_datareader(reader_); }
  bool take(SerializedSample& out) override {
    fdds::SampleInfo info;
    while (reader_->take_next_sample(&out.cdr, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      out.source_timestamp_ns = info.source_timestamp.to_ns();
      out.reception_ns = tr::wallClockNs();
      return true;
    }
    return false;
  }
  bool waitForData(tr::Nanoseconds timeout) override {
    if (reader_->get_unread_count() > 0) return true;
    return reader_->wait_for_unread_message(duration(timeout));
  }
  std::int32_t matched() const override {
    fdds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return s.current_count;
  }

 private:
  fdds::Subscriber* subscriber_;
  fdds::DataReader* reader_;
};

class Participant final : public SerializedParticipant {
 public:
  explicit Participant(const tr::ParticipantOptions& options)
      : factory_(fdds::DomainParticipantFactory::get_shared_instance()) {
    if (options.domain_id < 0 || options.domain_id > 232)
      throw std::runtime_error("Fast DDS: domain id must be 0..232, got " + std::to_string(options.domain_id));
    fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
    if (!options.name.empty()) qos.name(options.name);
    qos.wire_protocol().builtin.discovery_config.initial_announcements.count = options.fastdds_initial_announcements;
    const bool unicast = !options.peers.empty();
    // As the transport does (common/src/transport/fastdds/participant.cpp): UDP only unless shared memory is on.
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    if (options.loopback_only) udp->interfaceWhiteList.emplace_back("127.0.0.1");
    if (!options.interface_address.empty()) {
      udp->interfaceWhiteList.emplace_back(options.interface_address);
      if (unicast) udp->interfaceWhiteList.emplace_back("127.0.0.1");
    }
    udp->maxInitialPeersRange = static_cast<std::uint32_t>(tr::kMaxParticipantsPerHost);
    qos.transport().user_transports.push_back(udp);
    if (options.fastdds_shared_memory)
      qos.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
    if (unicast) {
      auto& builtin = qos.wire_protocol().builtin;
      for (const std::string& peer : options.peers) {
        eprosima::fastrtps::rtps::Locator_t locator;
        eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, peer);
        builtin.initialPeersList.push_back(locator);
      }
      eprosima::fastrtps::rtps::Locator_t listen;
      eprosima::fastrtps::rtps::IPLocator::setIPv4(
          listen, options.interface_address.empty() ? "0.0.0.0" : options.interface_address);
      listen.port = 0;
      builtin.metatrafficUnicastLocatorList.push_back(listen);
      builtin.metatrafficMulticastLocatorList.clear();
    }
    participant_ = factory_->create_participant(static_cast<fdds::DomainId_t>(options.domain_id), qos);
    if (!participant_)
      throw std::runtime_error("Fast DDS (domain " + std::to_string(options.domain_id) + "): create_participant failed");
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) throw std::runtime_error("Fast DDS: create_publisher/subscriber failed");
  }
  ~Participant() override {
    participant_->delete_contained_entities();
    factory_->delete_participant(participant_);
  }
  std::string_view backend() const override { return "fastdds"; }

  std::unique_ptr<SerializedWriter> createWriter(const std::string& topic, const std::string& type_name,
                                                 const tr::QosProfile& qos) override {
    fdds::Topic* t = topicFor(topic, type_name);
    fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
    applyCommon(q, qos);
    if (qos.liveliness_lease.count() > 0) q.liveliness().announcement_period = duration(qos.liveliness_lease / 3);
    fdds::DataWriter* writer = publisher_->create_datawriter(t, q, nullptr, fdds::StatusMask::none());
    if (!writer) throw std::runtime_error("Fast DDS: create_datawriter failed on " + topic + " (" + type_name + ")");
    return std::make_unique<Writer>(publisher_, writer);
  }
  std::unique_ptr<SerializedReader> createReader(const std::string& topic, const std::string& type_name,
                                                 const tr::QosProfile& qos) override {
    fdds::Topic* t = topicFor(topic, type_name);
    fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
    applyCommon(q, qos);
    fdds::DataReader* reader = subscriber_->create_datareader(t, q, nullptr, fdds::StatusMask::none());
    if (!reader) throw std::runtime_error("Fast DDS: create_datareader failed on " + topic + " (" + type_name + ")");
    return std::make_unique<Reader>(subscriber_, reader);
  }

 private:
  fdds::Topic* topicFor(const std::string& topic, const std::string& type_name) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = topics_.find(topic); it != topics_.end()) {
      if (it->second->get_type_name() != type_name)
        throw std::runtime_error("Fast DDS: topic " + topic + " already has type " + it->second->get_type_name() +
                                 ", not " + type_name);
      return it->second;
    }
    if (participant_->find_type(type_name).empty()) {
      fdds::TypeSupport type(new SerializedType(type_name));
      if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK)
        throw std::runtime_error("Fast DDS: register_type failed for " + type_name);
    }
    fdds::Topic* t = participant_->create_topic(topic, type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!t) throw std::runtime_error("Fast DDS: create_topic failed for " + topic + " (" + type_name + ")");
    topics_[topic] = t;
    return t;
  }

  std::shared_ptr<fdds::DomainParticipantFactory> factory_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, fdds::Topic*> topics_;
};

}  // namespace

std::unique_ptr<SerializedParticipant> makeFastDdsSerializedParticipant(const tr::ParticipantOptions& options) {
  return std::make_unique<Participant>(options);
}

}  // namespace rmc::raw_dds
