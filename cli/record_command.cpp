// `rmc record --out run.mcap [--duration S] [--topics LIST]`: records rmc's topics (and the ROS 2 mirror's,
// when rmc-ros2 runs) into an MCAP file, each message as the plain-CDR bytes the vendor received (header
// included), with its schema (ros2msg), so Foxglove, `ros2 bag` and the `mcap` tools open it. Off the control
// loop: its own participant, best-effort readers with a deep history on the loop's topics (reliable where the
// topic is reliable; --lockstep: reliable keep all, as the recorder of rmc launch).
//
// `rmc record --csv run.mcap [--out run.csv]`: the run record (the CSV of rmc sim / rmc launch) from a
// recording, on stdout or into --out.
//
// Exit codes: 0 done, 1 DDS or file error, 2 invalid input.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "commands.hpp"
#include "common/service.hpp"
#include "operator_transport.hpp"
#include "recording.hpp"
#include "rmc/mcap/mcap.hpp"
#include "rmc/raw_dds/raw_dds.hpp"
#include "rmc/ros2/messages.hpp"
#include "rmc/ros2/rmc_cdr.hpp"
#include "rmc/ros2/schemas.hpp"
#include "rmc/sim/run_record_csv.hpp"
#include "rmc/transport/qos.hpp"

namespace rmc::cli {

namespace tr = rmc::transport;
namespace ros2 = rmc::ros2;

std::vector<RecordedTopic> recordableTopics(const std::string& robot, bool lockstep) {
  std::vector<RecordedTopic> topics;
  for (tr::TopicId id : tr::kAllTopics) {
    RecordedTopic t;
    t.key = tr::topicKey(id);
    t.dds_topic = tr::topicName(robot, id);
    t.mcap_topic = t.dds_topic;
    t.dds_type = tr::typeName(id);
    t.qos = tr::qosFor(id, lockstep ? tr::Mode::kLockstep : tr::Mode::kRealTime);
    if (t.qos.history == tr::History::kKeepLast) t.qos.depth = std::max(t.qos.depth, 4096);
    t.qos.deadline = t.qos.watchdog = t.qos.liveliness_lease = tr::Nanoseconds(0);
    topics.push_back(t);
  }
  auto ros = [&](const std::string& ros_topic, const char* type, const char* key) {
    RecordedTopic t;
    t.key = key;
    t.dds_topic = ros2::ddsTopicName(ros_topic);
    t.mcap_topic = ros_topic;   // ROS tools know topics by their ROS name
    t.dds_type = type;
    t.qos.reliability = tr::Reliability::kReliable;
    t.qos.history = lockstep ? tr::History::kKeepAll : tr::History::kKeepLast;
    t.qos.depth = 4096;
    topics.push_back(t);
  };
  ros("/" + robot + "/joint_states", ros2::kJointStateType.dds_name, "ros2_joint_states");
  ros("/" + robot + "/joint_setpoint", ros2::kJointStateType.dds_name, "ros2_joint_setpoint");
  ros("/" + robot + "/tracking_error", ros2::kJointStateType.dds_name, "ros2_tracking_error");
  ros("/diagnostics", ros2::kDiagnosticArrayType.dds_name, "ros2_diagnostics");
  ros("/" + robot + "/joint_trajectory", ros2::kJointTrajectoryType.dds_name, "ros2_joint_trajectory");
  return topics;
}

std::string selectTopics(const std::vector<std::string>& wanted, std::vector<RecordedTopic>& topics) {
  if (wanted.empty()) return {};
  std::vector<RecordedTopic> chosen;
  for (const std::string& w : wanted) {
    bool found = false;
    for (const RecordedTopic& t : topics)
      if (w == t.key || w == t.dds_topic || w == t.mcap_topic) {
        chosen.push_back(t);
        found = true;
        break;
      }
    if (!found) {
      std::string valid;
      for (const RecordedTopic& t : topics) valid += (valid.empty() ? "" : ", ") + t.key;
      return "--topics: unknown topic \"" + w + "\": expected a key (" + valid + ") or a full topic name";
    }
  }
  topics = chosen;
  return {};
}

tr::ParticipantOptions operatorParticipantOptions(const OperatorTransportOptions& o, const std::string& name,
                                                 const std::string& enclave) {
  auto environment = [](const char* variable) -> const char* {
    const char* value = std::getenv(variable);
    return value && *value ? value : nullptr;
  };
  tr::ParticipantOptions options;
  const char* env_dds = environment("RMC_DDS");
  options.backend = !o.dds.empty() ? o.dds : (env_dds ? env_dds : "cyclonedds");
  options.domain_id = rmc::cli::resolveOperatorDomain(o);   // --domain, RMC_DDS_DOMAIN, 0; refuses what is not 0..232
  const char* env_loopback = environment("RMC_DDS_LOOPBACK");
  options.loopback_only = o.loopback || (env_loopback && std::string(env_loopback) != "0" &&
                                         std::string(env_loopback) != "false");
  options.name = name;
  options.peers = o.peers;
  options.interface_address = o.interface_address;
  options.fastdds_discovery_server = o.discovery_server;
  options.fastdds_shared_memory = false;
  if (o.security) throw std::invalid_argument("--security: not supported for serialized samples (record, replay)");
  (void)enclave;
  if (options.domain_id < 0 || options.domain_id > 232)
    throw std::invalid_argument("--domain: expected 0..232, got " + std::to_string(options.domain_id));
  return options;
}

std::map<std::string, std::string> channelMetadata(const RecordedTopic& t) {
  return {{"dds_topic", t.dds_topic},
          {"dds_type", t.dds_type},
          {"reliability", t.qos.reliability == tr::Reliability::kReliable ? "reliable" : "best_effort"},
          {"durability", t.qos.durability == tr::Durability::kTransientLocal ? "transient_local" : "volatile"}};
}

namespace {

struct RecordOptions {
  std::string robot = "panda";
  OperatorTransportOptions transport;
  std::string out;
  std::string csv;
  double duration_s = 0;
  std::vector<std::string> topics;
  bool lockstep = false;
  double wait_s = 10;   // --wait: the duration starts once the loop's writers matched (at most this long)
};

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

int runRecord(const RecordOptions& o) {
  std::vector<RecordedTopic> topics = recordableTopics(o.robot, o.lockstep);
  if (std::string e = selectTopics(o.topics, topics); !e.empty()) {
    std::cerr << "rmc record: " << e << "\n";
    return 2;
  }
  if (o.out.empty()) {
    std::cerr << "rmc record: --out FILE.mcap: required (or --csv FILE.mcap to convert a recording)\n";
    return 2;
  }
  tr::ParticipantOptions options;
  try {
    options = operatorParticipantOptions(o.transport, "rmc-record", "/rmc/recorder");
  } catch (const std::exception& e) {
    std::cerr << "rmc record: " << e.what() << "\n";
    return 2;
  }
  std::unique_ptr<rmc::raw_dds::SerializedParticipant> participant;
  std::vector<std::unique_ptr<rmc::raw_dds::SerializedReader>> readers;
  try {
    participant = rmc::raw_dds::makeSerializedParticipant(options);
    for (const RecordedTopic& t : topics) readers.push_back(participant->createReader(t.dds_topic, t.dds_type, t.qos));
  } catch (const std::invalid_argument& e) {
    std::cerr << "rmc record: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rmc record: " << e.what() << "\n";
    return 1;
  }
  std::unique_ptr<rmc::mcap::Writer> writer;
  try {
    writer = std::make_unique<rmc::mcap::Writer>(o.out, "ros2", "rmc record");
    writer->addMetadata("rmc", {{"robot", o.robot}, {"dds", options.backend}, {"domain", std::to_string(options.domain_id)}});
  } catch (const std::exception& e) {
    std::cerr << "rmc record: " << e.what() << "\n";
    return 1;
  }
  std::map<std::string, std::uint16_t> schema_ids;
  std::vector<std::uint16_t> channel_ids(topics.size(), 0);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  std::fprintf(stderr, "rmc record: recording %zu topics of robot %s (%s, domain %d) to %s%s\n", topics.size(),
               o.robot.c_str(), options.backend.c_str(), options.domain_id, o.out.c_str(),
               o.duration_s > 0 ? (" for " + std::to_string(o.duration_s) + " s").c_str() : " until Ctrl-C");
  // --duration counts from the moment the loop's writers matched: joining a running loop takes a participant
  // 0.1..3 s of discovery (more beside a real-time loop), and a short recording would miss whole topics.
  // Recording starts at once; the clock waits for a joint_state writer, then (at most 2 s more) for
  // torque_command and setpoint, or --wait seconds in all.
  std::vector<std::size_t> loop_readers;   // joint_state first
  for (const char* key : {"joint_state", "torque_command", "setpoint"})
    for (std::size_t i = 0; i < topics.size(); ++i)
      if (topics[i].key == key) loop_readers.push_back(i);
  const auto opened = std::chrono::steady_clock::now();
  auto start = opened;
  bool clock_started = o.duration_s <= 0 || o.wait_s <= 0 || loop_readers.empty();
  std::optional<std::chrono::steady_clock::time_point> first_match;
  auto seconds = [](auto d) { return std::chrono::duration<double>(d).count(); };
  rmc::raw_dds::SerializedSample sample;
  try {
    while (!g_stop) {
      const auto now = std::chrono::steady_clock::now();
      if (!clock_started) {
        const bool state_matched = readers[loop_readers.front()]->matched() > 0;
        if (state_matched && !first_match) first_match = now;
        bool all = state_matched;
        for (std::size_t i : loop_readers) all = all && readers[i]->matched() > 0;
        const bool waited_enough = seconds(now - opened) >= o.wait_s || (first_match && seconds(now - *first_match) >= 2.0);
        if (all || waited_enough) {
          clock_started = true;
          start = now;
          if (!state_matched)
            std::fprintf(stderr, "rmc record: no joint_state writer matched in %.1f s (--wait); recording %g s anyway\n",
                         seconds(now - opened), o.duration_s);
          else
            std::fprintf(stderr, "rmc record: the loop's writers matched after %.2f s; recording %g s from now\n",
                         seconds(now - opened), o.duration_s);
        }
      }
      if (clock_started && o.duration_s > 0 && now - start >= std::chrono::duration<double>(o.duration_s))
        break;
      readers.front()->waitForData(std::chrono::milliseconds(5));
      for (std::size_t i = 0; i < readers.size(); ++i) {
        while (readers[i]->take(sample)) {
          if (channel_ids[i] == 0) {
            const RecordedTopic& t = topics[i];
            const ros2::MessageSchema* schema = ros2::findSchemaByDdsType(t.dds_type);
            std::uint16_t& sid = schema_ids[t.dds_type];
            if (sid == 0) sid = writer->addSchema(schema->name, schema->encoding, schema->text);
            channel_ids[i] = writer->addChannel(sid, t.mcap_topic, "cdr", channelMetadata(t));
          }
          const auto publish = sample.source_timestamp_ns > 0 ? sample.source_timestamp_ns : sample.reception_ns;
          writer->write(channel_ids[i], static_cast<std::uint64_t>(sample.reception_ns),
                        static_cast<std::uint64_t>(publish), sample.cdr.data(), sample.cdr.size());
        }
      }
    }
    writer->close();
  } catch (const std::exception& e) {
    std::cerr << "rmc record: " << e.what() << "\n";
    return 1;
  }
  std::size_t channels = 0;
  for (std::uint16_t id : channel_ids) channels += id != 0;
  std::fprintf(stderr, "rmc record: %llu messages on %zu channels in %s\n",
               static_cast<unsigned long long>(writer->messageCount()), channels, o.out.c_str());
  return 0;
}

}  // namespace

// ---- rmc record --csv ---------------------------------------------------------------------------------------
rmc::sim::RunRecord runRecordFromMcap(const std::string& path, std::string robot) {
  const std::vector<std::uint8_t> bytes = rmc::mcap::readFileBytes(path);
  struct Rows {
    std::map<std::int64_t, tr::JointState> states;
    std::map<std::int64_t, tr::Setpoint> setpoints;
    std::map<std::int64_t, tr::Estimate> estimates;
    std::map<std::int64_t, tr::TorqueCommand> commands;
    std::map<std::int64_t, tr::Diagnostics> diagnostics;
  } rows;
  std::uint32_t session = 0;
  std::string why;
  std::size_t bad = 0;
  rmc::mcap::Summary summary;
  auto keep = [&](auto& message, auto& store, std::span<const std::uint8_t> data) {
    if (!ros2::decodeRmc(data, message, &why)) {
      ++bad;
      return;
    }
    if (robot.empty()) robot = message.robot.str();
    if (message.robot.view() != robot) return;
    if (session == 0) session = message.session;   // the first bridge session seen is the run
    if (message.session != session || message.step < 0) return;
    store[message.step] = message;
  };
  tr::JointState js;
  tr::Setpoint sp;
  tr::Estimate es;
  tr::TorqueCommand tc;
  tr::Diagnostics di;
  try {
    rmc::mcap::read(bytes, summary, [&](const rmc::mcap::Message& m, const rmc::mcap::Summary& s) {
      const auto& ch = s.channels.at(m.channel_id);
      const auto type = ch.metadata.find("dds_type");
      const std::string t = type != ch.metadata.end() ? type->second : "";
      if (t == "rmc::msg::JointState") keep(js, rows.states, m.data);
      else if (t == "rmc::msg::Setpoint") keep(sp, rows.setpoints, m.data);
      else if (t == "rmc::msg::Estimate") keep(es, rows.estimates, m.data);
      else if (t == "rmc::msg::TorqueCommand") keep(tc, rows.commands, m.data);
      else if (t == "rmc::msg::Diagnostics") keep(di, rows.diagnostics, m.data);
    });
  } catch (const rmc::mcap::McapError& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  if (bad) std::fprintf(stderr, "rmc record --csv: %zu samples could not be decoded (last: %s)\n", bad, why.c_str());
  if (rows.states.empty())
    throw std::runtime_error(path + ": no rmc joint_state message" + (robot.empty() ? "" : " of robot " + robot) +
                             " in the recording (record with the default --topics)");
  // The rules of the recorder of rmc launch (services/recorder/recorder.hpp): row k from joint_state k and k+1,
  // setpoint k, torque_command k, diagnostics k and the newest estimate up to k.
  rmc::sim::RunRecord r;
  r.dof = static_cast<int>(rows.states.begin()->second.q.size());
  Eigen::VectorXd v;
  const tr::Estimate* last_estimate = nullptr;
  auto estimate_it = rows.estimates.begin();
  for (const auto& [k, state] : rows.states) {
    while (estimate_it != rows.estimates.end() && estimate_it->first <= k) last_estimate = &(estimate_it++)->second;
    const auto next = rows.states.find(k + 1);
    const auto setpoint = rows.setpoints.find(k);
    const auto command = rows.commands.find(k);
    if (next == rows.states.end() || setpoint == rows.setpoints.end() || command == rows.commands.end()) continue;
    r.t.push_back(state.t);
    state.q.copyTo(v);
    r.q.push_back(v);
    state.qd.copyTo(v);
    r.qd.push_back(v);
    setpoint->second.q_d.copyTo(v);
    r.q_d.push_back(v);
    setpoint->second.qd_d.copyTo(v);
    r.qd_d.push_back(v);
    setpoint->second.qdd_d.copyTo(v);
    r.qdd_d.push_back(v);
    next->second.tau_measured.copyTo(v);
    r.tau.push_back(v);
    const auto d = rows.diagnostics.find(k);
    r.lyapunov.push_back(d != rows.diagnostics.end() ? d->second.lyapunov : std::numeric_limits<double>::quiet_NaN());
    rmc::control::Estimate estimate;
    if (last_estimate) rmc::services::copyEstimate(*last_estimate, estimate);
    r.phi_hat.push_back(estimate.phi_hat);
    r.delta_hat.push_back(estimate.delta_hat);
    r.d_hat.push_back(estimate.d_hat);
    r.epsilon.push_back(estimate.delta_hat.size() ? estimate.epsilon : std::numeric_limits<double>::quiet_NaN());
    r.saturated.push_back(command->second.saturated || next->second.tau_clamped ? 1 : 0);
  }
  return r;
}

namespace {
int runCsv(const RecordOptions& o) {
  try {
    const rmc::sim::RunRecord record = runRecordFromMcap(o.csv, o.robot);
    if (o.out.empty()) {
      rmc::sim::writeRunRecordCsv(std::cout, record);
    } else {
      rmc::sim::writeRunRecordCsvFile(o.out, record);
    }
    std::fprintf(stderr, "rmc record --csv: %zu rows from %s%s%s\n", record.size(), o.csv.c_str(),
                 o.out.empty() ? "" : " to ", o.out.c_str());
    return record.size() ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "rmc record --csv: " << e.what() << "\n";
    return 1;
  }
}
}  // namespace

void registerRecordCommands(CLI::App& app) {
  auto o = std::make_shared<RecordOptions>();
  CLI::App* record = app.add_subcommand(
      "record", "Record rmc's topics (and the ROS 2 mirror's) into an MCAP file; --csv: a recording's run record");
  record->add_option("--out", o->out, "The MCAP file to write (with --csv: the CSV file; default stdout)");
  record->add_option("--csv", o->csv, "Write the run record (CSV of rmc sim) of this MCAP recording instead");
  record->add_option("--duration", o->duration_s,
                     "Stop after this many seconds, counted from the loop's writers matching (default: at Ctrl-C / "
                     "SIGTERM)");
  record->add_option("--wait", o->wait_s,
                     "With --duration: wait at most this long [s] for the loop's writers before counting (0: count "
                     "from the start)")
      ->check(CLI::Range(0.0, 3600.0));
  record->add_option("--topics", o->topics, "Topics to record (keys or full names, comma separated; default: all)")
      ->delimiter(',');
  record->add_option("--robot", o->robot, "Robot name (topic prefix)");
  record->add_flag("--lockstep", o->lockstep, "Record a lockstep run (reliable keep-all readers)");
  addOperatorTransportOptions(*record, o->transport, "/rmc/recorder");
  record->callback([o] {
    // The name becomes part of the topic names (rmc/<robot>/joint_state): the services' rule, checked before the
    // participant exists (the vendor's own answer is "Bad Parameter (-3)"); with --csv it selects the robot.
    if (std::string error = tr::checkName("--robot", o->robot); !error.empty()) {
      std::cerr << (o->csv.empty() ? "rmc record: " : "rmc record --csv: ") << error << "\n";
      throw CLI::RuntimeError(2);
    }
    const int code = o->csv.empty() ? runRecord(*o) : runCsv(*o);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
