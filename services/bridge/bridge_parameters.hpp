// The bridge's live parameters (issue 14), on parameter_request / parameter_reply beside the controller's and
// the estimator's: the supervisor's thresholds and the payload the operator told about.
//   safety.collision.threshold   [N m] per joint, > 0 (only while the collision detection is on)
//   safety.max_tracking_error    [rad] per joint, > 0 (.inf: off for a joint)
//   payload                      rmc payload set|clear: the collision observer's model when no estimate is there
// Requests are handled on a thread of their own at the loop's priority (parsing allocates; the loop never waits
// for it); a change is applied between two cycles under the kit's mutex, without allocating.
#pragma once

#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <thread>

#include "../kit/kit.hpp"
#include "../kit/parameter_channel.hpp"
#include "rmc/bridge/bridge_core.hpp"
#include "rmc/core/live_parameters.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"

namespace rmc::services {

class BridgeParameters {
 public:
  BridgeParameters(ServiceKit& kit, rmc::bridge::BridgeCore& core, const rmc::dynamics::Model& model,
                   const std::int64_t& last_step)
      : kit_(kit),
        core_(core),
        model_(model),
        last_step_(last_step),
        channel_(kit) {}
  ~BridgeParameters() { stop(); }

  void start() {
    thread_ = std::thread([this] {
      // The loop's priority (inherited), not SCHED_OTHER: this thread takes the kit's mutex to apply a change, and a
      // normal-priority holder preempted by other work stalled the loop (a COMMAND_DEADLINE_MISSED stop 130 ms
      // after a set, beside two busy loops). Its work is a few microseconds every 10 ms.
      while (!stop_.load()) {
        poll();
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    });
  }
  void stop() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void poll() {
    tr::ParameterRequest r;
    while (channel_.take(r)) {
      handle(r);
      channel_.flush();
    }
  }

  void reply(const tr::ParameterRequest& request, std::uint8_t result, std::int64_t step, const std::string& key,
             const std::string& value, const std::string& detail) {
    channel_.reply(request, result, step, key, value, detail);
  }

  std::string valueOf(const std::string& key) {
    const std::lock_guard lock(kit_.mutex());
    auto& s = core_.supervisor();
    if (key == "safety.collision.threshold")
      return s.collisionDetection() ? rmc::core::formatNumbers(s.collisionThreshold(), true) : std::string("off");
    if (key == "safety.max_tracking_error") return rmc::core::formatNumbers(s.maxTrackingError(), true);
    return has_payload_ ? payload_.link + ":" + rmc::core::formatPayload(payload_) : "none";
  }

  void handle(const tr::ParameterRequest& request) {
    namespace p = tr::parameter;
    const std::string key = request.key.str();
    const std::string value = request.value.str();
    static const char* kCollision = "[N m] > 0, per joint: the supervisor's collision threshold on the estimated external torque";
    static const char* kTracking = "[rad] > 0 (.inf: off), per joint: the supervisor's tracking-error limit |q_d - q|";
    auto refuse = [&](const std::string& why) {
      spdlog::warn("parameter {} {}: refused: {}", p::kindName(request.kind), key, why);
      reply(request, p::kRefused, -1, key, value, why);
    };
    const bool threshold_key = key == "safety.collision.threshold" || key == "safety.max_tracking_error";
    switch (request.kind) {
      case p::kList:
        reply(request, p::kOk, -1, "safety.collision.threshold", valueOf("safety.collision.threshold"), kCollision);
        reply(request, p::kOk, -1, "safety.max_tracking_error", valueOf("safety.max_tracking_error"), kTracking);
        return;
      case p::kGet:
        if (threshold_key || key == "payload")
          return reply(request, p::kOk, -1, key, valueOf(key),
                       key == "payload" ? "" : (key == "safety.collision.threshold" ? kCollision : kTracking));
        return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of the bridge");
      case p::kSet: {
        if (!threshold_key) return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of the bridge");
        rmc::control::RawParameter raw;
        std::string error;
        if (!rmc::core::parseParameterValue(key, value, raw, error)) return refuse(error);
        const int n = model_.dof();
        if (raw.is_text || (raw.numbers.size() != 1 && static_cast<int>(raw.numbers.size()) != n))
          return refuse(key + ": expected a number or " + std::to_string(n) + " numbers (one per joint)");
        Eigen::VectorXd v(n);
        for (int i = 0; i < n; ++i) v[i] = raw.numbers.size() == 1 ? raw.numbers[0] : raw.numbers[static_cast<std::size_t>(i)];
        const bool collision = key == "safety.collision.threshold";
        for (int i = 0; i < n; ++i) {
          const bool bad = collision ? !(std::isfinite(v[i]) && v[i] > 0.0) : (std::isnan(v[i]) || !(v[i] > 0.0));
          if (bad)
            return refuse(key + "[" + std::to_string(i) + "] (joint " + model_.joint_names[static_cast<std::size_t>(i)] +
                          "): " + rmc::core::formatNumbers(v.segment(i, 1), false) + " is out of range, expected " +
                          (collision ? "a finite number > 0 [N m]" : "> 0 [rad] (.inf: off)"));
        }
        std::int64_t step = -1;
        {
          const std::lock_guard lock(kit_.mutex());
          auto& s = core_.supervisor();
          if (collision && !s.collisionDetection())
            return refuse("safety.collision.threshold: the collision detection is off (safety.collision.enabled: "
                          "false in the scenario): turn it on there");
          if (!(collision ? s.setCollisionThreshold(v) : s.setMaxTrackingError(v))) return refuse(key + ": not applied");
          step = last_step_ + 1;
        }
        spdlog::info("parameter {} = {}: applied from step {}", key, rmc::core::formatNumbers(v, true), step);
        return reply(request, p::kOk, step, key, rmc::core::formatNumbers(v, true), "applied from step " + std::to_string(step));
      }
      case p::kPayloadSet:
      case p::kPayloadClear: {
        rmc::core::Payload payload;
        std::string error;
        Eigen::VectorXd phi;
        if (request.kind == p::kPayloadSet) {
          rmc::dynamics::Model with;
          if (!rmc::core::parsePayload(key, value, payload, error)) return refuse(error);
          if (!rmc::core::modelWithPayload(model_, payload, with, error)) return refuse(error);
          phi = rmc::dynamics::modelParameters(with);
        }
        std::int64_t step = -1;
        {
          const std::lock_guard lock(kit_.mutex());
          core_.setPayloadParameters(phi);
          has_payload_ = request.kind == p::kPayloadSet;
          payload_ = payload;
          step = last_step_ + 1;
        }
        const std::string shown = has_payload_ ? payload.link + ":" + rmc::core::formatPayload(payload) : "none";
        return reply(request, p::kOk, step, "payload", shown, "the collision observer's model from step " + std::to_string(step));
      }
      default:
        return reply(request, p::kUnknownKey, -1, key, "", "the bridge has no control law (the controller answers)");
    }
  }

  ServiceKit& kit_;
  rmc::bridge::BridgeCore& core_;
  const rmc::dynamics::Model& model_;
  const std::int64_t& last_step_;
  ParameterChannel channel_;
  rmc::core::Payload payload_;
  bool has_payload_ = false;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace rmc::services
