// The in-process transport: every participant of a process on the same domain id shares one bus; a write
// copies the (trivially copyable) message into each matched reader's queue. Used to run the services in one
// process (unit tests, `--dds inprocess`). Emulates matching, keep-last/keep-all and transient-local; DDS
// deadline and liveliness events do not exist here (the subscribers' local watchdogs still work).
#include <algorithm>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <vector>

#include "backends.hpp"

namespace rmc::transport {

namespace {

std::size_t messageSize(TopicId topic) {
  switch (topic) {
    case TopicId::kJointState: return sizeof(JointState);
    case TopicId::kSetpoint: return sizeof(Setpoint);
    case TopicId::kEstimate: return sizeof(Estimate);
    case TopicId::kTorqueCommand: return sizeof(TorqueCommand);
    case TopicId::kGoal: return sizeof(Goal);
    case TopicId::kStatus: return sizeof(ServiceStatus);
    case TopicId::kSafetyEvent: return sizeof(SafetyEvent);
    case TopicId::kSafetyRequest: return sizeof(SafetyRequest);
    case TopicId::kDiagnostics: return sizeof(Diagnostics);
  }
  return 0;
}

// A FIFO of fixed-size byte records; capacity grows only for keep-all beyond the preallocated size.
class SampleQueue {
 public:
  void configure(std::size_t record_size, std::size_t capacity) {
    record_size_ = record_size;
    storage_.assign(record_size * capacity, 0);
    capacity_ = capacity;
  }
  bool full() const { return count_ == capacity_; }
  std::size_t size() const { return count_; }
  void grow() {
    std::vector<unsigned char> bigger(record_size_ * capacity_ * 2);
    for (std::size_t i = 0; i < count_; ++i)
      std::memcpy(&bigger[i * record_size_], &storage_[((head_ + i) % capacity_) * record_size_], record_size_);
    storage_.swap(bigger);
    head_ = 0;
    capacity_ *= 2;
  }
  void dropOldest() {
    head_ = (head_ + 1) % capacity_;
    --count_;
  }
  void push(const void* record) {
    std::memcpy(&storage_[((head_ + count_) % capacity_) * record_size_], record, record_size_);
    ++count_;
  }
  bool pop(void* record) {
    if (!count_) return false;
    std::memcpy(record, &storage_[head_ * record_size_], record_size_);
    dropOldest();
    return true;
  }

 private:
  std::vector<unsigned char> storage_;
  std::size_t record_size_ = 0, capacity_ = 0, head_ = 0, count_ = 0;
};

class InProcessReader;
class InProcessWriter;

struct TopicEntry {
  TopicId topic{};
  std::vector<InProcessReader*> readers;
  std::vector<InProcessWriter*> writers;
};

// One bus per domain id, shared by the participants of the process.
class Bus {
 public:
  static std::shared_ptr<Bus> forDomain(int domain_id) {
    static std::mutex registry_mutex;
    static std::map<int, std::weak_ptr<Bus>> registry;
    std::lock_guard lock(registry_mutex);
    std::shared_ptr<Bus> bus = registry[domain_id].lock();
    if (!bus) {
      bus = std::make_shared<Bus>();
      registry[domain_id] = bus;
    }
    return bus;
  }
  std::recursive_mutex mutex;   // a data callback may write (with it held)
  std::map<std::string, TopicEntry> topics;
};

class InProcessReader final : public RawReader {
 public:
  InProcessReader(std::shared_ptr<Bus> bus, TopicId topic, std::string name, const QosProfile& qos,
                  EventCallback events)
      : bus_(std::move(bus)), topic_(topic), name_(std::move(name)), qos_(qos), events_(std::move(events)) {
    const std::size_t capacity =
        qos.history == History::kKeepAll ? std::min<std::size_t>(static_cast<std::size_t>(qos.max_samples), 256)
                                         : static_cast<std::size_t>(std::max(1, qos.depth));
    queue_.configure(messageSize(topic) + sizeof(std::uint64_t), capacity);
  }
  ~InProcessReader() override;
  void attach();

  bool take(void* message, std::uint64_t* writer) override {
    std::lock_guard lock(mutex_);
    if (!queue_.pop(record_.data())) return false;
    std::memcpy(message, record_.data(), messageSize(topic_));
    if (writer) std::memcpy(writer, record_.data() + messageSize(topic_), sizeof *writer);
    ++status_.samples_taken;
    return true;
  }
  bool waitForData(Nanoseconds timeout) override {
    std::unique_lock lock(mutex_);
    return ready_.wait_for(lock, timeout, [&] { return queue_.size() > 0; });
  }
  ReaderStatus status() const override {
    std::lock_guard lock(mutex_);
    return status_;
  }

  // Called by writers with the bus mutex held (recursive: a data callback may write, as the services'
  // callbacks do).
  void deliver(const void* message, std::uint64_t writer) {
    {
      std::lock_guard lock(mutex_);
      std::memcpy(record_.data(), message, messageSize(topic_));
      std::memcpy(record_.data() + messageSize(topic_), &writer, sizeof writer);
      if (queue_.full()) {
        if (qos_.history == History::kKeepAll && queue_.size() < static_cast<std::size_t>(qos_.max_samples))
          queue_.grow();
        else
          queue_.dropOldest();
      }
      queue_.push(record_.data());
    }
    ready_.notify_all();
    if (events_) events_(Event{EventKind::kDataAvailable, topic_, 1, 0});
  }
  void matchedChanged(int delta) {
    int now = 0;
    {
      std::lock_guard lock(mutex_);
      status_.matched += delta;
      status_.alive_writers = status_.matched;
      now = status_.matched;
    }
    if (events_) events_(Event{EventKind::kMatched, topic_, now, 0});
  }
  const QosProfile& qos() const { return qos_; }

 private:
  std::shared_ptr<Bus> bus_;
  TopicId topic_;
  std::string name_;
  QosProfile qos_;
  EventCallback events_;
  mutable std::mutex mutex_;
  std::condition_variable ready_;
  SampleQueue queue_;
  std::vector<unsigned char> record_ = std::vector<unsigned char>(messageSize(topic_) + sizeof(std::uint64_t));
  ReaderStatus status_;
};

bool compatible(const QosProfile& writer, const QosProfile& reader) {
  // The DDS request/offer rules that matter here: reliability, durability and ownership kind.
  if (reader.reliability == Reliability::kReliable && writer.reliability == Reliability::kBestEffort) return false;
  if (reader.durability == Durability::kTransientLocal && writer.durability == Durability::kVolatile) return false;
  return reader.ownership == writer.ownership;
}

class InProcessWriter final : public RawWriter {
 public:
  InProcessWriter(std::shared_ptr<Bus> bus, TopicId topic, std::string name, const QosProfile& qos,
                  EventCallback events)
      : bus_(std::move(bus)), topic_(topic), name_(std::move(name)), qos_(qos), events_(std::move(events)) {
    if (qos.durability == Durability::kTransientLocal)
      history_.configure(messageSize(topic), static_cast<std::size_t>(std::max(1, qos.depth)));
    std::lock_guard lock(bus_->mutex);
    TopicEntry& entry = bus_->topics[name_];
    entry.topic = topic;
    entry.writers.push_back(this);
    for (InProcessReader* reader : entry.readers) {
      if (!compatible(qos_, reader->qos())) continue;
      reader->matchedChanged(+1);
      matchedChanged(+1);
    }
  }
  ~InProcessWriter() override {
    std::lock_guard lock(bus_->mutex);
    TopicEntry& entry = bus_->topics[name_];
    std::erase(entry.writers, this);
    for (InProcessReader* reader : entry.readers)
      if (compatible(qos_, reader->qos())) reader->matchedChanged(-1);
  }
  bool write(const void* message) override {
    std::lock_guard lock(bus_->mutex);
    TopicEntry& entry = bus_->topics[name_];
    for (InProcessReader* reader : entry.readers)
      if (compatible(qos_, reader->qos())) reader->deliver(message, id());
    if (qos_.durability == Durability::kTransientLocal) {
      if (history_.full()) history_.dropOldest();
      history_.push(message);
    }
    ++status_.samples_written;
    return true;
  }
  WriterStatus status() const override {
    std::lock_guard lock(bus_->mutex);
    return status_;
  }
  bool waitForAcknowledgments(Nanoseconds) override { return true; }   // delivery is synchronous

  // With the bus mutex held: replays the transient-local history to a late-joining reader.
  void replayTo(InProcessReader& reader) {
    if (qos_.durability != Durability::kTransientLocal) return;
    SampleQueue copy = history_;
    std::vector<unsigned char> record(messageSize(topic_));
    while (copy.pop(record.data())) reader.deliver(record.data(), id());
  }
  void matchedChanged(int delta) {
    status_.matched += delta;
    if (events_) events_(Event{EventKind::kMatched, topic_, status_.matched, 0});
  }
  const QosProfile& qos() const { return qos_; }
  std::uint64_t id() const { return reinterpret_cast<std::uintptr_t>(this); }

 private:
  std::shared_ptr<Bus> bus_;
  TopicId topic_;
  std::string name_;
  QosProfile qos_;
  EventCallback events_;
  WriterStatus status_;
  SampleQueue history_;
};

void InProcessReader::attach() {
  std::lock_guard lock(bus_->mutex);
  TopicEntry& entry = bus_->topics[name_];
  entry.topic = topic_;
  entry.readers.push_back(this);
  for (InProcessWriter* writer : entry.writers) {
    if (!compatible(writer->qos(), qos_)) continue;
    writer->matchedChanged(+1);
    matchedChanged(+1);
    if (qos_.durability == Durability::kTransientLocal) writer->replayTo(*this);
  }
}

InProcessReader::~InProcessReader() {
  std::lock_guard lock(bus_->mutex);
  TopicEntry& entry = bus_->topics[name_];
  std::erase(entry.readers, this);
  for (InProcessWriter* writer : entry.writers)
    if (compatible(writer->qos(), qos_)) writer->matchedChanged(-1);
}

class InProcessParticipant final : public Participant {
 public:
  explicit InProcessParticipant(const ParticipantOptions& options)
      : bus_(Bus::forDomain(options.domain_id)), domain_id_(options.domain_id) {}
  std::string_view backend() const override { return "inprocess"; }
  int domainId() const override { return domain_id_; }
  std::unique_ptr<RawWriter> createWriter(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override {
    return std::make_unique<InProcessWriter>(bus_, topic, topic_name, qos, std::move(events));
  }
  std::unique_ptr<RawReader> createReader(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override {
    auto reader = std::make_unique<InProcessReader>(bus_, topic, topic_name, qos, std::move(events));
    reader->attach();
    return reader;
  }

 private:
  std::shared_ptr<Bus> bus_;
  int domain_id_;
};

}  // namespace

std::unique_ptr<Participant> makeInProcessParticipant(const ParticipantOptions& options) {
  return std::make_unique<InProcessParticipant>(options);
}

}  // namespace rmc::transport
