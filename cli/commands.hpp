// Subcommands of the `rmc` tool.
#pragma once

#include <CLI/CLI.hpp>

namespace rmc::cli {

// `rmc dynamics`: JSON-lines dynamics calculator. `rmc demo`: prints M, g and tau for a Panda pose.
void registerDynamicsCommands(CLI::App& app);
// `rmc sim`: runs a scenario (plant + control scheme) and writes the run record as CSV.
void registerSimCommands(CLI::App& app);
// `rmc topic list|echo|hz`: watch the DDS topics of a running system (docs/watching.md).
void registerTopicCommands(CLI::App& app);
// `rmc launch`: the scenario on the four services as separate processes (lockstep or real time).
void registerLaunchCommands(CLI::App& app);
// `rmc goal`: sends a goal to the trajectory generator and reports its answer.
void registerGoalCommands(CLI::App& app);
// rmc safety: operator safety requests to the bridge (safety_command.cpp)
void registerSafetyCommands(CLI::App& app);
// `rmc record`: rmc's topics (and the ROS 2 mirror's) into an MCAP file; --csv: a recording's run record.
void registerRecordCommands(CLI::App& app);
// `rmc replay`: republishes an MCAP recording on DDS with its timing.
void registerReplayCommands(CLI::App& app);
// `rmc view`: live plots and health of the running robot in the browser.
void registerViewCommands(CLI::App& app);

}  // namespace rmc::cli
