// `rmc replay run.mcap [--rate R] [--topics LIST]`: republishes a recording on DDS with its timing (the
// recorded reception times, scaled by 1 / --rate), each message as its recorded CDR bytes under its recorded
// topic and type (channel metadata dds_topic / dds_type; for recordings made elsewhere: ROS topics "/x" go to
// "rt/x" with the rosidl type name of their schema). Writers use the recorded reliability and durability.
// Replay onto a domain where no live system runs: replayed joint_states would look like the robot's.
//
// Exit codes: 0 done, 1 DDS or file error, 2 invalid input.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <thread>

#include "commands.hpp"
#include "recording.hpp"
#include "rmc/mcap/mcap.hpp"
#include "rmc/raw_dds/raw_dds.hpp"

namespace rmc::cli {
namespace {

namespace tr = rmc::transport;

struct ReplayOptions {
  std::string file;
  OperatorTransportOptions transport;
  double rate = 1.0;
  double wait_s = 2.0;
  std::vector<std::string> topics;
};

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

// "sensor_msgs/msg/JointState" -> "sensor_msgs::msg::dds_::JointState_"; "rmc/msg/JointState" -> rmc::msg::...
std::string ddsTypeOfSchema(const std::string& name) {
  const auto a = name.find('/'), b = name.rfind('/');
  if (a == std::string::npos || a == b) return "";
  const std::string package = name.substr(0, a), kind = name.substr(a + 1, b - a - 1), type = name.substr(b + 1);
  if (package == "rmc") return "rmc::" + kind + "::" + type;
  return package + "::" + kind + "::dds_::" + type + "_";
}

int runReplay(const ReplayOptions& o) {
  if (!(o.rate > 0)) {
    std::cerr << "rmc replay: --rate: expected > 0, got " << o.rate << "\n";
    return 2;
  }
  std::vector<std::uint8_t> bytes;
  rmc::mcap::Summary summary;
  try {
    bytes = rmc::mcap::readFileBytes(o.file);
    rmc::mcap::read(bytes, summary);   // channels, and a full check of the file before anything is sent
  } catch (const std::exception& e) {
    std::cerr << "rmc replay: " << o.file << ": " << e.what() << "\n";
    return 1;
  }
  tr::ParticipantOptions options;
  try {
    options = operatorParticipantOptions(o.transport, "rmc-replay", "/rmc/replay");
  } catch (const std::exception& e) {
    std::cerr << "rmc replay: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<rmc::raw_dds::SerializedParticipant> participant;
  std::map<std::uint16_t, std::unique_ptr<rmc::raw_dds::SerializedWriter>> writers;
  try {
    participant = rmc::raw_dds::makeSerializedParticipant(options);
    for (const auto& [id, channel] : summary.channels) {
      auto meta = [&](const char* key, const std::string& fallback) {
        const auto it = channel.metadata.find(key);
        return it != channel.metadata.end() ? it->second : fallback;
      };
      const auto schema = summary.schemas.find(channel.schema_id);
      const std::string topic = meta("dds_topic", channel.topic.rfind('/', 0) == 0 ? "rt" + channel.topic : channel.topic);
      const std::string type = meta("dds_type", schema != summary.schemas.end() ? ddsTypeOfSchema(schema->second.name) : "");
      if (!o.topics.empty() && std::find(o.topics.begin(), o.topics.end(), channel.topic) == o.topics.end() &&
          std::find(o.topics.begin(), o.topics.end(), topic) == o.topics.end())
        continue;
      if (channel.message_encoding != "cdr" || type.empty()) {
        std::fprintf(stderr, "rmc replay: channel %s skipped (encoding \"%s\", no DDS type)\n", channel.topic.c_str(),
                     channel.message_encoding.c_str());
        continue;
      }
      tr::QosProfile qos;
      qos.reliability = meta("reliability", "reliable") == "reliable" ? tr::Reliability::kReliable : tr::Reliability::kBestEffort;
      qos.durability = meta("durability", "volatile") == "transient_local" ? tr::Durability::kTransientLocal
                                                                          : tr::Durability::kVolatile;
      qos.history = tr::History::kKeepLast;
      qos.depth = qos.durability == tr::Durability::kTransientLocal ? 50 : 100;
      qos.max_blocking = tr::Nanoseconds(10'000'000);
      writers[id] = participant->createWriter(topic, type, qos);
    }
  } catch (const std::exception& e) {
    std::cerr << "rmc replay: " << e.what() << "\n";
    return 1;
  }
  if (writers.empty()) {
    std::cerr << "rmc replay: " << o.file << ": no channel to replay\n";
    return 2;
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  // Give readers a moment to discover the writers, or the first messages go nowhere.
  const auto wait_until = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.wait_s);
  while (std::chrono::steady_clock::now() < wait_until && !g_stop) {
    bool all = true;
    for (const auto& [id, w] : writers) all &= w->matched() > 0;
    if (all) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::fprintf(stderr, "rmc replay: %llu messages on %zu channels from %s at %.3gx (%s, domain %d)\n",
               static_cast<unsigned long long>(summary.messages), writers.size(), o.file.c_str(), o.rate,
               options.backend.c_str(), options.domain_id);
  const auto start = std::chrono::steady_clock::now();
  std::uint64_t first = 0, sent = 0, failed = 0;
  bool started = false;
  rmc::mcap::Summary again;
  try {
    rmc::mcap::read(bytes, again, [&](const rmc::mcap::Message& m, const rmc::mcap::Summary&) {
      if (g_stop) return;
      const auto w = writers.find(m.channel_id);
      if (w == writers.end()) return;
      if (!started) {
        first = m.log_time;
        started = true;
      }
      const double offset = static_cast<double>(m.log_time > first ? m.log_time - first : 0) * 1e-9 / o.rate;
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(offset)));
      if (w->second->write(m.data.data(), m.data.size())) ++sent;
      else ++failed;
    });
  } catch (const std::exception& e) {
    std::cerr << "rmc replay: " << e.what() << "\n";
    return 1;
  }
  for (auto& [id, w] : writers) w->waitForAcknowledgments(std::chrono::milliseconds(500));
  std::fprintf(stderr, "rmc replay: %llu messages sent%s\n", static_cast<unsigned long long>(sent),
               failed ? (", " + std::to_string(failed) + " refused by the writer").c_str() : "");
  return failed && !sent ? 1 : 0;
}

}  // namespace

void registerReplayCommands(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  CLI::App* replay = app.add_subcommand("replay", "Republish an MCAP recording on DDS with its timing");
  replay->add_option("file", o->file, "The recording (rmc record --out)")->required()->check(CLI::ExistingFile);
  replay->add_option("--rate", o->rate, "Playback speed factor (default 1: real time)");
  replay->add_option("--wait", o->wait_s, "Seconds to wait for readers before the first message (default 2)");
  replay->add_option("--topics", o->topics, "Channels to replay (their topic names; default all)")->delimiter(',');
  addOperatorTransportOptions(*replay, o->transport, "/rmc/replay");
  replay->callback([o] {
    const int code = runReplay(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
