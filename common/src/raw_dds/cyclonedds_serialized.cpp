// Cyclone DDS 0.10 backend of the serialized-sample endpoints (rmc/raw_dds/raw_dds.hpp).
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "../transport/cyclonedds/log_sink.hpp"
#include "rmc_cyclone/rmc_msgs.h"
#include "ros2_cyclone/ros2_msgs.h"
#include "serialized_backends.hpp"

namespace rmc::raw_dds {
namespace {

constexpr std::uint32_t kXcdr1 = 1;   // CDR_ENC_VERSION_1 (dds/ddsi/q_protocol.h)

struct KnownType {
  const char* name;
  const dds_topic_descriptor_t* descriptor;
};
const KnownType kKnownTypes[] = {
    {"rmc::msg::JointState", &rmc_msg_JointState_desc},
    {"rmc::msg::Setpoint", &rmc_msg_Setpoint_desc},
    {"rmc::msg::Estimate", &rmc_msg_Estimate_desc},
    {"rmc::msg::TorqueCommand", &rmc_msg_TorqueCommand_desc},
    {"rmc::msg::Goal", &rmc_msg_Goal_desc},
    {"rmc::msg::ServiceStatus", &rmc_msg_ServiceStatus_desc},
    {"rmc::msg::SafetyEvent", &rmc_msg_SafetyEvent_desc},
    {"rmc::msg::SafetyRequest", &rmc_msg_SafetyRequest_desc},
    {"rmc::msg::Diagnostics", &rmc_msg_Diagnostics_desc},
    {"rmc::msg::ParameterRequest", &rmc_msg_ParameterRequest_desc},
    {"rmc::msg::ParameterReply", &rmc_msg_ParameterReply_desc},
    {"sensor_msgs::msg::dds_::JointState_", &sensor_msgs_msg_dds__JointState__desc},
    {"diagnostic_msgs::msg::dds_::DiagnosticArray_", &diagnostic_msgs_msg_dds__DiagnosticArray__desc},
    {"trajectory_msgs::msg::dds_::JointTrajectory_", &trajectory_msgs_msg_dds__JointTrajectory__desc},
};

const dds_topic_descriptor_t* descriptorOf(const std::string& type_name) {
  for (const KnownType& t : kKnownTypes)
    if (type_name == t.name) return t.descriptor;
  return nullptr;
}

std::string error(dds_return_t rc) { return std::string(dds_strretcode(rc)) + " (" + std::to_string(rc) + ")"; }

constexpr const char* kLoopbackConfig =
    "<CycloneDDS><Domain Id=\"any\"><General><Interfaces>"
    "<NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces></General></Domain></CycloneDDS>";

// The same configurations as the transport's Cyclone backend (common/src/transport/cyclonedds/participant.cpp),
// so whichever participant of a process creates the domain, it is configured alike.
std::string configFor(const tr::ParticipantOptions& options) {
  if (!options.cyclonedds_config.empty()) return options.cyclonedds_config;
  if (options.peers.empty() && options.interface_address.empty()) return options.loopback_only ? kLoopbackConfig : "";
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
           std::to_string(tr::kMaxParticipantsPerHost - 1) + "</MaxAutoParticipantIndex><Peers>";
    for (const std::string& peer : options.peers) xml += "<Peer address=\"" + peer + "\"/>";
    xml += "</Peers></Discovery>";
  }
  return xml + "</Domain></CycloneDDS>";
}

dds_duration_t duration(tr::Nanoseconds ns) { return ns.count() <= 0 ? DDS_INFINITY : ns.count(); }

struct QosDeleter {
  void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
};

std::unique_ptr<dds_qos_t, QosDeleter> makeQos(const tr::QosProfile& p) {
  std::unique_ptr<dds_qos_t, QosDeleter> q(dds_create_qos());
  dds_qset_reliability(q.get(), p.reliability == tr::Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                            : DDS_RELIABILITY_BEST_EFFORT,
                       duration(p.max_blocking));
  dds_qset_durability(q.get(), p.durability == tr::Durability::kTransientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                               : DDS_DURABILITY_VOLATILE);
  if (p.history == tr::History::kKeepAll) {
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
    dds_qset_resource_limits(q.get(), p.max_samples, DDS_LENGTH_UNLIMITED, p.max_samples);
  } else {
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, std::max(p.depth, 1));
  }
  dds_qset_deadline(q.get(), duration(p.deadline));
  dds_qset_liveliness(q.get(), DDS_LIVELINESS_AUTOMATIC, duration(p.liveliness_lease));
  dds_qset_ownership(q.get(), DDS_OWNERSHIP_SHARED);
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q.get(), 1, xcdr1);
  return q;
}

class Writer final : public SerializedWriter {
 public:
  Writer(dds_entity_t writer, const dds_topic_descriptor_t* descriptor)
      : writer_(writer), descriptor_(descriptor), sample_(descriptor->m_size + 16, 0) {}
  ~Writer() override { dds_delete(writer_); }
  bool write(const std::uint8_t* cdr, std::size_t size) override {
    if (size < 4 || size > (1u << 24) || cdr[0] != 0x00 || cdr[1] > 0x01) return false;
    const bool byte_swap = cdr[1] == 0x00;   // big endian on this little-endian machine
    scratch_.assign(cdr + 4, cdr + size);
    const auto n = static_cast<std::uint32_t>(scratch_.size());
    std::uint32_t offset = 0;
    // Checks every length against the buffer and the type (and swaps to native order): never read garbage.
    if (!dds_stream_normalize_data(reinterpret_cast<char*>(scratch_.data()), &offset, n, byte_swap, kXcdr1,
                                   descriptor_->m_ops))
      return false;
    dds_istream_t in;
    dds_istream_init(&in, n, scratch_.data(), kXcdr1);
    std::memset(sample_.data(), 0, sample_.size());
    dds_stream_read(&in, reinterpret_cast<char*>(sample_.data()), descriptor_->m_ops);
    dds_istream_fini(&in);
    const dds_return_t rc = dds_write(writer_, sample_.data());
    dds_stream_free_sample(sample_.data(), descriptor_->m_ops);
    return rc == DDS_RETCODE_OK;
  }
  std::int32_t matched() const override {
    dds_publication_matched_status_t s{};
    dds_get_publication_matched_status(writer_, &s);
    return static_cast<std::int32_t>(s.current_count);
  }
  bool waitForAcknowledgments(tr::Nanoseconds timeout) override {
    return dds_wait_for_acks(writer_, duration(timeout)) == DDS_RETCODE_OK;
  }

 private:
  dds_entity_t writer_;
  const dds_topic_descriptor_t* descriptor_;
  std::vector<std::uint8_t> scratch_;
  std::vector<std::uint8_t> sample_;   // one C sample of the type (descriptor m_size), zeroed before each read
};

class Reader final : public SerializedReader {
 public:
  explicit Reader(dds_entity_t reader) : reader_(reader) {
    waitset_ = dds_create_waitset(dds_get_participant(reader));
    condition_ = dds_create_readcondition(reader, DDS_ANY_STATE);
    dds_waitset_attach(waitset_, condition_, 0);
  }
  ~Reader() override {
    dds_delete(waitset_);
    dds_delete(condition_);
    dds_delete(reader_);
  }
  bool take(SerializedSample& out) override {
    for (;;) {
      struct ddsi_serdata* data = nullptr;
      dds_sample_info_t info{};
      if (dds_takecdr(reader_, &data, 1, &info, DDS_ANY_STATE) <= 0) return false;
      if (!info.valid_data) {
        ddsi_serdata_unref(data);
        continue;
      }
      const std::uint32_t size = ddsi_serdata_size(data);
      out.cdr.resize(size);
      ddsi_serdata_to_ser(data, 0, size, out.cdr.data());
      ddsi_serdata_unref(data);
      out.source_timestamp_ns = info.source_timestamp;
      out.reception_ns = tr::wallClockNs();
      return true;
    }
  }
  bool waitForData(tr::Nanoseconds timeout) override {
    return dds_waitset_wait(waitset_, nullptr, 0, duration(timeout)) > 0;
  }
  std::int32_t matched() const override {
    dds_subscription_matched_status_t s{};
    dds_get_subscription_matched_status(reader_, &s);
    return static_cast<std::int32_t>(s.current_count);
  }

 private:
  dds_entity_t reader_;
  dds_entity_t waitset_ = 0, condition_ = 0;
};

class Participant final : public SerializedParticipant {
 public:
  explicit Participant(const tr::ParticipantOptions& options) {
    if (options.domain_id < 0 || options.domain_id > 232)
      throw std::runtime_error("Cyclone DDS: domain id must be 0..232, got " + std::to_string(options.domain_id));
    rmc::transport::cyclonedds::sendCycloneLogToStderr();   // the vendor's log lines: stderr, rate limited
    const std::string config = configFor(options);
    if (!config.empty()) {
      dds_entity_t domain = dds_create_domain(static_cast<dds_domainid_t>(options.domain_id), config.c_str());
      for (int attempt = 1; attempt < 5 && domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET; ++attempt) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20 * attempt));
        domain = dds_create_domain(static_cast<dds_domainid_t>(options.domain_id), config.c_str());
      }
      // PRECONDITION_NOT_MET: the domain exists in this process already (the transport's participant made it
      // from the same options), and is shared.
      if (domain < 0 && domain != DDS_RETCODE_PRECONDITION_NOT_MET)
        throw std::runtime_error("Cyclone DDS (domain " + std::to_string(options.domain_id) +
                                 "): dds_create_domain failed: " + error(domain));
    }
    dds_qos_t* qos = dds_create_qos();
    if (!options.name.empty()) dds_qset_entity_name(qos, options.name.c_str());
    participant_ = dds_create_participant(static_cast<dds_domainid_t>(options.domain_id), qos, nullptr);
    dds_delete_qos(qos);
    if (participant_ < 0)
      throw std::runtime_error("Cyclone DDS (domain " + std::to_string(options.domain_id) +
                               "): dds_create_participant failed: " + error(participant_));
  }
  ~Participant() override { dds_delete(participant_); }
  std::string_view backend() const override { return "cyclonedds"; }

  std::unique_ptr<SerializedWriter> createWriter(const std::string& topic, const std::string& type_name,
                                                 const tr::QosProfile& qos) override {
    const dds_topic_descriptor_t* descriptor = nullptr;
    const dds_entity_t t = topicFor(topic, type_name, descriptor);
    auto q = makeQos(qos);
    const dds_entity_t writer = dds_create_writer(participant_, t, q.get(), nullptr);
    if (writer < 0)
      throw std::runtime_error("Cyclone DDS: dds_create_writer failed on " + topic + ": " + error(writer));
    return std::make_unique<Writer>(writer, descriptor);
  }
  std::unique_ptr<SerializedReader> createReader(const std::string& topic, const std::string& type_name,
                                                 const tr::QosProfile& qos) override {
    const dds_topic_descriptor_t* descriptor = nullptr;
    const dds_entity_t t = topicFor(topic, type_name, descriptor);
    auto q = makeQos(qos);
    const dds_entity_t reader = dds_create_reader(participant_, t, q.get(), nullptr);
    if (reader < 0)
      throw std::runtime_error("Cyclone DDS: dds_create_reader failed on " + topic + ": " + error(reader));
    return std::make_unique<Reader>(reader);
  }

 private:
  dds_entity_t topicFor(const std::string& topic, const std::string& type_name, const dds_topic_descriptor_t*& d) {
    d = descriptorOf(type_name);
    if (!d) {
      std::string known;
      for (const KnownType& k : kKnownTypes) known += std::string(known.empty() ? "" : ", ") + k.name;
      throw std::runtime_error("Cyclone DDS: topic " + topic + ": type " + type_name +
                               " is unknown here (Cyclone needs the generated type; known: " + known +
                               "); use --dds fastdds for other types");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = topics_.find(topic); it != topics_.end()) return it->second;
    const dds_entity_t t = dds_create_topic(participant_, d, topic.c_str(), nullptr, nullptr);
    if (t < 0) throw std::runtime_error("Cyclone DDS: dds_create_topic failed on " + topic + ": " + error(t));
    topics_[topic] = t;
    return t;
  }

  dds_entity_t participant_ = 0;
  std::mutex mutex_;
  std::map<std::string, dds_entity_t> topics_;
};

}  // namespace

std::unique_ptr<SerializedParticipant> makeCycloneDdsSerializedParticipant(const tr::ParticipantOptions& options) {
  return std::make_unique<Participant>(options);
}

std::vector<std::string> cycloneTypeNames() {
  std::vector<std::string> names;
  for (const KnownType& t : kKnownTypes) names.emplace_back(t.name);
  return names;
}

}  // namespace rmc::raw_dds
