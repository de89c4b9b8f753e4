// Conversions expanded from the RMC_*_FIELDS X-macros of messages.hpp: a field added to a message cannot be
// forgotten here (it would not compile, or the round-trip test would catch it). Scalars go through the
// generated reference accessors (`out.step() = in.step`), whose types must equal the neutral field's exactly.
#include "convert.hpp"

#include <cstring>
#include <string_view>
#include <type_traits>
#include <vector>

namespace rmc::transport::fastdds {

static_assert(rmc::msg::MAX_DOF == kMaxDof, "IDL MAX_DOF differs from kMaxDof");
static_assert(rmc::msg::MAX_PARAMETERS == kMaxParameters, "IDL MAX_PARAMETERS differs from kMaxParameters");
static_assert(rmc::msg::MAX_BOUNDS == kMaxBounds, "IDL MAX_BOUNDS differs from kMaxBounds");

namespace {

template <class T>
struct IsBoundedVector : std::false_type {};
template <std::size_t N>
struct IsBoundedVector<BoundedVector<N>> : std::true_type {};
template <class T>
struct IsBoundedString : std::false_type {};
template <std::size_t N>
struct IsBoundedString<BoundedString<N>> : std::true_type {};

// ---- neutral -> generated ----------------------------------------------------------------------------------
template <class Scalar>
  requires std::is_arithmetic_v<Scalar>
void toFastField(const Scalar& in, Scalar& out) {
  out = in;  // same type on both sides (a mismatch fails overload resolution): bit-exact, NaN payloads included
}

template <std::size_t N>
void toFastField(const BoundedString<N>& in, eprosima::fastrtps::fixed_string<N>& out) {
  // operator=(const char*) copies up to and including the NUL (fixed_string::assign would not terminate);
  // `in` never holds more than N characters, and the NUL at [N] of a fixed_string is never overwritten.
  out = in.c_str();
}

template <std::size_t N>
void toFastField(const BoundedVector<N>& in, std::vector<double>& out) {
  out.assign(in.data(), in.data() + in.size());  // within the capacity reserved by reserveBounds
}

// ---- generated -> neutral ----------------------------------------------------------------------------------
template <class Neutral, class Generated>
bool fieldFits(const Generated& in) {
  if constexpr (IsBoundedVector<Neutral>::value) {
    return in.size() <= Neutral::kCapacity;
  } else if constexpr (IsBoundedString<Neutral>::value) {
    // fastddsgen's deserialize has already cut an over-long wire string to N characters (fixed_string<N>), so
    // this only catches a length that disagrees with the NUL; over-long strings cannot be detected here.
    return in.size() <= Neutral::kCapacity && std::strlen(in.c_str()) == in.size();
  } else {
    return true;
  }
}

template <class Scalar>
  requires std::is_arithmetic_v<Scalar>
void fromFastField(const Scalar& in, Scalar& out) {
  out = in;
}

template <std::size_t N>
void fromFastField(const eprosima::fastrtps::fixed_string<N>& in, BoundedString<N>& out) {
  out.assign(std::string_view(in.c_str(), in.size()));  // fits: checked by fieldFits
}

template <std::size_t N>
void fromFastField(const std::vector<double>& in, BoundedVector<N>& out) {
  out.assign(in.data(), in.size());  // fits: checked by fieldFits
}

template <class Neutral, class Generated>
void reserveField(Generated& field) {
  if constexpr (IsBoundedVector<Neutral>::value) field.reserve(Neutral::kCapacity);
}

}  // namespace

#define RMC_FASTDDS_TO_FAST(type, name) toFastField(in.name, out.name());
#define RMC_FASTDDS_FITS(type, name) fits = fits && fieldFits<type>(in.name());
#define RMC_FASTDDS_FROM_FAST(type, name) fromFastField(in.name(), out.name);
#define RMC_FASTDDS_RESERVE(type, name) reserveField<type>(sample.name());

#define RMC_FASTDDS_DEFINE_CONVERSIONS(Neutral, Generated, FIELDS) \
  void toFast(const Neutral& in, Generated& out) { FIELDS(RMC_FASTDDS_TO_FAST) } \
  bool fitsBounds(const Generated& in) {                           \
    bool fits = true;                                              \
    FIELDS(RMC_FASTDDS_FITS)                                       \
    return fits;                                                   \
  }                                                                \
  void fromFast(const Generated& in, Neutral& out) { FIELDS(RMC_FASTDDS_FROM_FAST) } \
  void reserveBounds(Generated& sample) { FIELDS(RMC_FASTDDS_RESERVE) }

RMC_FASTDDS_DEFINE_CONVERSIONS(JointState, rmc::msg::JointState, RMC_JOINT_STATE_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(Setpoint, rmc::msg::Setpoint, RMC_SETPOINT_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(Estimate, rmc::msg::Estimate, RMC_ESTIMATE_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(TorqueCommand, rmc::msg::TorqueCommand, RMC_TORQUE_COMMAND_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(Goal, rmc::msg::Goal, RMC_GOAL_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(ServiceStatus, rmc::msg::ServiceStatus, RMC_SERVICE_STATUS_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(SafetyEvent, rmc::msg::SafetyEvent, RMC_SAFETY_EVENT_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(SafetyRequest, rmc::msg::SafetyRequest, RMC_SAFETY_REQUEST_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(Diagnostics, rmc::msg::Diagnostics, RMC_DIAGNOSTICS_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(ParameterRequest, rmc::msg::ParameterRequest, RMC_PARAMETER_REQUEST_FIELDS)
RMC_FASTDDS_DEFINE_CONVERSIONS(ParameterReply, rmc::msg::ParameterReply, RMC_PARAMETER_REPLY_FIELDS)

#undef RMC_FASTDDS_DEFINE_CONVERSIONS
#undef RMC_FASTDDS_RESERVE
#undef RMC_FASTDDS_FROM_FAST
#undef RMC_FASTDDS_FITS
#undef RMC_FASTDDS_TO_FAST

}  // namespace rmc::transport::fastdds
