// Cyclone DDS's own log lines (warnings and errors) go to stderr rate limited per call site: the first 5, then
// one per second with the count of those not shown. A peer sending samples that cannot be deserialized (an
// oversize sequence) made Cyclone log one "deserialization ... failed" line per sample (299 lines for 300 samples,
// tests/dds/realtime_test.cpp). Installed once per process, before the first domain or participant.
#pragma once

#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

#include <dds/dds.h>

namespace rmc::transport::cyclonedds {

inline void sendCycloneLogToStderr() {
  struct Sink {
    struct Counter {
      long long shown = 0, suppressed = 0;
      std::chrono::steady_clock::time_point last{};
    };
    std::mutex mutex;
    std::map<std::string, Counter> counters;
    static void write(void* self, const dds_log_data_t* data) {
      auto& sink = *static_cast<Sink*>(self);
      const std::lock_guard lock(sink.mutex);
      const std::string key = std::string(data->file ? data->file : "") + ":" + std::to_string(data->line);
      Counter& c = sink.counters[key];
      const auto now = std::chrono::steady_clock::now();
      if (c.shown >= 5 && now - c.last < std::chrono::seconds(1)) {
        ++c.suppressed;
        return;
      }
      // Cyclone 0.10 passes the message without its timestamp and thread header (hdrsize is the header's size
      // in its own buffer, not a prefix of `message`: erasing it cut the first 33 characters of every line).
      std::string text(data->message ? data->message : "", data->size);
      while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
      std::fprintf(stderr, "[cyclonedds] %s", text.c_str());
      if (c.suppressed > 0) std::fprintf(stderr, " (%lld more like it not shown)", c.suppressed);
      std::fputc('\n', stderr);
      c.suppressed = 0;
      ++c.shown;
      c.last = now;
    }
  };
  static Sink* const sink = [] {
    auto* s = new Sink;   // lives as long as the process (Cyclone may log during its own teardown)
    dds_set_log_sink(&Sink::write, s);
    return s;
  }();
  (void)sink;
}

}  // namespace rmc::transport::cyclonedds
