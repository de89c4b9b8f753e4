#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <memory>

#include "commands.hpp"

namespace {

// "A subcommand is required" says neither which command nor what was given: name both, and the choices.
// Returns false when `e` is not that error.
bool explainMissingSubcommand(const CLI::App& app, const CLI::ParseError& e) {
  if (e.get_name() != "RequiredError" || std::string(e.what()).find("subcommand") == std::string::npos)
    return false;
  const CLI::App* command = &app;
  std::string path = "rmc";   // not argv[0]: the messages of rmc name it so
  while (true) {  // the deepest subcommand that was parsed
    const std::vector<const CLI::App*> parsed =
        command->get_subcommands([](const CLI::App* s) { return s->parsed(); });
    if (parsed.empty()) break;
    command = parsed.front();
    path += " " + command->get_name();
  }
  std::string choices;
  const std::vector<const CLI::App*> subcommands =
      command->get_subcommands([](const CLI::App*) { return true; });
  for (std::size_t i = 0; i < subcommands.size(); ++i)
    choices += (i == 0 ? "" : i + 1 == subcommands.size() ? " or " : ", ") + subcommands[i]->get_name();
  const std::vector<std::string> given = command->remaining();
  if (given.empty())
    std::cerr << path << ": a subcommand is required: " << choices << " (" << path << " --help)\n";
  else
    std::cerr << path << ": unknown subcommand \"" << given.front() << "\", expected " << choices << " ("
              << path << " --help)\n";
  return true;
}

}  // namespace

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
  rmc::cli::registerParamCommands(app);
  rmc::cli::registerRecordCommands(app);
  rmc::cli::registerReplayCommands(app);
  rmc::cli::registerViewCommands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (explainMissingSubcommand(app, e)) return 2;  // a usage error, as every refused value of rmc
    // app.exit prints CLI11's message (the help for --help). A command's own exit code (CLI::RuntimeError) and the
    // help's 0 pass through; every other parse error is a usage error and exits 2 like every refused value of
    // rmc, not with CLI11's own codes (a required option missing was 106, a value outside its set 105, a value
    // that does not convert 104).
    const int code = app.exit(e);
    if (code == 0 || dynamic_cast<const CLI::RuntimeError*>(&e) != nullptr) return code;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "rmc: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
