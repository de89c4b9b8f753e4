// Internals of the Fast DDS backend (participant, writers, readers), shared by participant.cpp and
// test_hooks.cpp. Nothing outside common/src/transport/fastdds/ includes this header.
#pragma once

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <array>
#include <atomic>
#include <map>
#include <memory>
#include <condition_variable>
#include <mutex>
#include <string>

#include "convert.hpp"
#include "rmc/transport/transport.hpp"

namespace rmc::transport::fastdds {

namespace fdds = eprosima::fastdds::dds;

// The DomainParticipant with its one Publisher and one Subscriber, registered types and topics. Shared (by
// shared_ptr) between the Participant object and every writer and reader created from it, so that endpoints may
// outlive the Participant object; the DDS participant is deleted when the last of them goes.
class ParticipantCore {
 public:
  explicit ParticipantCore(const ParticipantOptions& options);
  ~ParticipantCore();
  ParticipantCore(const ParticipantCore&) = delete;
  ParticipantCore& operator=(const ParticipantCore&) = delete;

  int domainId() const { return domain_id_; }
  bool dataSharing() const { return data_sharing_; }
  // With DDS Security: the permissions document (empty when security is off), for error messages.
  const std::string& permissionsFile() const { return permissions_file_; }
  // Why an endpoint could not be created: the permissions when security is on, else the QoS.
  std::string endpointFailureHint(const std::string& qos_text) const {
    return permissions_file_.empty()
               ? "QoS inconsistent for Fast DDS? " + qos_text
               : "not allowed by the permissions " + permissions_file_ + " of this identity, or QoS inconsistent: " + qos_text;
  }
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  // Serialises entity creation and deletion (Fast DDS's factories are not meant to be raced against each other).
  std::mutex& entityMutex() { return entity_mutex_; }
  // The topic named `topic_name`, created on first use (registering the type once); the caller holds
  // entityMutex(). Throws std::runtime_error if the name is already used for another message type.
  fdds::Topic* topicLocked(TopicId topic, const std::string& topic_name);

 private:
  void registerTypeLocked(TopicId topic);

  // Keeps the factory alive until our participant is deleted (static destruction order at exit).
  std::shared_ptr<fdds::DomainParticipantFactory> factory_;
  int domain_id_ = 0;
  bool data_sharing_ = true;
  std::string permissions_file_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::mutex entity_mutex_;
  std::array<bool, kTopicCount> type_registered_{};
  struct TopicEntry {
    TopicId id;
    fdds::Topic* topic;
  };
  std::map<std::string, TopicEntry> topics_;
};

// ---- writers -----------------------------------------------------------------------------------------------
class WriterBase : public RawWriter, private fdds::DataWriterListener {
 public:
  WriterBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
             const QosProfile& qos, EventCallback events);
  ~WriterBase() override;
  WriterBase(const WriterBase&) = delete;
  WriterBase& operator=(const WriterBase&) = delete;

  WriterStatus status() const override;
  bool waitForAcknowledgments(Nanoseconds timeout) override;

 protected:
  // Writes the generated sample; counts success and failure.
  bool writeSample(void* fast_sample);

 private:
  void on_publication_matched(fdds::DataWriter* writer, const fdds::PublicationMatchedStatus& info) override;
  void on_offered_deadline_missed(fdds::DataWriter* writer, const fdds::OfferedDeadlineMissedStatus& status) override;
  void on_offered_incompatible_qos(fdds::DataWriter* writer,
                                   const fdds::OfferedIncompatibleQosStatus& status) override;
  void on_liveliness_lost(fdds::DataWriter* writer, const fdds::LivelinessLostStatus& status) override;
  void notify(EventKind kind, std::int32_t count, std::int32_t count2 = 0) const;

  std::shared_ptr<ParticipantCore> core_;
  TopicId topic_;
  std::string topic_name_;
  EventCallback events_;
  fdds::DataWriter* writer_ = nullptr;
  std::atomic<std::int32_t> matched_{0};
  std::atomic<std::int32_t> deadline_missed_{0};
  std::atomic<std::int32_t> liveliness_lost_{0};
  std::atomic<std::int32_t> incompatible_qos_{0};
  std::atomic<std::int64_t> samples_written_{0};
  std::atomic<std::int64_t> write_failures_{0};
  std::atomic<bool> incompatible_logged_{false};
};

template <TopicId kTopic>
class FastDdsWriter final : public WriterBase {
 public:
  using Message = MessageOf<kTopic>;

  FastDdsWriter(std::shared_ptr<ParticipantCore> core, const std::string& topic_name, const QosProfile& qos,
                EventCallback events)
      : WriterBase(std::move(core), kTopic, topic_name, qos, std::move(events)) {
    reserveBounds(sample_);
  }

  bool write(const void* message) override {
    std::lock_guard lock(sample_mutex_);
    toFast(*static_cast<const Message*>(message), sample_);
    return writeSample(&sample_);
  }

  // Tests only (test_hooks.cpp): converts `message`, lets `mutate` alter the generated sample (e.g. lengthen a
  // sequence past its bound, which no neutral message can express), then writes it.
  template <class Mutate>
  bool writeMutated(const Message& message, Mutate&& mutate) {
    std::lock_guard lock(sample_mutex_);
    toFast(message, sample_);
    mutate(sample_);
    return writeSample(&sample_);
  }

 private:
  std::mutex sample_mutex_;  // the one preallocated sample; uncontended in normal use (one writing thread)
  FastSampleOf<kTopic> sample_;
};

// ---- readers -----------------------------------------------------------------------------------------------
class ReaderBase : public RawReader, private fdds::DataReaderListener {
 public:
  ReaderBase(std::shared_ptr<ParticipantCore> core, TopicId topic, const std::string& topic_name,
             const QosProfile& qos, EventCallback events);
  ~ReaderBase() override;
  ReaderBase(const ReaderBase&) = delete;
  ReaderBase& operator=(const ReaderBase&) = delete;

  bool take(void* message, std::uint64_t* writer) override;
  bool waitForData(Nanoseconds timeout) override;
  ReaderStatus status() const override;

 protected:
  // Per type: the preallocated generated sample, its bound check and its conversion.
  virtual void* fastSample() = 0;
  virtual bool fastSampleFitsBounds() const = 0;
  virtual void convertFastSample(void* message) const = 0;

 private:
  // Takes samples into fastSample() until one is valid and within bounds (skipping writer-gone notifications,
  // counting and dropping out-of-bound samples); false when the reader has no more. Caller holds take_mutex_.
  bool takeAcceptableLocked();

  void on_data_available(fdds::DataReader* reader) override;
  void on_subscription_matched(fdds::DataReader* reader, const fdds::SubscriptionMatchedStatus& info) override;
  void on_requested_deadline_missed(fdds::DataReader* reader,
                                    const fdds::RequestedDeadlineMissedStatus& status) override;
  void on_liveliness_changed(fdds::DataReader* reader, const fdds::LivelinessChangedStatus& status) override;
  void on_requested_incompatible_qos(fdds::DataReader* reader,
                                     const fdds::RequestedIncompatibleQosStatus& status) override;
  void notify(EventKind kind, std::int32_t count, std::int32_t count2 = 0) const;

  std::shared_ptr<ParticipantCore> core_;
  TopicId topic_;
  std::string topic_name_;
  EventCallback events_;
  fdds::DataReader* reader_ = nullptr;
  std::mutex take_mutex_;
  std::uint64_t pending_writer_ = 0;   // writer id of the sample in fastSample()
  bool has_pending_ = false;  // fastSample() holds an accepted sample that waitForData took ahead of take()
  // waitForData sleeps on this, woken by on_data_available: measured, DataReader::wait_for_unread_message
  // (2.9) woke late enough to make a lockstep step ~2x slower.
  std::mutex data_mutex_;
  std::condition_variable data_ready_;
  std::uint64_t data_events_ = 0;
  std::atomic<std::int32_t> matched_{0};
  std::atomic<std::int32_t> deadline_missed_{0};
  std::atomic<std::int32_t> alive_writers_{0};
  std::atomic<std::int32_t> not_alive_writers_{0};
  std::atomic<std::int32_t> incompatible_qos_{0};
  std::atomic<std::int64_t> samples_taken_{0};
  std::atomic<std::int64_t> samples_rejected_{0};
  std::atomic<bool> incompatible_logged_{false};
};

template <TopicId kTopic>
class FastDdsReader final : public ReaderBase {
 public:
  using Message = MessageOf<kTopic>;

  FastDdsReader(std::shared_ptr<ParticipantCore> core, const std::string& topic_name, const QosProfile& qos,
                EventCallback events)
      : ReaderBase(std::move(core), kTopic, topic_name, qos, std::move(events)) {
    reserveBounds(sample_);
  }

 protected:
  void* fastSample() override { return &sample_; }
  bool fastSampleFitsBounds() const override { return fitsBounds(sample_); }
  void convertFastSample(void* message) const override { fromFast(sample_, *static_cast<Message*>(message)); }

 private:
  FastSampleOf<kTopic> sample_;
};

// ---- participant -------------------------------------------------------------------------------------------
class FastDdsParticipant final : public Participant {
 public:
  explicit FastDdsParticipant(const ParticipantOptions& options);
  std::string_view backend() const override { return "fastdds"; }
  int domainId() const override { return core_->domainId(); }
  std::unique_ptr<RawWriter> createWriter(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override;
  std::unique_ptr<RawReader> createReader(TopicId topic, const std::string& topic_name, const QosProfile& qos,
                                          EventCallback events) override;
  const std::shared_ptr<ParticipantCore>& core() const { return core_; }

 private:
  std::shared_ptr<ParticipantCore> core_;
};

}  // namespace rmc::transport::fastdds
