// What the services' cores say about a received sample: accepted, or rejected with the reason. Fixed-size, so
// handling a sample never allocates (the text is formatted only when a sample is refused).
#pragma once

#include <cstdarg>
#include <cstdint>
#include <cstdio>

#include "rmc/transport/messages.hpp"

namespace rmc::core {

namespace tr = rmc::transport;

enum class Verdict : std::uint8_t {
  kAccepted,
  kRejected,      // invalid (robot, sizes, non-finite, out of range): counted and reported, rate-limited
  kIgnored,       // valid but not for us now (stale step, another session we do not follow): counted only
  kSecondWriter,  // a second writer of a topic that has exactly one (a rogue or a misconfigured peer)
};

struct InputResult {
  Verdict verdict = Verdict::kAccepted;
  tr::Text why;   // empty when accepted

  bool accepted() const { return verdict == Verdict::kAccepted; }
  static InputResult accept() { return {}; }
  static InputResult make(Verdict verdict, const char* format, ...) __attribute__((format(printf, 2, 3))) {
    InputResult result;
    result.verdict = verdict;
    char text[tr::Text::kCapacity + 1];
    va_list arguments;
    va_start(arguments, format);
    std::vsnprintf(text, sizeof text, format, arguments);
    va_end(arguments);
    result.why.assignTruncated(text);
    return result;
  }
};

// A short state text (status detail) without allocation.
inline void formatText(tr::Text& out, const char* format, ...) __attribute__((format(printf, 2, 3)));
inline void formatText(tr::Text& out, const char* format, ...) {
  char text[tr::Text::kCapacity + 1];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(text, sizeof text, format, arguments);
  va_end(arguments);
  out.assignTruncated(text);
}

// Robot name, sizes and finiteness of every sequence, and of a joint_state: the period (the deployment's), t
// (the bridge's own clock: t = step * period, rmc-bridge's beginStep; within kJointStateTimeTolerance), the
// supervisor state and safety_reason within their enums, the lockstep flag equal to `lockstep` (this service's
// mode). The first problem names the field and the expected value. No allocation.
inline constexpr double kJointStateTimeTolerance = 1e-6;   // [s], plus 1e-12 of |step * period|
InputResult checkJointState(const tr::JointState& m, const char* robot, std::size_t dof, double period_s,
                            bool lockstep);
InputResult checkSetpoint(const tr::Setpoint& m, const char* robot, std::size_t dof);
InputResult checkEstimate(const tr::Estimate& m, const char* robot, std::size_t dof);
InputResult checkTorqueCommand(const tr::TorqueCommand& m, const char* robot, std::size_t dof);

}  // namespace rmc::core
