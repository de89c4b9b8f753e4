// `rmc sim SCENARIO.yaml [--set key=value ...] [--out run.csv] [--black-box-dir DIR]`: runs one scenario in a
// single process (plant, control law and estimation law stepped as the distributed system steps them, the
// bridge's safety supervisor between the control law and the plant) and writes the run record.
// `rmc sim --list-schemes [--robot URDF]`: the registered schemes and their gains as Markdown (docs/sim.md);
// `rmc sim --list-safety [--robot URDF]`: the keys of the scenario's `safety:` section.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "rmc/transport/messages.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/safety/black_box.hpp"
#include "rmc/safety/safety_settings.hpp"
#include "rmc/sim/run_record_csv.hpp"
#include "rmc/sim/scenario.hpp"

namespace rmc::cli {

namespace {

namespace ctl = rmc::control;

struct SimOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::string out;
  bool list_schemes = false;
  bool list_safety = false;
  std::string robot;  // --list-schemes: evaluate model-dependent defaults on this robot
  std::string black_box_dir;
};

std::string formatNumber(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", v);
  return buffer;
}

std::string formatVector(const Eigen::VectorXd& v) {
  if (v.size() > 0 && (v.array() == v[0]).all()) return formatNumber(v[0]);
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + formatNumber(v[i]);
  return out + "]";
}

std::string defaultText(const ctl::ParameterSpec& spec, const rmc::dynamics::Model* model) {
  if (spec.shape == ctl::ParameterShape::kChoice) return spec.default_choice;
  if (!spec.default_from_model) return formatNumber(spec.default_value);
  if (!model) return "from the model";
  try {
    return formatVector(spec.default_from_model(*model));
  } catch (const std::exception& e) {
    return std::string("from the model (") + e.what() + ")";
  }
}

std::string rangeText(const ctl::ParameterSpec& spec) {
  if (spec.shape == ctl::ParameterShape::kChoice) {
    std::string out;
    for (const std::string& c : spec.choices) out += (out.empty() ? "" : ", ") + c;
    return "one of " + out;
  }
  std::string out;
  if (std::isfinite(spec.minimum))
    out += (spec.minimum_exclusive ? "> " : ">= ") + formatNumber(spec.minimum);
  if (std::isfinite(spec.maximum)) out += (out.empty() ? "<= " : ", <= ") + formatNumber(spec.maximum);
  return out.empty() ? "any" : out;
}

const char* shapeText(ctl::ParameterShape shape) {
  switch (shape) {
    case ctl::ParameterShape::kScalar:
      return "scalar";
    case ctl::ParameterShape::kPerJoint:
      return "per joint";
    case ctl::ParameterShape::kChoice:
      return "choice";
  }
  return "";
}

// Markdown-safe table cell.
std::string cell(std::string text) {
  for (std::size_t p = 0; (p = text.find('|', p)) != std::string::npos; p += 2) text.replace(p, 1, "\\|");
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  return text;
}

int listSchemes(const SimOptions& o) {
  std::unique_ptr<rmc::dynamics::Model> model;
  if (!o.robot.empty()) {
    try {
      model = std::make_unique<rmc::dynamics::Model>(rmc::dynamics::buildModelFromUrdfFile(o.robot));
    } catch (const std::exception& e) {
      std::cerr << "rmc sim: --robot: " << e.what() << "\n";
      return 2;
    }
  }
  const auto& all = ctl::schemes();
  std::cout << "| scheme | title | equations | gains | estimation law | guarantee |\n"
            << "|---|---|---|---|---|---|\n";
  for (const ctl::SchemeDefinition& s : all) {
    std::string gains;
    for (const ctl::ParameterSpec& p : s.parameters.specs())
      gains += (gains.empty() ? "`" : ", `") + p.name + "`";
    std::cout << "| `" << s.id << "` | " << cell(s.title) << " | " << cell(s.equations) << " | " << gains
              << " | " << (s.make_estimation_law ? "yes" : "no") << " | " << cell(s.guarantee) << " |\n";
  }
  if (all.empty()) std::cout << "\n(no schemes are registered in this build)\n";
  for (const ctl::SchemeDefinition& s : all) {
    std::cout << "\n#### `" << s.id << "`: " << cell(s.title) << " " << cell(s.equations) << "\n\n"
              << "| gain | unit | shape | default" << (model ? " (" + model->robot_name + ")" : std::string())
              << " | range | description |\n|---|---|---|---|---|---|\n";
    for (const ctl::ParameterSpec& p : s.parameters.specs()) {
      std::cout << "| `" << p.name << "` | " << cell(p.unit) << " | " << shapeText(p.shape) << " | "
                << cell(defaultText(p, model.get())) << " | " << cell(rangeText(p)) << " | "
                << cell(p.description) << " |\n";
    }
  }
  return 0;
}

int listSafety() {
  std::cout << "| key | unit | shape | default | range | description |\n|---|---|---|---|---|---|\n";
  for (const ctl::ParameterSpec& p : rmc::safety::safetySchema().specs()) {
    std::string default_text = defaultText(p, nullptr);
    if (p.name == "max_tracking_error") default_text = "not checked";
    std::cout << "| `safety." << p.name << "` | " << cell(p.unit.empty() ? "-" : p.unit) << " | "
              << shapeText(p.shape) << " | " << cell(default_text) << " | " << cell(rangeText(p)) << " | "
              << cell(p.description) << " |\n";
  }
  return 0;
}

// One line per protective stop or fault of the run (transitions out of ACTIVE, into FAULT), from the record.
void printSafety(const rmc::sim::RunRecord& record, std::ostream& out) {
  namespace sv = rmc::transport::supervisor;
  std::size_t stops = 0;
  for (std::size_t k = 0; k < record.safety_state.size(); ++k) {
    const std::uint8_t previous = k ? record.safety_state[k - 1] : sv::kActive;
    const std::uint8_t now = record.safety_state[k];
    if (now == previous || (now != sv::kStopping && now != sv::kFault)) continue;
    ++stops;
    char line[200];
    std::snprintf(line, sizeof line, "safety: %s at t = %.4g s (step %zu): %s\n", rmc::safety::stateName(now),
                  record.t[k], k, rmc::safety::reasonName(record.safety_reason[k]));
    out << line;
  }
  if (stops == 0 && !record.safety_state.empty()) {
    const std::uint8_t last = record.safety_state.back();
    if (last != sv::kActive) out << "safety: " << rmc::safety::stateName(last) << " at the end of the run\n";
  }
}

void printSummary(const rmc::sim::Scenario& scenario, const rmc::sim::RunRecord& record, std::ostream& out) {
  const rmc::sim::RunSummary s = rmc::sim::summarizeRunRecord(record);
  out << "scheme " << scenario.scheme->id << " on " << scenario.controller_model.robot_name << " ("
      << scenario.controller_model.dof() << " joints): " << s.steps << " steps at " << scenario.rate_hz
      << " Hz (" << scenario.duration_s << " s)\n";
  char line[256];
  std::snprintf(line, sizeof line, "tracking error |q_d - q| [rad]: final %.6g, max %.6g, rms %.6g\n",
                s.final_error, s.max_error, s.rms_error);
  out << line;
  std::snprintf(line, sizeof line, "max |tau| %.6g N m, saturated steps: %zu of %zu\n", s.max_abs_tau,
                s.saturated_steps, s.steps);
  out << line;
}

int runSim(const SimOptions& o) {
  if (o.list_schemes) return listSchemes(o);
  if (o.list_safety) return listSafety();
  if (o.scenario.empty()) {
    std::cerr << "rmc sim: a SCENARIO.yaml is required (or --list-schemes)\n";
    return 2;
  }
  rmc::sim::ScenarioOptions options;
  options.overrides = o.sets;
  rmc::sim::Scenario scenario;
  try {
    scenario = rmc::sim::loadScenarioFile(o.scenario, options);
  } catch (const rmc::sim::ScenarioError& e) {
    std::cerr << "rmc sim: " << o.scenario << ": " << e.errors().size() << " error"
              << (e.errors().size() == 1 ? "" : "s") << "\n";
    for (const std::string& error : e.errors()) std::cerr << "  " << error << "\n";
    return 2;
  }
  for (const std::string& w : scenario.warnings) std::cerr << "rmc sim: warning: " << w << "\n";
  if (std::string e = rmc::sim::checkSimSteps(scenario); !e.empty()) {
    std::cerr << "rmc sim: " << o.scenario << ": 1 error\n  " << e << "\n";
    return 2;
  }
  rmc::sim::RunRecord record;
  std::unique_ptr<rmc::safety::BlackBox> black_box;
  try {
    rmc::sim::RunOptions run;
    if (!o.black_box_dir.empty()) {
      rmc::safety::BlackBoxConfig box;
      box.directory = o.black_box_dir;
      box.prefix = "blackbox_" + scenario.controller_model.robot_name;
      box.period_s = 1.0 / scenario.rate_hz;
      black_box = std::make_unique<rmc::safety::BlackBox>(scenario.controller_model.dof(), box);
      run.black_box = black_box.get();
    }
    record = rmc::sim::runScenario(scenario, run);
    if (black_box) {
      black_box->complete();
      std::string error;
      while (black_box->writePending(&error)) {
      }
      if (!error.empty()) throw std::runtime_error(error);
    }
  } catch (const std::exception& e) {
    std::cerr << "rmc sim: " << o.scenario << ": scheme " << scenario.scheme->id << ": " << e.what() << "\n";
    return 2;
  }
  if (!o.out.empty()) {
    try {
      rmc::sim::writeRunRecordCsvFile(o.out, record);
    } catch (const std::exception& e) {
      std::cerr << "rmc sim: --out: " << e.what() << "\n";
      return 2;
    }
  }
  printSummary(scenario, record, std::cout);
  printSafety(record, std::cout);
  if (black_box && black_box->dumpsWritten() > 0) {
    const std::int64_t files = black_box->dumpsWritten();
    std::cout << "black box: " << files << " file" << (files == 1 ? "" : "s") << " in " << o.black_box_dir
              << " (last " << black_box->lastFile() << ")\n";
  }
  if (!o.out.empty()) {
    std::cout << "wrote " << o.out << " (" << record.size() << " rows, "
              << rmc::sim::runRecordCsvHeader(record).size() << " columns)\n";
  }
  return 0;
}

}  // namespace

void registerSimCommands(CLI::App& app) {
  auto options = std::make_shared<SimOptions>();
  CLI::App* sim = app.add_subcommand("sim",
                                     "Simulate a scenario (YAML: robot, plant, trajectory, controller, "
                                     "estimator) in one process and write the "
                                     "run record as CSV; see docs/sim.md");
  sim->add_option("scenario", options->scenario, "scenario file (YAML)");
  sim->add_option("--set", options->sets,
                  "override a scenario value by key path, e.g. controller.kp=50 (YAML value); repeatable")
      ->allow_extra_args(false)  // one value per --set, so a scenario path after it stays positional
      ->take_all();
  sim->add_option("--out", options->out, "write the run record (one row per control step) to this CSV file");
  sim->add_flag("--list-schemes", options->list_schemes,
                "print the registered schemes and their gains as Markdown, then exit");
  sim->add_option("--robot", options->robot,
                  "with --list-schemes: evaluate model-dependent defaults on this URDF");
  sim->add_flag("--list-safety", options->list_safety,
                "print the keys of the scenario's safety: section as Markdown, then exit");
  sim->add_option("--black-box-dir", options->black_box_dir,
                  "write the supervisor's black box (the last 2 s before every protective stop and "
                  "fault, and the stop) as CSV files into this folder");
  sim->callback([options]() {
    const int code = runSim(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
