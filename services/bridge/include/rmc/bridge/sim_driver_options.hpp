// The sim driver's options (docs/robot.md "The sim driver"): the plant is a scenario's. The bridge passes the
// scenario it was started with this way; a robot file names one in `driver.options.scenario`.
//
//   scenario: FILE          the scenario whose plant (plant: urdf, payload, friction, disturbance, initial state,
//                           engine) is simulated; relative to the robot file's folder
//   overrides: [k=v, ...]   --set overrides of that scenario
#pragma once

#include <string>
#include <vector>

namespace rmc::bridge {

// {scenario: <path>, overrides: [...]} as YAML text.
std::string simDriverOptions(const std::string& scenario, const std::vector<std::string>& overrides = {});

}  // namespace rmc::bridge
