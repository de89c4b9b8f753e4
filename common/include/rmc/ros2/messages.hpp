// The ROS 2 messages rmc-ros2 publishes and reads, as plain C++ structs with their plain-CDR codec (the
// bytes rmw_fastrtps_cpp and rmw_cyclonedds_cpp put on the wire for Humble and Jazzy). Field names are those
// of the .msg files; idl/ros2/ros2_msgs.idl has the same layouts in rosidl's DDS IDL form.
//
// Registered DDS type names ("sensor_msgs::msg::dds_::JointState_") and ROS names ("sensor_msgs/msg/JointState")
// are in kJointStateType etc. Topic names: ROS topic "/panda/joint_states" is DDS topic "rt/panda/joint_states".
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rmc::ros2 {

struct RosType {
  const char* dds_name;   // registered type name on both vendors
  const char* ros_name;   // the ROS 2 type ("pkg/msg/Name"): MCAP schema name, `ros2 topic info` type
};
inline constexpr RosType kJointStateType{"sensor_msgs::msg::dds_::JointState_", "sensor_msgs/msg/JointState"};
inline constexpr RosType kDiagnosticArrayType{"diagnostic_msgs::msg::dds_::DiagnosticArray_",
                                              "diagnostic_msgs/msg/DiagnosticArray"};
inline constexpr RosType kJointTrajectoryType{"trajectory_msgs::msg::dds_::JointTrajectory_",
                                              "trajectory_msgs/msg/JointTrajectory"};

// "/panda/joint_states" or "panda/joint_states" -> "rt/panda/joint_states" (the rmw topic-name mangling).
std::string ddsTopicName(std::string_view ros_topic);

struct Time {   // builtin_interfaces/msg/Time
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};
using Duration = Time;   // builtin_interfaces/msg/Duration: same layout
// ns since the epoch -> Time (floor division: nanosec is always 0..999999999).
Time timeFromNs(std::int64_t ns);
std::int64_t nsFromTime(const Time& t);

struct Header {   // std_msgs/msg/Header
  Time stamp;
  std::string frame_id;
};

struct JointState {   // sensor_msgs/msg/JointState
  Header header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};

struct KeyValue {   // diagnostic_msgs/msg/KeyValue
  std::string key, value;
};
namespace diagnostic_level {
inline constexpr std::uint8_t kOk = 0, kWarn = 1, kError = 2, kStale = 3;
}
struct DiagnosticStatus {   // diagnostic_msgs/msg/DiagnosticStatus
  std::uint8_t level = diagnostic_level::kOk;
  std::string name, message, hardware_id;
  std::vector<KeyValue> values;
};
struct DiagnosticArray {   // diagnostic_msgs/msg/DiagnosticArray
  Header header;
  std::vector<DiagnosticStatus> status;
};

struct JointTrajectoryPoint {   // trajectory_msgs/msg/JointTrajectoryPoint
  std::vector<double> positions, velocities, accelerations, effort;
  Duration time_from_start;
};
struct JointTrajectory {   // trajectory_msgs/msg/JointTrajectory
  Header header;
  std::vector<std::string> joint_names;
  std::vector<JointTrajectoryPoint> points;
};

// Encoders: clear `out` and write header + fields. With `out` reserved large enough they do not allocate.
void encode(const JointState& m, std::vector<std::uint8_t>& out);
void encode(const DiagnosticArray& m, std::vector<std::uint8_t>& out);
void encode(const JointTrajectory& m, std::vector<std::uint8_t>& out);
// The mirror's per-sample encoder: a JointState from arrays (n joints each; velocity or effort may be null =
// empty sequence) without building the struct.
void encodeJointState(const Time& stamp, std::string_view frame_id, const std::vector<std::string>& names,
                      const double* position, const double* velocity, const double* effort, std::size_t n,
                      std::vector<std::uint8_t>& out);

// Decoders: false (with the reason in `why`, naming the field and the offset) on malformed input; never read
// past `bytes`, never allocate more than the input can describe.
bool decode(std::span<const std::uint8_t> bytes, JointState& m, std::string* why = nullptr);
bool decode(std::span<const std::uint8_t> bytes, DiagnosticArray& m, std::string* why = nullptr);
bool decode(std::span<const std::uint8_t> bytes, JointTrajectory& m, std::string* why = nullptr);

}  // namespace rmc::ros2
