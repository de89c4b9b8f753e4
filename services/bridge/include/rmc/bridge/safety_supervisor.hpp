// Compatibility header: the safety supervisor moved to the transport-free library rmc::safety
// (common/include/rmc/safety/safety_supervisor.hpp) so that `rmc sim` and the bridge run the same class.
// The old names in rmc::bridge stay valid.
#pragma once

#include "rmc/safety/safety_supervisor.hpp"

namespace rmc::bridge {
using rmc::safety::CommandCheck;
using rmc::safety::SafetySupervisor;
using rmc::safety::SupervisorConfig;
using rmc::safety::SupervisorEvent;
using rmc::safety::SupervisorInput;
}  // namespace rmc::bridge
