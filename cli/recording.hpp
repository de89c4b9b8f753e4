// What `rmc record`, `rmc replay` and `rmc view` share: the recordable topics with their types and reader QoS,
// the channel metadata of a recording, and the run record of a recording (record_command.cpp).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "operator_transport.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::cli {

struct RecordedTopic {
  std::string key;          // "joint_state", ..., "ros2_joint_states"
  std::string dds_topic;    // "rmc/panda/joint_state", "rt/panda/joint_states"
  std::string mcap_topic;   // the channel's topic: the DDS name for rmc topics, the ROS name for ROS topics
  std::string dds_type;     // registered type name
  rmc::transport::QosProfile qos;   // the recorder's reader QoS
};

// rmc's nine topics of `robot` and the five of the ROS 2 mirror.
std::vector<RecordedTopic> recordableTopics(const std::string& robot, bool lockstep);
// Keeps the topics named in `wanted` (keys or full names; empty: all). "" or the error naming the entry.
std::string selectTopics(const std::vector<std::string>& wanted, std::vector<RecordedTopic>& topics);
// dds_topic, dds_type, reliability, durability: what `rmc replay` needs to put a channel back on DDS.
std::map<std::string, std::string> channelMetadata(const RecordedTopic& topic);
// The resolved transport options of the operator flags (RMC_DDS, RMC_DDS_DOMAIN, RMC_DDS_LOOPBACK), without
// creating a participant; Fast DDS without shared memory (as the services run by default).
rmc::transport::ParticipantOptions operatorParticipantOptions(const OperatorTransportOptions& options,
                                                              const std::string& name, const std::string& enclave);
// The run record (rows of rmc sim) of a recording's first bridge session; throws std::runtime_error naming the
// file. `robot` empty: the first robot seen.
rmc::sim::RunRecord runRecordFromMcap(const std::string& path, std::string robot);

}  // namespace rmc::cli
