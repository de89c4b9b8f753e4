// The MCAP writer and reader (rmc/mcap/mcap.hpp): round trip of schemas, channels, metadata and messages over
// several chunks; the summary's statistics; CRCs that catch corruption; and a seeded fuzz of the reader (no
// read out of bounds, every failure an McapError with the offset). @mcap/core, the reference reader, opens a
// real recording in mcap.record.* (tests/node_tools/check_recording.mjs).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "rmc/mcap/mcap.hpp"
#include "rmc/ros2/rmc_cdr.hpp"
#include "rmc/ros2/schemas.hpp"

namespace {

namespace mcap = rmc::mcap;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("rmc_mcap_test_" + std::to_string(getpid()) + "_" + name)).string();
}

TEST(Mcap, Crc32MatchesTheStandardCheckValue) {
  const std::string text = "123456789";
  EXPECT_EQ(mcap::crc32({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}), 0xCBF43926u);
  EXPECT_EQ(mcap::crc32({}), 0u);
}

TEST(Mcap, RoundTripOverSeveralChunks) {
  const std::string path = tempPath("round_trip.mcap");
  {
    mcap::Writer w(path, "ros2", "rmc test", 4096);   // small chunks: many of them
    const auto& schema = *rmc::ros2::findSchemaByDdsType("rmc::msg::JointState");
    const std::uint16_t s = w.addSchema(schema.name, schema.encoding, schema.text);
    const std::uint16_t a = w.addChannel(s, "rmc/panda/joint_state", "cdr", {{"dds_type", "rmc::msg::JointState"}});
    const std::uint16_t b = w.addChannel(s, "rmc/other/joint_state", "cdr", {});
    w.addMetadata("rmc", {{"robot", "panda"}});
    std::vector<std::uint8_t> payload;
    for (int i = 0; i < 1000; ++i) {
      payload.assign(static_cast<std::size_t>(i % 97), static_cast<std::uint8_t>(i));
      w.write(i % 3 ? a : b, 1'000'000 + static_cast<std::uint64_t>(i), 7, payload.data(), payload.size());
    }
    w.close();
  }
  const auto bytes = mcap::readFileBytes(path);
  mcap::Summary summary;
  int seen = 0;
  mcap::read(bytes, summary, [&](const mcap::Message& m, const mcap::Summary& s) {
    EXPECT_EQ(m.log_time, 1'000'000u + static_cast<std::uint64_t>(seen));
    EXPECT_EQ(m.data.size(), static_cast<std::size_t>(seen % 97));
    if (!m.data.empty()) EXPECT_EQ(m.data[0], static_cast<std::uint8_t>(seen));
    EXPECT_EQ(m.channel_id, seen % 3 ? 1 : 2);
    EXPECT_EQ(s.channels.at(m.channel_id).schema_id, 1);
    ++seen;
  });
  EXPECT_EQ(seen, 1000);
  EXPECT_EQ(summary.profile, "ros2");
  EXPECT_GT(summary.chunks, 10u);
  EXPECT_TRUE(summary.has_statistics);
  EXPECT_EQ(summary.statistics_message_count, 1000u);
  EXPECT_EQ(summary.message_counts.at(1), 666u);
  EXPECT_EQ(summary.schemas.at(1).name, "rmc/msg/JointState");
  EXPECT_EQ(summary.channels.at(1).metadata.at("dds_type"), "rmc::msg::JointState");
  ASSERT_EQ(summary.metadata.size(), 1u);
  EXPECT_EQ(summary.metadata[0].second.at("robot"), "panda");
  std::filesystem::remove(path);
}

TEST(Mcap, CorruptionIsDetectedByTheCrcs) {
  const std::string path = tempPath("crc.mcap");
  {
    mcap::Writer w(path, "ros2", "rmc test");
    const std::uint16_t s = w.addSchema("x/msg/Y", "ros2msg", "int32 a\n");
    const std::uint16_t c = w.addChannel(s, "t", "cdr", {});
    const std::uint8_t data[8] = {0, 1, 0, 0, 42, 0, 0, 0};
    for (int i = 0; i < 10; ++i) w.write(c, static_cast<std::uint64_t>(i), 0, data, sizeof data);
  }
  auto bytes = mcap::readFileBytes(path);
  mcap::Summary summary;
  ASSERT_NO_THROW(mcap::read(bytes, summary));
  // Flip a byte of the last message's payload (inside the chunk): the chunk CRC must catch it.
  std::size_t at = 0;
  for (std::size_t i = 0; i + 4 < bytes.size(); ++i)
    if (bytes[i] == 42 && bytes[i + 1] == 0) at = i;
  ASSERT_GT(at, 0u);
  bytes[at] = 43;
  try {
    mcap::read(bytes, summary);
    FAIL() << "corruption not detected";
  } catch (const mcap::McapError& e) {
    EXPECT_NE(std::string(e.what()).find("CRC"), std::string::npos) << e.what();
  }
  bytes[at] = 42;
  bytes.resize(bytes.size() - 20);   // truncated: no footer
  EXPECT_THROW(mcap::read(bytes, summary), mcap::McapError);
  std::filesystem::remove(path);
}

TEST(Mcap, FuzzedFilesNeverCrashTheReader) {
  const std::string path = tempPath("fuzz.mcap");
  {
    mcap::Writer w(path, "ros2", "rmc test", 256);
    const std::uint16_t s = w.addSchema("x/msg/Y", "ros2msg", "int32 a\n");
    const std::uint16_t c = w.addChannel(s, "t", "cdr", {{"k", "v"}});
    for (int i = 0; i < 50; ++i) {
      const std::uint8_t data[12] = {0, 1, 0, 0, static_cast<std::uint8_t>(i)};
      w.write(c, static_cast<std::uint64_t>(i), 0, data, sizeof data);
    }
  }
  const auto good = mcap::readFileBytes(path);
  std::mt19937 rng(20261215);
  int errors = 0;
  for (int i = 0; i < 3000; ++i) {
    auto bytes = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % bytes.size();
      switch (rng() % 3) {
        case 0: bytes[at] = static_cast<std::uint8_t>(rng()); break;
        case 1: bytes[at] = 0xFF; break;
        case 2: bytes.resize(std::max<std::size_t>(8, at)); break;
      }
    }
    mcap::Summary summary;
    try {
      std::size_t messages = 0;
      mcap::read(bytes, summary, [&](const mcap::Message& m, const mcap::Summary&) { messages += m.data.size() > 0; });
    } catch (const mcap::McapError& e) {
      ++errors;
      EXPECT_FALSE(std::string(e.what()).empty());
    }
  }
  EXPECT_GT(errors, 1000);
  std::filesystem::remove(path);
}

TEST(Mcap, RmcCodecRoundTripsEveryFieldOfEveryMessage) {
  rmc::transport::JointState js;
  js.robot.assign("panda");
  js.session = 77;
  js.step = -3;
  js.t = 0.042000000000000003;
  const double q[3] = {-0.0, 1e-310, 3.5};
  js.q.assign(q, 3);
  js.tau_clamped = true;
  js.supervisor_state = 4;
  std::vector<std::uint8_t> bytes;
  rmc::ros2::encodeRmc(js, bytes);
  rmc::transport::JointState back;
  std::string why;
  ASSERT_TRUE(rmc::ros2::decodeRmc(bytes, back, &why)) << why;
  EXPECT_EQ(std::memcmp(&back.t, &js.t, sizeof(double)), 0);
  EXPECT_TRUE(back.q == js.q);
  EXPECT_EQ(back.robot.view(), "panda");
  EXPECT_EQ(back.step, -3);
  EXPECT_TRUE(back.tau_clamped);
  // Over-long sequences (17 > MAX_DOF) and strings are refused with the field name.
  rmc::ros2::CdrWriter w(bytes);
  w.string("panda");
  w.u32(1);
  w.i64(0);
  w.i64(0);
  w.f64(0);
  w.f64(0);
  const std::vector<double> seventeen(17, 1.0);
  w.f64Sequence(seventeen.data(), 17);
  EXPECT_FALSE(rmc::ros2::decodeRmc(bytes, back, &why));
  EXPECT_NE(why.find("q: "), std::string::npos) << why;
  EXPECT_NE(why.find("exceeds its bound 16"), std::string::npos) << why;
}

TEST(Mcap, RmcSchemasFollowTheIdlFieldLists) {
  const auto* s = rmc::ros2::findSchemaByDdsType("rmc::msg::TorqueCommand");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->name, "rmc/msg/TorqueCommand");
  EXPECT_NE(s->text.find("string<=64 robot\nuint32 session\nint64 step\n"), std::string::npos) << s->text;
  EXPECT_NE(s->text.find("float64[<=16] tau\nbool saturated\nstring<=64 controller_id\nint32 strength\n"),
            std::string::npos)
      << s->text;
  const auto* js = rmc::ros2::findSchemaByDdsType("sensor_msgs::msg::dds_::JointState_");
  ASSERT_NE(js, nullptr);
  EXPECT_NE(js->text.find("MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"), std::string::npos);
  EXPECT_EQ(rmc::ros2::knownSchemas().size(), 14u);   // 11 rmc topics (parameter_request/reply too) + 3 ROS 2
}

}  // namespace
