// The trajectories moved to rmc/trajectory/trajectory.hpp (library rmc::trajectory, which the trajectory
// generator links without the simulation); these names keep the simulation's code and tests as they were.
#pragma once

#include "rmc/sim/closed_loop.hpp"
#include "rmc/trajectory/trajectory.hpp"

namespace rmc::sim {

using rmc::trajectory::checkReference;
using rmc::trajectory::checkWithinJointLimits;
using rmc::trajectory::kDefaultAccelerationPerVelocity;
using rmc::trajectory::TimeScaling;
using rmc::trajectory::Trajectory;
using rmc::trajectory::TrajectoryKind;
using rmc::trajectory::TrajectoryLimits;
using rmc::trajectory::trajectoryLimits;
using rmc::trajectory::TrajectorySpec;

}  // namespace rmc::sim
