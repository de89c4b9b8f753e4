#include "qos_mapping.hpp"

#include <algorithm>
#include <stdexcept>

namespace rmc::transport::fastdds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::Duration_t;

namespace {

constexpr std::int32_t kAllocatedSamplesKeepAll = 64;  // grows on demand up to max_samples

// Policies common to writers and readers.
template <class EndpointQos>
void applyCommonPolicies(const QosProfile& profile, bool data_sharing, const std::string& topic_name,
                         EndpointQos& qos) {
  auto reject = [&](const std::string& what) {
    throw std::runtime_error("Fast DDS QoS of topic \"" + topic_name + "\": " + what);
  };

  qos.reliability().kind = profile.reliability == Reliability::kReliable ? fdds::RELIABLE_RELIABILITY_QOS
                                                                         : fdds::BEST_EFFORT_RELIABILITY_QOS;
  if (profile.max_blocking.count() < 0) reject("max_blocking must be >= 0");
  qos.reliability().max_blocking_time = durationOf(profile.max_blocking);

  qos.durability().kind = profile.durability == Durability::kTransientLocal ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                            : fdds::VOLATILE_DURABILITY_QOS;

  // Topics are keyless (one instance), so per-instance limits equal the totals; Fast DDS rejects
  // max_samples < max_instances * max_samples_per_instance.
  fdds::ResourceLimitsQosPolicy& limits = qos.resource_limits();
  if (profile.history == History::kKeepLast) {
    if (profile.depth < 1) reject("keep-last depth must be >= 1, got " + std::to_string(profile.depth));
    qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = profile.depth;
    limits.max_samples = profile.depth;
    limits.max_samples_per_instance = profile.depth;
    limits.allocated_samples = std::min(profile.depth, kAllocatedSamplesKeepAll);
  } else {
    if (profile.max_samples < 1)
      reject("keep-all max_samples must be >= 1, got " + std::to_string(profile.max_samples));
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    qos.history().depth = std::max(profile.depth, 1);  // unused with keep-all
    limits.max_samples = profile.max_samples;
    limits.max_samples_per_instance = profile.max_samples;
    limits.allocated_samples = std::min(profile.max_samples, kAllocatedSamplesKeepAll);
  }
  limits.max_instances = 1;
  limits.extra_samples = 1;

  if (profile.deadline.count() < 0) reject("deadline must be >= 0");
  qos.deadline().period = durationOrInfinite(profile.deadline);

  if (profile.liveliness_lease.count() < 0) reject("liveliness lease must be >= 0");
  qos.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = durationOrInfinite(profile.liveliness_lease);
  // Writers assert AUTOMATIC liveliness every announcement_period; a third of the lease tolerates one lost
  // announcement. Fast's default (infinite) is rejected by create_datawriter as soon as the lease is finite.
  qos.liveliness().announcement_period = profile.liveliness_lease.count() > 0
                                             ? durationOf(profile.liveliness_lease / 3)
                                             : eprosima::fastrtps::c_TimeInfinite;

  qos.ownership().kind =
      profile.ownership == Ownership::kExclusive ? fdds::EXCLUSIVE_OWNERSHIP_QOS : fdds::SHARED_OWNERSHIP_QOS;

  // Same as Cyclone's defaults, set anyway so that neither vendor's default decides.
  qos.destination_order().kind = fdds::BY_RECEPTION_TIMESTAMP_DESTINATIONORDER_QOS;
  qos.lifespan().duration = eprosima::fastrtps::c_TimeInfinite;

  if (data_sharing) {
    qos.data_sharing().automatic();
  } else {
    qos.data_sharing().off();
  }
}

}  // namespace

Duration_t durationOf(Nanoseconds duration) {
  const std::int64_t ns = std::max<std::int64_t>(duration.count(), 0);
  return Duration_t(static_cast<std::int32_t>(ns / 1'000'000'000), static_cast<std::uint32_t>(ns % 1'000'000'000));
}

Duration_t durationOrInfinite(Nanoseconds duration) {
  return duration.count() > 0 ? durationOf(duration) : eprosima::fastrtps::c_TimeInfinite;
}

fdds::DataWriterQos makeWriterQos(const QosProfile& profile, bool data_sharing, const std::string& topic_name) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  applyCommonPolicies(profile, data_sharing, topic_name, qos);
  if (profile.ownership_strength < 0)
    throw std::runtime_error("Fast DDS QoS of topic \"" + topic_name + "\": ownership strength must be >= 0");
  qos.ownership_strength().value = static_cast<std::uint32_t>(profile.ownership_strength);
  qos.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;  // serialise and send on the calling thread
  // Reliable writers heartbeat every 100 ms (Cyclone's default) instead of Fast DDS 2.9's 3 s: a reader that
  // lost a sample (a lossy link, tests/netns) gets the repair within 100 ms, e.g. the bridge's last EXITED status
  // before the bridge is gone.
  qos.reliable_writer_qos().times.heartbeatPeriod = Duration_t(0, 100'000'000);
  return qos;
}

fdds::DataReaderQos makeReaderQos(const QosProfile& profile, bool data_sharing, const std::string& topic_name) {
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  applyCommonPolicies(profile, data_sharing, topic_name, qos);
  return qos;
}

std::string describeProfile(const QosProfile& profile) {
  std::string text = profile.reliability == Reliability::kReliable ? "reliable" : "best_effort";
  text += profile.durability == Durability::kTransientLocal ? " transient_local" : " volatile";
  text += profile.history == History::kKeepLast ? " keep_last(" + std::to_string(profile.depth) + ")"
                                                : " keep_all(" + std::to_string(profile.max_samples) + ")";
  text += " deadline " + std::to_string(profile.deadline.count()) + " ns";
  text += " lease " + std::to_string(profile.liveliness_lease.count()) + " ns";
  text += profile.ownership == Ownership::kExclusive
              ? " exclusive(strength " + std::to_string(profile.ownership_strength) + ")"
              : " shared";
  text += " max_blocking " + std::to_string(profile.max_blocking.count()) + " ns";
  return text;
}

const char* qosPolicyName(std::uint32_t policy_id) {
  switch (policy_id) {
    case fdds::DURABILITY_QOS_POLICY_ID: return "durability";
    case fdds::PRESENTATION_QOS_POLICY_ID: return "presentation";
    case fdds::DEADLINE_QOS_POLICY_ID: return "deadline";
    case fdds::LATENCYBUDGET_QOS_POLICY_ID: return "latency_budget";
    case fdds::OWNERSHIP_QOS_POLICY_ID: return "ownership";
    case fdds::LIVELINESS_QOS_POLICY_ID: return "liveliness";
    case fdds::RELIABILITY_QOS_POLICY_ID: return "reliability";
    case fdds::DESTINATIONORDER_QOS_POLICY_ID: return "destination_order";
    case fdds::DATAREPRESENTATION_QOS_POLICY_ID: return "data_representation";
    case fdds::DISABLEPOSITIVEACKS_QOS_POLICY_ID: return "disable_positive_acks";
    default: return "other";
  }
}

}  // namespace rmc::transport::fastdds
