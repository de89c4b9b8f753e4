// Fast DDS backend: round trip of every message type (bit-exact), bound checks on take, QoS events (matched,
// deadline, liveliness, incompatible QoS), keep-last semantics, endpoint lifetimes. Two participants in one
// process, loopback only, DDS domains 150..169 (one per test, see tests/transport/README.md). Every wait is
// bounded: a failure never hangs.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "../../common/src/transport/backends.hpp"
#include "../../common/src/transport/fastdds/test_hooks.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

extern char** environ;

namespace rmc::transport {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

ParticipantOptions fastOptions(int domain_id, const std::string& name, bool shared_memory = true) {
  ParticipantOptions options;
  options.backend = "fastdds";
  options.domain_id = domain_id;
  options.name = name;
  options.loopback_only = true;
  options.fastdds_shared_memory = shared_memory;
  return options;
}

QosProfile reliableKeepAll(std::int32_t max_samples = 64) {
  QosProfile qos;
  qos.reliability = Reliability::kReliable;
  qos.durability = Durability::kVolatile;
  qos.history = History::kKeepAll;
  qos.max_samples = max_samples;
  qos.max_blocking = 1s;
  return qos;
}

QosProfile bestEffortKeepLast1() {
  QosProfile qos;
  qos.reliability = Reliability::kBestEffort;
  qos.history = History::kKeepLast;
  qos.depth = 1;
  return qos;
}

// Polls `condition` every millisecond until it holds or `timeout` passes; returns its last value.
bool waitUntil(const std::function<bool()>& condition, Clock::duration timeout) {
  const auto deadline = Clock::now() + timeout;
  while (!condition()) {
    if (Clock::now() >= deadline) return condition();
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

double millisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Counts the events of one endpoint (the callback runs on middleware threads: atomics only).
struct EventLog {
  static constexpr std::size_t kKinds = 6;
  std::array<std::atomic<int>, kKinds> counts{};
  std::array<std::atomic<int>, kKinds> last_count{};
  std::array<std::atomic<int>, kKinds> last_count2{};

  EventCallback callback() {
    return [this](const Event& event) {
      const auto kind = static_cast<std::size_t>(event.kind);
      counts[kind].fetch_add(1);
      last_count[kind].store(event.count);
      last_count2[kind].store(event.count2);
    };
  }
  int count(EventKind kind) const { return counts[static_cast<std::size_t>(kind)].load(); }
  int last(EventKind kind) const { return last_count[static_cast<std::size_t>(kind)].load(); }
  int last2(EventKind kind) const { return last_count2[static_cast<std::size_t>(kind)].load(); }
};

// ---- distinct field values -----------------------------------------------------------------------------
double fromBits(std::uint64_t bits) { return std::bit_cast<double>(bits); }

// Doubles whose bits a careless conversion would change: NaN payloads (quiet, negative, signalling), -0.0,
// denormals, infinities, extremes.
const std::array<double, 12> kSpecialDoubles = {
    fromBits(0x7ff8000000000123ULL),  // quiet NaN with payload
    fromBits(0xfff800000000beefULL),  // negative quiet NaN with payload
    fromBits(0x7ff0000000000001ULL),  // signalling NaN
    fromBits(0x8000000000000000ULL),  // -0.0
    fromBits(0x0000000000000001ULL),  // smallest denormal
    fromBits(0x800fffffffffffffULL),  // largest negative denormal
    std::numeric_limits<double>::infinity(),
    -std::numeric_limits<double>::infinity(),
    std::numeric_limits<double>::max(),
    std::numeric_limits<double>::min(),
    0.1,
    -3.141592653589793,
};

enum class Variant { kFull, kEmpty, kMixed };

// Fills every field (forEachField) with a value distinct from every other field's, so a swapped or forgotten
// field in a conversion is detected.
struct FieldFiller {
  Variant variant;
  std::uint64_t counter = 1;

  double nextDouble() {
    const std::uint64_t n = counter++;
    if (n % 2 == 0) return kSpecialDoubles[(n / 2) % kSpecialDoubles.size()];
    return 1000.0 + static_cast<double>(n) * 0.001;
  }

  void operator()(const char*, bool& value) {
    value = variant == Variant::kFull || (variant == Variant::kMixed && counter++ % 2 == 0);
  }
  void operator()(const char*, double& value) { value = variant == Variant::kEmpty ? -0.0 : nextDouble(); }
  template <class Integer>
    requires std::is_integral_v<Integer>
  void operator()(const char*, Integer& value) {
    const auto n = static_cast<Integer>(counter++);
    switch (variant) {
      case Variant::kFull: value = static_cast<Integer>(std::numeric_limits<Integer>::max() - n); break;
      case Variant::kEmpty: value = static_cast<Integer>(std::numeric_limits<Integer>::min() + n); break;
      case Variant::kMixed: value = static_cast<Integer>(n * 37 + 5); break;
    }
  }
  template <std::size_t N>
  void operator()(const char*, BoundedVector<N>& vector) {
    const std::size_t size = variant == Variant::kFull ? N : variant == Variant::kEmpty ? 0 : 1 + counter % (N - 1);
    ASSERT_TRUE(vector.resize(size));
    for (std::size_t i = 0; i < size; ++i) vector[i] = nextDouble();
  }
  template <std::size_t N>
  void operator()(const char* name, BoundedString<N>& text) {
    std::string value;
    switch (variant) {
      case Variant::kFull:  // exactly N characters, printable and varied
        for (std::size_t i = 0; i < N; ++i) value.push_back(static_cast<char>('!' + (i + counter) % 94));
        break;
      case Variant::kEmpty: break;
      case Variant::kMixed: value = std::string(name) + "-\xc3\xa9-" + std::to_string(counter); break;
    }
    ++counter;
    ASSERT_TRUE(text.assign(value)) << name;
  }
};

// Every field as (name, exact bytes of the value): sizes and contents, not padding or unused capacity.
struct FieldBytes {
  std::vector<std::pair<std::string, std::string>> fields;

  template <class Scalar>
    requires std::is_arithmetic_v<Scalar>
  void operator()(const char* name, const Scalar& value) {
    std::string bytes(sizeof value, '\0');
    std::memcpy(bytes.data(), &value, sizeof value);
    fields.emplace_back(name, std::move(bytes));
  }
  template <std::size_t N>
  void operator()(const char* name, const BoundedVector<N>& vector) {
    std::string bytes = "size " + std::to_string(vector.size()) + ":";
    bytes.append(reinterpret_cast<const char*>(vector.data()), vector.size() * sizeof(double));
    fields.emplace_back(name, std::move(bytes));
  }
  template <std::size_t N>
  void operator()(const char* name, const BoundedString<N>& text) {
    fields.emplace_back(name, "string:" + text.str());
  }
};

template <class Message>
FieldBytes bytesOf(const Message& message) {
  FieldBytes bytes;
  forEachField(message, bytes);
  return bytes;
}

template <class Message>
void expectFieldsIdentical(const Message& expected, const Message& actual, const std::string& context) {
  const FieldBytes expected_bytes = bytesOf(expected);
  const FieldBytes actual_bytes = bytesOf(actual);
  ASSERT_EQ(expected_bytes.fields.size(), actual_bytes.fields.size());
  for (std::size_t i = 0; i < expected_bytes.fields.size(); ++i) {
    EXPECT_EQ(expected_bytes.fields[i].second, actual_bytes.fields[i].second)
        << context << ": field " << expected_bytes.fields[i].first;
  }
}

template <class Visitor, std::size_t... I>
void forAllTopicsImpl(Visitor& visitor, std::index_sequence<I...>) {
  (visitor.template operator()<kAllTopics[I]>(), ...);
}
template <class Visitor>
void forAllTopics(Visitor&& visitor) {
  forAllTopicsImpl(visitor, std::make_index_sequence<kTopicCount>{});
}

// ---- 1. every type round-trips bit-exactly --------------------------------------------------------------
TEST(FastDdsBackend, EveryTypeRoundTripsBitExactly) {
  auto writer_side = makeParticipant(fastOptions(150, "roundtrip-writer"));
  auto reader_side = makeParticipant(fastOptions(150, "roundtrip-reader"));
  ASSERT_EQ(writer_side->backend(), "fastdds");
  ASSERT_EQ(writer_side->domainId(), 150);

  std::vector<std::unique_ptr<RawReader>> readers;
  std::vector<std::unique_ptr<RawWriter>> writers;
  for (TopicId topic : kAllTopics) {
    const std::string name = topicName("roundtrip", topic);
    readers.push_back(reader_side->createReader(topic, name, reliableKeepAll(), {}));
    writers.push_back(writer_side->createWriter(topic, name, reliableKeepAll(), {}));
  }
  const auto match_start = Clock::now();
  for (std::size_t i = 0; i < kTopicCount; ++i) {
    ASSERT_TRUE(waitUntil([&] { return writers[i]->status().matched == 1 && readers[i]->status().matched == 1; }, 10s))
        << "topic " << topicKey(kAllTopics[i]) << " never matched";
  }
  std::printf("[ info ] 9 topic pairs matched after %.1f ms\n", millisecondsSince(match_start));

  std::size_t index = 0;
  forAllTopics([&]<TopicId kTopic>() {
    using Message = MessageOf<kTopic>;
    RawWriter& writer = *writers[index];
    RawReader& reader = *readers[index];
    ++index;
    const std::array<Variant, 3> variants = {Variant::kFull, Variant::kEmpty, Variant::kMixed};
    std::array<Message, 3> sent{};
    for (std::size_t v = 0; v < variants.size(); ++v) {
      forEachField(sent[v], FieldFiller{variants[v]});
      ASSERT_TRUE(writer.write(&sent[v])) << topicKey(kTopic);
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
      ASSERT_TRUE(reader.waitForData(5s)) << topicKey(kTopic) << " variant " << v << " never arrived";
      Message received{};
      ASSERT_TRUE(reader.take(&received, nullptr)) << topicKey(kTopic);
      expectFieldsIdentical(sent[v], received, std::string(topicKey(kTopic)) + " variant " + std::to_string(v));
    }
    Message extra{};
    EXPECT_FALSE(reader.take(&extra, nullptr)) << topicKey(kTopic) << ": more samples than written";
    EXPECT_EQ(reader.status().samples_taken, 3);
    EXPECT_EQ(reader.status().samples_rejected, 0);
    EXPECT_EQ(writer.status().samples_written, 3);
    EXPECT_EQ(writer.status().write_failures, 0);
    EXPECT_TRUE(writer.waitForAcknowledgments(2s)) << topicKey(kTopic);
  });
}

// Writer and reader of one topic in one participant share the topic; the endpoints outlive the Participant
// object; a topic name cannot carry two types.
TEST(FastDdsBackend, SameParticipantTopicReuseAndLifetimes) {
  auto participant = makeParticipant(fastOptions(151, "single"));
  const std::string name = topicName("single", TopicId::kSetpoint);
  auto reader = participant->createReader(TopicId::kSetpoint, name, reliableKeepAll(), {});
  auto writer = participant->createWriter(TopicId::kSetpoint, name, reliableKeepAll(), {});
  EXPECT_THROW(participant->createWriter(TopicId::kGoal, name, reliableKeepAll(), {}), std::runtime_error);

  participant.reset();  // the DDS participant lives on while its endpoints do
  ASSERT_TRUE(waitUntil([&] { return writer->status().matched == 1 && reader->status().matched == 1; }, 10s));
  Setpoint sent{};
  forEachField(sent, FieldFiller{Variant::kMixed});
  ASSERT_TRUE(writer->write(&sent));
  ASSERT_TRUE(reader->waitForData(5s));
  Setpoint received{};
  ASSERT_TRUE(reader->take(&received, nullptr));
  expectFieldsIdentical(sent, received, "setpoint in one participant");
  reader.reset();  // endpoints are destroyed in any order; the last one deletes the participant
  writer.reset();
}

// ---- 2. over-long sequences on the wire are rejected by take() ------------------------------------------
TEST(FastDdsBackend, SequenceLongerThanItsBoundIsRejectedOnTake) {
  auto writer_side = makeParticipant(fastOptions(152, "unchecked-writer"));
  auto reader_side = makeParticipant(fastOptions(152, "bounded-reader"));
  const std::string name = topicName("bounds", TopicId::kJointState);
  auto reader = reader_side->createReader(TopicId::kJointState, name, reliableKeepAll(), {});
  fastdds_testing::UncheckedJointStateWriter unchecked(*writer_side, name, reliableKeepAll());
  ASSERT_TRUE(waitUntil([&] { return unchecked.status().matched == 1 && reader->status().matched == 1; }, 10s));

  JointState base{};
  forEachField(base, FieldFiller{Variant::kMixed});

  // Only an over-long sample is there: waitForData must not report it, take() must not return it.
  ASSERT_TRUE(unchecked.writeWithQLength(base, kMaxDof + 1));  // Fast DDS writes it without complaint
  EXPECT_FALSE(reader->waitForData(500ms));
  EXPECT_EQ(reader->status().samples_rejected, 1);
  JointState received{};
  EXPECT_FALSE(reader->take(&received, nullptr));

  // A sample at the bound, a far longer one, then a short one. Fast DDS's writer refuses a payload above the
  // type's maximum serialised size (write() false: 1000 doubles do not get out), so the far longer one is
  // written with the other fields empty: 4 x bound fits in the payload of a full sample.
  ASSERT_TRUE(unchecked.writeWithQLength(base, kMaxDof));
  EXPECT_FALSE(unchecked.writeWithQLength(base, 1000));
  ASSERT_TRUE(unchecked.writeWithQLength(JointState{}, 4 * kMaxDof));
  ASSERT_TRUE(unchecked.writeWithQLength(base, 3));
  std::vector<std::size_t> sizes;
  const auto deadline = Clock::now() + 5s;
  while (sizes.size() < 2 && Clock::now() < deadline) {
    if (reader->waitForData(100ms) && reader->take(&received, nullptr)) {
      sizes.push_back(received.q.size());
      EXPECT_EQ(received.robot, base.robot);
      EXPECT_EQ(received.step, base.step);
      for (std::size_t i = 0; i < received.q.size(); ++i) EXPECT_EQ(received.q[i], static_cast<double>(i) + 0.5);
    }
  }
  EXPECT_EQ(sizes, (std::vector<std::size_t>{kMaxDof, 3}));
  EXPECT_FALSE(reader->take(&received, nullptr));
  const ReaderStatus status = reader->status();
  EXPECT_EQ(status.samples_rejected, 2);
  EXPECT_EQ(status.samples_taken, 2);
}

// ---- 3. matched, deadline, liveliness ---------------------------------------------------------------------
TEST(FastDdsBackend, MatchedDeadlineAndLivelinessEvents) {
  // UDP only, data sharing off: the other transport configuration.
  auto writer_side = makeParticipant(fastOptions(153, "events-writer", /*shared_memory=*/false));
  auto reader_side = makeParticipant(fastOptions(153, "events-reader", /*shared_memory=*/false));
  QosProfile qos = bestEffortKeepLast1();
  qos.deadline = 20ms;
  qos.liveliness_lease = 100ms;
  const std::string name = topicName("events", TopicId::kTorqueCommand);

  EventLog reader_events;
  EventLog writer_events;
  auto reader = reader_side->createReader(TopicId::kTorqueCommand, name, qos, reader_events.callback());
  auto writer = writer_side->createWriter(TopicId::kTorqueCommand, name, qos, writer_events.callback());

  ASSERT_TRUE(waitUntil([&] { return writer->status().matched == 1 && reader->status().matched == 1; }, 10s));
  EXPECT_GE(reader_events.count(EventKind::kMatched), 1);
  EXPECT_EQ(reader_events.last(EventKind::kMatched), 1);
  EXPECT_GE(writer_events.count(EventKind::kMatched), 1);
  EXPECT_EQ(writer_events.last(EventKind::kMatched), 1);

  // Deadlines run from the first sample: write faster than the deadline, then stop.
  TorqueCommand command{};
  forEachField(command, FieldFiller{Variant::kMixed});
  Clock::duration longest_gap{};
  auto last_write = Clock::now();
  for (int i = 0; i < 10; ++i) {
    command.step = i;
    ASSERT_TRUE(writer->write(&command));
    const auto now = Clock::now();
    if (i > 0) longest_gap = std::max(longest_gap, now - last_write);
    last_write = now;
    std::this_thread::sleep_for(5ms);
  }
  const int misses_while_writing = reader->status().deadline_missed;
  const auto stopped = last_write;
  ASSERT_TRUE(waitUntil([&] { return reader->status().deadline_missed > misses_while_writing; }, 2s));
  const double first_reader_miss_ms = millisecondsSince(stopped);
  ASSERT_TRUE(waitUntil([&] { return writer->status().deadline_missed > 0; }, 2s));
  const double first_writer_miss_ms = millisecondsSince(stopped);
  EXPECT_GE(reader_events.count(EventKind::kDeadlineMissed), 1);
  EXPECT_GE(writer_events.count(EventKind::kDeadlineMissed), 1);
  EXPECT_GE(reader_events.last(EventKind::kDeadlineMissed), 1);

  // AUTOMATIC liveliness is asserted by the participant (announcement period lease / 3): the writer stays
  // alive while silent, for several leases.
  ASSERT_TRUE(waitUntil([&] { return reader->status().alive_writers == 1; }, 2s));
  std::this_thread::sleep_for(350ms);
  ReaderStatus silent = reader->status();
  EXPECT_EQ(silent.alive_writers, 1);
  EXPECT_EQ(silent.not_alive_writers, 0);
  EXPECT_EQ(writer->status().liveliness_lost, 0);
  const double silent_ms = millisecondsSince(stopped);
  std::printf("[ info ] deadline 20 ms: misses while writing every 5 ms (longest gap %.1f ms): %d; first reader "
              "miss %.1f ms and first writer miss %.1f ms after the last write; %d reader / %d writer misses in "
              "%.0f ms of silence\n",
              std::chrono::duration<double, std::milli>(longest_gap).count(), misses_while_writing,
              first_reader_miss_ms, first_writer_miss_ms, silent.deadline_missed, writer->status().deadline_missed,
              silent_ms);
  // No miss while writing, unless a loaded machine stretched a 5 ms sleep towards the deadline.
  if (longest_gap < 15ms) {
    EXPECT_EQ(misses_while_writing, 0);
  }
  EXPECT_GT(silent.deadline_missed, 5);  // ~ silent_ms / 20 ms

  // Writer gone: within 2 x lease the reader sees it (Fast DDS unmatches a deleted writer at once, which
  // drops alive_writers to 0, rather than counting it not-alive).
  const int liveliness_events_before = reader_events.count(EventKind::kLivelinessChanged);
  const auto destroyed = Clock::now();
  writer.reset();
  ASSERT_TRUE(waitUntil([&] {
    const ReaderStatus s = reader->status();
    return s.alive_writers == 0 || s.not_alive_writers > 0;
  }, 2s));
  const double liveliness_ms = millisecondsSince(destroyed);
  ASSERT_TRUE(waitUntil([&] { return reader->status().matched == 0; }, 2s));
  const double unmatched_ms = millisecondsSince(destroyed);
  const ReaderStatus gone = reader->status();
  std::printf("[ info ] lease 100 ms, writer deleted: liveliness changed after %.1f ms (alive %d, not alive %d), "
              "reader unmatched after %.1f ms\n",
              liveliness_ms, gone.alive_writers, gone.not_alive_writers, unmatched_ms);
  EXPECT_LT(liveliness_ms, 200.0);
  EXPECT_GT(reader_events.count(EventKind::kLivelinessChanged), liveliness_events_before);
  EXPECT_EQ(reader_events.last(EventKind::kLivelinessChanged), gone.alive_writers);
  EXPECT_EQ(reader_events.last2(EventKind::kLivelinessChanged), gone.not_alive_writers);
  EXPECT_EQ(reader_events.last(EventKind::kMatched), 0);
}

// ---- 4. best effort keep-last-1 keeps the newest ---------------------------------------------------------
TEST(FastDdsBackend, BestEffortKeepLastOneKeepsTheNewest) {
  auto writer_side = makeParticipant(fastOptions(154, "burst-writer"));
  auto reader_side = makeParticipant(fastOptions(154, "burst-reader"));
  const std::string name = topicName("burst", TopicId::kJointState);
  EventLog reader_events;
  auto reader = reader_side->createReader(TopicId::kJointState, name, bestEffortKeepLast1(), reader_events.callback());
  auto writer = writer_side->createWriter(TopicId::kJointState, name, bestEffortKeepLast1(), {});
  ASSERT_TRUE(waitUntil([&] { return writer->status().matched == 1 && reader->status().matched == 1; }, 10s));

  JointState state{};
  forEachField(state, FieldFiller{Variant::kFull});
  constexpr int kBurst = 100;
  for (int step = 0; step < kBurst; ++step) {
    state.step = step;
    ASSERT_TRUE(writer->write(&state));
  }
  ASSERT_TRUE(waitUntil([&] { return reader_events.count(EventKind::kDataAvailable) > 0; }, 2s));
  std::this_thread::sleep_for(200ms);  // let every sample of the burst land
  JointState received{};
  ASSERT_TRUE(reader->waitForData(1s));
  ASSERT_TRUE(reader->take(&received, nullptr));
  EXPECT_EQ(received.step, kBurst - 1);
  EXPECT_FALSE(reader->take(&received, nullptr));
  EXPECT_EQ(reader->status().samples_taken, 1);
  EXPECT_EQ(writer->status().samples_written, kBurst);
}

// ---- 5. incompatible QoS is reported ---------------------------------------------------------------------
TEST(FastDdsBackend, IncompatibleQosIsReported) {
  auto writer_side = makeParticipant(fastOptions(155, "incompatible-writer", /*shared_memory=*/false));
  auto reader_side = makeParticipant(fastOptions(155, "incompatible-reader", /*shared_memory=*/false));
  const std::string name = topicName("incompatible", TopicId::kGoal);
  QosProfile reader_qos = reliableKeepAll();
  QosProfile writer_qos = reliableKeepAll();
  writer_qos.reliability = Reliability::kBestEffort;
  EventLog reader_events;
  EventLog writer_events;
  auto reader = reader_side->createReader(TopicId::kGoal, name, reader_qos, reader_events.callback());
  auto writer = writer_side->createWriter(TopicId::kGoal, name, writer_qos, writer_events.callback());

  const auto start = Clock::now();
  ASSERT_TRUE(waitUntil([&] {
    return reader_events.count(EventKind::kIncompatibleQos) > 0 || writer_events.count(EventKind::kIncompatibleQos) > 0;
  }, 5s));
  std::this_thread::sleep_for(100ms);  // the other side may report too
  std::printf("[ info ] incompatible QoS reported after %.1f ms: reader %d (status %d), writer %d (status %d)\n",
              millisecondsSince(start), reader_events.count(EventKind::kIncompatibleQos),
              reader->status().incompatible_qos, writer_events.count(EventKind::kIncompatibleQos),
              writer->status().incompatible_qos);
  EXPECT_GT(reader->status().incompatible_qos + writer->status().incompatible_qos, 0);
  EXPECT_EQ(reader->status().matched, 0);
  EXPECT_EQ(writer->status().matched, 0);
}

// ---- the QoS table: every profile is accepted by Fast DDS and matches itself --------------------------------
TEST(FastDdsBackend, EveryProfileOfTheQosTableCreatesAndMatches) {
  auto writer_side = makeParticipant(fastOptions(156, "table-writer"));
  auto reader_side = makeParticipant(fastOptions(156, "table-reader"));
  std::vector<std::unique_ptr<RawReader>> readers;
  std::vector<std::unique_ptr<RawWriter>> writers;
  std::vector<std::string> labels;
  for (Mode mode : {Mode::kRealTime, Mode::kLockstep}) {
    for (TopicId topic : kAllTopics) {
      const std::string robot = mode == Mode::kRealTime ? "realtime" : "lockstep";
      const QosProfile qos = qosFor(topic, mode);
      const std::string name = topicName(robot, topic);
      ASSERT_NO_THROW(readers.push_back(reader_side->createReader(topic, name, qos, {}))) << name;
      ASSERT_NO_THROW(writers.push_back(writer_side->createWriter(topic, name, qos, {}))) << name;
      labels.push_back(name);
    }
  }
  for (std::size_t i = 0; i < labels.size(); ++i) {
    EXPECT_TRUE(waitUntil([&] { return writers[i]->status().matched == 1 && readers[i]->status().matched == 1; }, 10s))
        << labels[i];
  }
}

// Transient local: a late reader gets the writer's last sample only (writer keep last 1).
TEST(FastDdsBackend, TransientLocalLateJoinerGetsTheLastSample) {
  auto writer_side = makeParticipant(fastOptions(157, "status-writer"));
  QosProfile writer_qos = qosFor(TopicId::kStatus, Mode::kRealTime);
  writer_qos.depth = 1;
  const std::string name = topicName("late", TopicId::kStatus);
  auto writer = writer_side->createWriter(TopicId::kStatus, name, writer_qos, {});
  ServiceStatus status{};
  forEachField(status, FieldFiller{Variant::kMixed});
  status.state = service_state::kWaiting;
  ASSERT_TRUE(writer->write(&status));
  status.state = service_state::kRunning;
  ASSERT_TRUE(writer->write(&status));

  auto reader_side = makeParticipant(fastOptions(157, "status-reader"));
  auto reader = reader_side->createReader(TopicId::kStatus, name, qosFor(TopicId::kStatus, Mode::kRealTime), {});
  ASSERT_TRUE(reader->waitForData(10s));
  ServiceStatus received{};
  ASSERT_TRUE(reader->take(&received, nullptr));
  expectFieldsIdentical(status, received, "late-joined status");
  EXPECT_FALSE(reader->waitForData(200ms));
  EXPECT_TRUE(writer->waitForAcknowledgments(2s));
}

// Lockstep profile: reliable keep-all delivers every sample in order.
TEST(FastDdsBackend, ReliableKeepAllDeliversEverySampleInOrder) {
  auto writer_side = makeParticipant(fastOptions(158, "lockstep-writer"));
  auto reader_side = makeParticipant(fastOptions(158, "lockstep-reader"));
  const QosProfile qos = qosFor(TopicId::kEstimate, Mode::kLockstep);
  const std::string name = topicName("lockstep", TopicId::kEstimate);
  auto reader = reader_side->createReader(TopicId::kEstimate, name, qos, {});
  auto writer = writer_side->createWriter(TopicId::kEstimate, name, qos, {});
  ASSERT_TRUE(waitUntil([&] { return writer->status().matched == 1 && reader->status().matched == 1; }, 10s));
  Estimate estimate{};
  forEachField(estimate, FieldFiller{Variant::kFull});
  constexpr int kSamples = 500;
  for (int step = 0; step < kSamples; ++step) {
    estimate.step = step;
    ASSERT_TRUE(writer->write(&estimate));
  }
  int expected_step = 0;
  Estimate received{};
  const auto deadline = Clock::now() + 10s;
  while (expected_step < kSamples && Clock::now() < deadline) {
    if (!reader->waitForData(100ms)) continue;
    while (reader->take(&received, nullptr)) {
      ASSERT_EQ(received.step, expected_step);
      ++expected_step;
    }
  }
  EXPECT_EQ(expected_step, kSamples);
  EXPECT_TRUE(writer->waitForAcknowledgments(2s));
}

// Vendor refusals and inexpressible profiles become std::runtime_error naming the domain or topic.
TEST(FastDdsBackend, ErrorsNameTheDomainOrTopic) {
  // Domain 233 is beyond Fast DDS's port mapping, and Fast DDS 2.9 calls exit() on it ("Calculated port number
  // is too high"): both the factory and the backend refuse it before Fast DDS sees it.
  EXPECT_THROW(makeParticipant(fastOptions(233, "bad-domain")), std::invalid_argument);
  try {
    makeFastDdsParticipant(fastOptions(233, "bad-domain"));
    ADD_FAILURE() << "domain 233 accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("domain 233"), std::string::npos) << error.what();
  }

  auto participant = makeParticipant(fastOptions(159, "bad-qos"));
  const std::string name = topicName("errors", TopicId::kDiagnostics);
  QosProfile no_depth = bestEffortKeepLast1();
  no_depth.depth = 0;
  for (bool writer : {true, false}) {
    try {
      if (writer) {
        participant->createWriter(TopicId::kDiagnostics, name, no_depth, {});
      } else {
        participant->createReader(TopicId::kDiagnostics, name, no_depth, {});
      }
      ADD_FAILURE() << "keep-last depth 0 accepted";
    } catch (const std::runtime_error& error) {
      EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
    }
  }
}

// Exclusive ownership: the reader takes only the strongest writer's samples.
TEST(FastDdsBackend, ExclusiveOwnershipDeliversTheStrongestWriter) {
  auto primary_side = makeParticipant(fastOptions(161, "primary"));
  auto standby_side = makeParticipant(fastOptions(161, "standby"));
  auto reader_side = makeParticipant(fastOptions(161, "owner-reader"));
  QosProfile qos = reliableKeepAll();
  qos.ownership = Ownership::kExclusive;
  const std::string name = topicName("owner", TopicId::kTorqueCommand);
  auto reader = reader_side->createReader(TopicId::kTorqueCommand, name, qos, {});
  qos.ownership_strength = 100;
  auto primary = primary_side->createWriter(TopicId::kTorqueCommand, name, qos, {});
  qos.ownership_strength = 50;
  auto standby = standby_side->createWriter(TopicId::kTorqueCommand, name, qos, {});
  ASSERT_TRUE(waitUntil([&] {
    return primary->status().matched == 1 && standby->status().matched == 1 && reader->status().matched == 2;
  }, 10s));

  TorqueCommand command{};
  for (int step = 0; step < 20; ++step) {
    command.step = step;
    ASSERT_TRUE(command.controller_id.assign("primary"));
    ASSERT_TRUE(primary->write(&command));
    ASSERT_TRUE(command.controller_id.assign("standby"));
    ASSERT_TRUE(standby->write(&command));
  }
  ASSERT_TRUE(primary->waitForAcknowledgments(2s));
  ASSERT_TRUE(standby->waitForAcknowledgments(2s));
  int from_primary = 0;
  int from_standby = 0;
  TorqueCommand received{};
  while (reader->waitForData(200ms) && reader->take(&received, nullptr)) {
    (received.controller_id == std::string_view("primary") ? from_primary : from_standby) += 1;
  }
  std::printf("[ info ] exclusive ownership: %d samples from the strength-100 writer, %d from the strength-50 one\n",
              from_primary, from_standby);
  EXPECT_EQ(from_primary, 20);
  EXPECT_EQ(from_standby, 0);
}

// ---- liveliness of a writer that stops (another process, SIGSTOP): not alive without being unmatched ----------
constexpr const char* kChildDomainVariable = "RMC_FASTDDS_TEST_CHILD_DOMAIN";

QosProfile livelinessQos() {
  QosProfile qos = bestEffortKeepLast1();
  qos.liveliness_lease = 100ms;
  return qos;
}

// Run only as the child of LivelinessLostWhenTheWriterProcessStops: writes every 10 ms for at most 20 s.
TEST(FastDdsBackend, DISABLED_LivelinessChildWriter) {
  const char* domain = std::getenv(kChildDomainVariable);
  if (domain == nullptr) GTEST_SKIP() << "child process of LivelinessLostWhenTheWriterProcessStops only";
  auto participant = makeParticipant(fastOptions(std::atoi(domain), "liveliness-child", /*shared_memory=*/false));
  auto writer = participant->createWriter(TopicId::kJointState, topicName("liveliness", TopicId::kJointState),
                                          livelinessQos(), {});
  JointState state{};
  const auto end = Clock::now() + 20s;
  for (std::int64_t step = 0; Clock::now() < end; ++step) {
    state.step = step;
    writer->write(&state);
    std::this_thread::sleep_for(10ms);
  }
}

TEST(FastDdsBackend, LivelinessLostWhenTheWriterProcessStops) {
  constexpr int kDomain = 160;
  auto reader_side = makeParticipant(fastOptions(kDomain, "liveliness-reader", /*shared_memory=*/false));
  EventLog reader_events;
  auto reader = reader_side->createReader(TopicId::kJointState, topicName("liveliness", TopicId::kJointState),
                                          livelinessQos(), reader_events.callback());

  // The child: this binary, running only the child test, with the domain in its environment.
  std::string self(4096, '\0');
  const ssize_t length = readlink("/proc/self/exe", self.data(), self.size() - 1);
  ASSERT_GT(length, 0);
  self.resize(static_cast<std::size_t>(length));
  std::string filter = "--gtest_filter=FastDdsBackend.DISABLED_LivelinessChildWriter";
  std::string also_disabled = "--gtest_also_run_disabled_tests";
  std::vector<char*> argv = {self.data(), filter.data(), also_disabled.data(), nullptr};
  std::string domain_setting = std::string(kChildDomainVariable) + "=" + std::to_string(kDomain);
  std::vector<char*> envp;
  for (char** variable = environ; *variable != nullptr; ++variable) envp.push_back(*variable);
  envp.push_back(domain_setting.data());
  envp.push_back(nullptr);
  posix_spawn_file_actions_t quiet_stdout;  // the child's gtest banner would interleave with ours
  posix_spawn_file_actions_init(&quiet_stdout);
  posix_spawn_file_actions_addopen(&quiet_stdout, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t child = -1;
  const int spawned = posix_spawn(&child, self.c_str(), &quiet_stdout, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&quiet_stdout);
  ASSERT_EQ(spawned, 0);
  struct ChildGuard {  // kills exactly our child, whatever happens below
    pid_t pid;
    ~ChildGuard() {
      kill(pid, SIGKILL);
      int status = 0;
      waitpid(pid, &status, 0);
    }
  } guard{child};

  ASSERT_TRUE(waitUntil([&] { return reader->status().matched == 1 && reader->status().alive_writers == 1; }, 10s));
  ASSERT_TRUE(reader->waitForData(5s));

  ASSERT_EQ(kill(child, SIGSTOP), 0);
  const auto stopped = Clock::now();
  ASSERT_TRUE(waitUntil([&] { return reader->status().not_alive_writers == 1; }, 2s));
  const double not_alive_ms = millisecondsSince(stopped);
  const ReaderStatus status = reader->status();
  std::printf("[ info ] lease 100 ms, writer process stopped: not alive after %.1f ms (alive %d, not alive %d, "
              "matched %d)\n", not_alive_ms, status.alive_writers, status.not_alive_writers, status.matched);
  EXPECT_LT(not_alive_ms, 200.0);  // 2 x lease
  EXPECT_EQ(status.alive_writers, 0);
  EXPECT_EQ(status.matched, 1);  // matched only drops with the participant lease (20 s)
  EXPECT_EQ(reader_events.last(EventKind::kLivelinessChanged), 0);
  EXPECT_EQ(reader_events.last2(EventKind::kLivelinessChanged), 1);

  // Resumed: alive again.
  ASSERT_EQ(kill(child, SIGCONT), 0);
  EXPECT_TRUE(waitUntil([&] { return reader->status().alive_writers == 1; }, 2s));
}

}  // namespace
}  // namespace rmc::transport
