#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <memory>

#include "commands.hpp"

int main(int argc, char** argv) {
  // stdout carries the commands' output only (JSON lines, CSV, tables). spdlog's default logger writes to
  // stdout, so every log line of this process, from any library, goes through a stderr logger instead.
  // (Commands that set up a logger of their own, as `rmc launch` does, replace it with another stderr
  // logger.)
  spdlog::set_default_logger(
      std::make_shared<spdlog::logger>("rmc", std::make_shared<spdlog::sinks::stderr_color_sink_mt>()));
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
