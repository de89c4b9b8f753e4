// The transport side of live parameters, shared by every service that owns keys (the controller and estimator's
// LiveParameterEndpoint, BridgeParameters, TrajectoryParameters): the parameter_request reader and the
// parameter_reply writer, the filter of requests (this robot, this instance or every service, each issuer's
// request once: IssuerTable, at most 256 issuers remembered), and the replies, queued while a request is handled and written by flush() with no lock held (a
// vendor's receive thread may be waiting for the kit's mutex in a data callback; a reliable write must never
// wait on it while we hold that mutex).
#pragma once

#include <string>
#include <vector>

#include "issuer_table.hpp"
#include "kit.hpp"

namespace rmc::services {

class ParameterChannel {
 public:
  explicit ParameterChannel(ServiceKit& kit)
      : kit_(kit),
        requests_(kit.participant(), kit.setup().robot, kit.setup().qos[tr::TopicId::kParameterRequest]),
        replies_(kit.participant(), kit.setup().robot, kit.setup().qos[tr::TopicId::kParameterReply]) {}

  // The next request for this service (another robot's, another instance's and repeats are skipped).
  bool take(tr::ParameterRequest& request) {
    while (requests_.take(request)) {
      if (!(request.robot == kit_.setup().robot)) continue;
      if (!request.service.view().empty() && !(request.service == kit_.setup().instance)) continue;
      if (!seen_.fresh(request.issuer, request.request_id)) continue;   // a repeat
      return true;
    }
    return false;
  }

  // Queues the answer to `request` (written by flush()).
  void reply(const tr::ParameterRequest& request, std::uint8_t result, std::int64_t step, const std::string& key,
             const std::string& value, const std::string& detail) {
    tr::ParameterReply& r = outbox_.emplace_back();
    r.robot.assign(kit_.setup().robot);
    r.service.assign(kit_.setup().instance);
    r.issuer = request.issuer;
    r.request_id = request.request_id;
    r.stamp_ns = tr::wallClockNs();
    r.kind = request.kind;
    r.result = result;
    r.step = step;
    r.key.assignTruncated(key);
    r.value.assignTruncated(value);
    r.detail.assignTruncated(detail);
  }

  // Writes the queued replies; call with no lock held.
  void flush() {
    for (const tr::ParameterReply& r : outbox_)
      if (replies_.write(r)) kit_.status().countPublished();
    outbox_.clear();
  }

 private:
  ServiceKit& kit_;
  tr::Subscriber<tr::TopicId::kParameterRequest> requests_;
  tr::Publisher<tr::TopicId::kParameterReply> replies_;
  IssuerTable<> seen_;   // issuer -> last request id (bounded: the least recently heard issuer is forgotten)
  std::vector<tr::ParameterReply> outbox_;
};

}  // namespace rmc::services
