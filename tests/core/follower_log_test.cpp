// One writer per topic (WriterFollower) and rate-limited per-sample logging (RateLimitedLog): injected clocks.
#include <gtest/gtest.h>

#include "kit/issuer_table.hpp"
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

// The suppressed occurrences of a flood that has ended are reported by summary(), once, a second after the last
// line; nothing is due while none were suppressed.
TEST(RateLimitedLog, SummaryReportsTheSuppressedOfAFloodThatEnded) {
  rmc::services::RateLimitedLog log(2, 1000 * kMs);
  std::int64_t suppressed = -1;
  EXPECT_FALSE(log.summary(5000 * kMs, suppressed)) << "nothing suppressed";
  for (int i = 0; i < 50; ++i) log.allow(i * kMs, suppressed);   // 2 logged, 48 suppressed
  EXPECT_EQ(log.pending(), 48);
  EXPECT_FALSE(log.summary(999 * kMs, suppressed)) << "within the second of the last line";
  EXPECT_TRUE(log.summary(1001 * kMs, suppressed));
  EXPECT_EQ(suppressed, 48);
  EXPECT_FALSE(log.summary(5000 * kMs, suppressed)) << "reported once";
}

// Issue 10 item 7: the parameter channel remembers each issuer's last request id (a repeat is skipped) in a table of
// fixed capacity: a participant inventing an issuer per request cannot grow it; the least recently heard issuer is
// forgotten, an issuer heard often stays.
TEST(ParameterIssuerTable, IsBoundedAndForgetsTheLeastRecentlyHeardIssuer) {
  rmc::services::IssuerTable<8> table;
  rmc::transport::Name issuer;
  issuer.assign("operator");
  EXPECT_TRUE(table.fresh(issuer, 1));
  EXPECT_FALSE(table.fresh(issuer, 1)) << "a repeat";
  EXPECT_FALSE(table.fresh(issuer, 0)) << "an older request";
  for (int i = 0; i < 10000; ++i) {
    rmc::transport::Name rogue;
    rogue.assign("rogue-" + std::to_string(i));
    EXPECT_TRUE(table.fresh(rogue, 1));
    if (i % 4 == 0) EXPECT_FALSE(table.fresh(issuer, 1)) << "the operator, heard often, is remembered";
    ASSERT_LE(table.size(), 8u);
  }
  EXPECT_EQ(table.size(), 8u);
  EXPECT_GT(table.evicted(), 9000u);
  EXPECT_TRUE(table.fresh(issuer, 2));
}

}  // namespace
