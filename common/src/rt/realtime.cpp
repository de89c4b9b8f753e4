#include "rmc/rt/realtime.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace rmc::rt {

namespace {

std::string errnoText(int error) { return std::string(std::strerror(error)); }

// Touches `bytes` of stack below the caller's frame, so that later growth never page-faults (with
// MCL_FUTURE the pages stay resident).
__attribute__((noinline)) void prefaultStack(std::size_t bytes) {
  constexpr std::size_t kChunk = 4096;
  volatile unsigned char page[kChunk];
  for (std::size_t i = 0; i < kChunk; i += 64) page[i] = static_cast<unsigned char>(i);
  if (bytes > kChunk) prefaultStack(bytes - kChunk);
  (void)page[0];
}

}  // namespace

std::string RealTimeReport::describe() const {
  std::string text = scheduled ? describeThisThread() : std::string("normal scheduling");
  if (memory_locked) text += ", memory locked";
  if (affinity_set) {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0) {
      std::vector<int> cpus;
      for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
        if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
      text += ", CPUs " + formatCpuList(cpus);
    }
  }
  return text;
}

std::string checkPriority(std::string_view what, int priority) {
  if (priority >= 0 && priority <= 99) return {};
  return std::string(what) + ": expected a SCHED_FIFO priority 1..99 (0 = off), got " + std::to_string(priority);
}

bool realTimeAllowed(int priority) {
  if (priority <= 0) return false;
  if (geteuid() == 0) return true;
  rlimit limit{};
  if (getrlimit(RLIMIT_RTPRIO, &limit) != 0) return false;
  return limit.rlim_cur == RLIM_INFINITY || static_cast<long long>(limit.rlim_cur) >= priority;
}

RealTimeReport applyRealTime(const RealTimeOptions& options) {
  RealTimeReport report;
  if (std::string e = checkPriority("real-time priority", options.priority); !e.empty()) {
    report.problems.push_back(e);
    return report;
  }
  if (!options.cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int cpu : options.cpus)
      if (cpu >= 0 && cpu < CPU_SETSIZE) CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof set, &set) == 0) {
      report.affinity_set = true;
    } else {
      report.problems.push_back("CPU affinity " + formatCpuList(options.cpus) + " refused (" + errnoText(errno) +
                                "): is every CPU in the list online? (nproc, /sys/devices/system/cpu/online)");
    }
  }
  if (options.priority == 0) return report;
  if (options.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      report.memory_locked = true;
    } else {
      report.problems.push_back(std::string("mlockall refused (") + errnoText(errno) +
                                "): raise RLIMIT_MEMLOCK (systemd LimitMEMLOCK=infinity, limits.conf memlock)");
    }
  }
  sched_param parameters{};
  parameters.sched_priority = options.priority;
  if (sched_setscheduler(0, SCHED_FIFO, &parameters) == 0) {
    report.scheduled = true;
  } else {
    report.problems.push_back("SCHED_FIFO " + std::to_string(options.priority) + " refused (" + errnoText(errno) +
                              "): needs root, CAP_SYS_NICE or an rtprio limit (systemd LimitRTPRIO, limits.conf)");
  }
  if (options.prefault_stack_bytes > 0) prefaultStack(options.prefault_stack_bytes);
  return report;
}

std::vector<int> parseCpuList(std::string_view text) {
  auto fail = [&]() -> std::invalid_argument {
    return std::invalid_argument("CPU list \"" + std::string(text) +
                                 "\": expected CPU numbers 0..1023 and ranges a-b (a <= b) separated by commas, "
                                 "e.g. 1 or 0,2-3");
  };
  std::vector<int> cpus;
  if (text.empty()) throw fail();
  std::size_t position = 0;
  while (position <= text.size()) {
    const std::size_t comma = text.find(',', position);
    const std::string_view item = text.substr(position, comma == std::string_view::npos ? text.npos : comma - position);
    const std::size_t dash = item.find('-');
    auto number = [&](std::string_view digits) {
      int value = -1;
      const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
      if (digits.empty() || error != std::errc() || end != digits.data() + digits.size() || value < 0 || value > 1023)
        throw fail();
      return value;
    };
    const int first = number(item.substr(0, dash));
    const int last = dash == std::string_view::npos ? first : number(item.substr(dash + 1));
    if (last < first) throw fail();
    for (int cpu = first; cpu <= last; ++cpu) {
      bool seen = false;
      for (int c : cpus) seen |= c == cpu;
      if (!seen) cpus.push_back(cpu);
    }
    if (comma == std::string_view::npos) break;
    position = comma + 1;
  }
  return cpus;
}

std::string formatCpuList(const std::vector<int>& cpus) {
  std::string text;
  for (int cpu : cpus) text += (text.empty() ? "" : ",") + std::to_string(cpu);
  return text;
}

bool makeThisThreadNonRealTime() {
  sched_param parameters{};
  parameters.sched_priority = 0;
  return pthread_setschedparam(pthread_self(), SCHED_OTHER, &parameters) == 0;
}

std::string describeThisThread() {
  int policy = 0;
  sched_param parameters{};
  if (pthread_getschedparam(pthread_self(), &policy, &parameters) != 0) return "unknown scheduling";
  switch (policy) {
    case SCHED_FIFO: return "SCHED_FIFO " + std::to_string(parameters.sched_priority);
    case SCHED_RR: return "SCHED_RR " + std::to_string(parameters.sched_priority);
    default: return "SCHED_OTHER";
  }
}

}  // namespace rmc::rt
