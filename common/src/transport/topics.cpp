#include <string>

#include "rmc/transport/transport.hpp"

namespace rmc::transport {

namespace {
struct TopicInfo {
  const char* key;
  const char* type;
};
constexpr TopicInfo kTopicInfo[kTopicCount] = {
    {"joint_state", "rmc::msg::JointState"},   {"setpoint", "rmc::msg::Setpoint"},
    {"estimate", "rmc::msg::Estimate"},        {"torque_command", "rmc::msg::TorqueCommand"},
    {"goal", "rmc::msg::Goal"},                {"status", "rmc::msg::ServiceStatus"},
    {"safety_event", "rmc::msg::SafetyEvent"}, {"safety_request", "rmc::msg::SafetyRequest"},
    {"diagnostics", "rmc::msg::Diagnostics"},  {"parameter_request", "rmc::msg::ParameterRequest"},
    {"parameter_reply", "rmc::msg::ParameterReply"}};
}  // namespace

const char* topicKey(TopicId topic) { return kTopicInfo[static_cast<std::size_t>(topic)].key; }
const char* typeName(TopicId topic) { return kTopicInfo[static_cast<std::size_t>(topic)].type; }

bool parseTopicKey(std::string_view key, TopicId& topic) {
  for (TopicId id : kAllTopics) {
    if (key == topicKey(id)) {
      topic = id;
      return true;
    }
  }
  return false;
}

std::string topicName(std::string_view robot, TopicId topic) {
  return "rmc/" + std::string(robot) + "/" + topicKey(topic);
}

std::string checkName(std::string_view what, std::string_view name) {
  if (name.empty() || name.size() > 64)
    return std::string(what) + ": expected 1..64 characters of [A-Za-z0-9_-], got \"" + std::string(name) + "\"";
  for (char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok)
      return std::string(what) + ": expected only [A-Za-z0-9_-], got \"" + std::string(name) + "\"";
  }
  return {};
}

}  // namespace rmc::transport
