// The goal id `rmc goal` sends when --id is not given (issue 10 item 15).
//
// The trajectory generator (services/core TrajectoryCore::onGoal) refuses goal_id 0 and does not look at ids
// otherwise: a goal whose id was used before is followed like any other. What an id is for is telling goals apart:
// the trajectory generator's answer ("following goal N", "goal N refused: ..."), the goal_id of every setpoint
// (`rmc goal --wait`: which goal the loop follows, "preempted by goal N") and the logs. So two goals must not
// share one, and each `rmc goal` is a process of its own with no memory of the last one's id.
//
// The wall clock in milliseconds (the former default) gave two goals sent within the same millisecond the same id,
// and went backwards when the clock did. The default is random instead: an even number in [2^16, 2^31), from the
// operating system's entropy (std::random_device): two invocations share one with probability about 1e-9.
//   - >= 2^16: never a small id a user types with --id (1, 2, 3 ...);
//   - even: never one of the ROS 2 mirror's ids (rmc-ros2 counts odd ids up from the clock);
//   - < 2^31: a positive number also where a reader takes it for a signed 32-bit integer.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <exception>
#include <random>

namespace rmc::cli {

inline constexpr std::uint32_t kDefaultGoalIdMin = std::uint32_t{1} << 16;    // the smallest default id
inline constexpr std::uint32_t kDefaultGoalIdLimit = std::uint32_t{1} << 31;  // every default id is below

inline std::uint32_t defaultGoalId() {
  std::uint64_t bits = 0;
  try {
    std::random_device device;   // getrandom(2) / /dev/urandom
    bits = (std::uint64_t{device()} << 32) ^ device();
  } catch (const std::exception&) {
    // No entropy source (std::random_device throws): the clock and the process id, mixed below.
    bits = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^
           (static_cast<std::uint64_t>(getpid()) << 40);
  }
  // splitmix64's finalizer: every input bit moves every output bit.
  bits = (bits ^ (bits >> 30)) * 0xbf58476d1ce4e5b9ULL;
  bits = (bits ^ (bits >> 27)) * 0x94d049bb133111ebULL;
  bits ^= bits >> 31;
  constexpr std::uint32_t kEvenIds = (kDefaultGoalIdLimit - kDefaultGoalIdMin) / 2;
  return kDefaultGoalIdMin + 2 * static_cast<std::uint32_t>(bits % kEvenIds);
}

}  // namespace rmc::cli
