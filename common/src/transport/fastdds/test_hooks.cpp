#include "test_hooks.hpp"

#include <stdexcept>

#include "participant.hpp"

namespace rmc::transport::fastdds_testing {

struct UncheckedJointStateWriter::Impl {
  Impl(std::shared_ptr<fastdds::ParticipantCore> core, const std::string& topic_name, const QosProfile& qos)
      : writer(std::move(core), topic_name, qos, {}) {}
  fastdds::FastDdsWriter<TopicId::kJointState> writer;
};

UncheckedJointStateWriter::UncheckedJointStateWriter(Participant& participant, const std::string& topic_name,
                                                     const QosProfile& qos) {
  auto* fast_participant = dynamic_cast<fastdds::FastDdsParticipant*>(&participant);
  if (fast_participant == nullptr) throw std::invalid_argument("UncheckedJointStateWriter needs a fastdds participant");
  impl_ = std::make_unique<Impl>(fast_participant->core(), topic_name, qos);
}

UncheckedJointStateWriter::~UncheckedJointStateWriter() = default;

bool UncheckedJointStateWriter::writeWithQLength(const JointState& message, std::size_t q_length) {
  return impl_->writer.writeMutated(message, [q_length](rmc::msg::JointState& sample) {
    sample.q().resize(q_length);
    for (std::size_t i = 0; i < q_length; ++i) sample.q()[i] = static_cast<double>(i) + 0.5;
  });
}

WriterStatus UncheckedJointStateWriter::status() const { return impl_->writer.status(); }

}  // namespace rmc::transport::fastdds_testing
