// QosProfile -> Fast DDS DataWriterQos / DataReaderQos. Every policy the profile describes is set explicitly on
// both sides: Fast DDS's defaults differ from Cyclone's (writer TRANSIENT_LOCAL, reader BEST_EFFORT), so
// nothing may be left at a vendor default.
#pragma once

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <string>

#include "rmc/transport/transport.hpp"

namespace rmc::transport::fastdds {

// 0 (or negative) = infinite: the profile's convention for deadline and liveliness lease.
eprosima::fastrtps::Duration_t durationOrInfinite(Nanoseconds duration);
// Literal duration, 0 = zero (max_blocking, waits).
eprosima::fastrtps::Duration_t durationOf(Nanoseconds duration);

// Throws std::runtime_error naming `topic_name` and the field if the profile cannot be expressed.
eprosima::fastdds::dds::DataWriterQos makeWriterQos(const QosProfile& profile, bool data_sharing,
                                                    const std::string& topic_name);
eprosima::fastdds::dds::DataReaderQos makeReaderQos(const QosProfile& profile, bool data_sharing,
                                                    const std::string& topic_name);

// One line for error messages: "reliable transient_local keep_last(1) deadline 2000000 ns lease ...".
std::string describeProfile(const QosProfile& profile);

// "reliability", "deadline", ... for incompatible-QoS logs.
const char* qosPolicyName(std::uint32_t policy_id);

}  // namespace rmc::transport::fastdds
