// Neutral messages (messages.hpp) <-> fastddsgen types (rmc_fastdds/rmc_msgs.h). Internal to the Fast DDS
// backend: the only place, with the other files of this folder, that includes generated code.
#pragma once

#include "rmc/transport/messages.hpp"
#include "rmc/transport/transport.hpp"
#include "rmc_fastdds/rmc_msgs.h"
#include "rmc_fastdds/rmc_msgsPubSubTypes.h"

namespace rmc::transport::fastdds {

// Generated sample and type-support classes per topic.
template <TopicId>
struct FastTypes;
template <> struct FastTypes<TopicId::kJointState> {
  using Sample = rmc::msg::JointState;
  using PubSub = rmc::msg::JointStatePubSubType;
};
template <> struct FastTypes<TopicId::kSetpoint> {
  using Sample = rmc::msg::Setpoint;
  using PubSub = rmc::msg::SetpointPubSubType;
};
template <> struct FastTypes<TopicId::kEstimate> {
  using Sample = rmc::msg::Estimate;
  using PubSub = rmc::msg::EstimatePubSubType;
};
template <> struct FastTypes<TopicId::kTorqueCommand> {
  using Sample = rmc::msg::TorqueCommand;
  using PubSub = rmc::msg::TorqueCommandPubSubType;
};
template <> struct FastTypes<TopicId::kGoal> {
  using Sample = rmc::msg::Goal;
  using PubSub = rmc::msg::GoalPubSubType;
};
template <> struct FastTypes<TopicId::kStatus> {
  using Sample = rmc::msg::ServiceStatus;
  using PubSub = rmc::msg::ServiceStatusPubSubType;
};
template <> struct FastTypes<TopicId::kSafetyEvent> {
  using Sample = rmc::msg::SafetyEvent;
  using PubSub = rmc::msg::SafetyEventPubSubType;
};
template <> struct FastTypes<TopicId::kSafetyRequest> {
  using Sample = rmc::msg::SafetyRequest;
  using PubSub = rmc::msg::SafetyRequestPubSubType;
};
template <> struct FastTypes<TopicId::kDiagnostics> {
  using Sample = rmc::msg::Diagnostics;
  using PubSub = rmc::msg::DiagnosticsPubSubType;
};
template <> struct FastTypes<TopicId::kParameterRequest> {
  using Sample = rmc::msg::ParameterRequest;
  using PubSub = rmc::msg::ParameterRequestPubSubType;
};
template <> struct FastTypes<TopicId::kParameterReply> {
  using Sample = rmc::msg::ParameterReply;
  using PubSub = rmc::msg::ParameterReplyPubSubType;
};
template <TopicId kTopic>
using FastSampleOf = typename FastTypes<kTopic>::Sample;

// Calls `visitor.template operator()<kTopic>()` with the compile-time id of `topic`.
template <class Visitor>
decltype(auto) dispatchTopic(TopicId topic, Visitor&& visitor) {
  switch (topic) {
    case TopicId::kJointState: return visitor.template operator()<TopicId::kJointState>();
    case TopicId::kSetpoint: return visitor.template operator()<TopicId::kSetpoint>();
    case TopicId::kEstimate: return visitor.template operator()<TopicId::kEstimate>();
    case TopicId::kTorqueCommand: return visitor.template operator()<TopicId::kTorqueCommand>();
    case TopicId::kGoal: return visitor.template operator()<TopicId::kGoal>();
    case TopicId::kStatus: return visitor.template operator()<TopicId::kStatus>();
    case TopicId::kSafetyEvent: return visitor.template operator()<TopicId::kSafetyEvent>();
    case TopicId::kSafetyRequest: return visitor.template operator()<TopicId::kSafetyRequest>();
    case TopicId::kDiagnostics: return visitor.template operator()<TopicId::kDiagnostics>();
    case TopicId::kParameterRequest: return visitor.template operator()<TopicId::kParameterRequest>();
    case TopicId::kParameterReply: break;
  }
  return visitor.template operator()<TopicId::kParameterReply>();
}

// Per message type (all eleven):
//   toFast:        neutral -> generated; never allocates once the sample's vectors are reserved (cannot fail:
//                  neutral bounded types never exceed the IDL bounds).
//   fitsBounds:    false if a sequence of the generated sample is longer than its IDL bound (Fast DDS readers
//                  deserialise sequences without bound checks). Strings longer than their bound are silently
//                  truncated to it by the generated deserialize, before this check can see them.
//   fromFast:      generated -> neutral; precondition fitsBounds(in).
//   reserveBounds: reserves every sequence to its bound, so deserialisation and toFast stay within capacity.
#define RMC_FASTDDS_DECLARE_CONVERSIONS(Neutral, Generated)   \
  void toFast(const Neutral& in, Generated& out);              \
  bool fitsBounds(const Generated& in);                        \
  void fromFast(const Generated& in, Neutral& out);            \
  void reserveBounds(Generated& sample);

RMC_FASTDDS_DECLARE_CONVERSIONS(JointState, rmc::msg::JointState)
RMC_FASTDDS_DECLARE_CONVERSIONS(Setpoint, rmc::msg::Setpoint)
RMC_FASTDDS_DECLARE_CONVERSIONS(Estimate, rmc::msg::Estimate)
RMC_FASTDDS_DECLARE_CONVERSIONS(TorqueCommand, rmc::msg::TorqueCommand)
RMC_FASTDDS_DECLARE_CONVERSIONS(Goal, rmc::msg::Goal)
RMC_FASTDDS_DECLARE_CONVERSIONS(ServiceStatus, rmc::msg::ServiceStatus)
RMC_FASTDDS_DECLARE_CONVERSIONS(SafetyEvent, rmc::msg::SafetyEvent)
RMC_FASTDDS_DECLARE_CONVERSIONS(SafetyRequest, rmc::msg::SafetyRequest)
RMC_FASTDDS_DECLARE_CONVERSIONS(Diagnostics, rmc::msg::Diagnostics)
RMC_FASTDDS_DECLARE_CONVERSIONS(ParameterRequest, rmc::msg::ParameterRequest)
RMC_FASTDDS_DECLARE_CONVERSIONS(ParameterReply, rmc::msg::ParameterReply)

#undef RMC_FASTDDS_DECLARE_CONVERSIONS

}  // namespace rmc::transport::fastdds
