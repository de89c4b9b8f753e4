// Per-sample log lines are rate-limited: garbage or a hostile peer at 1 kHz must not flood the log or slow the
// loop. The first `burst` occurrences of a kind are logged, then at most one per `interval_ns`, each saying how
// many were suppressed since the last one; summary() reports the suppressed ones of a flood that has ended.
// Transport-free, no allocation; the clock is injected.
#pragma once

#include <cstdint>

namespace rmc::core {

class RateLimitedLog {
 public:
  explicit RateLimitedLog(int burst = 5, std::int64_t interval_ns = 1'000'000'000)
      : burst_(burst), interval_ns_(interval_ns) {}

  // True when this occurrence should be logged; `suppressed` receives how many were not since the last logged one.
  bool allow(std::int64_t now_ns, std::int64_t& suppressed) {
    ++total_;
    if (logged_ < burst_ || now_ns - last_ns_ >= interval_ns_) {
      suppressed = suppressed_;
      suppressed_ = 0;
      ++logged_;
      last_ns_ = now_ns;
      return true;
    }
    ++suppressed_;
    return false;
  }
  // Call periodically: true (once per interval) when occurrences were suppressed and `interval_ns` has passed
  // since the last line, with their number; then a line summarising them is due.
  bool summary(std::int64_t now_ns, std::int64_t& suppressed) {
    if (suppressed_ == 0 || now_ns - last_ns_ < interval_ns_) return false;
    suppressed = suppressed_;
    suppressed_ = 0;
    last_ns_ = now_ns;
    return true;
  }
  std::int64_t total() const { return total_; }
  std::int64_t pending() const { return suppressed_; }   // suppressed since the last line
  std::int64_t intervalNs() const { return interval_ns_; }

 private:
  int burst_;
  std::int64_t interval_ns_;
  int logged_ = 0;
  std::int64_t last_ns_ = 0, suppressed_ = 0, total_ = 0;
};

}  // namespace rmc::core
