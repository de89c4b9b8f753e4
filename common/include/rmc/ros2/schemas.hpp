// Message schemas for MCAP (schema encoding "ros2msg": the .msg text of the type followed by the .msg text of
// every type it uses, each after a line of 80 '=' and "MSG: pkg/Name", exactly as `ros2 bag record` writes
// them), so Foxglove, `ros2 bag` and the `mcap` tools decode the CDR payloads.
//
// rmc's own types get a ros2msg schema too ("rmc/msg/JointState"), generated from the field lists of
// rmc/transport/messages.hpp (the same lists the vendors' conversions use): bounded strings as string<=N,
// bounded sequences as float64[<=N], which have the same CDR bytes as the IDL's string<N> / sequence<double, N>.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "rmc/transport/transport.hpp"

namespace rmc::ros2 {

struct MessageSchema {
  std::string dds_type;   // registered DDS type name: "rmc::msg::JointState", "sensor_msgs::msg::dds_::JointState_"
  std::string name;       // MCAP schema name, the ROS type: "rmc/msg/JointState", "sensor_msgs/msg/JointState"
  std::string encoding;   // "ros2msg"
  std::string text;       // the schema data
};

// The schema of an rmc topic's type.
MessageSchema rmcSchema(rmc::transport::TopicId topic);
// Every type rmc records: the nine rmc types and the ROS 2 types of the mirror.
const std::vector<MessageSchema>& knownSchemas();
// By registered DDS type name; nullptr if unknown.
const MessageSchema* findSchemaByDdsType(std::string_view dds_type);

}  // namespace rmc::ros2
