// `rmc topic list | echo | hz` as a user runs them, against a JointState publisher in this test process, on
// both vendors and across them. DDS domains 140..149 (tests/transport/README.md), one per test, loopback only.
// Every command runs under `timeout`, and every command has its own --timeout, so no test can hang.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"
#include "run_command.hpp"

namespace {

namespace tr = rmc::transport;
using json = nlohmann::ordered_json;  // keeps the key order of the output
using Result = rmc::test::CommandResult;

constexpr const char* kRobot = "testbot";
constexpr int kJoints = 7;
constexpr double kPublishRateHz = 200.0;

// Values with long binary expansions, so that any loss of precision in the JSON shows.
double jointPosition(std::int64_t step, int joint) { return 0.001 * static_cast<double>(step) + 0.1 * joint - 0.35; }

// `rmc ARGS`, bounded by `timeout` (exit 124 if it ever hangs). stdout only, or stdout + stderr.
Result rmc(const std::string& arguments, bool with_stderr = false) {
  const std::string command = "timeout -k 2 20 " + std::string(RMC_BINARY_DIR) + "/bin/rmc " + arguments +
                              (with_stderr ? " 2>&1" : " 2>/dev/null");
  return rmc::test::runCommand(command);
}

// The same, with stderr to a file.
Result rmc(const std::string& arguments, const std::string& stderr_path) {
  return rmc::test::runCommand("timeout -k 2 20 " + std::string(RMC_BINARY_DIR) + "/bin/rmc " + arguments + " 2>" +
                               stderr_path);
}

std::vector<json> jsonLines(const std::string& text) {
  std::vector<json> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    lines.push_back(json::parse(line, nullptr, false));
  }
  return lines;
}

tr::ParticipantOptions testOptions(const std::string& backend, int domain_id) {
  tr::ParticipantOptions options;
  options.backend = backend;
  options.domain_id = domain_id;
  options.name = "topic-cli-test";
  options.loopback_only = true;
  return options;
}

// Publishes JointState on rmc/testbot/joint_state at ~200 Hz with the QoS of the table, as the bridge does
// (real time: best effort, deadline 2 ms, liveliness 50 ms; lockstep: reliable, keep all), from its own thread.
class JointStatePublisher {
 public:
  JointStatePublisher(const std::string& backend, int domain_id, tr::Mode mode = tr::Mode::kRealTime)
      : participant_(tr::makeParticipant(testOptions(backend, domain_id))),
        publisher_(*participant_, kRobot, tr::qosFor(tr::TopicId::kJointState, mode)),
        thread_([this] { publish(); }) {}
  ~JointStatePublisher() {
    stop_.store(true);
    thread_.join();
  }
  JointStatePublisher(const JointStatePublisher&) = delete;
  JointStatePublisher& operator=(const JointStatePublisher&) = delete;

 private:
  void publish() {
    const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / kPublishRateHz));
    auto next = std::chrono::steady_clock::now();
    for (std::int64_t step = 0; !stop_.load(); ++step) {
      tr::JointState message;
      message.robot.assign(kRobot);
      message.session = 7;
      message.step = step;
      message.stamp_ns = tr::wallClockNs();
      message.t = static_cast<double>(step) / kPublishRateHz;
      message.period = 1.0 / kPublishRateHz;
      message.q.resize(kJoints);
      message.qd.resize(kJoints);
      for (int joint = 0; joint < kJoints; ++joint) {
        message.q[static_cast<std::size_t>(joint)] = jointPosition(step, joint);
        message.qd[static_cast<std::size_t>(joint)] = -0.5 * joint;
      }
      message.supervisor_state = tr::supervisor::kActive;
      publisher_.write(message);
      next += period;
      std::this_thread::sleep_until(next);
    }
  }

  std::unique_ptr<tr::Participant> participant_;
  tr::Publisher<tr::TopicId::kJointState> publisher_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts once everything it uses exists
};

// Each vendor gets domains of its own: fastdds 140, 142, 144; cyclonedds 141, 143, 145.
struct Vendor {
  const char* backend;
  int first_domain;
};

void PrintTo(const Vendor& vendor, std::ostream* out) {
  *out << vendor.backend << " (domains " << vendor.first_domain << ", " << vendor.first_domain + 2 << ", "
       << vendor.first_domain + 4 << ")";
}

class TopicCliOnVendor : public ::testing::TestWithParam<Vendor> {
 protected:
  std::string backend() const { return GetParam().backend; }
  int domain(int test) const { return GetParam().first_domain + 2 * test; }
  std::string common(int test) const {
    return std::string("--robot ") + kRobot + " --dds " + backend() + " --domain " + std::to_string(domain(test)) +
           " --loopback";
  }
};

TEST_P(TopicCliOnVendor, HzReportsThePublishedRatePerWindow) {
  JointStatePublisher publisher(backend(), domain(0));
  const Result r = rmc("topic hz joint_state " + common(0) + " --json --count 2 --timeout 10");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::vector<json> windows = jsonLines(r.out);
  ASSERT_EQ(windows.size(), 2u) << r.out;
  for (const json& window : windows) {
    ASSERT_TRUE(window.is_object()) << r.out;
    for (const char* key : {"rate_hz", "mean_period_us", "min_period_us", "max_period_us", "jitter_us",
                            "deadline_misses", "gaps_over_deadline", "samples", "writers"})
      EXPECT_TRUE(window.contains(key)) << key << " in " << window.dump();
    EXPECT_GE(window["rate_hz"].get<double>(), 150.0) << window.dump();
    EXPECT_LE(window["rate_hz"].get<double>(), 250.0) << window.dump();
    EXPECT_GE(window["mean_period_us"].get<double>(), 4000.0) << window.dump();
    EXPECT_LE(window["mean_period_us"].get<double>(), 6667.0) << window.dump();
    EXPECT_LE(window["min_period_us"].get<double>(), window["max_period_us"].get<double>()) << window.dump();
    EXPECT_GE(window["jitter_us"].get<double>(), 0.0) << window.dump();
    EXPECT_EQ(window["writers"].get<int>(), 1) << window.dump();
    // A 5 ms period against the table's 2 ms deadline: nearly every gap is over it, and DDS counts misses (the
    // publisher offers exactly the 2 ms the hz reader requests, so the deadline reader matched).
    ASSERT_TRUE(window["deadline_misses"].is_number()) << window.dump();
    EXPECT_GT(window["deadline_misses"].get<int>(), 0) << window.dump();
    EXPECT_GE(window["gaps_over_deadline"].get<int>(), window["samples"].get<int>() / 2) << window.dump();
  }
}

TEST_P(TopicCliOnVendor, EchoPrintsTheRequestedSamplesAsJsonLines) {
  JointStatePublisher publisher(backend(), domain(1));
  const Result r = rmc("topic echo joint_state " + common(1) + " --json --count 3 --timeout 10");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::vector<json> samples = jsonLines(r.out);
  ASSERT_EQ(samples.size(), 3u) << r.out;
  std::int64_t previous_step = -1;
  for (const json& sample : samples) {
    ASSERT_TRUE(sample.is_object()) << r.out;
    std::vector<std::string> keys;
    for (const auto& item : sample.items()) keys.push_back(item.key());
    EXPECT_EQ(keys, (std::vector<std::string>{"robot", "session", "step", "stamp_ns", "t", "period", "q", "qd",
                                              "qdd", "tau_measured", "tau_clamped", "supervisor_state", "lockstep",
                                              "protective_stops", "safety_reason", "tau_ext"}));
    EXPECT_EQ(sample["robot"], kRobot);
    EXPECT_EQ(sample["session"], 7);
    const std::int64_t step = sample["step"].get<std::int64_t>();
    EXPECT_GT(step, previous_step);
    previous_step = step;
    ASSERT_EQ(sample["q"].size(), static_cast<std::size_t>(kJoints)) << sample.dump();
    for (int joint = 0; joint < kJoints; ++joint)
      EXPECT_EQ(sample["q"][static_cast<std::size_t>(joint)].get<double>(), jointPosition(step, joint)) << joint;
    EXPECT_EQ(sample["qdd"], json::array());
    EXPECT_EQ(sample["tau_clamped"], false);
    EXPECT_EQ(sample["supervisor_state"], tr::supervisor::kActive);
  }
}

TEST_P(TopicCliOnVendor, ListShowsTheMatchedWritersOfEveryTopic) {
  JointStatePublisher publisher(backend(), domain(2));
  const Result r = rmc("topic list " + common(2) + " --json --wait 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::vector<json> topics = jsonLines(r.out);
  ASSERT_EQ(topics.size(), tr::kTopicCount) << r.out;
  for (std::size_t i = 0; i < tr::kTopicCount; ++i) {
    const tr::TopicId topic = tr::kAllTopics[i];
    ASSERT_TRUE(topics[i].is_object()) << r.out;
    EXPECT_EQ(topics[i]["name"], tr::topicName(kRobot, topic));
    EXPECT_EQ(topics[i]["type"], tr::typeName(topic));
    EXPECT_EQ(topics[i]["qos"], tr::describe(tr::qosFor(topic, tr::Mode::kRealTime)));
    if (topic == tr::TopicId::kJointState)
      EXPECT_GE(topics[i]["writers"].get<int>(), 1) << r.out;
    else
      EXPECT_EQ(topics[i]["writers"].get<int>(), 0) << r.out;
  }
}

INSTANTIATE_TEST_SUITE_P(Vendors, TopicCliOnVendor,
                         ::testing::Values(Vendor{"fastdds", 140}, Vendor{"cyclonedds", 141}),
                         [](const ::testing::TestParamInfo<Vendor>& vendor) {
                           return std::string(vendor.param.backend);
                         });

TEST(TopicCli, EchoOnCycloneDdsReceivesAFastDdsPublisher) {
  JointStatePublisher publisher("fastdds", 146);
  const Result r = rmc("topic echo rmc/testbot/joint_state --dds cyclonedds --domain 146 --loopback --json "
                       "--count 3 --timeout 10");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::vector<json> samples = jsonLines(r.out);
  ASSERT_EQ(samples.size(), 3u) << r.out;
  for (const json& sample : samples) {
    EXPECT_EQ(sample["robot"], kRobot);
    const std::int64_t step = sample["step"].get<std::int64_t>();
    ASSERT_EQ(sample["q"].size(), static_cast<std::size_t>(kJoints)) << sample.dump();
    EXPECT_EQ(sample["q"][3].get<double>(), jointPosition(step, 3));
  }
}

TEST(TopicCli, HumanReadableEchoAndHzTakeTheFullTopicName) {
  JointStatePublisher publisher("fastdds", 148);
  const std::string where = " --domain 148 --loopback --timeout 10";
  const Result echo = rmc("topic echo rmc/testbot/joint_state --count 1" + where);
  ASSERT_EQ(echo.exit_code, 0) << echo.out;
  EXPECT_EQ(echo.out.rfind("---\nrobot: \"testbot\"\nsession: 7\nstep: ", 0), 0u) << echo.out;
  EXPECT_NE(echo.out.find("\nqdd: []\n"), std::string::npos) << echo.out;
  EXPECT_NE(echo.out.find("\nsupervisor_state: 2  # ACTIVE\n"), std::string::npos) << echo.out;

  const Result hz = rmc("topic hz rmc/testbot/joint_state --count 1 --window 0.5" + where);
  ASSERT_EQ(hz.exit_code, 0) << hz.out;
  EXPECT_EQ(hz.out.rfind("rmc/testbot/joint_state: rate ", 0), 0u) << hz.out;
  EXPECT_NE(hz.out.find(" Hz, period mean "), std::string::npos) << hz.out;
  EXPECT_NE(hz.out.find(", 1 writer\n"), std::string::npos) << hz.out;
}

TEST(TopicCli, LockstepWatchersAreReliableAndHaveNoDeadline) {
  JointStatePublisher publisher("fastdds", 149, tr::Mode::kLockstep);
  const std::string common = " --robot testbot --domain 149 --loopback --lockstep --json";
  const std::string where = common + " --timeout 10";
  // list first: right after other participants came and went, Fast DDS 2.9 sometimes matches a new one only
  // after ~3 s (measured; docs/watching.md), longer than a short --wait. echo and hz wait up to --timeout.
  const Result list = rmc("topic list --wait 2" + common);
  ASSERT_EQ(list.exit_code, 0) << list.out;
  const std::vector<json> topics = jsonLines(list.out);
  ASSERT_EQ(topics.size(), tr::kTopicCount) << list.out;
  EXPECT_EQ(topics[0]["writers"], 1) << list.out;
  EXPECT_EQ(topics[0]["qos"], tr::describe(tr::qosFor(tr::TopicId::kJointState, tr::Mode::kLockstep)));

  const Result echo = rmc("topic echo joint_state --count 5" + where);
  ASSERT_EQ(echo.exit_code, 0) << echo.out;
  const std::vector<json> samples = jsonLines(echo.out);
  ASSERT_EQ(samples.size(), 5u) << echo.out;
  for (std::size_t i = 1; i < samples.size(); ++i)  // reliable: no step is lost once matched
    EXPECT_EQ(samples[i]["step"].get<std::int64_t>(), samples[i - 1]["step"].get<std::int64_t>() + 1) << echo.out;

  const Result hz = rmc("topic hz joint_state --count 1 --window 0.5" + where);
  ASSERT_EQ(hz.exit_code, 0) << hz.out;
  const std::vector<json> windows = jsonLines(hz.out);
  ASSERT_EQ(windows.size(), 1u) << hz.out;
  EXPECT_TRUE(windows[0]["deadline_misses"].is_null()) << hz.out;
  EXPECT_TRUE(windows[0]["gaps_over_deadline"].is_null()) << hz.out;
  EXPECT_GE(windows[0]["samples"].get<int>(), 75) << hz.out;

  // A deadline asked for, which these writers do not offer: DDS cannot count it, the local gap count still runs.
  const std::string stderr_path = ::testing::TempDir() + "rmc_topic_hz_deadline.err";
  const Result with_deadline = rmc("topic hz joint_state --count 1 --window 0.5 --deadline-ms 2" + where, stderr_path);
  ASSERT_EQ(with_deadline.exit_code, 0) << with_deadline.out;
  const std::vector<json> deadline_windows = jsonLines(with_deadline.out);
  ASSERT_EQ(deadline_windows.size(), 1u) << with_deadline.out;
  EXPECT_TRUE(deadline_windows[0]["deadline_misses"].is_null()) << with_deadline.out;
  EXPECT_GE(deadline_windows[0]["gaps_over_deadline"].get<int>(), 50) << with_deadline.out;  // 5 ms gaps > 2 ms
  std::ifstream stderr_file(stderr_path);
  const std::string stderr_text((std::istreambuf_iterator<char>(stderr_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(stderr_text.find("DDS deadline misses are not counted"), std::string::npos) << stderr_text;
}

TEST(TopicCli, EchoWithoutWritersExits1AtTheTimeout) {
  const auto start = std::chrono::steady_clock::now();
  const Result r = rmc("topic echo goal --robot testbot --domain 147 --loopback --count 1 --timeout 1", true);
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("0 of 1 samples of rmc/testbot/goal"), std::string::npos) << r.out;
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(8));
  const Result hz = rmc("topic hz goal --robot testbot --domain 147 --loopback --count 1 --timeout 1", true);
  EXPECT_EQ(hz.exit_code, 1) << hz.out;
  EXPECT_NE(hz.out.find("no sample of rmc/testbot/goal"), std::string::npos) << hz.out;
}

TEST(TopicCli, BadArgumentsExit2WithAMessage) {
  Result r = rmc("topic echo jointstate --domain 147 --timeout 1", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("unknown topic \"jointstate\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("joint_state, setpoint, estimate, torque_command, goal, status, safety_event, "
                       "safety_request, diagnostics"),
            std::string::npos)
      << r.out;

  r = rmc("topic hz rmc/panda/nothing --domain 147 --timeout 1", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("unknown topic"), std::string::npos) << r.out;

  r = rmc("topic echo rmc/panda/joint_state --robot other --domain 147 --timeout 1", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--robot"), std::string::npos) << r.out;

  r = rmc("topic list --dds opendds --domain 147 --wait 0", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--dds: unknown DDS vendor \"opendds\""), std::string::npos) << r.out;

  r = rmc("topic list --domain 233 --wait 0", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--domain: expected a DDS domain id 0..232, got \"233\""), std::string::npos) << r.out;

  r = rmc("topic list --domain x --wait 0", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;

  // A bad environment value is named as such (checked before any DDS participant exists).
  const Result from_env = rmc::test::runCommand("RMC_DDS_DOMAIN=-1 timeout 20 " + std::string(RMC_BINARY_DIR) +
                                                "/bin/rmc topic list --wait 0 2>&1");
  EXPECT_EQ(from_env.exit_code, 2) << from_env.out;
  EXPECT_NE(from_env.out.find("RMC_DDS_DOMAIN: expected a DDS domain id 0..232"), std::string::npos)
      << from_env.out;

  r = rmc("topic echo joint_state --domain 147 --count 0", true);
  EXPECT_EQ(r.exit_code, 2) << r.out;
}

}  // namespace
