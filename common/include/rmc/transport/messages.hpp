// Vendor-neutral messages: field for field the structs of idl/rmc_msgs.idl (same names, same order, same
// units), but fixed-capacity and trivially copyable, so services never touch generated code and the hot path
// never allocates. Each field list is declared once (the RMC_*_FIELDS X-macros below); the structs, the
// backends' conversions and the round-trip tests are all expanded from it, so a field cannot be forgotten.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>

namespace rmc::transport {

inline constexpr std::size_t kMaxDof = 16;          // == rmc::msg::MAX_DOF
inline constexpr std::size_t kMaxParameters = 160;  // == rmc::msg::MAX_PARAMETERS
inline constexpr std::size_t kMaxBounds = 8;        // == rmc::msg::MAX_BOUNDS

// A sequence<double, N>: std::array plus length. No heap, memcpy-able.
template <std::size_t N>
class BoundedVector {
 public:
  static constexpr std::size_t kCapacity = N;
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  const double* data() const { return values_.data(); }
  double* data() { return values_.data(); }
  double operator[](std::size_t i) const { return values_[i]; }
  double& operator[](std::size_t i) { return values_[i]; }
  // false (and unchanged) if n > N.
  bool assign(const double* values, std::size_t n) {
    if (n > N) return false;
    if (n) std::memcpy(values_.data(), values, n * sizeof(double));
    size_ = static_cast<std::uint32_t>(n);
    return true;
  }
  bool assign(const Eigen::VectorXd& v) { return assign(v.data(), static_cast<std::size_t>(v.size())); }
  bool resize(std::size_t n) {
    if (n > N) return false;
    size_ = static_cast<std::uint32_t>(n);
    return true;
  }
  void clear() { size_ = 0; }
  // Copies into an owned Eigen vector, resizing it only when the size differs (services size theirs once).
  void copyTo(Eigen::VectorXd& out) const {
    if (out.size() != static_cast<Eigen::Index>(size_)) out.resize(static_cast<Eigen::Index>(size_));
    if (size_) std::memcpy(out.data(), values_.data(), size_ * sizeof(double));
  }
  bool allFinite() const;
  friend bool operator==(const BoundedVector& a, const BoundedVector& b) {
    return a.size_ == b.size_ && std::memcmp(a.values_.data(), b.values_.data(), a.size_ * sizeof(double)) == 0;
  }

 private:
  std::array<double, N> values_{};
  std::uint32_t size_ = 0;
};

// A string<N>: N characters plus NUL.
template <std::size_t N>
class BoundedString {
 public:
  static constexpr std::size_t kCapacity = N;
  BoundedString() = default;
  // false (and unchanged) if longer than N or containing NUL.
  bool assign(std::string_view s) {
    if (s.size() > N || s.find('\0') != std::string_view::npos) return false;
    std::memcpy(chars_.data(), s.data(), s.size());
    chars_[s.size()] = '\0';
    return true;
  }
  // Truncating assignment, for human-readable detail text.
  void assignTruncated(std::string_view s) {
    const std::size_t n = s.size() > N ? N : s.size();
    std::memcpy(chars_.data(), s.data(), n);
    chars_[n] = '\0';
    for (std::size_t i = 0; i < n; ++i)
      if (chars_[i] == '\0') chars_[i] = '?';
  }
  const char* c_str() const { return chars_.data(); }
  std::string_view view() const { return {chars_.data(), std::strlen(chars_.data())}; }
  std::string str() const { return std::string(view()); }
  friend bool operator==(const BoundedString& a, std::string_view b) { return a.view() == b; }
  friend bool operator==(const BoundedString& a, const BoundedString& b) { return a.view() == b.view(); }

 private:
  std::array<char, N + 1> chars_{};
};

using Name = BoundedString<64>;
using SchemeName = BoundedString<32>;
using Text = BoundedString<256>;
using DofVector = BoundedVector<kMaxDof>;
using ParameterVector = BoundedVector<kMaxParameters>;
using BoundVector = BoundedVector<kMaxBounds>;

// ---- constants of the IDL (octets / unsigned shorts with names) -------------------------------------------
namespace supervisor {
inline constexpr std::uint8_t kInit = 0, kHold = 1, kActive = 2, kStopping = 3, kFault = 4;
const char* name(std::uint8_t state);
}  // namespace supervisor
namespace goal_kind {
inline constexpr std::uint8_t kHold = 0, kQuintic = 1, kSine = 2;
}
namespace role {
inline constexpr std::uint8_t kTrajectory = 1, kEstimator = 2, kController = 3, kBridge = 4, kCli = 5,
                              kRecorder = 6;
const char* name(std::uint8_t role);
}  // namespace role
namespace service_state {
inline constexpr std::uint8_t kStarting = 0, kWaiting = 1, kRunning = 2, kDegraded = 3, kStopping = 4,
                              kFault = 5, kExited = 6;
const char* name(std::uint8_t state);
}  // namespace service_state
namespace transport_kind {
inline constexpr std::uint8_t kInProcess = 0, kFastDds = 1, kCycloneDds = 2;
}
namespace reason {
inline constexpr std::uint16_t kNone = 0, kStartup = 1, kCommandsArrived = 2, kCommandDeadlineMissed = 3,
                               kControllerLivelinessLost = 4, kCommandNonFinite = 5, kCommandOutOfRange = 6,
                               kCommandStale = 7, kPositionLimit = 8, kVelocityLimit = 9, kEstop = 10,
                               kDriverError = 11, kStopComplete = 12, kReset = 13, kOperatorRequest = 14,
                               kShutdown = 15, kCollision = 16, kTrackingError = 17, kControllerFault = 18,
                               kControllerChanged = 19, kRejectedPeer = 20;
const char* name(std::uint16_t reason);
}  // namespace reason
namespace request {
inline constexpr std::uint8_t kEstop = 1, kStop = 2, kReset = 3, kEnable = 4;
}
namespace reason {
// The supervisor's stop time monitoring (issue 10 A2; names in rmc::safety::reasonName until messages.cpp and
// the IDL's REASON_* list them): kStopTimeout, a controlled stop that did not bring the robot to rest within
// its time budget (-> FAULT); kStopSpeedIncrease, a warning (no transition): a joint became faster during a
// controlled stop.
inline constexpr std::uint16_t kStopTimeout = 21, kStopSpeedIncrease = 22;
}  // namespace reason

// ---- field lists (X(type, name)), in IDL order -------------------------------------------------------------
#define RMC_JOINT_STATE_FIELDS(X)                                                                        \
  X(Name, robot) X(std::uint32_t, session) X(std::int64_t, step) X(std::int64_t, stamp_ns) X(double, t)  \
  X(double, period) X(DofVector, q) X(DofVector, qd) X(DofVector, qdd) X(DofVector, tau_measured)        \
  X(bool, tau_clamped) X(std::uint8_t, supervisor_state) X(bool, lockstep) X(std::uint32_t, protective_stops) \
  X(std::uint16_t, safety_reason) X(DofVector, tau_ext)

#define RMC_SETPOINT_FIELDS(X)                                                                           \
  X(Name, robot) X(std::uint32_t, session) X(std::int64_t, step) X(std::int64_t, stamp_ns) X(double, t)  \
  X(std::uint32_t, goal_id) X(DofVector, q_d) X(DofVector, qd_d) X(DofVector, qdd_d)

#define RMC_ESTIMATE_FIELDS(X)                                                                           \
  X(Name, robot) X(std::uint32_t, session) X(std::int64_t, step) X(std::int64_t, stamp_ns)               \
  X(SchemeName, scheme) X(ParameterVector, phi_hat) X(BoundVector, delta_hat) X(double, epsilon)         \
  X(DofVector, d_hat)

#define RMC_TORQUE_COMMAND_FIELDS(X)                                                                     \
  X(Name, robot) X(std::uint32_t, session) X(std::int64_t, step) X(std::int64_t, stamp_ns)               \
  X(std::int64_t, state_stamp_ns) X(std::int64_t, setpoint_step) X(std::int64_t, estimate_step)          \
  X(DofVector, tau) X(bool, saturated) X(Name, controller_id) X(std::int32_t, strength) X(DofVector, q_d) \
  X(std::uint16_t, fault)

#define RMC_GOAL_FIELDS(X)                                                                               \
  X(Name, robot) X(Name, issuer) X(std::uint32_t, goal_id) X(std::int64_t, stamp_ns) X(std::uint8_t, kind) \
  X(double, start_time) X(double, duration) X(DofVector, start) X(DofVector, target) X(DofVector, center)  \
  X(DofVector, amplitude) X(DofVector, frequency)

#define RMC_SERVICE_STATUS_FIELDS(X)                                                                     \
  X(Name, robot) X(Name, service) X(std::uint8_t, role) X(std::uint8_t, state) X(std::uint8_t, transport) \
  X(std::uint32_t, pid) X(Name, host) X(std::int64_t, stamp_ns) X(std::uint32_t, session)                \
  X(std::int64_t, last_step) X(std::uint64_t, config_hash) X(Text, detail) X(std::uint64_t, samples_received) \
  X(std::uint64_t, samples_published) X(std::uint32_t, deadline_misses) X(std::uint32_t, watchdog_trips)      \
  X(std::uint32_t, samples_rejected) X(Text, last_error)

#define RMC_SAFETY_EVENT_FIELDS(X)                                                                       \
  X(Name, robot) X(Name, source) X(std::uint32_t, event_id) X(std::int64_t, stamp_ns)                    \
  X(std::uint32_t, session) X(std::int64_t, step) X(std::uint8_t, from_state) X(std::uint8_t, to_state)  \
  X(std::uint16_t, reason) X(std::int16_t, joint) X(double, value) X(double, limit) X(Text, detail)

#define RMC_SAFETY_REQUEST_FIELDS(X)                                                                     \
  X(Name, robot) X(Name, issuer) X(std::uint32_t, request_id) X(std::int64_t, stamp_ns)                  \
  X(std::uint8_t, request) X(Text, detail)

#define RMC_DIAGNOSTICS_FIELDS(X)                                                                        \
  X(Name, robot) X(Name, service) X(std::uint32_t, session) X(std::int64_t, step) X(std::int64_t, stamp_ns) \
  X(DofVector, tracking_error) X(double, tracking_error_norm) X(double, lyapunov) X(bool, saturated)     \
  X(std::int64_t, compute_ns) X(std::int64_t, input_latency_ns) X(std::int64_t, estimate_age_steps)      \
  X(std::uint32_t, deadline_misses) X(std::uint32_t, watchdog_trips) X(std::uint32_t, samples_dropped)

#define RMC_DECLARE_FIELD(type, name) type name{};
#define RMC_VISIT_FIELD(type, name) f(#name, m.name);

#define RMC_DECLARE_MESSAGE(Struct, FIELDS)                                     \
  struct Struct {                                                               \
    FIELDS(RMC_DECLARE_FIELD)                                                   \
  };                                                                            \
  template <class M, class F>                                                   \
    requires std::is_same_v<std::remove_const_t<M>, Struct>                     \
  void forEachField(M& m, F&& f) {                                              \
    FIELDS(RMC_VISIT_FIELD)                                                     \
  }                                                                             \
  static_assert(std::is_trivially_copyable_v<Struct>);

RMC_DECLARE_MESSAGE(JointState, RMC_JOINT_STATE_FIELDS)
RMC_DECLARE_MESSAGE(Setpoint, RMC_SETPOINT_FIELDS)
RMC_DECLARE_MESSAGE(Estimate, RMC_ESTIMATE_FIELDS)
RMC_DECLARE_MESSAGE(TorqueCommand, RMC_TORQUE_COMMAND_FIELDS)
RMC_DECLARE_MESSAGE(Goal, RMC_GOAL_FIELDS)
RMC_DECLARE_MESSAGE(ServiceStatus, RMC_SERVICE_STATUS_FIELDS)
RMC_DECLARE_MESSAGE(SafetyEvent, RMC_SAFETY_EVENT_FIELDS)
RMC_DECLARE_MESSAGE(SafetyRequest, RMC_SAFETY_REQUEST_FIELDS)
RMC_DECLARE_MESSAGE(Diagnostics, RMC_DIAGNOSTICS_FIELDS)

#undef RMC_DECLARE_MESSAGE
#undef RMC_VISIT_FIELD
#undef RMC_DECLARE_FIELD

// Semantic checks the services run on every received sample (the backends already drop samples whose
// sequences exceed the IDL bounds). `dof` is the robot's joint count; `why` receives the first problem, naming
// the field and the expected value ("tau: expected 7 values, got 6", "q[3]: not finite (nan)").
bool validate(const JointState& m, std::size_t dof, std::string* why = nullptr);
bool validate(const Setpoint& m, std::size_t dof, std::string* why = nullptr);
bool validate(const Estimate& m, std::size_t dof, std::string* why = nullptr);
bool validate(const TorqueCommand& m, std::size_t dof, std::string* why = nullptr);
bool validate(const Goal& m, std::size_t dof, std::string* why = nullptr);

// CLOCK_REALTIME in ns (message stamps) and CLOCK_MONOTONIC in ns (local timing).
std::int64_t wallClockNs();
std::int64_t monotonicNs();

}  // namespace rmc::transport
