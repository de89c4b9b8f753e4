// Serialized-sample DDS endpoints: writers and readers that carry a sample as its plain-CDR bytes (with the
// 4-byte encapsulation header, as on the wire) for any topic name and registered type name. This is what the
// ROS 2 mirror (ROS types on "rt/..." topics), `rmc record` (every rmc topic, bytes as the vendor received
// them) and `rmc replay` (bytes back onto the wire) need, and what the typed transport interface
// (rmc/transport/transport.hpp: fixed topic names "rmc/<robot>/<key>", fixed types) does not offer.
//
// Fast DDS 2.9: a TopicDataType under the type's registered name whose (de)serialisation copies the payload.
// Cyclone DDS 0.10: the topic is created with the type's generated descriptor (Cyclone needs it to know the
// type); reads take the received serialized data as is (dds_takecdr); writes check the bytes against the type
// (dds_stream_normalize_data) and write the decoded sample. So Cyclone knows only the types of
// knownCycloneTypes(): rmc's nine and the ROS 2 types of idl/ros2/ros2_msgs.idl.
//
// QoS comes from rmc::transport::QosProfile (reliability, durability, history and depth, resource limits);
// every policy is set explicitly on both vendors (dds-facts.md: Fast's defaults differ). XCDR1 on Cyclone.
// Participant options: domain, name, loopback_only, fastdds_shared_memory, peers, interface_address as in the
// transport (same meaning); DDS Security is not supported here (refused with the reason).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "rmc/transport/transport.hpp"

namespace rmc::raw_dds {

namespace tr = rmc::transport;

struct SerializedSample {
  std::vector<std::uint8_t> cdr;         // encapsulation header + payload
  std::int64_t source_timestamp_ns = 0;  // the writer's clock (CLOCK_REALTIME), 0 if unknown
  std::int64_t reception_ns = 0;         // wallClockNs() when taken
};

class SerializedWriter {
 public:
  virtual ~SerializedWriter() = default;
  // `cdr` must start with the encapsulation header. false on a vendor error or (Cyclone) bytes that are not a
  // valid sample of the type.
  virtual bool write(const std::uint8_t* cdr, std::size_t size) = 0;
  virtual std::int32_t matched() const = 0;
  virtual bool waitForAcknowledgments(tr::Nanoseconds timeout) = 0;
};

class SerializedReader {
 public:
  virtual ~SerializedReader() = default;
  // Non-blocking; skips samples without data (writer gone). false: nothing to take.
  virtual bool take(SerializedSample& out) = 0;
  virtual bool waitForData(tr::Nanoseconds timeout) = 0;
  virtual std::int32_t matched() const = 0;
};

class SerializedParticipant {
 public:
  virtual ~SerializedParticipant() = default;
  virtual std::string_view backend() const = 0;
  // Throws std::runtime_error naming the topic and type on failure (unknown type on Cyclone, vendor error).
  virtual std::unique_ptr<SerializedWriter> createWriter(const std::string& topic, const std::string& type_name,
                                                         const tr::QosProfile& qos) = 0;
  virtual std::unique_ptr<SerializedReader> createReader(const std::string& topic, const std::string& type_name,
                                                         const tr::QosProfile& qos) = 0;
};

// "fastdds" or "cyclonedds". Throws std::invalid_argument on another backend or security options,
// std::runtime_error when the vendor refuses the participant.
std::unique_ptr<SerializedParticipant> makeSerializedParticipant(const tr::ParticipantOptions& options);

// The registered type names Cyclone can carry here (Fast DDS carries any).
std::vector<std::string> knownCycloneTypes();

}  // namespace rmc::raw_dds
