// Neutral message <-> idlc-generated C struct, for the nine topic types. Everything is expanded from the
// RMC_*_FIELDS X-macros of messages.hpp (the C structs have the same field names in the same order), so a
// field cannot be forgotten. Only the Cyclone backend includes this header (it pulls in generated code).
#pragma once

#include <array>
#include <cstddef>
#include <cstring>
#include <type_traits>

#include "rmc/transport/messages.hpp"
#include "rmc/transport/transport.hpp"
#include "rmc_cyclone/rmc_msgs.h"  // C header with its own extern "C" guard

namespace rmc::transport::cyclonedds {

// ---- per-field helpers (overloaded on the neutral field type) -----------------------------------------------

// Doubles by memcpy: bit-exact for every payload (signalling NaNs included), whatever the compiler does.
inline void toCycloneField(const double& in, double& out) { std::memcpy(&out, &in, sizeof out); }
inline bool fromCycloneField(const double& in, double& out) {
  std::memcpy(&out, &in, sizeof out);
  return true;
}

template <class T>
  requires std::is_integral_v<T>
inline void toCycloneField(const T& in, T& out) {
  out = in;
}
template <class T>
  requires std::is_integral_v<T>
inline bool fromCycloneField(const T& in, T& out) {
  out = in;
  return true;
}

// string<N> is char[N + 1] in C; the array size is checked at compile time against the neutral capacity.
template <std::size_t N, std::size_t M>
inline void toCycloneField(const BoundedString<N>& in, char (&out)[M]) {
  static_assert(M == N + 1, "IDL string bound differs from the neutral BoundedString capacity");
  const std::string_view text = in.view();
  std::memcpy(out, text.data(), text.size());
  out[text.size()] = '\0';
}
template <std::size_t N, std::size_t M>
inline bool fromCycloneField(const char (&in)[M], BoundedString<N>& out) {
  static_assert(M == N + 1, "IDL string bound differs from the neutral BoundedString capacity");
  const void* terminator = std::memchr(in, '\0', M);
  if (terminator == nullptr) return false;  // not terminated within its bound
  return out.assign(std::string_view(in, static_cast<std::size_t>(static_cast<const char*>(terminator) - in)));
}

// sequence<double, N>: the C sequence is bound once to storage of N doubles (see bindSequenceField), so this only
// copies the values; the bound check guards against a sequence bound differing from the neutral capacity.
template <std::size_t N>
inline bool toCycloneField(const BoundedVector<N>& in, dds_sequence_double& out) {
  if (in.size() > N || in.size() > out._maximum || (in.size() > 0 && out._buffer == nullptr)) return false;
  if (in.size() > 0) std::memcpy(out._buffer, in.data(), in.size() * sizeof(double));
  out._length = static_cast<std::uint32_t>(in.size());
  return true;
}
template <std::size_t N>
inline bool fromCycloneField(const dds_sequence_double& in, BoundedVector<N>& out) {
  if (in._length > N || (in._length > 0 && in._buffer == nullptr)) return false;
  return out.assign(in._buffer, in._length);
}

template <class T>
struct SequenceCapacity {
  static constexpr std::size_t value = 0;
};
template <std::size_t N>
struct SequenceCapacity<BoundedVector<N>> {
  static constexpr std::size_t value = N;
};

// Points a C sequence at `cursor` (N doubles owned by us, never freed or grown by Cyclone: _release = false).
template <class NeutralField, class CField>
inline void bindSequenceField(CField& field, double*& cursor) {
  if constexpr (SequenceCapacity<NeutralField>::value > 0) {
    static_assert(std::is_same_v<CField, dds_sequence_double>);
    field._buffer = cursor;
    field._maximum = static_cast<std::uint32_t>(SequenceCapacity<NeutralField>::value);
    field._length = 0;
    field._release = false;
    cursor += SequenceCapacity<NeutralField>::value;
  }
}

// ---- per-type traits ---------------------------------------------------------------------------------------

template <class Message>
struct CycloneType;

#define RMC_CYCLONE_TO_FIELD(type, name) ok = toCycloneFieldChecked(in.name, out.name) && ok;
#define RMC_CYCLONE_FROM_FIELD(type, name) ok = fromCycloneField(in.name, out.name) && ok;
#define RMC_CYCLONE_BIND_FIELD(type, name) bindSequenceField<type>(sample.name, cursor);
#define RMC_CYCLONE_COUNT_DOUBLES(type, name) +SequenceCapacity<type>::value

// Scalars and strings cannot fail on the way out; sequences can (bound). One spelling for the macro above.
template <class In, class Out>
inline bool toCycloneFieldChecked(const In& in, Out& out) {
  if constexpr (std::is_same_v<decltype(toCycloneField(in, out)), bool>) {
    return toCycloneField(in, out);
  } else {
    toCycloneField(in, out);
    return true;
  }
}

#define RMC_DECLARE_CYCLONE_TYPE(Neutral, CStruct, FIELDS)                                             \
  template <>                                                                                          \
  struct CycloneType<Neutral> {                                                                        \
    using C = CStruct;                                                                                 \
    static constexpr std::size_t kSequenceDoubles = 0 FIELDS(RMC_CYCLONE_COUNT_DOUBLES);               \
    static const dds_topic_descriptor_t* descriptor() { return &CStruct##_desc; }                      \
    static void bind(C& sample, double* cursor) { FIELDS(RMC_CYCLONE_BIND_FIELD) (void)cursor; }       \
    static bool toCyclone(const Neutral& in, C& out) {                                                 \
      bool ok = true;                                                                                  \
      FIELDS(RMC_CYCLONE_TO_FIELD)                                                                     \
      return ok;                                                                                       \
    }                                                                                                  \
    static bool fromCyclone(const C& in, Neutral& out) {                                               \
      bool ok = true;                                                                                  \
      FIELDS(RMC_CYCLONE_FROM_FIELD)                                                                   \
      return ok;                                                                                       \
    }                                                                                                  \
  };

RMC_DECLARE_CYCLONE_TYPE(JointState, rmc_msg_JointState, RMC_JOINT_STATE_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(Setpoint, rmc_msg_Setpoint, RMC_SETPOINT_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(Estimate, rmc_msg_Estimate, RMC_ESTIMATE_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(TorqueCommand, rmc_msg_TorqueCommand, RMC_TORQUE_COMMAND_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(Goal, rmc_msg_Goal, RMC_GOAL_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(ServiceStatus, rmc_msg_ServiceStatus, RMC_SERVICE_STATUS_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(SafetyEvent, rmc_msg_SafetyEvent, RMC_SAFETY_EVENT_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(SafetyRequest, rmc_msg_SafetyRequest, RMC_SAFETY_REQUEST_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(Diagnostics, rmc_msg_Diagnostics, RMC_DIAGNOSTICS_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(ParameterRequest, rmc_msg_ParameterRequest, RMC_PARAMETER_REQUEST_FIELDS)
RMC_DECLARE_CYCLONE_TYPE(ParameterReply, rmc_msg_ParameterReply, RMC_PARAMETER_REPLY_FIELDS)

#undef RMC_DECLARE_CYCLONE_TYPE
#undef RMC_CYCLONE_COUNT_DOUBLES
#undef RMC_CYCLONE_BIND_FIELD
#undef RMC_CYCLONE_FROM_FIELD
#undef RMC_CYCLONE_TO_FIELD

// A C sample plus the storage its sequences point into. Not copyable or movable: the sample points into it.
template <class Message>
class BoundSample {
 public:
  using Traits = CycloneType<Message>;
  BoundSample() { Traits::bind(sample_, sequence_storage_.data()); }
  BoundSample(const BoundSample&) = delete;
  BoundSample& operator=(const BoundSample&) = delete;
  typename Traits::C& sample() { return sample_; }
  const typename Traits::C& sample() const { return sample_; }

 private:
  typename Traits::C sample_{};
  std::array<double, Traits::kSequenceDoubles == 0 ? 1 : Traits::kSequenceDoubles> sequence_storage_{};
};

// The registered type name of a topic's descriptor (m_typename), for the check against typeName(topic).
const dds_topic_descriptor_t* descriptorOf(TopicId topic);

}  // namespace rmc::transport::cyclonedds
