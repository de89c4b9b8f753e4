// QoS per topic, declared once (the table of docs/transport-design.md (c)), overridable from config:
//   transport:
//     qos:
//       torque_command: {deadline_ms: 3, liveliness_ms: 80}
// Keys per topic: reliability (best_effort|reliable), durability (volatile|transient_local),
// history (keep_last|keep_all), depth, max_samples, deadline_ms, liveliness_ms, watchdog_ms,
// ownership (shared|exclusive), max_blocking_ms. Times in ms (0 = off).
#pragma once

#include <string>
#include <vector>

#include "rmc/transport/transport.hpp"

namespace YAML {
class Node;
}

namespace rmc::transport {

enum class Mode : std::uint8_t { kRealTime, kLockstep };

struct QosSettings {
  double period_s = 1e-3;                  // control period T (deadlines are 2 T)
  int estimate_deadline_periods = 10;      // N of the estimate deadline
  double lockstep_step_timeout_s = 10.0;   // lockstep local watchdog
};

// The table. Profiles for readers and writers of a topic are the same (the writer's strength is set apart).
QosProfile qosFor(TopicId topic, Mode mode, const QosSettings& settings = {});

// Applies `transport.qos.<topic>.<field>` overrides from `qos_node` (the map under transport.qos) to the
// profiles of every topic. Appends one error per bad key/value to `errors`, naming the key path
// ("transport.qos.torque_command.deadline_ms: expected a number >= 0, got \"x\"").
struct QosTable {
  QosProfile profiles[kTopicCount];
  const QosProfile& operator[](TopicId topic) const { return profiles[static_cast<std::size_t>(topic)]; }
  QosProfile& operator[](TopicId topic) { return profiles[static_cast<std::size_t>(topic)]; }
};
QosTable qosTable(Mode mode, const QosSettings& settings = {});
void applyQosOverrides(QosTable& table, const YAML::Node& qos_node, const std::string& path,
                       std::vector<std::string>& errors);

std::string describe(const QosProfile& qos);   // one line, for logs and `rmc topic list`

}  // namespace rmc::transport
