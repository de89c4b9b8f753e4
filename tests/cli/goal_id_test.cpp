// The default goal id of `rmc goal` (cli/goal_id.hpp; issue 10 item 15): not from the clock, so two goals sent
// within the same millisecond (here: two calls a few microseconds apart) get different ids; nonzero (the
// trajectory generator refuses 0), even (never an id of the ROS 2 mirror, which sends odd ids), at least 2^16
// (never a small id typed with --id) and below 2^31. The former default, the wall clock in milliseconds masked to
// 31 bits, returned the same id for calls within one millisecond and fails the first test.
#include <gtest/gtest.h>

#include <cstdint>
#include <set>

#include "goal_id.hpp"

namespace {

using rmc::cli::defaultGoalId;

TEST(GoalId, TwoSuccessiveDefaultIdsDiffer) {
  const std::uint32_t first = defaultGoalId();
  const std::uint32_t second = defaultGoalId();
  EXPECT_NE(first, second);
}

TEST(GoalId, DefaultIdsAreNonzeroEvenAtLeast65536AndBelow2To31) {
  std::set<std::uint32_t> seen;
  for (int i = 0; i < 20; ++i) {
    const std::uint32_t id = defaultGoalId();
    EXPECT_NE(id, 0u);
    EXPECT_GE(id, 65536u);
    EXPECT_LT(id, std::uint32_t{1} << 31);
    EXPECT_EQ(id % 2, 0u) << id;
    seen.insert(id);
  }
  // 20 random ids out of ~2^30: a repeat has probability ~2e-7; a clock would repeat within one millisecond.
  EXPECT_EQ(seen.size(), 20u);
}

TEST(GoalId, DefaultIdsAreNotIncreasingLikeAClock) {
  // Random ids go up and down; 12 clock readings never go down (12 increasing random ids: 1 in 12! = 2e-9).
  std::uint32_t previous = defaultGoalId();
  bool went_down = false;
  for (int i = 0; i < 11; ++i) {
    const std::uint32_t id = defaultGoalId();
    went_down |= id < previous;
    previous = id;
  }
  EXPECT_TRUE(went_down);
}

}  // namespace
