// The ROS 2 codec (rmc/ros2/messages.hpp) against both vendors' generated code for idl/ros2/ros2_msgs.idl:
// the bytes rmc-ros2 writes equal the bytes fastddsgen's and idlc's serialisers produce for the same message,
// and both vendors decode them back field for field. No DDS participant: the serialisers are called directly.
// Fast DDS headers before Cyclone's: Cyclone's ddsi headers #define PID_* names that Fast DDS uses as enumerators.
#include "ros2_fastdds/ros2_msgsPubSubTypes.h"
// clang-format off
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
// clang-format on
#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "rmc/ros2/cdr.hpp"
#include "rmc/ros2/messages.hpp"
#include "ros2_cyclone/ros2_msgs.h"

namespace {

namespace ros2 = rmc::ros2;
namespace fs = sensor_msgs::msg::dds_;
namespace fd = diagnostic_msgs::msg::dds_;
namespace ft = trajectory_msgs::msg::dds_;

template <class PubSubType, class T>
std::vector<std::uint8_t> fastBytes(T& sample) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

template <class PubSubType, class T>
void fastDecode(const std::vector<std::uint8_t>& bytes, T& sample) {
  PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(bytes.size()));
  std::memcpy(payload.data, bytes.data(), bytes.size());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  ASSERT_TRUE(type.deserialize(&payload, &sample));
}

std::vector<std::uint8_t> cycloneBytes(const void* sample, const dds_topic_descriptor_t& desc) {
  dds_ostream_t os;
  dds_ostream_init(&os, 0, 1);
  dds_stream_write(&os, static_cast<const char*>(sample), desc.m_ops);
  std::vector<std::uint8_t> bytes(4 + os.m_index);
  std::memcpy(bytes.data(), ros2::kCdrLittleEndianHeader, 4);
  if (os.m_index) std::memcpy(bytes.data() + 4, os.m_buffer, os.m_index);
  dds_ostream_fini(&os);
  return bytes;
}

// Decodes with Cyclone into a zeroed C sample (caller frees with dds_stream_free_sample).
void cycloneDecode(const std::vector<std::uint8_t>& bytes, void* sample, const dds_topic_descriptor_t& desc) {
  std::vector<std::uint8_t> body(bytes.begin() + 4, bytes.end());
  std::uint32_t off = 0;
  ASSERT_NE(dds_stream_normalize_data(reinterpret_cast<char*>(body.data()), &off, static_cast<std::uint32_t>(body.size()),
                                      false, 1, desc.m_ops),
            nullptr);
  dds_istream_t is;
  dds_istream_init(&is, static_cast<std::uint32_t>(body.size()), body.data(), 1);
  dds_stream_read(&is, static_cast<char*>(sample), desc.m_ops);
  dds_istream_fini(&is);
}

ros2::JointState pandaState(std::mt19937& rng, std::size_t n) {
  std::uniform_real_distribution<double> u(-3, 3);
  ros2::JointState m;
  m.header.stamp = ros2::timeFromNs(1'797'106'032'338'529'751);
  m.header.frame_id = n % 2 ? "panda_link0" : "";
  for (std::size_t i = 0; i < n; ++i) {
    m.name.push_back("panda_joint" + std::to_string(i + 1));
    m.position.push_back(u(rng));
    m.velocity.push_back(u(rng));
    m.effort.push_back(u(rng));
  }
  return m;
}

TEST(Ros2Codec, TypeNamesAreRosidlsOnBothVendors) {
  EXPECT_EQ(fs::JointState_PubSubType().getName(), std::string(ros2::kJointStateType.dds_name));
  EXPECT_STREQ(sensor_msgs_msg_dds__JointState__desc.m_typename, ros2::kJointStateType.dds_name);
  EXPECT_EQ(fd::DiagnosticArray_PubSubType().getName(), std::string(ros2::kDiagnosticArrayType.dds_name));
  EXPECT_STREQ(diagnostic_msgs_msg_dds__DiagnosticArray__desc.m_typename, ros2::kDiagnosticArrayType.dds_name);
  EXPECT_EQ(ft::JointTrajectory_PubSubType().getName(), std::string(ros2::kJointTrajectoryType.dds_name));
  EXPECT_STREQ(trajectory_msgs_msg_dds__JointTrajectory__desc.m_typename, ros2::kJointTrajectoryType.dds_name);
  EXPECT_EQ(ros2::ddsTopicName("/panda/joint_states"), "rt/panda/joint_states");
  EXPECT_EQ(ros2::ddsTopicName("diagnostics"), "rt/diagnostics");
}

TEST(Ros2Codec, TimeFromNsFloorsNegativeTimes) {
  EXPECT_EQ(ros2::timeFromNs(1'500'000'001).sec, 1);
  EXPECT_EQ(ros2::timeFromNs(1'500'000'001).nanosec, 500'000'001u);
  EXPECT_EQ(ros2::timeFromNs(-1).sec, -1);
  EXPECT_EQ(ros2::timeFromNs(-1).nanosec, 999'999'999u);
  EXPECT_EQ(ros2::nsFromTime(ros2::timeFromNs(-123456789012)), -123456789012);
}

TEST(Ros2Codec, JointStateBytesEqualBothVendorsEncoders) {
  std::mt19937 rng(15);
  for (std::size_t n : {0u, 1u, 2u, 7u, 16u}) {
    SCOPED_TRACE("joints " + std::to_string(n));
    const ros2::JointState m = pandaState(rng, n);
    std::vector<std::uint8_t> ours;
    ros2::encode(m, ours);
    // The mirror's direct encoder gives the same bytes.
    std::vector<std::uint8_t> direct;
    ros2::encodeJointState(m.header.stamp, m.header.frame_id, m.name, m.position.data(), m.velocity.data(),
                           m.effort.data(), n, direct);
    EXPECT_EQ(direct, ours);

    fs::JointState_ fast;
    fast.header_().stamp_().sec_(m.header.stamp.sec);
    fast.header_().stamp_().nanosec_(m.header.stamp.nanosec);
    fast.header_().frame_id_(m.header.frame_id);
    fast.name_(m.name);
    fast.position_(m.position);
    fast.velocity_(m.velocity);
    fast.effort_(m.effort);
    EXPECT_EQ(fastBytes<fs::JointState_PubSubType>(fast), ours);

    sensor_msgs_msg_dds__JointState_ c{};
    c.header_.stamp_.sec_ = m.header.stamp.sec;
    c.header_.stamp_.nanosec_ = m.header.stamp.nanosec;
    c.header_.frame_id_ = const_cast<char*>(m.header.frame_id.c_str());
    std::vector<char*> names;
    for (const std::string& s : m.name) names.push_back(const_cast<char*>(s.c_str()));
    c.name_._buffer = names.data();
    c.name_._length = c.name_._maximum = static_cast<std::uint32_t>(n);
    auto bind = [&](auto& seq, const std::vector<double>& v) {
      seq._buffer = const_cast<double*>(v.data());
      seq._length = seq._maximum = static_cast<std::uint32_t>(v.size());
    };
    bind(c.position_, m.position);
    bind(c.velocity_, m.velocity);
    bind(c.effort_, m.effort);
    EXPECT_EQ(cycloneBytes(&c, sensor_msgs_msg_dds__JointState__desc), ours);

    // Both vendors decode our bytes to the same message.
    fs::JointState_ fast_back;
    fastDecode<fs::JointState_PubSubType>(ours, fast_back);
    EXPECT_EQ(fast_back.name_(), m.name);
    EXPECT_EQ(fast_back.position_(), m.position);
    EXPECT_EQ(fast_back.effort_(), m.effort);
    EXPECT_EQ(fast_back.header_().stamp_().nanosec_(), m.header.stamp.nanosec);
    sensor_msgs_msg_dds__JointState_ c_back{};
    cycloneDecode(ours, &c_back, sensor_msgs_msg_dds__JointState__desc);
    ASSERT_EQ(c_back.name_._length, n);
    for (std::size_t i = 0; i < n; ++i) {
      EXPECT_EQ(std::string(c_back.name_._buffer[i]), m.name[i]);
      EXPECT_EQ(c_back.velocity_._buffer[i], m.velocity[i]);
    }
    EXPECT_EQ(std::string(c_back.header_.frame_id_), m.header.frame_id);
    dds_stream_free_sample(&c_back, sensor_msgs_msg_dds__JointState__desc.m_ops);

    ros2::JointState back;
    std::string why;
    ASSERT_TRUE(ros2::decode(ours, back, &why)) << why;
    EXPECT_EQ(back.name, m.name);
    EXPECT_EQ(back.position, m.position);
    EXPECT_EQ(back.velocity, m.velocity);
    EXPECT_EQ(back.effort, m.effort);
    EXPECT_EQ(back.header.frame_id, m.header.frame_id);
  }
}

ros2::DiagnosticArray diagnostics() {
  ros2::DiagnosticArray a;
  a.header.stamp = {12, 345};
  for (int s = 0; s < 3; ++s) {
    ros2::DiagnosticStatus status;
    status.level = static_cast<std::uint8_t>(s);
    status.name = "rmc/panda/service" + std::to_string(s);
    status.message = s == 1 ? "" : "running";
    status.hardware_id = "host-" + std::to_string(s);
    for (int k = 0; k < s + 1; ++k) status.values.push_back({"key" + std::to_string(k), std::string(k, 'v')});
    a.status.push_back(status);
  }
  return a;
}

TEST(Ros2Codec, DiagnosticArrayBytesEqualBothVendorsEncoders) {
  const ros2::DiagnosticArray a = diagnostics();
  std::vector<std::uint8_t> ours;
  ros2::encode(a, ours);

  fd::DiagnosticArray_ fast;
  fast.header_().stamp_().sec_(a.header.stamp.sec);
  fast.header_().stamp_().nanosec_(a.header.stamp.nanosec);
  for (const ros2::DiagnosticStatus& s : a.status) {
    fd::DiagnosticStatus_ f;
    f.level_(s.level);
    f.name_(s.name);
    f.message_(s.message);
    f.hardware_id_(s.hardware_id);
    for (const ros2::KeyValue& kv : s.values) {
      fd::KeyValue_ k;
      k.key_(kv.key);
      k.value_(kv.value);
      f.values_().push_back(k);
    }
    fast.status_().push_back(f);
  }
  EXPECT_EQ(fastBytes<fd::DiagnosticArray_PubSubType>(fast), ours);

  std::vector<diagnostic_msgs_msg_dds__DiagnosticStatus_> statuses(a.status.size());
  std::vector<std::vector<diagnostic_msgs_msg_dds__KeyValue_>> values(a.status.size());
  for (std::size_t i = 0; i < a.status.size(); ++i) {
    const ros2::DiagnosticStatus& s = a.status[i];
    statuses[i] = {};
    statuses[i].level_ = s.level;
    statuses[i].name_ = const_cast<char*>(s.name.c_str());
    statuses[i].message_ = const_cast<char*>(s.message.c_str());
    statuses[i].hardware_id_ = const_cast<char*>(s.hardware_id.c_str());
    for (const ros2::KeyValue& kv : s.values)
      values[i].push_back({const_cast<char*>(kv.key.c_str()), const_cast<char*>(kv.value.c_str())});
    statuses[i].values_._buffer = values[i].data();
    statuses[i].values_._length = statuses[i].values_._maximum = static_cast<std::uint32_t>(values[i].size());
  }
  diagnostic_msgs_msg_dds__DiagnosticArray_ c{};
  c.header_.stamp_.sec_ = a.header.stamp.sec;
  c.header_.stamp_.nanosec_ = a.header.stamp.nanosec;
  c.header_.frame_id_ = const_cast<char*>("");
  c.status_._buffer = statuses.data();
  c.status_._length = c.status_._maximum = static_cast<std::uint32_t>(statuses.size());
  EXPECT_EQ(cycloneBytes(&c, diagnostic_msgs_msg_dds__DiagnosticArray__desc), ours);

  ros2::DiagnosticArray back;
  std::string why;
  ASSERT_TRUE(ros2::decode(ours, back, &why)) << why;
  ASSERT_EQ(back.status.size(), 3u);
  EXPECT_EQ(back.status[2].values[2].value, "vv");
  EXPECT_EQ(back.status[1].level, 1);
  EXPECT_EQ(back.status[1].hardware_id, "host-1");
}

TEST(Ros2Codec, JointTrajectoryFromBothVendorsDecodes) {
  ft::JointTrajectory_ fast;
  fast.header_().stamp_().sec_(3);
  fast.joint_names_({"panda_joint2", "panda_joint1"});
  for (int p = 0; p < 3; ++p) {
    ft::JointTrajectoryPoint_ point;
    point.positions_({0.1 * p, -0.2 * p});
    if (p == 1) point.velocities_({0.5, 0.25});
    point.time_from_start_().sec_(p);
    point.time_from_start_().nanosec_(500'000'000u * static_cast<std::uint32_t>(p % 2));
    fast.points_().push_back(point);
  }
  const std::vector<std::uint8_t> bytes = fastBytes<ft::JointTrajectory_PubSubType>(fast);
  ros2::JointTrajectory m;
  std::string why;
  ASSERT_TRUE(ros2::decode(bytes, m, &why)) << why;
  ASSERT_EQ(m.joint_names, (std::vector<std::string>{"panda_joint2", "panda_joint1"}));
  ASSERT_EQ(m.points.size(), 3u);
  EXPECT_EQ(m.points[2].positions, (std::vector<double>{0.2, -0.4}));
  EXPECT_EQ(m.points[1].velocities, (std::vector<double>{0.5, 0.25}));
  EXPECT_TRUE(m.points[0].velocities.empty());
  EXPECT_EQ(m.points[1].time_from_start.nanosec, 500'000'000u);
  std::vector<std::uint8_t> ours;
  ros2::encode(m, ours);
  EXPECT_EQ(ours, bytes);

  trajectory_msgs_msg_dds__JointTrajectory_ c{};
  cycloneDecode(ours, &c, trajectory_msgs_msg_dds__JointTrajectory__desc);
  EXPECT_EQ(c.points_._length, 3u);
  EXPECT_EQ(cycloneBytes(&c, trajectory_msgs_msg_dds__JointTrajectory__desc), ours);
  dds_stream_free_sample(&c, trajectory_msgs_msg_dds__JointTrajectory__desc.m_ops);
}

// Malformed input: truncations, bit flips and random bytes are rejected or decoded, never read out of
// bounds (run under the sanitizers' build too) and never allocate beyond what the input can describe.
TEST(Ros2Codec, MalformedInputIsRejectedWithAReason) {
  std::mt19937 rng(1515);
  std::vector<std::uint8_t> good;
  ros2::encode(diagnostics(), good);
  std::vector<std::uint8_t> trajectory;
  ros2::JointTrajectory t;
  t.joint_names = {"a", "b"};
  t.points.resize(2);
  t.points[0].positions = {1, 2};
  ros2::encode(t, trajectory);
  std::size_t rejected = 0;
  for (int i = 0; i < 20000; ++i) {
    std::vector<std::uint8_t> bytes = i % 2 ? good : trajectory;
    switch (i % 4) {
      case 0: bytes.resize(rng() % bytes.size()); break;
      case 1: bytes[4 + rng() % (bytes.size() - 4)] ^= static_cast<std::uint8_t>(1u << (rng() % 8)); break;
      case 2: for (auto& b : bytes) b = static_cast<std::uint8_t>(rng()); bytes[0] = 0; bytes[1] = 1; break;
      case 3: bytes[4 + rng() % (bytes.size() - 4)] = 0xFF; bytes[4 + rng() % (bytes.size() - 4)] = 0xFF; break;
    }
    std::string why;
    ros2::DiagnosticArray a;
    ros2::JointTrajectory j;
    ros2::JointState s;
    const bool ok = ros2::decode(bytes, a, &why) | ros2::decode(bytes, j, &why) | ros2::decode(bytes, s, &why);
    if (!ok) {
      ++rejected;
      EXPECT_FALSE(why.empty());
    }
  }
  EXPECT_GT(rejected, 1000u);
  std::string why;
  ros2::JointState s;
  EXPECT_FALSE(ros2::decode(std::vector<std::uint8_t>{0x00, 0x01}, s, &why));
  EXPECT_NE(why.find("header"), std::string::npos) << why;
  EXPECT_FALSE(ros2::decode(std::vector<std::uint8_t>{0x00, 0x07, 0, 0, 1, 2, 3, 4}, s, &why));
  EXPECT_NE(why.find("plain CDR"), std::string::npos) << why;
}

}  // namespace
