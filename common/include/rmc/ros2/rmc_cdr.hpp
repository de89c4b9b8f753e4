// The plain-CDR codec of rmc's own messages (idl/rmc_msgs.idl), expanded from the same field lists as the
// vendor-neutral structs (forEachField), so it cannot miss a field. Used by `rmc record --csv` (MCAP payloads
// back into messages) and by the tests that check the recorded bytes against the vendors' own encoders.
#pragma once

#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "rmc/ros2/cdr.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::ros2 {

namespace detail {
template <class T>
struct IsBoundedVector : std::false_type {};
template <std::size_t N>
struct IsBoundedVector<rmc::transport::BoundedVector<N>> : std::true_type {};
template <class T>
struct IsBoundedString : std::false_type {};
template <std::size_t N>
struct IsBoundedString<rmc::transport::BoundedString<N>> : std::true_type {};
}  // namespace detail

template <class Message>
void encodeRmc(const Message& m, std::vector<std::uint8_t>& out) {
  CdrWriter w(out);
  forEachField(m, [&](const char*, const auto& v) {
    using T = std::decay_t<decltype(v)>;
    if constexpr (detail::IsBoundedString<T>::value) w.string(v.view());
    else if constexpr (detail::IsBoundedVector<T>::value) w.f64Sequence(v.data(), v.size());
    else if constexpr (std::is_same_v<T, bool>) w.boolean(v);
    else if constexpr (std::is_same_v<T, std::uint8_t>) w.u8(v);
    else if constexpr (std::is_same_v<T, std::uint16_t>) w.u16(v);
    else if constexpr (std::is_same_v<T, std::int16_t>) w.i16(v);
    else if constexpr (std::is_same_v<T, std::uint32_t>) w.u32(v);
    else if constexpr (std::is_same_v<T, std::int32_t>) w.i32(v);
    else if constexpr (std::is_same_v<T, std::uint64_t>) w.u64(v);
    else if constexpr (std::is_same_v<T, std::int64_t>) w.i64(v);
    else if constexpr (std::is_same_v<T, double>) w.f64(v);
    else static_assert(sizeof(T) == 0, "field type without a CDR mapping");
  });
}

// False with the reason (field name and offset) on malformed input or a string / sequence over its IDL bound.
template <class Message>
bool decodeRmc(std::span<const std::uint8_t> bytes, Message& m, std::string* why = nullptr) {
  CdrReader r(bytes);
  const char* failed_field = nullptr;
  forEachField(m, [&](const char* name, auto& v) {
    if (!r.ok()) return;
    using T = std::decay_t<decltype(v)>;
    bool ok = true;
    if constexpr (detail::IsBoundedString<T>::value) {
      char buffer[T::kCapacity + 1];
      ok = r.boundedString(buffer, T::kCapacity) && v.assign(buffer);
    } else if constexpr (detail::IsBoundedVector<T>::value) {
      std::size_t n = 0;
      ok = r.f64Sequence(v.data(), T::kCapacity, n) && v.resize(n);
    } else if constexpr (std::is_same_v<T, bool>) ok = r.boolean(v);
    else if constexpr (std::is_same_v<T, std::uint8_t>) ok = r.u8(v);
    else if constexpr (std::is_same_v<T, std::uint16_t>) ok = r.u16(v);
    else if constexpr (std::is_same_v<T, std::int16_t>) ok = r.i16(v);
    else if constexpr (std::is_same_v<T, std::uint32_t>) ok = r.u32(v);
    else if constexpr (std::is_same_v<T, std::int32_t>) ok = r.i32(v);
    else if constexpr (std::is_same_v<T, std::uint64_t>) ok = r.u64(v);
    else if constexpr (std::is_same_v<T, std::int64_t>) ok = r.i64(v);
    else if constexpr (std::is_same_v<T, double>) ok = r.f64(v);
    else static_assert(sizeof(T) == 0, "field type without a CDR mapping");
    if (!ok && !failed_field) failed_field = name;
  });
  if (r.ok() && !r.atEnd()) r.fail("unexpected bytes after the last field");
  if (r.ok()) return true;
  if (why) *why = (failed_field ? std::string(failed_field) + ": " : std::string()) + r.error();
  return false;
}

}  // namespace rmc::ros2
