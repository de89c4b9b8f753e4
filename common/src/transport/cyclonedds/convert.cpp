#include "convert.hpp"

namespace rmc::transport::cyclonedds {

// The neutral capacities must equal the IDL bounds (the string bounds are also checked per field).
static_assert(rmc_msg_MAX_DOF == kMaxDof);
static_assert(rmc_msg_MAX_PARAMETERS == kMaxParameters);
static_assert(rmc_msg_MAX_BOUNDS == kMaxBounds);
static_assert(rmc_msg_NAME_LENGTH == Name::kCapacity);
static_assert(rmc_msg_SCHEME_LENGTH == SchemeName::kCapacity);
static_assert(rmc_msg_TEXT_LENGTH == Text::kCapacity);

// Sequence storage per sample: the sums of the bounds of each type's sequences.
static_assert(CycloneType<JointState>::kSequenceDoubles == 5 * kMaxDof);
static_assert(CycloneType<TorqueCommand>::kSequenceDoubles == 2 * kMaxDof);
static_assert(CycloneType<Estimate>::kSequenceDoubles == kMaxParameters + kMaxBounds + kMaxDof);
static_assert(CycloneType<SafetyRequest>::kSequenceDoubles == 0);

const dds_topic_descriptor_t* descriptorOf(TopicId topic) {
  switch (topic) {
    case TopicId::kJointState: return CycloneType<JointState>::descriptor();
    case TopicId::kSetpoint: return CycloneType<Setpoint>::descriptor();
    case TopicId::kEstimate: return CycloneType<Estimate>::descriptor();
    case TopicId::kTorqueCommand: return CycloneType<TorqueCommand>::descriptor();
    case TopicId::kGoal: return CycloneType<Goal>::descriptor();
    case TopicId::kStatus: return CycloneType<ServiceStatus>::descriptor();
    case TopicId::kSafetyEvent: return CycloneType<SafetyEvent>::descriptor();
    case TopicId::kSafetyRequest: return CycloneType<SafetyRequest>::descriptor();
    case TopicId::kDiagnostics: return CycloneType<Diagnostics>::descriptor();
  }
  return nullptr;
}

}  // namespace rmc::transport::cyclonedds
