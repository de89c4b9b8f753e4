#include "rmc/ros2/messages.hpp"

#include "rmc/ros2/cdr.hpp"

namespace rmc::ros2 {

std::string ddsTopicName(std::string_view ros_topic) {
  while (!ros_topic.empty() && ros_topic.front() == '/') ros_topic.remove_prefix(1);
  return "rt/" + std::string(ros_topic);
}

Time timeFromNs(std::int64_t ns) {
  std::int64_t sec = ns / 1'000'000'000;
  std::int64_t rest = ns % 1'000'000'000;
  if (rest < 0) {
    rest += 1'000'000'000;
    --sec;
  }
  return Time{static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(rest)};
}

std::int64_t nsFromTime(const Time& t) { return static_cast<std::int64_t>(t.sec) * 1'000'000'000 + t.nanosec; }

namespace {

void put(CdrWriter& w, const Time& t) {
  w.i32(t.sec);
  w.u32(t.nanosec);
}
void put(CdrWriter& w, const Header& h) {
  put(w, h.stamp);
  w.string(h.frame_id);
}
void putStrings(CdrWriter& w, const std::vector<std::string>& v) {
  w.u32(static_cast<std::uint32_t>(v.size()));
  for (const std::string& s : v) w.string(s);
}
void put(CdrWriter& w, const std::vector<double>& v) { w.f64Sequence(v.data(), v.size()); }

bool get(CdrReader& r, Time& t) { return r.i32(t.sec) && r.u32(t.nanosec); }
bool get(CdrReader& r, Header& h) { return get(r, h.stamp) && r.string(h.frame_id); }
bool getStrings(CdrReader& r, std::vector<std::string>& v) {
  std::uint32_t n = 0;
  if (!r.count(n, 5)) return false;   // a string takes at least its length and NUL
  v.resize(n);
  for (std::string& s : v)
    if (!r.string(s)) return false;
  return true;
}
bool get(CdrReader& r, std::vector<double>& v) { return r.f64Sequence(v); }

bool finish(CdrReader& r, const char* type, std::string* why) {
  if (r.ok() && !r.atEnd()) r.fail("unexpected bytes after the last field");
  if (r.ok()) return true;
  if (why) *why = std::string(type) + ": " + r.error();
  return false;
}

}  // namespace

void encode(const JointState& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out);
  put(w, m.header);
  putStrings(w, m.name);
  put(w, m.position);
  put(w, m.velocity);
  put(w, m.effort);
}

void encodeJointState(const Time& stamp, std::string_view frame_id, const std::vector<std::string>& names,
                      const double* position, const double* velocity, const double* effort, std::size_t n,
                      std::vector<std::uint8_t>& out) {
  CdrWriter w(out);
  put(w, stamp);
  w.string(frame_id);
  putStrings(w, names);
  w.f64Sequence(position, position ? n : 0);
  w.f64Sequence(velocity, velocity ? n : 0);
  w.f64Sequence(effort, effort ? n : 0);
}

void encode(const DiagnosticArray& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out);
  put(w, m.header);
  w.u32(static_cast<std::uint32_t>(m.status.size()));
  for (const DiagnosticStatus& s : m.status) {
    w.u8(s.level);
    w.string(s.name);
    w.string(s.message);
    w.string(s.hardware_id);
    w.u32(static_cast<std::uint32_t>(s.values.size()));
    for (const KeyValue& kv : s.values) {
      w.string(kv.key);
      w.string(kv.value);
    }
  }
}

void encode(const JointTrajectory& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out);
  put(w, m.header);
  putStrings(w, m.joint_names);
  w.u32(static_cast<std::uint32_t>(m.points.size()));
  for (const JointTrajectoryPoint& p : m.points) {
    put(w, p.positions);
    put(w, p.velocities);
    put(w, p.accelerations);
    put(w, p.effort);
    put(w, p.time_from_start);
  }
}

bool decode(std::span<const std::uint8_t> bytes, JointState& m, std::string* why) {
  CdrReader r(bytes);
  get(r, m.header) && getStrings(r, m.name) && get(r, m.position) && get(r, m.velocity) && get(r, m.effort);
  return finish(r, "sensor_msgs/msg/JointState", why);
}

bool decode(std::span<const std::uint8_t> bytes, DiagnosticArray& m, std::string* why) {
  CdrReader r(bytes);
  std::uint32_t n = 0;
  if (get(r, m.header) && r.count(n, 1 + 3 * 5 + 4)) {
    m.status.resize(n);
    for (DiagnosticStatus& s : m.status) {
      std::uint32_t values = 0;
      if (!(r.u8(s.level) && r.string(s.name) && r.string(s.message) && r.string(s.hardware_id) && r.count(values, 10)))
        break;
      s.values.resize(values);
      bool ok = true;
      for (KeyValue& kv : s.values)
        if (!(ok = r.string(kv.key) && r.string(kv.value))) break;
      if (!ok) break;
    }
  }
  return finish(r, "diagnostic_msgs/msg/DiagnosticArray", why);
}

bool decode(std::span<const std::uint8_t> bytes, JointTrajectory& m, std::string* why) {
  CdrReader r(bytes);
  std::uint32_t n = 0;
  if (get(r, m.header) && getStrings(r, m.joint_names) && r.count(n, 4 * 4 + 8)) {
    m.points.resize(n);
    for (JointTrajectoryPoint& p : m.points)
      if (!(get(r, p.positions) && get(r, p.velocities) && get(r, p.accelerations) && get(r, p.effort) &&
            get(r, p.time_from_start)))
        break;
  }
  return finish(r, "trajectory_msgs/msg/JointTrajectory", why);
}

}  // namespace rmc::ros2
