#include "rmc/ros2/schemas.hpp"

#include <type_traits>

#include "rmc/ros2/messages.hpp"
#include "rmc/ros2/rmc_cdr.hpp"

namespace rmc::ros2 {
namespace {

namespace tr = rmc::transport;

template <class T>
std::string rosFieldType() {
  if constexpr (detail::IsBoundedString<T>::value) return "string<=" + std::to_string(T::kCapacity);
  else if constexpr (detail::IsBoundedVector<T>::value) return "float64[<=" + std::to_string(T::kCapacity) + "]";
  else if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8";
  else if constexpr (std::is_same_v<T, std::uint16_t>) return "uint16";
  else if constexpr (std::is_same_v<T, std::int16_t>) return "int16";
  else if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32";
  else if constexpr (std::is_same_v<T, std::int32_t>) return "int32";
  else if constexpr (std::is_same_v<T, std::uint64_t>) return "uint64";
  else if constexpr (std::is_same_v<T, std::int64_t>) return "int64";
  else if constexpr (std::is_same_v<T, double>) return "float64";
  else static_assert(sizeof(T) == 0, "field type without a ros2msg mapping");
}

template <class Message>
std::string rmcMessageText() {
  Message m{};
  std::string text = "# rmc message (idl/rmc_msgs.idl), plain CDR\n";
  forEachField(m, [&](const char* name, const auto& v) {
    text += rosFieldType<std::decay_t<decltype(v)>>() + " " + name + "\n";
  });
  return text;
}

MessageSchema makeRmcSchema(tr::TopicId topic) {
  MessageSchema s;
  s.dds_type = tr::typeName(topic);   // "rmc::msg::JointState"
  const std::string short_name = s.dds_type.substr(s.dds_type.rfind(':') + 1);
  s.name = "rmc/msg/" + short_name;
  s.encoding = "ros2msg";
  switch (topic) {
    case tr::TopicId::kJointState: s.text = rmcMessageText<tr::JointState>(); break;
    case tr::TopicId::kSetpoint: s.text = rmcMessageText<tr::Setpoint>(); break;
    case tr::TopicId::kEstimate: s.text = rmcMessageText<tr::Estimate>(); break;
    case tr::TopicId::kTorqueCommand: s.text = rmcMessageText<tr::TorqueCommand>(); break;
    case tr::TopicId::kGoal: s.text = rmcMessageText<tr::Goal>(); break;
    case tr::TopicId::kStatus: s.text = rmcMessageText<tr::ServiceStatus>(); break;
    case tr::TopicId::kSafetyEvent: s.text = rmcMessageText<tr::SafetyEvent>(); break;
    case tr::TopicId::kSafetyRequest: s.text = rmcMessageText<tr::SafetyRequest>(); break;
    case tr::TopicId::kDiagnostics: s.text = rmcMessageText<tr::Diagnostics>(); break;
  }
  return s;
}

// The .msg definitions of ROS 2 Humble / Jazzy (common_interfaces, rcl_interfaces), comments left out.
constexpr const char* kSeparator =
    "================================================================================\n";
constexpr const char* kTimeMsg = "int32 sec\nuint32 nanosec\n";
constexpr const char* kHeaderMsg = "builtin_interfaces/Time stamp\nstring frame_id\n";
constexpr const char* kDurationMsg = "int32 sec\nuint32 nanosec\n";

std::string dependency(const char* name, const char* text) {
  return std::string("\n") + kSeparator + "MSG: " + name + "\n" + text;
}

std::vector<MessageSchema> makeAll() {
  std::vector<MessageSchema> all;
  for (tr::TopicId topic : tr::kAllTopics) all.push_back(makeRmcSchema(topic));
  const std::string header_deps =
      dependency("std_msgs/Header", kHeaderMsg) + dependency("builtin_interfaces/Time", kTimeMsg);
  all.push_back({kJointStateType.dds_name, kJointStateType.ros_name, "ros2msg",
                 "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n" +
                     header_deps});
  all.push_back({kDiagnosticArrayType.dds_name, kDiagnosticArrayType.ros_name, "ros2msg",
                 "std_msgs/Header header\nDiagnosticStatus[] status\n" + header_deps +
                     dependency("diagnostic_msgs/DiagnosticStatus",
                                "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\nbyte level\nstring name\n"
                                "string message\nstring hardware_id\nKeyValue[] values\n") +
                     dependency("diagnostic_msgs/KeyValue", "string key\nstring value\n")});
  all.push_back({kJointTrajectoryType.dds_name, kJointTrajectoryType.ros_name, "ros2msg",
                 "std_msgs/Header header\nstring[] joint_names\nJointTrajectoryPoint[] points\n" + header_deps +
                     dependency("trajectory_msgs/JointTrajectoryPoint",
                                "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\n"
                                "float64[] effort\nbuiltin_interfaces/Duration time_from_start\n") +
                     dependency("builtin_interfaces/Duration", kDurationMsg)});
  return all;
}

}  // namespace

MessageSchema rmcSchema(tr::TopicId topic) { return makeRmcSchema(topic); }

const std::vector<MessageSchema>& knownSchemas() {
  static const std::vector<MessageSchema> all = makeAll();
  return all;
}

const MessageSchema* findSchemaByDdsType(std::string_view dds_type) {
  for (const MessageSchema& s : knownSchemas())
    if (s.dds_type == dds_type) return &s;
  return nullptr;
}

}  // namespace rmc::ros2
