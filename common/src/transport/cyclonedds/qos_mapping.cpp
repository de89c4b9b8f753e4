#include "qos_mapping.hpp"

#include <stdexcept>
#include <string>

namespace rmc::transport::cyclonedds {
namespace {

// 0 means "off" in QosProfile; DDS spells that as an infinite duration.
dds_duration_t durationOrInfinite(Nanoseconds value) { return value.count() == 0 ? DDS_INFINITY : value.count(); }

[[noreturn]] void throwBadProfile(std::string_view topic_name, const std::string& problem) {
  throw std::runtime_error("Cyclone DDS: QoS of topic \"" + std::string(topic_name) + "\": " + problem);
}

}  // namespace

QosPointer makeEndpointQos(const QosProfile& profile, EndpointKind kind, std::string_view topic_name) {
  if (profile.history == History::kKeepLast && profile.depth < 1)
    throwBadProfile(topic_name, "keep-last depth must be >= 1, got " + std::to_string(profile.depth));
  if (profile.history == History::kKeepAll && profile.max_samples < 1)
    throwBadProfile(topic_name, "keep-all max_samples must be >= 1, got " + std::to_string(profile.max_samples));
  if (profile.deadline.count() < 0 || profile.liveliness_lease.count() < 0 || profile.max_blocking.count() < 0)
    throwBadProfile(topic_name, "durations must be >= 0");

  QosPointer qos(dds_create_qos());
  if (!qos) throwBadProfile(topic_name, "dds_create_qos failed");
  dds_qos_t* q = qos.get();

  dds_qset_reliability(q,
                       profile.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE
                                                                     : DDS_RELIABILITY_BEST_EFFORT,
                       profile.max_blocking.count());
  dds_qset_durability(q, profile.durability == Durability::kTransientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL
                                                                           : DDS_DURABILITY_VOLATILE);
  if (profile.history == History::kKeepLast) {
    dds_qset_history(q, DDS_HISTORY_KEEP_LAST, profile.depth);
    dds_qset_resource_limits(q, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  } else {
    dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
    // Topics are keyless (one instance), so samples per instance = samples.
    dds_qset_resource_limits(q, profile.max_samples, DDS_LENGTH_UNLIMITED, profile.max_samples);
  }
  dds_qset_deadline(q, durationOrInfinite(profile.deadline));
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, durationOrInfinite(profile.liveliness_lease));
  dds_qset_ownership(q, profile.ownership == Ownership::kExclusive ? DDS_OWNERSHIP_EXCLUSIVE : DDS_OWNERSHIP_SHARED);
  if (kind == EndpointKind::kWriter) dds_qset_ownership_strength(q, profile.ownership_strength);
  // XCDR1 only: a Cyclone endpoint offering XCDR2 does not interoperate with Fast DDS 2.9 (dds-facts.md).
  const dds_data_representation_id_t xcdr1[] = {DDS_DATA_REPRESENTATION_XCDR1};
  dds_qset_data_representation(q, 1, xcdr1);
  return qos;
}

const char* policyName(std::uint32_t policy_id) {
  switch (policy_id) {
    case DDS_USERDATA_QOS_POLICY_ID: return "USER_DATA";
    case DDS_DURABILITY_QOS_POLICY_ID: return "DURABILITY";
    case DDS_PRESENTATION_QOS_POLICY_ID: return "PRESENTATION";
    case DDS_DEADLINE_QOS_POLICY_ID: return "DEADLINE";
    case DDS_LATENCYBUDGET_QOS_POLICY_ID: return "LATENCY_BUDGET";
    case DDS_OWNERSHIP_QOS_POLICY_ID: return "OWNERSHIP";
    case DDS_OWNERSHIPSTRENGTH_QOS_POLICY_ID: return "OWNERSHIP_STRENGTH";
    case DDS_LIVELINESS_QOS_POLICY_ID: return "LIVELINESS";
    case DDS_TIMEBASEDFILTER_QOS_POLICY_ID: return "TIME_BASED_FILTER";
    case DDS_PARTITION_QOS_POLICY_ID: return "PARTITION";
    case DDS_RELIABILITY_QOS_POLICY_ID: return "RELIABILITY";
    case DDS_DESTINATIONORDER_QOS_POLICY_ID: return "DESTINATION_ORDER";
    case DDS_HISTORY_QOS_POLICY_ID: return "HISTORY";
    case DDS_RESOURCELIMITS_QOS_POLICY_ID: return "RESOURCE_LIMITS";
    case DDS_ENTITYFACTORY_QOS_POLICY_ID: return "ENTITY_FACTORY";
    case DDS_WRITERDATALIFECYCLE_QOS_POLICY_ID: return "WRITER_DATA_LIFECYCLE";
    case DDS_READERDATALIFECYCLE_QOS_POLICY_ID: return "READER_DATA_LIFECYCLE";
    case DDS_TOPICDATA_QOS_POLICY_ID: return "TOPIC_DATA";
    case DDS_GROUPDATA_QOS_POLICY_ID: return "GROUP_DATA";
    case DDS_TRANSPORTPRIORITY_QOS_POLICY_ID: return "TRANSPORT_PRIORITY";
    case DDS_LIFESPAN_QOS_POLICY_ID: return "LIFESPAN";
    case DDS_DURABILITYSERVICE_QOS_POLICY_ID: return "DURABILITY_SERVICE";
    case DDS_PROPERTY_QOS_POLICY_ID: return "PROPERTY";
    case DDS_TYPE_CONSISTENCY_ENFORCEMENT_QOS_POLICY_ID: return "TYPE_CONSISTENCY_ENFORCEMENT";
    case DDS_DATA_REPRESENTATION_QOS_POLICY_ID: return "DATA_REPRESENTATION";
    default: return "UNKNOWN";
  }
}

}  // namespace rmc::transport::cyclonedds
