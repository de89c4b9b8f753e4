// The vendor backends of rmc/raw_dds/raw_dds.hpp (one file each; the factory in serialized_factory.cpp).
#pragma once

#include "rmc/raw_dds/raw_dds.hpp"

namespace rmc::raw_dds {
std::unique_ptr<SerializedParticipant> makeFastDdsSerializedParticipant(const tr::ParticipantOptions& options);
std::unique_ptr<SerializedParticipant> makeCycloneDdsSerializedParticipant(const tr::ParticipantOptions& options);
std::vector<std::string> cycloneTypeNames();
}  // namespace rmc::raw_dds
