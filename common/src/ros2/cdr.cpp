#include "rmc/ros2/cdr.hpp"

namespace rmc::ros2 {

CdrReader::CdrReader(std::span<const std::uint8_t> bytes) : bytes_(bytes) {
  if (bytes.size() < 4) {
    fail("expected at least the 4-byte CDR encapsulation header, got " + std::to_string(bytes.size()) + " bytes");
    return;
  }
  if (bytes[0] != 0x00 || bytes[1] > 0x01) {
    fail("encapsulation " + std::to_string(bytes[0]) + "," + std::to_string(bytes[1]) +
         ": expected plain CDR (0,0 big endian or 0,1 little endian; XCDR2 and parameter lists are not used by rmc "
         "or ROS 2)");
    return;
  }
  swap_ = bytes[1] == 0x00;   // this machine is little endian
}

bool CdrReader::fail(const std::string& why) {
  if (error_.empty()) error_ = "offset " + std::to_string(position_) + ": " + why;
  return false;
}

bool CdrReader::need(std::size_t n, const char* what) {
  if (!ok()) return false;
  if (bytes_.size() - position_ < n)
    return fail(std::string("truncated: ") + what + " needs " + std::to_string(n) + " bytes, " +
                std::to_string(bytes_.size() - position_) + " left");
  return true;
}

bool CdrReader::align(std::size_t n) {
  if (!ok()) return false;
  const std::size_t offset = position_ - 4;
  const std::size_t padded = (offset + n - 1) / n * n;
  if (padded + 4 > bytes_.size()) return fail("truncated in the alignment padding");
  position_ = padded + 4;
  return true;
}

bool CdrReader::u8(std::uint8_t& v) {
  if (!need(1, "an octet")) return false;
  v = bytes_[position_++];
  return true;
}

bool CdrReader::boolean(bool& v) {
  std::uint8_t b = 0;
  if (!u8(b)) return false;
  if (b > 1) return fail("boolean: expected 0 or 1, got " + std::to_string(b));
  v = b == 1;
  return true;
}

bool CdrReader::string(std::string& out, std::size_t max_length) {
  std::uint32_t length = 0;
  if (!u32(length)) return false;
  if (length == 0) {   // not valid CDR, but some writers send it for the empty string
    out.clear();
    return true;
  }
  if (!need(length, "a string")) return false;
  const char* chars = reinterpret_cast<const char*>(bytes_.data() + position_);
  if (chars[length - 1] != '\0') return fail("string: expected a terminating NUL");
  if (std::memchr(chars, '\0', length - 1) != nullptr) return fail("string: contains a NUL before its end");
  if (max_length && length - 1 > max_length)
    return fail("string of " + std::to_string(length - 1) + " characters exceeds its bound " + std::to_string(max_length));
  out.assign(chars, length - 1);
  position_ += length;
  return true;
}

bool CdrReader::boundedString(char* out, std::size_t capacity) {
  std::uint32_t length = 0;
  if (!u32(length)) return false;
  if (length == 0) {
    out[0] = '\0';
    return true;
  }
  if (!need(length, "a string")) return false;
  const char* chars = reinterpret_cast<const char*>(bytes_.data() + position_);
  if (chars[length - 1] != '\0') return fail("string: expected a terminating NUL");
  if (std::memchr(chars, '\0', length - 1) != nullptr) return fail("string: contains a NUL before its end");
  if (length - 1 > capacity)
    return fail("string of " + std::to_string(length - 1) + " characters exceeds its bound " + std::to_string(capacity));
  std::memcpy(out, chars, length);
  position_ += length;
  return true;
}

bool CdrReader::count(std::uint32_t& n, std::size_t min_element_size) {
  if (!u32(n)) return false;
  const std::size_t left = bytes_.size() - position_;
  if (min_element_size > 0 && static_cast<std::size_t>(n) > left / min_element_size)
    return fail("sequence of " + std::to_string(n) + " elements cannot fit in the " + std::to_string(left) +
                " bytes left");
  return true;
}

bool CdrReader::f64Sequence(std::vector<double>& out) {
  std::uint32_t n = 0;
  if (!count(n, sizeof(double))) return false;
  out.resize(n);
  if (n == 0) return true;
  if (!align(8) || !need(n * sizeof(double), "a float64 sequence")) return false;
  std::memcpy(out.data(), bytes_.data() + position_, n * sizeof(double));
  if (swap_)
    for (double& v : out) swapBytes(reinterpret_cast<std::uint8_t*>(&v), sizeof(double));
  position_ += n * sizeof(double);
  return true;
}

bool CdrReader::f64Sequence(double* out, std::size_t capacity, std::size_t& n) {
  std::uint32_t count_read = 0;
  if (!count(count_read, sizeof(double))) return false;
  if (count_read > capacity)
    return fail("sequence of " + std::to_string(count_read) + " values exceeds its bound " + std::to_string(capacity));
  n = count_read;
  if (n == 0) return true;
  if (!align(8) || !need(n * sizeof(double), "a float64 sequence")) return false;
  std::memcpy(out, bytes_.data() + position_, n * sizeof(double));
  if (swap_)
    for (std::size_t i = 0; i < n; ++i) swapBytes(reinterpret_cast<std::uint8_t*>(out + i), sizeof(double));
  position_ += n * sizeof(double);
  return true;
}

}  // namespace rmc::ros2
