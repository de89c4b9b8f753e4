// Real-time process set-up in one place (as ros2's realtime_tools does): SCHED_FIFO priority, mlockall, CPU
// affinity, a pre-faulted stack. A service calls applyRealTime() once, before it creates any DDS participant,
// so every thread the vendors create afterwards (Cyclone's receive threads, Fast DDS's listening threads)
// inherits the policy, the priority and the affinity.
//
// Nothing here depends on the transport or the services: the loop benchmark, the services and `rmc launch`
// share it.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace rmc::rt {

struct RealTimeOptions {
  int priority = 0;                      // SCHED_FIFO priority 1..99; 0 = normal scheduling (SCHED_OTHER)
  std::vector<int> cpus;                 // CPU affinity (logical CPU numbers); empty = every CPU
  bool lock_memory = true;               // mlockall(MCL_CURRENT | MCL_FUTURE) when priority > 0
  std::size_t prefault_stack_bytes = 256 * 1024;   // touched once so the loop never page-faults on its stack
};

// What applyRealTime() did. `problems` says what could not be applied and why (errno text, how to allow it).
struct RealTimeReport {
  bool scheduled = false;       // SCHED_FIFO at the priority asked
  bool memory_locked = false;   // mlockall succeeded
  bool affinity_set = false;    // the CPU list was applied
  std::vector<std::string> problems;
  std::string describe() const;  // one line for the log: "SCHED_FIFO 40, memory locked, CPUs 1"
};

// Applies the options to the calling process (its calling thread, and every thread created after it).
RealTimeReport applyRealTime(const RealTimeOptions& options);

// True when this process may use SCHED_FIFO at `priority` (root, CAP_SYS_NICE or RLIMIT_RTPRIO >= priority):
// `rmc launch` makes real-time scheduling its default only where it is allowed.
bool realTimeAllowed(int priority);

// "0,2-3" -> {0, 2, 3}. Throws std::invalid_argument naming the text and what was expected (numbers 0..1023,
// ranges a-b with a <= b, separated by commas).
std::vector<int> parseCpuList(std::string_view text);
std::string formatCpuList(const std::vector<int>& cpus);

// Checks a priority: "" if 0..99, else the message naming `what` and the range.
std::string checkPriority(std::string_view what, int priority);

// The calling thread back to normal scheduling (SCHED_OTHER, nice 0): for threads that must never compete
// with the loop (log writers, file output). Returns false if the kernel refused.
bool makeThisThreadNonRealTime();

// The calling thread's current policy and priority, e.g. "SCHED_FIFO 40" or "SCHED_OTHER".
std::string describeThisThread();

}  // namespace rmc::rt
