#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"rmc: model-based, adaptive and robust torque control of rigid manipulators"};
  app.require_subcommand(1);
  rmc::cli::registerDynamicsCommands(app);
  rmc::cli::registerSimCommands(app);
  rmc::cli::registerTopicCommands(app);
  rmc::cli::registerLaunchCommands(app);
  rmc::cli::registerGoalCommands(app);
  rmc::cli::registerSafetyCommands(app);
  rmc::cli::registerRecordCommands(app);
  rmc::cli::registerReplayCommands(app);
  rmc::cli::registerViewCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "rmc: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
