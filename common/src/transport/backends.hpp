// Entry points of the backends, used by factory.cpp only.
#pragma once

#include <memory>

#include "rmc/transport/transport.hpp"

namespace rmc::transport {

std::unique_ptr<Participant> makeInProcessParticipant(const ParticipantOptions& options);
std::unique_ptr<Participant> makeFastDdsParticipant(const ParticipantOptions& options);     // fastdds/
std::unique_ptr<Participant> makeCycloneDdsParticipant(const ParticipantOptions& options);  // cyclonedds/

}  // namespace rmc::transport
