// One writer per topic (WriterFollower) and rate-limited per-sample logging (RateLimitedLog): injected clocks.
#include <gtest/gtest.h>

#include "kit/rate_limited_log.hpp"
#include "rmc/core/writer_follower.hpp"

namespace {

using rmc::core::WriterFollower;
constexpr std::int64_t kMs = 1'000'000;

TEST(WriterFollower, FollowsTheFirstWriterAndAdoptsAnotherOnlyAfterItsSilence) {
  WriterFollower follower(50 * kMs);
  EXPECT_EQ(follower.offer(1, 0), WriterFollower::Decision::kAdopted);
  EXPECT_EQ(follower.offer(1, 10 * kMs), WriterFollower::Decision::kFollowed);
  EXPECT_EQ(follower.offer(2, 20 * kMs), WriterFollower::Decision::kSecondWriter);
  EXPECT_EQ(follower.offer(2, 59 * kMs), WriterFollower::Decision::kSecondWriter) << "49 ms after writer 1";
  EXPECT_TRUE(follower.secondWriterActive(60 * kMs));
  EXPECT_EQ(follower.offer(2, 61 * kMs), WriterFollower::Decision::kAdopted) << "writer 1 silent for 51 ms";
  EXPECT_EQ(follower.writer(), 2u);
  EXPECT_EQ(follower.secondWriterSamples(), 2);
  EXPECT_FALSE(follower.secondWriterActive(2000 * kMs));
}

TEST(RateLimitedLog, BurstThenOneLinePerIntervalCountingTheSuppressed) {
  rmc::services::RateLimitedLog log(3, 1000 * kMs);
  std::int64_t suppressed = -1;
  int logged = 0;
  for (int i = 0; i < 1000; ++i) logged += log.allow(i * kMs, suppressed) ? 1 : 0;   // 1000 samples in 1 s
  EXPECT_EQ(logged, 3);
  EXPECT_TRUE(log.allow(1002 * kMs, suppressed));
  EXPECT_EQ(suppressed, 997);
  EXPECT_FALSE(log.allow(1003 * kMs, suppressed));
  EXPECT_EQ(log.total(), 1002);
}

}  // namespace
