// QosProfile -> dds_qos_t for Cyclone DDS readers and writers. Every policy is set explicitly, so nothing
// depends on vendor defaults (which differ between Fast DDS and Cyclone DDS).
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>

#include <dds/dds.h>

#include "rmc/transport/transport.hpp"

namespace rmc::transport::cyclonedds {

struct QosDeleter {
  void operator()(dds_qos_t* qos) const { dds_delete_qos(qos); }
};
using QosPointer = std::unique_ptr<dds_qos_t, QosDeleter>;

enum class EndpointKind : std::uint8_t { kReader, kWriter };

// Throws std::runtime_error naming the topic when the profile is inconsistent (depth < 1 for keep last,
// max_samples < 1 for keep all, negative durations). The ownership strength is set on writers only.
QosPointer makeEndpointQos(const QosProfile& profile, EndpointKind kind, std::string_view topic_name);

// "RELIABILITY", "DEADLINE", ... for a DDS_*_QOS_POLICY_ID (incompatible-QoS logs); "UNKNOWN" otherwise.
const char* policyName(std::uint32_t policy_id);

}  // namespace rmc::transport::cyclonedds
