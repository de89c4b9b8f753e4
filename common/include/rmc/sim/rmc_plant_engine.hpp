// Plant engine "rmc": rmc's articulated-body algorithm (ABA) integrated with classical RK4 sub-steps. This is
// the plant as it was before engines existed, moved here unchanged (same arithmetic, same order), so every
// run with engine rmc is bit for bit what it was.
#pragma once

#include <memory>

#include "rmc/dynamics/model.hpp"
#include "rmc/sim/plant.hpp"

namespace rmc::sim {

// `options` with every per-joint vector sized (Plant's constructor does it).
std::unique_ptr<PlantEngine> makeRmcPlantEngine(const rmc::dynamics::Model& model,
                                                const PlantOptions& options);

}  // namespace rmc::sim
