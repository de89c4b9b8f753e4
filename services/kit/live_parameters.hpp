// The services' end of parameter_request / parameter_reply (`rmc param`, `rmc switch`, `rmc payload`), shared by
// the controller and the estimator. Requests are taken on the housekeeping thread (never in the control
// loop's callbacks); a get or list is answered at once; a set, switch or payload change is checked against the
// parameter schema (a refusal is answered at once and nothing changes), prepared off the loop (the new law is
// built here, allocation allowed) and handed to the core, which installs it at a step boundary; the reply then
// carries the step it took effect.
//
// Keys: controller.scheme, controller.<parameter> of the running scheme (its ParameterSchema), payload.
#pragma once

#include <spdlog/spdlog.h>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "kit.hpp"
#include "parameter_channel.hpp"
#include "rmc/core/live_parameters.hpp"

namespace rmc::services {

class LiveParameterEndpoint {
 public:
  // What the endpoint needs of the service's core (each called with the kit's mutex held).
  struct Core {
    std::function<const rmc::control::SchemeDefinition&()> scheme;
    std::function<const rmc::control::ParameterValues&()> gains;
    // Prepares and schedules a change; returns "" or why it was refused. `what` describes it for the status.
    std::function<std::string(const rmc::control::SchemeDefinition& scheme, rmc::control::ParameterValues gains,
                              std::shared_ptr<const rmc::dynamics::Model> model, std::int64_t at_step,
                              std::uint64_t tag, const std::string& what)>
        schedule;
    std::function<bool(std::uint64_t& tag, std::int64_t& step)> take_applied;
    std::function<bool()> change_pending;
  };

  // `base_model`: the service's model without any run-time payload (outlives the endpoint).
  LiveParameterEndpoint(ServiceKit& kit, const rmc::dynamics::Model& base_model, Core core);

  // Housekeeping: answers new requests, and the replies of changes the core installed since the last call.
  void poll();

 private:
  struct Pending {
    tr::ParameterRequest request;
    std::string key, value;
  };
  void handle(const tr::ParameterRequest& request);
  void reply(const tr::ParameterRequest& request, std::uint8_t result, std::int64_t step, const std::string& key,
             const std::string& value, const std::string& detail);
  void list(const tr::ParameterRequest& request);
  std::string schedule(const tr::ParameterRequest& request, const rmc::control::SchemeDefinition& scheme,
                       rmc::control::ParameterValues gains, std::shared_ptr<const rmc::dynamics::Model> model,
                       const std::string& key, const std::string& value, const std::string& what);

  ServiceKit& kit_;
  const rmc::dynamics::Model& base_model_;
  Core core_;
  ParameterChannel channel_;
  std::shared_ptr<const rmc::dynamics::Model> model_;   // base or base + payload (null: base)
  bool has_payload_ = false;
  rmc::core::Payload payload_;
  std::map<std::uint64_t, Pending> pending_;
  std::uint64_t next_tag_ = 1;
  RateLimitedLog refused_log_;   // the log lines of refused requests (each is answered)
};

}  // namespace rmc::services
