// Cyclone DDS backend: every type round-trips bit-exactly (in one process and through a helper process),
// statuses and events (matched, deadline, liveliness incl. a kill -9'd writer process, incompatible QoS),
// keep-last semantics, several participants per domain in one process, QoS mapping, lifetimes, errors.
// Domain ids 170..182 (range 170..189, tests/transport/README.md), one per TEST, loopback only. Every wait is
// bounded; the helper processes are this binary re-run with a filter, and are killed when their test ends.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "rmc/transport/messages.hpp"
#include "rmc/transport/transport.hpp"
// The backend's QoS mapping, checked policy by policy (a private header of the backend; <dds/dds.h> is in
// /usr/include and libddsc is linked through rmc::transport_all).
#include "../../common/src/transport/cyclonedds/qos_mapping.hpp"

extern char** environ;

namespace rmc::transport {
namespace {

using namespace std::chrono_literals;

// Set in the environment of the helper process spawned by the kill -9 liveliness test.
constexpr const char* kChildDomainVariable = "RMC_CYCLONEDDS_TEST_CHILD_DOMAIN";  // liveliness helper
constexpr const char* kRobot = "cyclone_test";

// Assigned field by field: designated initializers that skip members trip -Wmissing-field-initializers.
ParticipantOptions cycloneOptions(int domain_id, const std::string& name, bool loopback_only = true,
                                  const std::string& config = {}) {
  ParticipantOptions options;
  options.backend = "cyclonedds";
  options.domain_id = domain_id;
  options.name = name;
  options.loopback_only = loopback_only;
  options.cyclonedds_config = config;
  return options;
}

std::unique_ptr<Participant> makeCycloneParticipant(int domain_id, const std::string& name) {
  return makeParticipant(cycloneOptions(domain_id, name));
}

// Polls `condition` every millisecond until it holds or `timeout` passes.
bool waitUntil(const std::function<bool()>& condition, Nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) return condition();
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

double millisecondsSince(std::int64_t start_ns) { return static_cast<double>(monotonicNs() - start_ns) * 1e-6; }

QosProfile reliableProfile() {
  QosProfile qos;
  qos.reliability = Reliability::kReliable;
  qos.history = History::kKeepLast;
  qos.depth = 8;
  return qos;
}

// ---- filling every field with distinct values, comparing per field ------------------------------------------

std::uint64_t bitsOf(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}
double fromBits(std::uint64_t bits) {
  double value = 0.0;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

// Doubles a lossy conversion would alter: NaN payloads (quiet, signalling, negative), -0.0, denormals, infinities.
constexpr std::uint64_t kSpecialDoubleBits[] = {
    0x7ff8000000000123ull,  // quiet NaN with payload
    0x7ff4000000000abcull,  // signalling NaN with payload (quieted by any x87 load or arithmetic)
    0xfff8000000000456ull,  // negative quiet NaN with payload
    0x8000000000000000ull,  // -0.0
    0x0000000000000001ull,  // smallest positive denormal
    0x800fffffffffffffull,  // largest negative denormal
    0x7ff0000000000000ull,  // +inf
    0xfff0000000000000ull,  // -inf
    0x7fefffffffffffffull,  // largest finite
    0x3fb999999999999aull,  // 0.1
};
constexpr std::size_t kSpecialDoubleCount = sizeof kSpecialDoubleBits / sizeof kSpecialDoubleBits[0];

// Size pattern by variant % 3: 0 = sequences and strings at their bounds, 1 = all empty, 2 = sizes differing per
// field. Scalar doubles step through the special values with the variant, so each meets every one of them.
constexpr int kVariants = static_cast<int>(kSpecialDoubleCount);
struct FieldFiller {
  int variant = 0;
  std::uint64_t field_index = 1;

  template <class Field>
  void operator()(const char*, Field& field) {
    fill(field);
    ++field_index;
  }

  int sizePattern() const { return variant % 3; }
  void fill(double& value) const {
    value = fromBits(kSpecialDoubleBits[(field_index + static_cast<std::uint64_t>(variant)) % kSpecialDoubleCount]);
  }
  void fill(bool& value) const { value = (field_index + static_cast<std::uint64_t>(variant)) % 2 == 0; }
  template <class T>
    requires std::is_integral_v<T>
  void fill(T& value) const {
    // Odd multiplier: distinct per field even after truncation to 8 bits; pattern 0 sets the sign bits.
    const std::uint64_t base = sizePattern() == 0 ? 0xfedcba9876543210ull : 0x0123456789abcdefull;
    value = static_cast<T>(base * field_index + static_cast<std::uint64_t>(variant));
  }
  template <std::size_t N>
  void fill(BoundedString<N>& value) const {
    const std::size_t length = sizePattern() == 0 ? N : sizePattern() == 1 ? 0 : 1 + (field_index * 5) % N;
    std::string text(length, 'x');
    for (std::size_t i = 0; i < length; ++i) text[i] = static_cast<char>('!' + (field_index * 7 + i) % 94);
    ASSERT_TRUE(value.assign(text));
  }
  template <std::size_t N>
  void fill(BoundedVector<N>& value) const {
    const std::size_t size = sizePattern() == 0 ? N : sizePattern() == 1 ? 0 : 1 + field_index % N;
    ASSERT_TRUE(value.resize(size));
    for (std::size_t i = 0; i < size; ++i) {
      value[i] = i % 3 == 0 ? fromBits(kSpecialDoubleBits[(field_index + i + static_cast<std::uint64_t>(variant)) %
                                                          kSpecialDoubleCount])
                            : static_cast<double>(field_index * 1000 + i) + 1.0 / 3.0;
    }
  }
};

bool sameBits(double a, double b) { return bitsOf(a) == bitsOf(b); }
template <class T>
  requires std::is_integral_v<T>
bool sameBits(T a, T b) {
  return a == b;
}
template <std::size_t N>
bool sameBits(const BoundedString<N>& a, const BoundedString<N>& b) {
  return a.view() == b.view();
}
template <std::size_t N>
bool sameBits(const BoundedVector<N>& a, const BoundedVector<N>& b) {
  return a == b;  // size and memcmp of the elements
}

std::string show(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%g (bits 0x%016" PRIx64 ")", value, bitsOf(value));
  return text;
}
template <class T>
  requires std::is_integral_v<T>
std::string show(T value) {
  return std::to_string(static_cast<long long>(value));
}
template <std::size_t N>
std::string show(const BoundedString<N>& value) {
  std::string text(1, '"');  // appended piecewise: GCC 12 -Wrestrict false positive on "\"" + str + "\""
  text += value.view();
  text += '"';
  return text;
}
template <std::size_t N>
std::string show(const BoundedVector<N>& value) {
  std::string text = "size " + std::to_string(value.size()) + " [";
  for (std::size_t i = 0; i < value.size(); ++i) text += (i ? ", " : "") + show(value[i]);
  return text + "]";
}

// Compares field by field (padding and unused capacity are not compared): the field of `actual` is found at the
// same offset as the field of `expected` that forEachField hands us.
template <class Message>
void expectEveryFieldEqual(const Message& expected, const Message& actual, const std::string& context) {
  forEachField(expected, [&](const char* name, const auto& field) {
    using Field = std::remove_cvref_t<decltype(field)>;
    const std::ptrdiff_t offset = reinterpret_cast<const char*>(&field) - reinterpret_cast<const char*>(&expected);
    const Field& other = *reinterpret_cast<const Field*>(reinterpret_cast<const char*>(&actual) + offset);
    EXPECT_TRUE(sameBits(field, other)) << context << ": field " << name << "\n  sent:     " << show(field)
                                        << "\n  received: " << show(other);
  });
}

// Writes every variant on `writer_robot`'s topic and expects it back, field for field, on `reader_robot`'s (the
// same topic, or the one a helper process echoes to).
template <TopicId kTopic>
void roundTripEveryField(Participant& writer_side, Participant& reader_side, const QosProfile& qos = reliableProfile(),
                         std::string_view writer_robot = kRobot, std::string_view reader_robot = kRobot,
                         Nanoseconds match_timeout = 5s) {
  using Message = MessageOf<kTopic>;
  const std::string type = typeName(kTopic);
  Subscriber<kTopic> subscriber(reader_side, reader_robot, qos);
  Publisher<kTopic> publisher(writer_side, writer_robot, qos);
  ASSERT_TRUE(waitUntil([&] { return publisher.matched() == 1 && subscriber.matched() == 1; }, match_timeout))
      << type << ": writer matched " << publisher.matched() << ", reader matched " << subscriber.matched();

  for (int variant = 0; variant < kVariants; ++variant) {
    Message sent{};
    FieldFiller filler{variant};
    forEachField(sent, filler);
    // Pre-filled with other values, so a field that take() leaves untouched fails the comparison.
    Message received{};
    FieldFiller other_filler{variant + 1, 17};
    forEachField(received, other_filler);

    ASSERT_TRUE(publisher.write(sent)) << type << " variant " << variant;
    ASSERT_TRUE(subscriber.waitForData(5s)) << type << " variant " << variant;
    ASSERT_TRUE(subscriber.take(received)) << type << " variant " << variant;
    expectEveryFieldEqual(sent, received, type + " variant " + std::to_string(variant));
  }
  Message nothing{};
  EXPECT_FALSE(subscriber.take(nothing)) << type;
  EXPECT_TRUE(publisher.waitForAcknowledgments(2s)) << type;
  EXPECT_EQ(publisher.status().samples_written, kVariants) << type;
  EXPECT_EQ(publisher.status().write_failures, 0) << type;
  EXPECT_EQ(subscriber.status().samples_taken, kVariants) << type;
  EXPECT_EQ(subscriber.status().samples_rejected, 0) << type;
}

// ---- helper processes: this test binary, re-run with a filter selecting one CycloneDdsChildProcess test ------

// Spawns /proc/self/exe running `test` with `variable`=`domain` in its environment (posix_spawn: no fork of a
// process that already runs middleware threads). Kills and reaps the child when destroyed.
class ChildProcess {
 public:
  ChildProcess(const std::string& test, const char* variable, int domain) {
    const std::string filter = "--gtest_filter=" + test;
    const std::string setting = std::string(variable) + "=" + std::to_string(domain);
    std::vector<char*> environment;
    for (char** entry = environ; *entry != nullptr; ++entry) environment.push_back(*entry);
    environment.push_back(const_cast<char*>(setting.c_str()));
    environment.push_back(nullptr);
    char program[] = "/proc/self/exe";
    char* arguments[] = {program, const_cast<char*>(filter.c_str()), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);  // its gtest chatter
    spawn_error_ = posix_spawn(&pid_, program, &actions, nullptr, arguments, environment.data());
    posix_spawn_file_actions_destroy(&actions);
    if (spawn_error_ != 0) pid_ = -1;
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() { kill(); }

  bool running() const { return pid_ > 0; }
  std::string error() const { return std::strerror(spawn_error_); }
  // SIGKILL and reap; true if it was running.
  bool kill() {
    if (pid_ <= 0) return false;
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    return true;
  }

 private:
  pid_t pid_ = -1;
  int spawn_error_ = 0;
};

constexpr const char* kEchoDomainVariable = "RMC_CYCLONEDDS_TEST_ECHO_DOMAIN";
constexpr const char* kEchoIn = "echo_in";
constexpr const char* kEchoOut = "echo_out";

QosProfile echoProfile() {
  QosProfile qos = reliableProfile();
  qos.depth = 16;
  // Transient local: a sample is not lost when one side's endpoint has matched before the other's.
  qos.durability = Durability::kTransientLocal;
  return qos;
}

// One topic of the echo helper: everything taken from echo_in is written back unchanged to echo_out.
template <TopicId kTopic>
class Echo {
 public:
  explicit Echo(Participant& participant)
      : in_(participant, kEchoIn, echoProfile()), out_(participant, kEchoOut, echoProfile()) {}
  void pump() {
    while (in_.take(message_)) out_.write(message_);
  }

 private:
  Subscriber<kTopic> in_;
  Publisher<kTopic> out_;
  MessageOf<kTopic> message_{};
};

// ---- 1. round trip of every type ----------------------------------------------------------------------------

TEST(CycloneDdsBackend, EveryTypeRoundTripsBitExactlyBetweenTwoParticipants) {
  const auto writer_side = makeCycloneParticipant(170, "roundtrip-writer");
  const auto reader_side = makeCycloneParticipant(170, "roundtrip-reader");
  EXPECT_EQ(writer_side->backend(), "cyclonedds");
  EXPECT_EQ(writer_side->domainId(), 170);
  roundTripEveryField<TopicId::kJointState>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kSetpoint>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kEstimate>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kTorqueCommand>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kGoal>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kStatus>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kSafetyEvent>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kSafetyRequest>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kDiagnostics>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kParameterRequest>(*writer_side, *reader_side);
  roundTripEveryField<TopicId::kParameterReply>(*writer_side, *reader_side);
}

// The echo helper process of the next test (runs until killed, 30 s at most).
TEST(CycloneDdsChildProcess, EchoEveryType) {
  const char* domain_text = std::getenv(kEchoDomainVariable);
  if (domain_text == nullptr) GTEST_SKIP() << "helper process of EveryTypeRoundTripsBitExactlyThroughAnotherProcess";
  const auto participant = makeCycloneParticipant(std::atoi(domain_text), "echo-child");
  Echo<TopicId::kJointState> joint_state(*participant);
  Echo<TopicId::kSetpoint> setpoint(*participant);
  Echo<TopicId::kEstimate> estimate(*participant);
  Echo<TopicId::kTorqueCommand> torque_command(*participant);
  Echo<TopicId::kGoal> goal(*participant);
  Echo<TopicId::kStatus> status(*participant);
  Echo<TopicId::kSafetyEvent> safety_event(*participant);
  Echo<TopicId::kSafetyRequest> safety_request(*participant);
  Echo<TopicId::kDiagnostics> diagnostics(*participant);
  for (int round = 0; round < 30000; ++round) {
    joint_state.pump();
    setpoint.pump();
    estimate.pump();
    torque_command.pump();
    goal.pump();
    status.pump();
    safety_event.pump();
    safety_request.pump();
    diagnostics.pump();
    std::this_thread::sleep_for(1ms);
  }
}

// The same as above over UDP (loopback) through another process, so the received bytes are deserialised from the
// wire: two CDR encodings and decodings per sample, and still every bit of every field survives.
TEST(CycloneDdsBackend, EveryTypeRoundTripsBitExactlyThroughAnotherProcess) {
  constexpr int kDomain = 182;
  const auto participant = makeCycloneParticipant(kDomain, "echo-parent");
  ChildProcess echo("CycloneDdsChildProcess.EchoEveryType", kEchoDomainVariable, kDomain);
  ASSERT_TRUE(echo.running()) << echo.error();
  const QosProfile qos = echoProfile();
  roundTripEveryField<TopicId::kJointState>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kSetpoint>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kEstimate>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kTorqueCommand>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kGoal>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kStatus>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kSafetyEvent>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kSafetyRequest>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
  roundTripEveryField<TopicId::kDiagnostics>(*participant, *participant, qos, kEchoIn, kEchoOut, 10s);
}

// ---- 2. matched counts, deadline, liveliness ----------------------------------------------------------------

TEST(CycloneDdsBackend, MatchedCountsAndDeadlineMissedAfterTheWriterStops) {
  const auto writer_side = makeCycloneParticipant(171, "deadline-writer");
  const auto reader_side = makeCycloneParticipant(171, "deadline-reader");
  QosProfile qos;  // best effort, keep last 1
  qos.deadline = 20ms;

  std::atomic<int> reader_deadline_events{0};
  std::atomic<std::int32_t> reader_deadline_event_count{0};
  std::atomic<std::int64_t> first_miss_ns{0};
  std::atomic<int> matched_events{0};
  const EventCallback reader_events = [&](const Event& event) {
    if (event.kind == EventKind::kMatched) matched_events.fetch_add(1);
    if (event.kind != EventKind::kDeadlineMissed) return;
    EXPECT_EQ(event.topic, TopicId::kJointState);
    reader_deadline_events.fetch_add(1);
    reader_deadline_event_count.store(event.count);
    std::int64_t expected = 0;
    first_miss_ns.compare_exchange_strong(expected, monotonicNs());
  };
  std::atomic<int> writer_deadline_events{0};
  const EventCallback writer_events = [&](const Event& event) {
    if (event.kind == EventKind::kDeadlineMissed) writer_deadline_events.fetch_add(1);
  };

  Subscriber<TopicId::kJointState> first_reader(*reader_side, kRobot, qos, reader_events);
  Subscriber<TopicId::kJointState> second_reader(*reader_side, kRobot, qos);
  Publisher<TopicId::kJointState> writer(*writer_side, kRobot, qos, writer_events);
  ASSERT_TRUE(waitUntil([&] { return writer.matched() == 2 && first_reader.matched() == 1 &&
                                     second_reader.matched() == 1; }, 5s))
      << "writer matched " << writer.matched() << ", readers " << first_reader.matched() << ", "
      << second_reader.matched();
  EXPECT_GE(matched_events.load(), 1);

  // A sample every 2 ms: well inside the 20 ms deadline.
  JointState message{};
  std::int64_t last_write_ns = 0;
  for (int step = 0; step < 10; ++step) {
    message.step = step;
    ASSERT_TRUE(writer.write(message));
    last_write_ns = monotonicNs();
    std::this_thread::sleep_for(2ms);
  }
  EXPECT_EQ(first_reader.status().deadline_missed, 0);

  ASSERT_TRUE(waitUntil([&] { return first_reader.status().deadline_missed >= 1 && reader_deadline_events >= 1 &&
                                     writer.status().deadline_missed >= 1; }, 2s))
      << "reader misses " << first_reader.status().deadline_missed << ", reader events " << reader_deadline_events
      << ", writer misses " << writer.status().deadline_missed;
  const double first_miss_ms = static_cast<double>(first_miss_ns.load() - last_write_ns) * 1e-6;
  std::printf("[ measured ] first requested-deadline miss %.2f ms after the last write (deadline 20 ms)\n",
              first_miss_ms);
  RecordProperty("first_deadline_miss_ms", std::to_string(first_miss_ms));
  EXPECT_GE(first_miss_ms, 15.0);   // not before the deadline (timer granularity aside)
  EXPECT_LE(first_miss_ms, 500.0);  // and promptly
  EXPECT_GE(reader_deadline_event_count.load(), 1);
  EXPECT_GE(writer_deadline_events.load(), 1);
  EXPECT_GE(second_reader.status().deadline_missed, 1);  // no callback there: the status alone
  EXPECT_EQ(first_reader.status().incompatible_qos, 0);
}

TEST(CycloneDdsBackend, ReaderReportsWriterGoneWithinTwoLeasesAfterTheWriterIsDeleted) {
  const auto writer_side = makeCycloneParticipant(172, "liveliness-writer");
  const auto reader_side = makeCycloneParticipant(172, "liveliness-reader");
  QosProfile qos = reliableProfile();
  qos.liveliness_lease = 100ms;

  std::atomic<std::int32_t> last_alive_event{-1};
  Subscriber<TopicId::kTorqueCommand> reader(*reader_side, kRobot, qos, [&](const Event& event) {
    if (event.kind == EventKind::kLivelinessChanged) last_alive_event.store(event.count);
  });
  auto writer = std::make_unique<Publisher<TopicId::kTorqueCommand>>(*writer_side, kRobot, qos);
  ASSERT_TRUE(waitUntil([&] { return writer->matched() == 1 && reader.status().alive_writers == 1; }, 5s))
      << "matched " << writer->matched() << ", alive " << reader.status().alive_writers;
  EXPECT_EQ(last_alive_event.load(), 1);

  TorqueCommand command{};
  command.step = 7;
  ASSERT_TRUE(writer->write(command));
  ASSERT_TRUE(reader.waitForData(2s));
  TorqueCommand received{};
  ASSERT_TRUE(reader.take(received));
  EXPECT_EQ(received.step, 7);

  const std::int64_t deleted_ns = monotonicNs();
  writer.reset();
  const bool gone = waitUntil([&] { return reader.status().alive_writers == 0; }, 200ms);  // 2 x lease
  const double gone_ms = millisecondsSince(deleted_ns);
  const ReaderStatus status = reader.status();
  std::printf("[ measured ] writer deleted: alive %d, not alive %d, matched %d after %.2f ms (lease 100 ms)\n",
              status.alive_writers, status.not_alive_writers, status.matched, gone_ms);
  RecordProperty("writer_deleted_alive_drop_ms", std::to_string(gone_ms));
  EXPECT_TRUE(gone) << "alive writers still " << status.alive_writers;
  EXPECT_LE(gone_ms, 200.0);
  EXPECT_EQ(last_alive_event.load(), 0);
  // The writer's unregister notice is an invalid sample: take() skips it, and it is not a rejected sample.
  EXPECT_FALSE(reader.waitForData(50ms));
  EXPECT_FALSE(reader.take(received));
  EXPECT_EQ(reader.status().samples_taken, 1);
  EXPECT_EQ(reader.status().samples_rejected, 0);
}

// The helper process of the next test: a writer with a 100 ms lease that writes until it is killed.
TEST(CycloneDdsChildProcess, LivelinessWriterUntilKilled) {
  const char* domain_text = std::getenv(kChildDomainVariable);
  if (domain_text == nullptr) GTEST_SKIP() << "helper process of LivelinessLostWithinTwoLeasesWhenWriterIsKilled";
  const auto participant = makeCycloneParticipant(std::atoi(domain_text), "liveliness-child");
  QosProfile qos = reliableProfile();
  qos.liveliness_lease = 100ms;
  Publisher<TopicId::kTorqueCommand> writer(*participant, kRobot, qos);
  TorqueCommand command{};
  for (int step = 0; step < 3000; ++step) {  // 30 s at most, if nobody kills us
    command.step = step;
    writer.write(command);
    std::this_thread::sleep_for(10ms);
  }
}

TEST(CycloneDdsBackend, LivelinessLostWithinTwoLeasesWhenWriterProcessIsKilled) {
  constexpr int kDomain = 173;
  const auto reader_side = makeCycloneParticipant(kDomain, "liveliness-reader");
  QosProfile qos = reliableProfile();
  qos.liveliness_lease = 100ms;
  std::atomic<std::int64_t> not_alive_event_ns{0};
  Subscriber<TopicId::kTorqueCommand> reader(*reader_side, kRobot, qos, [&](const Event& event) {
    std::int64_t expected = 0;
    if (event.kind == EventKind::kLivelinessChanged && event.count2 >= 1)
      not_alive_event_ns.compare_exchange_strong(expected, monotonicNs());
  });

  ChildProcess writer_process("CycloneDdsChildProcess.LivelinessWriterUntilKilled", kChildDomainVariable, kDomain);
  ASSERT_TRUE(writer_process.running()) << writer_process.error();

  TorqueCommand received{};
  ASSERT_TRUE(waitUntil([&] { return reader.status().alive_writers == 1 && reader.take(received); }, 10s))
      << "no live writer from the helper process: alive " << reader.status().alive_writers;

  const std::int64_t killed_ns = monotonicNs();
  ASSERT_TRUE(writer_process.kill());  // SIGKILL: no goodbye on the wire, only the lease can tell
  const bool lost = waitUntil([&] { return reader.status().not_alive_writers >= 1; }, 1s);
  const double lost_ms = millisecondsSince(killed_ns);
  const double event_ms = not_alive_event_ns.load() ? static_cast<double>(not_alive_event_ns - killed_ns) * 1e-6 : -1;
  const ReaderStatus status = reader.status();
  std::printf("[ measured ] writer process killed: not alive after %.2f ms (event %.2f ms), alive %d, not alive %d, "
              "matched %d (lease 100 ms)\n",
              lost_ms, event_ms, status.alive_writers, status.not_alive_writers, status.matched);
  RecordProperty("writer_killed_not_alive_ms", std::to_string(lost_ms));
  ASSERT_TRUE(lost) << "the reader still reports the killed writer alive";
  EXPECT_EQ(status.alive_writers, 0);
  EXPECT_LE(event_ms, 200.0);  // 2 x lease
  EXPECT_GT(event_ms, 0.0);
}

// ---- 3. best effort keep last 1 --------------------------------------------------------------------------------

TEST(CycloneDdsBackend, BestEffortKeepLastOneKeepsOnlyTheNewestOfABurst) {
  const auto writer_side = makeCycloneParticipant(174, "burst-writer");
  const auto reader_side = makeCycloneParticipant(174, "burst-reader");
  const QosProfile qos;  // best effort, volatile, keep last 1
  Subscriber<TopicId::kSetpoint> reader(*reader_side, kRobot, qos);
  Publisher<TopicId::kSetpoint> writer(*writer_side, kRobot, qos);
  ASSERT_TRUE(waitUntil([&] { return writer.matched() == 1 && reader.matched() == 1; }, 5s));

  Setpoint received{};
  const std::int64_t wait_start_ns = monotonicNs();
  EXPECT_FALSE(reader.waitForData(30ms));
  const double waited_ms = millisecondsSince(wait_start_ns);
  EXPECT_GE(waited_ms, 25.0);
  EXPECT_LE(waited_ms, 1000.0);
  EXPECT_FALSE(reader.take(received));

  Setpoint message{};
  constexpr int kBurst = 50;
  for (int step = 0; step < kBurst; ++step) {
    message.step = step;
    message.q_d.assign(std::vector<double>(static_cast<std::size_t>(step % 16 + 1), step).data(),
                       static_cast<std::size_t>(step % 16 + 1));
    ASSERT_TRUE(writer.write(message));
  }
  ASSERT_TRUE(reader.waitForData(2s));
  std::this_thread::sleep_for(50ms);  // let any straggler of the burst arrive: it would replace the newest
  ASSERT_TRUE(reader.take(received));
  EXPECT_EQ(received.step, kBurst - 1);
  EXPECT_EQ(received.q_d.size(), static_cast<std::size_t>((kBurst - 1) % 16 + 1));
  EXPECT_FALSE(reader.take(received));
  EXPECT_EQ(reader.status().samples_taken, 1);
  EXPECT_EQ(writer.status().samples_written, kBurst);
}

// ---- 4. incompatible QoS ---------------------------------------------------------------------------------------

TEST(CycloneDdsBackend, ReliableReaderAndBestEffortWriterReportIncompatibleQos) {
  const auto writer_side = makeCycloneParticipant(175, "incompatible-writer");
  const auto reader_side = makeCycloneParticipant(175, "incompatible-reader");
  QosProfile reader_qos = reliableProfile();
  QosProfile writer_qos = reliableProfile();
  writer_qos.reliability = Reliability::kBestEffort;

  std::atomic<std::int32_t> reader_event_count{0};
  std::atomic<std::int32_t> writer_event_count{0};
  Subscriber<TopicId::kGoal> reader(*reader_side, kRobot, reader_qos, [&](const Event& event) {
    if (event.kind == EventKind::kIncompatibleQos) reader_event_count.store(event.count);
  });
  Publisher<TopicId::kGoal> writer(*writer_side, kRobot, writer_qos, [&](const Event& event) {
    if (event.kind == EventKind::kIncompatibleQos) writer_event_count.store(event.count);
  });
  ASSERT_TRUE(waitUntil([&] { return reader.status().incompatible_qos >= 1 && writer.status().incompatible_qos >= 1 &&
                                     reader_event_count >= 1 && writer_event_count >= 1; }, 5s))
      << "reader " << reader.status().incompatible_qos << " (event " << reader_event_count << "), writer "
      << writer.status().incompatible_qos << " (event " << writer_event_count << ")";
  EXPECT_EQ(reader.matched(), 0);
  EXPECT_EQ(writer.matched(), 0);
}

// ---- 5. several participants of one process on one domain -------------------------------------------------------

TEST(CycloneDdsBackend, SeveralParticipantsOfOneProcessShareTheLoopbackDomain) {
  constexpr int kDomain = 176;
  auto first = makeCycloneParticipant(kDomain, "first");
  auto second = makeCycloneParticipant(kDomain, "second");  // the domain exists already: must still work

  // Both directions.
  std::atomic<int> data_available_events{0};
  Publisher<TopicId::kSafetyRequest> first_writer(*first, kRobot, reliableProfile());
  Subscriber<TopicId::kSafetyRequest> second_reader(*second, kRobot, reliableProfile(), [&](const Event& event) {
    if (event.kind == EventKind::kDataAvailable && event.topic == TopicId::kSafetyRequest) data_available_events++;
  });
  Publisher<TopicId::kSafetyEvent> second_writer(*second, kRobot, reliableProfile());
  Subscriber<TopicId::kSafetyEvent> first_reader(*first, kRobot, reliableProfile());
  ASSERT_TRUE(waitUntil([&] { return first_writer.matched() == 1 && second_writer.matched() == 1; }, 5s));
  SafetyRequest request{};
  request.request_id = 11;
  ASSERT_TRUE(first_writer.write(request));
  SafetyEvent event{};
  event.event_id = 22;
  ASSERT_TRUE(second_writer.write(event));
  ASSERT_TRUE(second_reader.waitForData(2s));
  ASSERT_TRUE(first_reader.waitForData(2s));
  SafetyRequest received_request{};
  SafetyEvent received_event{};
  ASSERT_TRUE(second_reader.take(received_request));
  ASSERT_TRUE(first_reader.take(received_event));
  EXPECT_EQ(received_request.request_id, 11u);
  EXPECT_EQ(received_event.event_id, 22u);
  EXPECT_TRUE(waitUntil([&] { return data_available_events >= 1; }, 1s));

  // A third participant with the same configuration given explicitly joins the same (existing) domain.
  const std::string loopback =
      "<CycloneDDS><Domain Id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/>"
      "</Interfaces></General></Domain></CycloneDDS>";
  auto third = makeParticipant(cycloneOptions(kDomain, "third", false, loopback));
  Subscriber<TopicId::kSafetyRequest> third_reader(*third, kRobot, reliableProfile());
  ASSERT_TRUE(waitUntil([&] { return first_writer.matched() == 2; }, 5s)) << first_writer.matched();
  request.request_id = 12;
  ASSERT_TRUE(first_writer.write(request));
  ASSERT_TRUE(third_reader.waitForData(2s));
  ASSERT_TRUE(third_reader.take(received_request));
  EXPECT_EQ(received_request.request_id, 12u);
}

TEST(CycloneDdsBackend, DomainIsRecreatedAfterItsLastParticipantIsGone) {
  constexpr int kDomain = 177;
  for (int round = 0; round < 2; ++round) {
    auto writer_side = makeCycloneParticipant(kDomain, "round-writer");
    auto reader_side = makeCycloneParticipant(kDomain, "round-reader");
    Publisher<TopicId::kDiagnostics> writer(*writer_side, kRobot, reliableProfile());
    Subscriber<TopicId::kDiagnostics> reader(*reader_side, kRobot, reliableProfile());
    ASSERT_TRUE(waitUntil([&] { return writer.matched() == 1 && reader.matched() == 1; }, 5s)) << "round " << round;
    Diagnostics message{};
    message.step = round;
    ASSERT_TRUE(writer.write(message));
    ASSERT_TRUE(reader.waitForData(2s)) << "round " << round;
    Diagnostics received{};
    ASSERT_TRUE(reader.take(received));
    EXPECT_EQ(received.step, round);
  }
}

// ---- QoS mapping: every policy set explicitly ---------------------------------------------------------------------

TEST(CycloneDdsBackend, QosProfileMapsToEveryPolicyExplicitly) {
  using cyclonedds::EndpointKind;
  QosProfile keep_all;
  keep_all.reliability = Reliability::kReliable;
  keep_all.durability = Durability::kTransientLocal;
  keep_all.history = History::kKeepAll;
  keep_all.max_samples = 1234;
  keep_all.deadline = 2ms;
  keep_all.liveliness_lease = 50ms;
  keep_all.ownership = Ownership::kExclusive;
  keep_all.ownership_strength = 100;
  keep_all.max_blocking = 7ms;
  const QosProfile keep_last;  // best effort, volatile, keep last 1, everything off

  for (const EndpointKind kind : {EndpointKind::kReader, EndpointKind::kWriter}) {
    const bool writer = kind == EndpointKind::kWriter;
    SCOPED_TRACE(writer ? "writer" : "reader");
    {
      const cyclonedds::QosPointer qos = cyclonedds::makeEndpointQos(keep_all, kind, "rmc/x/goal");
      dds_reliability_kind_t reliability{};
      dds_duration_t max_blocking = 0;
      ASSERT_TRUE(dds_qget_reliability(qos.get(), &reliability, &max_blocking));
      EXPECT_EQ(reliability, DDS_RELIABILITY_RELIABLE);
      EXPECT_EQ(max_blocking, DDS_MSECS(7));
      dds_durability_kind_t durability{};
      ASSERT_TRUE(dds_qget_durability(qos.get(), &durability));
      EXPECT_EQ(durability, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_history_kind_t history{};
      int32_t depth = -5;
      ASSERT_TRUE(dds_qget_history(qos.get(), &history, &depth));
      EXPECT_EQ(history, DDS_HISTORY_KEEP_ALL);
      int32_t max_samples = 0, max_instances = 0, max_samples_per_instance = 0;
      ASSERT_TRUE(dds_qget_resource_limits(qos.get(), &max_samples, &max_instances, &max_samples_per_instance));
      EXPECT_EQ(max_samples, 1234);
      EXPECT_EQ(max_instances, DDS_LENGTH_UNLIMITED);
      EXPECT_EQ(max_samples_per_instance, 1234);
      dds_duration_t deadline = 0;
      ASSERT_TRUE(dds_qget_deadline(qos.get(), &deadline));
      EXPECT_EQ(deadline, DDS_MSECS(2));
      dds_liveliness_kind_t liveliness{};
      dds_duration_t lease = 0;
      ASSERT_TRUE(dds_qget_liveliness(qos.get(), &liveliness, &lease));
      EXPECT_EQ(liveliness, DDS_LIVELINESS_AUTOMATIC);
      EXPECT_EQ(lease, DDS_MSECS(50));
      dds_ownership_kind_t ownership{};
      ASSERT_TRUE(dds_qget_ownership(qos.get(), &ownership));
      EXPECT_EQ(ownership, DDS_OWNERSHIP_EXCLUSIVE);
      int32_t strength = -1;
      EXPECT_EQ(dds_qget_ownership_strength(qos.get(), &strength), writer);
      if (writer) {
        EXPECT_EQ(strength, 100);
      }
      uint32_t representations = 0;
      dds_data_representation_id_t* values = nullptr;
      ASSERT_TRUE(dds_qget_data_representation(qos.get(), &representations, &values));
      ASSERT_EQ(representations, 1u);
      EXPECT_EQ(values[0], DDS_DATA_REPRESENTATION_XCDR1);
      dds_free(values);
    }
    {
      const cyclonedds::QosPointer qos = cyclonedds::makeEndpointQos(keep_last, kind, "rmc/x/joint_state");
      dds_reliability_kind_t reliability{};
      dds_duration_t max_blocking = 0;
      ASSERT_TRUE(dds_qget_reliability(qos.get(), &reliability, &max_blocking));
      EXPECT_EQ(reliability, DDS_RELIABILITY_BEST_EFFORT);
      dds_durability_kind_t durability{};
      ASSERT_TRUE(dds_qget_durability(qos.get(), &durability));
      EXPECT_EQ(durability, DDS_DURABILITY_VOLATILE);
      dds_history_kind_t history{};
      int32_t depth = 0;
      ASSERT_TRUE(dds_qget_history(qos.get(), &history, &depth));
      EXPECT_EQ(history, DDS_HISTORY_KEEP_LAST);
      EXPECT_EQ(depth, 1);
      int32_t max_samples = 0, max_instances = 0, max_samples_per_instance = 0;
      ASSERT_TRUE(dds_qget_resource_limits(qos.get(), &max_samples, &max_instances, &max_samples_per_instance));
      EXPECT_EQ(max_samples, DDS_LENGTH_UNLIMITED);
      dds_duration_t deadline = 0;
      ASSERT_TRUE(dds_qget_deadline(qos.get(), &deadline));
      EXPECT_EQ(deadline, DDS_INFINITY);  // 0 = off
      dds_liveliness_kind_t liveliness{};
      dds_duration_t lease = 0;
      ASSERT_TRUE(dds_qget_liveliness(qos.get(), &liveliness, &lease));
      EXPECT_EQ(lease, DDS_INFINITY);
      dds_ownership_kind_t ownership{};
      ASSERT_TRUE(dds_qget_ownership(qos.get(), &ownership));
      EXPECT_EQ(ownership, DDS_OWNERSHIP_SHARED);
    }
  }
  QosProfile bad = keep_last;
  bad.depth = 0;
  EXPECT_THROW(cyclonedds::makeEndpointQos(bad, EndpointKind::kReader, "rmc/x/joint_state"), std::runtime_error);
  bad = keep_all;
  bad.max_samples = 0;
  EXPECT_THROW(cyclonedds::makeEndpointQos(bad, EndpointKind::kWriter, "rmc/x/goal"), std::runtime_error);
  EXPECT_STREQ(cyclonedds::policyName(DDS_RELIABILITY_QOS_POLICY_ID), "RELIABILITY");
}

// ---- lifetimes and errors -------------------------------------------------------------------------------------------

TEST(CycloneDdsBackend, ReadersAndWritersOutliveTheirParticipantObject) {
  constexpr int kDomain = 178;
  auto writer_side = makeCycloneParticipant(kDomain, "short-lived-writer-side");
  auto reader_side = makeCycloneParticipant(kDomain, "short-lived-reader-side");
  auto writer = std::make_unique<Publisher<TopicId::kStatus>>(*writer_side, kRobot, reliableProfile());
  auto reader = std::make_unique<Subscriber<TopicId::kStatus>>(*reader_side, kRobot, reliableProfile());
  writer_side.reset();  // the DDS participant stays alive as long as its endpoints
  reader_side.reset();
  ASSERT_TRUE(waitUntil([&] { return writer->matched() == 1 && reader->matched() == 1; }, 5s));
  ServiceStatus message{};
  message.pid = 4242;
  ASSERT_TRUE(writer->write(message));
  ASSERT_TRUE(reader->waitForData(2s));
  ServiceStatus received{};
  ASSERT_TRUE(reader->take(received));
  EXPECT_EQ(received.pid, 4242u);
  reader.reset();  // in either order
  writer.reset();
}

TEST(CycloneDdsBackend, ConcurrentCreationOfReadersAndWritersOnOneParticipant) {
  constexpr int kDomain = 181;
  const auto participant = makeCycloneParticipant(kDomain, "concurrent");
  constexpr int kThreads = 4;
  constexpr int kPerThread = 4;
  std::vector<std::unique_ptr<RawWriter>> writers[kThreads];
  std::vector<std::unique_ptr<RawReader>> readers[kThreads];
  std::atomic<int> failures{0};
  {
    std::vector<std::jthread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        try {
          for (int i = 0; i < kPerThread; ++i) {
            // Two topics created concurrently by every thread: each must exist once, with its type.
            const TopicId topic = i % 2 == 0 ? TopicId::kGoal : TopicId::kSafetyRequest;
            writers[t].push_back(participant->createWriter(topic, topicName(kRobot, topic), reliableProfile(), {}));
            readers[t].push_back(participant->createReader(topic, topicName(kRobot, topic), reliableProfile(), {}));
          }
        } catch (const std::exception& error) {
          ADD_FAILURE() << error.what();
          failures++;
        }
      });
    }
  }
  ASSERT_EQ(failures.load(), 0);
  // Each topic has kThreads * kPerThread / 2 writers and as many readers, all matched with each other.
  constexpr int kPerTopic = kThreads * kPerThread / 2;
  EXPECT_TRUE(waitUntil([&] {
    for (int t = 0; t < kThreads; ++t)
      for (int i = 0; i < kPerThread; ++i)
        if (writers[t][i]->status().matched != kPerTopic || readers[t][i]->status().matched != kPerTopic) return false;
    return true;
  }, 5s)) << "writer 0 matched " << writers[0][0]->status().matched << ", reader 0 matched "
           << readers[0][0]->status().matched << ", expected " << kPerTopic;
}

TEST(CycloneDdsBackend, ErrorsNameTheTopic) {
  const auto participant = makeCycloneParticipant(179, "errors");
  const std::string name = topicName(kRobot, TopicId::kJointState);
  const auto writer = participant->createWriter(TopicId::kJointState, name, reliableProfile(), {});
  // The same topic name with another type.
  try {
    participant->createReader(TopicId::kSetpoint, name, reliableProfile(), {});
    ADD_FAILURE() << "expected std::runtime_error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
  }
  // An inconsistent profile.
  QosProfile bad = reliableProfile();
  bad.depth = 0;
  const std::string setpoint_name = topicName(kRobot, TopicId::kSetpoint);
  try {
    participant->createReader(TopicId::kSetpoint, setpoint_name, bad, {});
    ADD_FAILURE() << "expected std::runtime_error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find(setpoint_name), std::string::npos) << error.what();
  }
  // A configuration Cyclone refuses, on a domain not created yet.
  EXPECT_THROW(makeParticipant(cycloneOptions(180, "bad-config", false, "<CycloneDDS><Nonsense")), std::runtime_error);
}

}  // namespace
}  // namespace rmc::transport
