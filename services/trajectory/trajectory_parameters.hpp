// The trajectory generator's live parameters (issue 14), on parameter_request / parameter_reply:
//   trajectory.max_velocity      [rad/s] per joint, in [0, the URDF limit] (0 for a joint without one: unlimited)
//   trajectory.max_acceleration  [rad/s^2] per joint, >= 0 (0: unlimited)
// Goals accepted from the change on respect them (the running goal keeps its timing). Polled on the
// housekeeping thread; the replies are written with no lock held.
#pragma once

#include <spdlog/spdlog.h>

#include <map>
#include <string>
#include <vector>

#include "../kit/kit.hpp"
#include "../kit/parameter_channel.hpp"
#include "rmc/core/live_parameters.hpp"
#include "rmc/core/trajectory_core.hpp"

namespace rmc::services {

class TrajectoryParameters {
 public:
  TrajectoryParameters(ServiceKit& kit, rmc::core::TrajectoryCore& core)
      : kit_(kit),
        core_(core),
        channel_(kit) {}

  void poll() {
    tr::ParameterRequest r;
    while (channel_.take(r)) {
      handle(r);
      channel_.flush();
    }
  }

 private:
  static constexpr const char* kVelocity = "trajectory.max_velocity";
  static constexpr const char* kAcceleration = "trajectory.max_acceleration";

  void reply(const tr::ParameterRequest& request, std::uint8_t result, std::int64_t step, const std::string& key,
             const std::string& value, const std::string& detail) {
    channel_.reply(request, result, step, key, value, detail);
  }

  static const char* describe(const std::string& key) {
    return key == kVelocity ? "[rad/s] in [0, URDF limit], per joint: the velocity limit goals respect (0: none)"
                            : "[rad/s^2] >= 0, per joint: the acceleration limit goals respect (0: none)";
  }

  std::string valueOf(const std::string& key) {
    const std::lock_guard lock(kit_.mutex());
    return rmc::core::formatNumbers(key == kVelocity ? core_.limits().velocity : core_.limits().acceleration, true);
  }

  void handle(const tr::ParameterRequest& request) {
    namespace p = tr::parameter;
    const std::string key = request.key.str();
    const std::string value = request.value.str();
    const bool ours = key == kVelocity || key == kAcceleration;
    switch (request.kind) {
      case p::kList:
        for (const char* k : {kVelocity, kAcceleration}) reply(request, p::kOk, -1, k, valueOf(k), describe(k));
        return;
      case p::kGet:
        if (!ours) return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of the trajectory generator");
        return reply(request, p::kOk, -1, key, valueOf(key), describe(key));
      case p::kSet: {
        if (!ours) return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of the trajectory generator");
        rmc::control::RawParameter raw;
        std::string error;
        auto refuse = [&](const std::string& why) {
          spdlog::warn("parameter set {}: refused: {}", key, why);
          reply(request, p::kRefused, -1, key, value, why);
        };
        if (!rmc::core::parseParameterValue(key, value, raw, error)) return refuse(error);
        std::int64_t step = -1;
        Eigen::VectorXd v;
        {
          const std::lock_guard lock(kit_.mutex());
          const int n = static_cast<int>(core_.limits().velocity.size());
          if (raw.is_text || (raw.numbers.size() != 1 && static_cast<int>(raw.numbers.size()) != n))
            return refuse(key + ": expected a number or " + std::to_string(n) + " numbers (one per joint)");
          v.resize(n);
          for (int i = 0; i < n; ++i) v[i] = raw.numbers.size() == 1 ? raw.numbers[0] : raw.numbers[static_cast<std::size_t>(i)];
          error = key == kVelocity ? core_.setLimits(&v, nullptr) : core_.setLimits(nullptr, &v);
          step = core_.lastStep() + 1;
        }
        if (!error.empty()) return refuse(error);
        spdlog::info("parameter {} = {}: goals accepted from step {} respect it", key, rmc::core::formatNumbers(v, true), step);
        return reply(request, p::kOk, step, key, rmc::core::formatNumbers(v, true),
                     "goals accepted from step " + std::to_string(step) + " respect it");
      }
      default:
        return reply(request, p::kUnknownKey, -1, key, "", "the trajectory generator has no control law or model");
    }
  }

  ServiceKit& kit_;
  rmc::core::TrajectoryCore& core_;
  ParameterChannel channel_;
};

}  // namespace rmc::services
