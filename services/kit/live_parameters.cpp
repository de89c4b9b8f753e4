#include "live_parameters.hpp"

namespace rmc::services {

namespace ctl = rmc::control;
namespace core = rmc::core;

LiveParameterEndpoint::LiveParameterEndpoint(ServiceKit& kit, const rmc::dynamics::Model& base_model, Core core)
    : kit_(kit),
      base_model_(base_model),
      core_(std::move(core)),
      channel_(kit) {}

void LiveParameterEndpoint::poll() {
  tr::ParameterRequest request;
  while (channel_.take(request)) {
    handle(request);
    channel_.flush();
  }
  std::int64_t suppressed = 0;
  if (refused_log_.summary(tr::monotonicNs(), suppressed))
    spdlog::warn("parameter requests: {} more refused since the last line (each answered)", suppressed);
  std::uint64_t tag = 0;
  std::int64_t step = -1;
  bool applied = false;
  {
    const std::lock_guard lock(kit_.mutex());
    applied = core_.take_applied(tag, step);
  }
  if (applied) {
    const auto it = pending_.find(tag);
    if (it != pending_.end()) {
      spdlog::info("{} {} = {}: applied at step {}", tr::parameter::kindName(it->second.request.kind), it->second.key,
                   it->second.value, step);
      reply(it->second.request, tr::parameter::kOk, step, it->second.key, it->second.value,
            "applied at step " + std::to_string(step));
      pending_.erase(it);
    }
  }
  channel_.flush();
}

void LiveParameterEndpoint::reply(const tr::ParameterRequest& request, std::uint8_t result, std::int64_t step,
                                  const std::string& key, const std::string& value, const std::string& detail) {
  channel_.reply(request, result, step, key, value, detail);
}

void LiveParameterEndpoint::list(const tr::ParameterRequest& request) {
  const std::lock_guard lock(kit_.mutex());
  const ctl::SchemeDefinition& scheme = core_.scheme();
  reply(request, tr::parameter::kOk, -1, "controller.scheme", scheme.id,
        "the running control scheme (change it with rmc switch SCHEME)");
  for (const ctl::ParameterSpec& spec : scheme.parameters.specs())
    if (spec.live)
      reply(request, tr::parameter::kOk, -1, "controller." + spec.name, core::formatParameter(core_.gains(), spec),
            core::describeParameter(spec));
  reply(request, tr::parameter::kOk, -1, "payload", has_payload_ ? payload_.link + ":" + core::formatPayload(payload_) : "none",
        "payload known to the model: link:mass;com;inertia (rmc payload set|clear)");
}

std::string LiveParameterEndpoint::schedule(const tr::ParameterRequest& request, const ctl::SchemeDefinition& scheme,
                                            ctl::ParameterValues gains, std::shared_ptr<const rmc::dynamics::Model> model,
                                            const std::string& key, const std::string& value, const std::string& what) {
  if (core_.change_pending()) return "another change is pending (it takes effect at its step first)";
  const std::uint64_t tag = next_tag_++;
  std::string error = core_.schedule(scheme, std::move(gains), std::move(model), request.at_step, tag, what);
  if (error.empty()) pending_[tag] = Pending{request, key, value};
  return error;
}

void LiveParameterEndpoint::handle(const tr::ParameterRequest& request) {
  namespace p = tr::parameter;
  const std::string key = request.key.str();
  const std::string value = request.value.str();
  auto refuse = [&](const std::string& why) {
    // Every refusal is answered; its log line is rate-limited (a flood of bad requests must not flood the log).
    std::int64_t suppressed = 0;
    if (refused_log_.allow(tr::monotonicNs(), suppressed))
      spdlog::warn("parameter {} {} from \"{}\": refused: {}{}", p::kindName(request.kind), key, request.issuer.str(),
                   why, suppressed > 0 ? " (" + std::to_string(suppressed) + " refusals not logged since the last line)" : "");
    reply(request, p::kRefused, -1, key, value, why);
  };
  switch (request.kind) {
    case p::kList:
      list(request);
      return;
    case p::kGet: {
      const std::lock_guard lock(kit_.mutex());
      if (key == "controller.scheme") return reply(request, p::kOk, -1, key, core_.scheme().id, "the running scheme");
      if (key == "payload")
        return reply(request, p::kOk, -1, key,
                     has_payload_ ? payload_.link + ":" + core::formatPayload(payload_) : "none", "");
      if (key.rfind("controller.", 0) == 0) {
        const ctl::ParameterSpec* spec = core_.scheme().parameters.find(key.substr(11));
        if (spec)
          return reply(request, p::kOk, -1, key, core::formatParameter(core_.gains(), *spec), core::describeParameter(*spec));
        std::string names;
        for (const auto& s : core_.scheme().parameters.specs()) names += (names.empty() ? "" : ", ") + s.name;
        return reply(request, p::kUnknownKey, -1, key, "",
                     key + ": not a parameter of the running scheme " + core_.scheme().id + " (its parameters: " +
                         names + ")");
      }
      return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of this service");
    }
    case p::kSet:
    case p::kSwitch: {
      const bool is_switch = request.kind == p::kSwitch || key == "controller.scheme";
      std::vector<std::string> errors;
      const std::lock_guard lock(kit_.mutex());
      const rmc::dynamics::Model& model = model_ ? *model_ : base_model_;
      if (is_switch) {
        const std::string id = request.kind == p::kSwitch ? key : value;
        const ctl::SchemeDefinition* scheme = ctl::findScheme(id);
        if (!scheme) {
          std::string ids;
          for (const auto& s : ctl::schemes()) ids += (ids.empty() ? "" : ", ") + s.id;
          return refuse("unknown scheme \"" + id + "\" (valid: " + ids + ")");
        }
        const auto sets = request.kind == p::kSwitch ? core::parseAssignments(value, errors)
                                                     : std::map<std::string, ctl::RawParameter>{};
        std::vector<std::string> gain_errors;
        ctl::ParameterValues gains =
            ctl::resolveParameters(scheme->parameters, sets, model, "controller", gain_errors, {"scheme"});
        errors.insert(errors.end(), gain_errors.begin(), gain_errors.end());
        if (!errors.empty()) {
          std::string all;
          for (const auto& e : errors) all += (all.empty() ? "" : "; ") + e;
          return refuse(all);
        }
        const std::string error = schedule(request, *scheme, std::move(gains), model_, "controller.scheme", scheme->id,
                                           "switched from " + core_.scheme().id + " to " + scheme->id);
        if (!error.empty()) return refuse(error);
        return;
      }
      if (key.rfind("controller.", 0) != 0)
        return reply(request, p::kUnknownKey, -1, key, "", key + ": not a key of this service");
      const std::string name = key.substr(11);
      const ctl::ParameterSpec* spec = core_.scheme().parameters.find(name);
      if (!spec) {
        std::string names;
        for (const auto& s : core_.scheme().parameters.specs()) names += (names.empty() ? "" : ", ") + s.name;
        return refuse(key + ": not a parameter of the running scheme " + core_.scheme().id + " (its parameters: " +
                      names + ")");
      }
      ctl::RawParameter raw;
      std::string error;
      if (!core::parseParameterValue(key, value, raw, error)) return refuse(error);
      auto gains = core::applyChanges(core_.scheme(), core_.gains(), {{name, raw}}, model, errors);
      if (!gains) {
        std::string all;
        for (const auto& e : errors) all += (all.empty() ? "" : "; ") + e;
        return refuse(all);
      }
      const std::string formatted = core::formatParameter(*gains, *spec);
      error = schedule(request, core_.scheme(), std::move(*gains), model_, key, formatted, key + " = " + formatted);
      if (!error.empty()) return refuse(error);
      return;
    }
    case p::kPayloadSet:
    case p::kPayloadClear: {
      core::Payload payload;
      std::string error;
      auto model = std::make_shared<rmc::dynamics::Model>();
      if (request.kind == p::kPayloadSet) {
        if (!core::parsePayload(key, value, payload, error)) return refuse(error);
        if (!core::modelWithPayload(base_model_, payload, *model, error)) return refuse(error);
      } else {
        *model = base_model_;
      }
      const std::lock_guard lock(kit_.mutex());
      const std::string shown = request.kind == p::kPayloadSet ? payload.link + ":" + core::formatPayload(payload) : "none";
      error = schedule(request, core_.scheme(), core_.gains(), model, "payload", shown, "payload " + shown);
      if (!error.empty()) return refuse(error);
      model_ = model;
      has_payload_ = request.kind == p::kPayloadSet;
      payload_ = payload;
      return;
    }
    default:
      return refuse("unknown request kind " + std::to_string(request.kind));
  }
}

}  // namespace rmc::services
