// Plain CDR (OMG CDR, XCDR version 1), the encoding of every rmc and ROS 2 message on the wire: a 4-byte
// encapsulation header (0x00 0x01 = CDR little endian, 0x00 0x00 = big endian, then two option bytes), then
// the fields in order, each primitive aligned to its size (at most 8) relative to the first byte after the
// header; strings as uint32 length (including the NUL) + characters + NUL; sequences as uint32 count +
// elements. Fast DDS 2.9 and Cyclone DDS 0.10 write exactly this for @final types (tests/ros2 compare the bytes).
//
// CdrWriter appends to a caller-owned byte vector: with enough reserved capacity it never allocates (the
// mirror's per-sample path). CdrReader never reads past its buffer: every read checks the remaining size, and
// sequence counts are checked against the bytes left before anything is allocated, so a malformed or hostile
// sample is rejected with a reason instead of crashing or exhausting memory.
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rmc::ros2 {

inline constexpr std::uint8_t kCdrLittleEndianHeader[4] = {0x00, 0x01, 0x00, 0x00};

class CdrWriter {
 public:
  // Clears `out` and writes the little-endian encapsulation header.
  explicit CdrWriter(std::vector<std::uint8_t>& out) : out_(out) {
    out_.clear();
    out_.insert(out_.end(), kCdrLittleEndianHeader, kCdrLittleEndianHeader + 4);
  }
  void u8(std::uint8_t v) { out_.push_back(v); }
  void boolean(bool v) { out_.push_back(v ? 1 : 0); }
  void u16(std::uint16_t v) { primitive(v); }
  void i16(std::int16_t v) { primitive(v); }
  void u32(std::uint32_t v) { primitive(v); }
  void i32(std::int32_t v) { primitive(v); }
  void u64(std::uint64_t v) { primitive(v); }
  void i64(std::int64_t v) { primitive(v); }
  void f64(double v) { primitive(v); }
  void string(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size() + 1));
    out_.insert(out_.end(), s.begin(), s.end());
    out_.push_back(0);
  }
  void f64Sequence(const double* values, std::size_t n) {
    u32(static_cast<std::uint32_t>(n));
    if (n == 0) return;
    align(8);
    const std::size_t at = out_.size();
    out_.resize(at + n * sizeof(double));
    std::memcpy(out_.data() + at, values, n * sizeof(double));   // x86-64 is little endian, as the header says
  }
  std::size_t size() const { return out_.size(); }

 private:
  template <class T>
  void primitive(T v) {
    align(sizeof(T));
    const std::size_t at = out_.size();
    out_.resize(at + sizeof(T));
    std::memcpy(out_.data() + at, &v, sizeof(T));
  }
  void align(std::size_t n) {
    while ((out_.size() - 4) % n != 0) out_.push_back(0);
  }
  std::vector<std::uint8_t>& out_;
};

class CdrReader {
 public:
  // Checks the encapsulation header (CDR little or big endian, XCDR1); ok() is false otherwise.
  explicit CdrReader(std::span<const std::uint8_t> bytes);
  bool ok() const { return error_.empty(); }
  // The first problem: "offset 36: string length 4000000 exceeds the 12 bytes left", ...
  const std::string& error() const { return error_; }
  // Every field read so far and no bytes left but the alignment padding (at most 3 bytes, which the RTPS
  // layer adds to reach a multiple of 4).
  bool atEnd() const { return ok() && bytes_.size() - position_ < 4; }
  std::size_t position() const { return position_; }

  bool u8(std::uint8_t& v);
  bool boolean(bool& v);
  bool u16(std::uint16_t& v) { return primitive(v); }
  bool i16(std::int16_t& v) { return primitive(v); }
  bool u32(std::uint32_t& v) { return primitive(v); }
  bool i32(std::int32_t& v) { return primitive(v); }
  bool u64(std::uint64_t& v) { return primitive(v); }
  bool i64(std::int64_t& v) { return primitive(v); }
  bool f64(double& v) { return primitive(v); }
  // `max_length` 0: unbounded. The string must end in its NUL and contain no other NUL.
  bool string(std::string& out, std::size_t max_length = 0);
  // Reads a string into a fixed buffer of `capacity` characters (plus NUL); false if longer.
  bool boundedString(char* out, std::size_t capacity);
  // A sequence count, checked against the bytes left (each element takes at least `min_element_size`).
  bool count(std::uint32_t& n, std::size_t min_element_size);
  bool f64Sequence(std::vector<double>& out);
  bool f64Sequence(double* out, std::size_t capacity, std::size_t& n);
  bool fail(const std::string& why);

 private:
  template <class T>
  bool primitive(T& v) {
    if (!align(sizeof(T)) || !need(sizeof(T), "a value")) return false;
    std::memcpy(&v, bytes_.data() + position_, sizeof(T));
    if (swap_) swapBytes(reinterpret_cast<std::uint8_t*>(&v), sizeof(T));
    position_ += sizeof(T);
    return true;
  }
  static void swapBytes(std::uint8_t* p, std::size_t n) {
    for (std::size_t i = 0; i < n / 2; ++i) std::swap(p[i], p[n - 1 - i]);
  }
  bool align(std::size_t n);
  bool need(std::size_t n, const char* what);

  std::span<const std::uint8_t> bytes_;
  std::size_t position_ = 4;
  bool swap_ = false;
  std::string error_;
};

}  // namespace rmc::ros2
