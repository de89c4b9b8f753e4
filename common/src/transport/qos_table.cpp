// The QoS of every topic, declared once (docs/transport-design.md (c) explains each choice).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <sstream>

#include "rmc/transport/qos.hpp"

namespace rmc::transport {

namespace {

Nanoseconds seconds(double s) { return Nanoseconds(static_cast<std::int64_t>(std::llround(s * 1e9))); }

bool isControlLoopTopic(TopicId topic) {
  return topic == TopicId::kJointState || topic == TopicId::kSetpoint || topic == TopicId::kEstimate ||
         topic == TopicId::kTorqueCommand || topic == TopicId::kDiagnostics;
}

}  // namespace

QosProfile qosFor(TopicId topic, Mode mode, const QosSettings& settings) {
  const Nanoseconds two_periods = seconds(2.0 * settings.period_s);
  const Nanoseconds lease = std::chrono::milliseconds(50);
  QosProfile q;
  if (mode == Mode::kLockstep && isControlLoopTopic(topic)) {
    // Lossless and deterministic: every sample of every step, no deadline (a step may take longer than 2 T
    // on a busy machine); the local watchdog ends a stuck run. Shared ownership: exactly one controller.
    q.reliability = Reliability::kReliable;
    q.durability = Durability::kVolatile;
    q.history = History::kKeepAll;
    q.max_samples = 10000;
    q.max_blocking = std::chrono::seconds(1);
    q.watchdog = seconds(settings.lockstep_step_timeout_s);
    return q;
  }
  switch (topic) {
    case TopicId::kJointState:
    case TopicId::kSetpoint:
      q.deadline = two_periods;
      q.liveliness_lease = lease;
      break;
    case TopicId::kEstimate:
      q.deadline = seconds(settings.estimate_deadline_periods * settings.period_s);
      q.liveliness_lease = lease;
      break;
    case TopicId::kTorqueCommand:
      // Hot standby is arbitrated by the bridge (the strongest controller that answered step k), not by DDS
      // exclusive ownership: measured on this machine, Fast DDS 2.9 readers fail over only on deadline
      // (+5..8 ms) and Cyclone 0.10 readers only on liveliness (+50 ms) (dds-facts.md), both longer than
      // the 2 ms command timeout, so exclusive ownership would turn every failover into a stop. Shared
      // ownership also lets the bridge see (and reject, count) every writer's garbage. `ownership:
      // exclusive` stays available as a QoS override.
      q.deadline = two_periods;
      q.liveliness_lease = lease;
      // Keyless topic, one instance for all writers: with depth 1 a standby's sample would overwrite the
      // primary's before the bridge takes it. 8 covers a primary and several standbys.
      q.depth = 8;
      break;
    case TopicId::kGoal:
    case TopicId::kSafetyRequest:
    case TopicId::kParameterRequest:
    case TopicId::kParameterReply:
      q.reliability = Reliability::kReliable;
      q.history = History::kKeepAll;
      q.max_samples = 64;
      break;
    case TopicId::kStatus:
      // Late joiners see every service's last status. Writers keep 1; readers keep 32 (topics are keyless,
      // so one reader history spans all writers) and dedupe by `service`.
      q.reliability = Reliability::kReliable;
      q.durability = Durability::kTransientLocal;
      q.depth = 32;
      q.liveliness_lease = std::chrono::seconds(1);
      break;
    case TopicId::kSafetyEvent:
      q.reliability = Reliability::kReliable;
      q.durability = Durability::kTransientLocal;
      q.depth = 50;
      break;
    case TopicId::kDiagnostics:
      q.depth = 10;
      break;
  }
  return q;
}

QosTable qosTable(Mode mode, const QosSettings& settings) {
  QosTable table;
  for (TopicId topic : kAllTopics) table[topic] = qosFor(topic, mode, settings);
  return table;
}

namespace {

template <class Enum>
bool parseChoice(const YAML::Node& value, std::initializer_list<std::pair<const char*, Enum>> choices, Enum& out) {
  if (!value.IsScalar()) return false;
  const std::string text = value.Scalar();
  for (const auto& [name, e] : choices) {
    if (text == name) {
      out = e;
      return true;
    }
  }
  return false;
}

bool parseNumber(const YAML::Node& value, double& out) {
  if (!value.IsScalar()) return false;
  try {
    out = value.as<double>();
  } catch (const YAML::Exception&) {
    return false;
  }
  return std::isfinite(out);
}

std::string quoted(const YAML::Node& value) {
  if (value.IsScalar()) return "\"" + value.Scalar() + "\"";
  std::ostringstream out;
  out << YAML::Dump(value);
  return out.str();
}

}  // namespace

void applyQosOverrides(QosTable& table, const YAML::Node& qos_node, const std::string& path,
                       std::vector<std::string>& errors) {
  if (!qos_node) return;
  if (!qos_node.IsMap()) {
    errors.push_back(path + ": expected a map of topic -> QoS fields");
    return;
  }
  for (const auto& topic_entry : qos_node) {
    const std::string key = topic_entry.first.as<std::string>();
    TopicId topic{};
    if (!parseTopicKey(key, topic)) {
      std::string valid;
      for (TopicId t : kAllTopics) valid += (valid.empty() ? "" : ", ") + std::string(topicKey(t));
      errors.push_back(path + "." + key + ": unknown topic, expected one of " + valid);
      continue;
    }
    const YAML::Node fields = topic_entry.second;
    if (!fields.IsMap()) {
      errors.push_back(path + "." + key + ": expected a map of QoS fields");
      continue;
    }
    QosProfile& q = table[topic];
    for (const auto& field_entry : fields) {
      const std::string field = field_entry.first.as<std::string>();
      const YAML::Node value = field_entry.second;
      const std::string where = path + "." + key + "." + field;
      double number = 0.0;
      auto needNumber = [&](double minimum) {
        if (parseNumber(value, number) && number >= minimum) return true;
        errors.push_back(where + ": expected a number >= " + std::to_string(static_cast<int>(minimum)) + ", got " +
                         quoted(value));
        return false;
      };
      if (field == "reliability") {
        if (!parseChoice<Reliability>(value, {{"best_effort", Reliability::kBestEffort}, {"reliable", Reliability::kReliable}}, q.reliability))
          errors.push_back(where + ": expected best_effort or reliable, got " + quoted(value));
      } else if (field == "durability") {
        if (!parseChoice<Durability>(value, {{"volatile", Durability::kVolatile}, {"transient_local", Durability::kTransientLocal}}, q.durability))
          errors.push_back(where + ": expected volatile or transient_local, got " + quoted(value));
      } else if (field == "history") {
        if (!parseChoice<History>(value, {{"keep_last", History::kKeepLast}, {"keep_all", History::kKeepAll}}, q.history))
          errors.push_back(where + ": expected keep_last or keep_all, got " + quoted(value));
      } else if (field == "ownership") {
        if (!parseChoice<Ownership>(value, {{"shared", Ownership::kShared}, {"exclusive", Ownership::kExclusive}}, q.ownership))
          errors.push_back(where + ": expected shared or exclusive, got " + quoted(value));
      } else if (field == "depth") {
        if (needNumber(1)) q.depth = static_cast<std::int32_t>(number);
      } else if (field == "max_samples") {
        if (needNumber(1)) q.max_samples = static_cast<std::int32_t>(number);
      } else if (field == "deadline_ms") {
        if (needNumber(0)) q.deadline = seconds(number * 1e-3);
      } else if (field == "liveliness_ms") {
        if (needNumber(0)) q.liveliness_lease = seconds(number * 1e-3);
      } else if (field == "watchdog_ms") {
        if (needNumber(0)) q.watchdog = seconds(number * 1e-3);
      } else if (field == "max_blocking_ms") {
        if (needNumber(0)) q.max_blocking = seconds(number * 1e-3);
      } else {
        errors.push_back(where + ": unknown QoS field, expected one of reliability, durability, history, depth, "
                                 "max_samples, deadline_ms, liveliness_ms, watchdog_ms, ownership, max_blocking_ms");
      }
    }
    if (q.ownership == Ownership::kExclusive && q.deadline.count() == 0 && q.liveliness_lease.count() == 0)
      errors.push_back(path + "." + key +
                       ": exclusive ownership needs a deadline or a liveliness lease, or the standby never takes over");
  }
}

std::string describe(const QosProfile& q) {
  std::ostringstream out;
  out << (q.reliability == Reliability::kReliable ? "reliable" : "best_effort") << ", "
      << (q.durability == Durability::kTransientLocal ? "transient_local" : "volatile") << ", ";
  if (q.history == History::kKeepAll)
    out << "keep_all(" << q.max_samples << ")";
  else
    out << "keep_last(" << q.depth << ")";
  auto ms = [](Nanoseconds ns) { return static_cast<double>(ns.count()) * 1e-6; };
  if (q.deadline.count()) out << ", deadline " << ms(q.deadline) << " ms";
  if (q.liveliness_lease.count()) out << ", liveliness " << ms(q.liveliness_lease) << " ms";
  if (q.watchdog.count()) out << ", watchdog " << ms(q.watchdog) << " ms";
  if (q.ownership == Ownership::kExclusive) out << ", exclusive(" << q.ownership_strength << ")";
  return out.str();
}

}  // namespace rmc::transport
