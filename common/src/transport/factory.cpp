#include <stdexcept>

#include "backends.hpp"

namespace rmc::transport {

std::vector<std::string> availableBackends() {
  std::vector<std::string> names;
#if RMC_WITH_FASTDDS
  names.emplace_back("fastdds");
#endif
#if RMC_WITH_CYCLONEDDS
  names.emplace_back("cyclonedds");
#endif
  names.emplace_back("inprocess");
  return names;
}

std::unique_ptr<Participant> makeParticipant(const ParticipantOptions& options) {
  if (options.domain_id < 0 || options.domain_id > 232)
    throw std::invalid_argument("DDS domain id: expected 0..232, got " + std::to_string(options.domain_id));
  if (const std::vector<std::string> errors = checkNetworkOptions(options); !errors.empty()) {
    std::string text;
    for (const std::string& error : errors) text += (text.empty() ? "" : "\n") + error;
    throw std::invalid_argument(text);
  }
#if RMC_WITH_FASTDDS
  if (options.backend == "fastdds") return makeFastDdsParticipant(options);
#endif
#if RMC_WITH_CYCLONEDDS
  if (options.backend == "cyclonedds") return makeCycloneDdsParticipant(options);
#endif
  if (options.backend == "inprocess") return makeInProcessParticipant(options);
  std::string valid;
  for (const std::string& name : availableBackends()) valid += (valid.empty() ? "" : ", ") + name;
  throw std::invalid_argument("--dds: unknown transport \"" + options.backend + "\", expected one of " + valid);
}

}  // namespace rmc::transport
