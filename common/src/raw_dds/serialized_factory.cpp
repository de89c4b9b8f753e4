#include <stdexcept>

#include "serialized_backends.hpp"

namespace rmc::raw_dds {

std::unique_ptr<SerializedParticipant> makeSerializedParticipant(const tr::ParticipantOptions& options) {
  if (options.security.enabled())
    throw std::invalid_argument("DDS Security is not supported by rmc-ros2, rmc record and rmc replay (serialized "
                                "samples); run them on an unsecured domain");
  if (!options.fastdds_discovery_server.empty())
    throw std::invalid_argument("--discovery-server is not supported by rmc-ros2, rmc record and rmc replay");
#if RMC_WITH_FASTDDS
  if (options.backend == "fastdds") return makeFastDdsSerializedParticipant(options);
#endif
#if RMC_WITH_CYCLONEDDS
  if (options.backend == "cyclonedds") return makeCycloneDdsSerializedParticipant(options);
#endif
  throw std::invalid_argument("--dds: expected fastdds or cyclonedds for serialized samples, got \"" +
                              options.backend + "\"");
}

std::vector<std::string> knownCycloneTypes() {
#if RMC_WITH_CYCLONEDDS
  return cycloneTypeNames();
#else
  return {};
#endif
}

}  // namespace rmc::raw_dds
