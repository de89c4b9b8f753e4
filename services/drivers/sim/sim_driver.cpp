// The `sim` driver: the simulated plant of `rmc sim` behind the Driver interface, the only part of the services'
// deployment that knows a plant. Its options (rmc/bridge/sim_driver_options.hpp) name a scenario; it builds the
// plant from it exactly as `rmc sim` does (rmc::sim::makePlant), so a lockstep bridge run steps the same plant
// with the same torques: read() advances it by one period with the torque of the last write().
#include <yaml-cpp/yaml.h>

#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include "rmc/bridge/driver.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"

namespace rmc::bridge {
namespace {

class SimDriver final : public Driver {
 public:
  const char* name() const override { return "sim"; }

  DriverStatus configure(const DriverConfig& config) override {
    try {
      active_ = false;
      plant_.reset();
      config_scenario_.clear();
      if (!config.model) return fail(DriverStatus::kInvalidConfig, "sim driver: no model given");
      if (!(config.period_s > 0.0 && config.period_s < 1e300)) {
        return fail(DriverStatus::kInvalidConfig,
                    "sim driver: period_s = " + std::to_string(config.period_s) + ": expected a finite number > 0");
      }
      rmc::sim::ScenarioOptions options;
      std::string scenario_path;
      if (std::string e = readOptions(config, scenario_path, options.overrides); !e.empty())
        return fail(DriverStatus::kInvalidConfig, "sim driver: " + e);
      config_scenario_ = scenario_path;
      const rmc::sim::Scenario scenario = rmc::sim::loadScenarioFile(scenario_path, options);
      // The bridge's model and the plant must agree on the joints, in order.
      const rmc::dynamics::Model& plant_model = scenario.plant_model;
      const rmc::dynamics::Model& bridge_model = *config.model;
      if (plant_model.dof() != bridge_model.dof()) {
        return fail(DriverStatus::kInvalidConfig,
                    "sim driver: scenario " + config_scenario_ + ": the plant (" + plant_model.source + ") has " +
                        std::to_string(plant_model.dof()) + " joints, the bridge's model (" + bridge_model.source +
                        ") has " + std::to_string(bridge_model.dof()));
      }
      for (std::size_t i = 0; i < plant_model.joint_names.size(); ++i) {
        if (plant_model.joint_names[i] != bridge_model.joint_names[i]) {
          return fail(DriverStatus::kInvalidConfig,
                      "sim driver: scenario " + config_scenario_ + ": joint " + std::to_string(i) +
                          " of the plant is \"" + plant_model.joint_names[i] + "\", of the bridge's model \"" +
                          bridge_model.joint_names[i] + "\"");
        }
      }
      plant_.emplace(rmc::sim::makePlant(scenario));   // the same plant as `rmc sim`
      period_s_ = config.period_s;
      torque_ = Eigen::VectorXd::Zero(plant_model.dof());
      error_.clear();
      return DriverStatus::kOk;
    } catch (const std::exception& error) {
      plant_.reset();
      return fail(DriverStatus::kInvalidConfig,
                  "sim driver: scenario " + config_scenario_ + ": " + std::string(error.what()));
    } catch (...) {
      plant_.reset();
      return fail(DriverStatus::kInvalidConfig, "sim driver: scenario " + config_scenario_ + ": unknown error");
    }
  }

  // options: {scenario: FILE, overrides: [k=v, ...]}; "" or what is wrong.
  static std::string readOptions(const DriverConfig& config, std::string& scenario,
                                 std::vector<std::string>& overrides) {
    const std::string expected =
        "expected the options {scenario: FILE, overrides: [key=value, ...]} (the scenario whose plant is simulated)";
    YAML::Node options;
    try {
      options = YAML::Load(config.options_yaml.empty() ? "{}" : config.options_yaml);
    } catch (const YAML::Exception& e) {
      return "options: not valid YAML (" + std::string(e.what()) + "); " + expected;
    }
    if (!options.IsMap()) return "options: " + expected;
    for (const auto& entry : options) {
      const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      if (key != "scenario" && key != "overrides") return "options." + key + ": unknown key; " + expected;
    }
    if (!options["scenario"] || !options["scenario"].IsScalar() || options["scenario"].Scalar().empty())
      return "options.scenario: no scenario file (the plant is built from it); " + expected;
    std::filesystem::path path(options["scenario"].Scalar());
    if (path.is_relative() && !config.config_directory.empty()) path = std::filesystem::path(config.config_directory) / path;
    scenario = path.lexically_normal().string();
    if (const YAML::Node o = options["overrides"]) {
      if (!o.IsSequence()) return "options.overrides: " + expected;
      for (const auto& item : o) {
        if (!item.IsScalar()) return "options.overrides: " + expected;
        overrides.push_back(item.Scalar());
      }
    }
    return {};
  }

  DriverStatus activate() override {
    if (!plant_) return fail(DriverStatus::kNotReady, "sim driver: activate() before a successful configure()");
    torque_.setZero();
    active_ = true;
    first_read_ = true;   // the first read shows the state as it is, without advancing
    return DriverStatus::kOk;
  }

  DriverStatus read(DriverState& state) override {
    try {
      if (!active_ || !plant_) return fail(DriverStatus::kNotReady, "sim driver: read() while not active");
      const Eigen::Index n = torque_.size();
      // The bridge sizes the vectors once; resizing here only covers a caller that did not.
      for (Eigen::VectorXd* v : {&state.q, &state.qd, &state.tau_measured}) {
        if (v->size() != n) v->resize(n);
      }
      if (first_read_) {
        first_read_ = false;
        state.tau_measured.setZero();
        state.tau_clamped = false;
      } else {
        const Eigen::VectorXd& applied = plant_->step(torque_, period_s_);
        state.tau_measured = applied;
        state.tau_clamped = plant_->lastStepClamped();
      }
      state.q = plant_->q();
      state.qd = plant_->qd();
      state.t = plant_->time();
      if (!state.q.allFinite() || !state.qd.allFinite()) {
        return fail(DriverStatus::kError, "sim driver: the simulated state is no longer finite (t = " +
                                              std::to_string(state.t) + " s)");
      }
      return DriverStatus::kOk;
    } catch (const std::exception& error) {
      return fail(DriverStatus::kError, std::string("sim driver: read(): ") + error.what());
    } catch (...) {
      return fail(DriverStatus::kError, "sim driver: read(): unknown error");
    }
  }

  DriverStatus write(const Eigen::VectorXd& tau) override {
    try {
      if (!active_) return fail(DriverStatus::kNotReady, "sim driver: write() while not active");
      if (tau.size() != torque_.size()) {
        return fail(DriverStatus::kError, "sim driver: write(): " + std::to_string(tau.size()) +
                                              " torques, expected " + std::to_string(torque_.size()));
      }
      torque_ = tau;   // same size: a copy, no allocation
      return DriverStatus::kOk;
    } catch (...) {
      return fail(DriverStatus::kError, "sim driver: write(): unknown error");
    }
  }

  DriverStatus deactivate() override {
    torque_.setZero();
    active_ = false;
    return DriverStatus::kOk;
  }

  std::string lastError() const override { return error_; }

 private:
  DriverStatus fail(DriverStatus status, std::string message) {
    try {
      error_ = std::move(message);
    } catch (...) {   // out of memory while reporting: keep the status at least
    }
    return status;
  }

  std::optional<rmc::sim::Plant> plant_;
  std::string config_scenario_;
  Eigen::VectorXd torque_;   // held over the coming period
  double period_s_ = 1e-3;
  bool active_ = false;
  bool first_read_ = true;
  std::string error_;
};

}  // namespace
}  // namespace rmc::bridge

extern "C" {

__attribute__((visibility("default"))) int rmc_driver_api_version() { return rmc::bridge::kDriverApiVersion; }

__attribute__((visibility("default"))) rmc::bridge::Driver* rmc_create_driver() {
  try {
    return new rmc::bridge::SimDriver();
  } catch (...) {   // nothing may cross the C boundary
    return nullptr;
  }
}

}  // extern "C"
