// Cyclone DDS's own log lines go to stderr rate limited per call site (common/src/transport/cyclonedds/
// log_sink.hpp; issue 10 item 7): an oversize sample made Cyclone log one "deserialization failed" line per
// sample. 300 warnings from one call site leave 5 lines, the next one after a second says how many were not shown,
// and another call site has a budget of its own. No DDS participant: Cyclone's logging API only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "log_sink.hpp"

namespace {

// Runs `body` with stderr redirected to a file and returns what it wrote.
template <typename Body>
std::string captureStderr(Body body) {
  char path[] = "/tmp/rmc_log_sink_XXXXXX";
  const int fd = mkstemp(path);
  std::fflush(stderr);
  const int saved = dup(STDERR_FILENO);
  dup2(fd, STDERR_FILENO);
  body();
  std::fflush(stderr);
  dup2(saved, STDERR_FILENO);
  close(saved);
  close(fd);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::remove(path);
  return text.str();
}

int countLines(const std::string& text, const std::string& what) {
  int n = 0;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) n += line.find(what) != std::string::npos ? 1 : 0;
  return n;
}

void warnFromOneSite(int i) { dds_log(DDS_LC_WARNING, __FILE__, 40, "test", "deserialization of sample %d failed (test)\n", i); }
void warnFromAnotherSite() { dds_log(DDS_LC_WARNING, __FILE__, 41, "test", "another call site (test)\n"); }

TEST(CycloneLogSink, AFloodFromOneCallSiteIsRateLimitedAndCounted) {
  rmc::transport::cyclonedds::sendCycloneLogToStderr();
  const std::string flood = captureStderr([] {
    for (int i = 0; i < 300; ++i) warnFromOneSite(i);
    warnFromAnotherSite();
  });
  // 5 of the flood (6 if this process stalled for a second in the middle of it), 1 of the other site.
  const int shown = countLines(flood, "deserialization of sample");
  EXPECT_GE(shown, 5) << flood;
  EXPECT_LE(shown, 6) << flood;
  EXPECT_EQ(countLines(flood, "another call site"), 1) << flood;

  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  const std::string later = captureStderr([] { warnFromOneSite(300); });
  EXPECT_EQ(countLines(later, "[cyclonedds]"), 1) << later;
  EXPECT_NE(later.find(std::to_string(300 - shown) + " more like it not shown)"), std::string::npos) << later;
}

}  // namespace
