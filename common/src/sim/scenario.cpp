#include "rmc/sim/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>

#include "rmc/config/yaml_check.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/robot/robot_sections.hpp"
#include "rmc/dynamics/model_edit.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"

namespace rmc::sim {

namespace {

using namespace rmc::config;
namespace dyn = rmc::dynamics;
namespace ctl = rmc::control;
namespace fs = std::filesystem;

const Bound kInertia{-1000.0, false, 1000.0};  // [kg m^2]

// Inertia about the COM: 3 numbers (diagonal), 6 (ixx, ixy, ixz, iyy, iyz, izz) or a 3x3 list of rows.
std::optional<Eigen::Matrix3d> readInertia(const YAML::Node& node, const std::string& path, Checker& check) {
  const std::string expected =
      "expected 3 numbers (ixx, iyy, izz), 6 (ixx, ixy, ixz, iyy, iyz, izz) or a 3x3 list of rows";
  if (!node.IsSequence() || (node.size() != 3 && node.size() != 6)) {
    check.error(path, expected + ", got " + describe(node));
    return std::nullopt;
  }
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  if (node.size() == 3 && node[0].IsSequence()) {
    for (std::size_t r = 0; r < 3; ++r) {
      const std::optional<Eigen::VectorXd> row = check.numbers(node[r], element(path, r), 3, kInertia);
      if (!row) return std::nullopt;
      inertia.row(static_cast<Eigen::Index>(r)) = row->transpose();
    }
    if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > 1e-12 * std::max(1.0, inertia.norm())) {
      check.error(path, "the 3x3 inertia must be symmetric");
      return std::nullopt;
    }
  } else {
    const std::optional<Eigen::VectorXd> v = check.numbers(node, path, node.size(), kInertia);
    if (!v) return std::nullopt;
    const Eigen::VectorXd& i = *v;
    if (i.size() == 3) {
      inertia.diagonal() = i;
    } else {
      inertia << i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5];
    }
  }
  // About the COM the inertia must be positive semi-definite (a point mass has zero inertia).
  const double smallest = inertia.selfadjointView<Eigen::Lower>().eigenvalues().minCoeff();
  if (smallest < -1e-12 * std::max(1.0, inertia.norm())) {
    check.error(path, "expected a positive semi-definite inertia about the COM [kg m^2]");
    return std::nullopt;
  }
  return inertia;
}

Scenario loadFromNode(YAML::Node root,
                      const std::string& base_directory,
                      const ScenarioOptions& options,
                      const std::string& source_name) {
  Checker check;
  for (const std::string& assignment : options.overrides) applyOverride(root, assignment, check);
  // `robot: FILE.yaml`: the robot file's sections, this file's merged over them.
  root = rmc::robot::includeRobotFile(root, base_directory, check);

  Scenario s;
  s.source = source_name;
  s.directory = base_directory;
  if (!check.map(
          root, "",
          {"robot", "gravity", "rate_hz", "duration_s", "plant", "trajectory", "controller", "estimator",
           "safety", "driver"})) {
    throw ScenarioError(check.errors);
  }

  if (!root["duration_s"]) {
    check.error("duration_s", "required: the run length in seconds (a number > 0)");
  } else if (const auto d = check.number(root["duration_s"], "duration_s", kDuration)) {
    s.duration_s = *d;
  }

  // The controller's model (and gravity, rate_hz): the robot's.
  std::optional<dyn::Model> controller_model = rmc::robot::readRobotModel(root, base_directory, check, s);
  if (s.duration_s > 0.0 && s.steps() < 1) {
    std::ostringstream out;
    out << "duration_s x rate_hz = " << s.duration_s * s.rate_hz
        << " rounds to 0 steps: expected a run of at least 1 step (duration_s >= " << 0.5 / s.rate_hz
        << " s at rate_hz " << s.rate_hz << " Hz)";
    check.error("duration_s", out.str());
  }

  // The plant: its URDF (default: the robot's), payload, friction, disturbance and initial state.
  const YAML::Node plant = root["plant"];
  const bool plant_ok = !plant || check.map(plant, "plant",
                                            {"urdf", "payload", "friction", "disturbance_torque",
                                             "disturbance_start_s", "initial_q", "initial_qd", "engine"});
  if (plant_ok && plant && plant["engine"]) {
    // Which engine integrates the plant (docs/sim.md "Plant engines"); everything else stays the same.
    const YAML::Node engine = plant["engine"];
    const std::optional<PlantEngineKind> kind =
        engine.IsScalar() ? plantEngineFromName(engine.Scalar()) : std::optional<PlantEngineKind>();
    if (!kind) {
      check.error("plant.engine",
                  "expected one of: " + std::string(plantEngineNames()) + ", got " + describe(engine));
    } else if (!plantEngineAvailable(*kind)) {
      check.error("plant.engine", std::string(plantEngineName(*kind)) +
                                      ": this build of rmc has no MuJoCo (install libmujoco-dev, e.g. with "
                                      "scripts/setup.sh, and configure again)");
    } else {
      s.plant_engine = *kind;
    }
  }
  std::optional<dyn::Model> plant_model;
  if (plant_ok && plant && plant["urdf"]) {
    if (const std::optional<std::string> file = check.word(plant["urdf"], "plant.urdf", "a URDF file path"))
      plant_model = rmc::robot::loadUrdfFile(*file, "plant.urdf", "plant.urdf", base_directory, s.gravity, s.base_link,
                                             s.tip_link, check, s.warnings, s.plant_urdf_path);
  } else if (controller_model) {
    plant_model = controller_model;
    s.plant_urdf_path = s.robot_path;
  }
  if (controller_model && plant_model && plant_model->dof() != controller_model->dof()) {
    check.error("plant.urdf", "the plant has " + std::to_string(plant_model->dof()) +
                                  " joints but the robot has " + std::to_string(controller_model->dof()));
    plant_model.reset();
  }
  const int dof = controller_model ? controller_model->dof() : plant_model ? plant_model->dof() : -1;
  const std::vector<std::string> joint_names = controller_model ? controller_model->joint_names
                                               : plant_model    ? plant_model->joint_names
                                                                : std::vector<std::string>{};
  const std::size_t n = static_cast<std::size_t>(std::max(dof, 0));
  auto perJoint = [&](const YAML::Node& node, const std::string& path, const Bound& bound,
                      Eigen::VectorXd& out) {
    if (const auto v = check.perJoint(node, path, dof, joint_names, bound)) out = *v;
  };
  s.viscous_friction = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  s.coulomb_friction = s.viscous_friction;
  s.disturbance_torque = s.viscous_friction;
  s.initial_q = s.viscous_friction;
  s.initial_qd = s.viscous_friction;
  if (plant_ok && plant) {
    if (const YAML::Node payload = plant["payload"]) {
      if (check.map(payload, "plant.payload", {"link", "mass", "com", "inertia"})) {
        s.payload.present = true;
        if (!payload["link"]) {
          check.error("plant.payload.link", "required: the link the payload is attached to");
          s.payload.present = false;
        } else if (const auto link = check.word(payload["link"], "plant.payload.link", "a link name")) {
          s.payload.link = *link;
        } else {
          s.payload.present = false;
        }
        if (!payload["mass"]) {
          check.error("plant.payload.mass", "required: the payload mass in kg (a number >= 0)");
        } else if (const auto m = check.number(payload["mass"], "plant.payload.mass", kMass)) {
          s.payload.mass = *m;
        }
        if (payload["com"]) {
          if (const auto c = check.numbers(payload["com"], "plant.payload.com", 3, kLength)) s.payload.com = *c;
        }
        if (payload["inertia"]) {
          if (const auto i = readInertia(payload["inertia"], "plant.payload.inertia", check))
            s.payload.inertia = *i;
        }
      }
    }
    if (const YAML::Node friction = plant["friction"]) {
      if (check.map(friction, "plant.friction", {"viscous", "coulomb"})) {
        if (friction["viscous"])
          perJoint(friction["viscous"], "plant.friction.viscous", kNonNegativeTorque, s.viscous_friction);
        if (friction["coulomb"])
          perJoint(friction["coulomb"], "plant.friction.coulomb", kNonNegativeTorque, s.coulomb_friction);
      }
    }
    if (plant["disturbance_torque"]) {
      perJoint(plant["disturbance_torque"], "plant.disturbance_torque", kTorque, s.disturbance_torque);
    }
    if (plant["disturbance_start_s"]) {
      if (const auto t =
              check.number(plant["disturbance_start_s"], "plant.disturbance_start_s", kTime)) {
        s.disturbance_start_s = *t;
      }
    }
    if (plant["initial_q"]) perJoint(plant["initial_q"], "plant.initial_q", kPosition, s.initial_q);
    if (plant["initial_qd"]) perJoint(plant["initial_qd"], "plant.initial_qd", kVelocity, s.initial_qd);
  }
  if (plant_model && s.payload.present) {
    const int frame = plant_model->frameIndex(s.payload.link);
    if (frame < 0) {
      std::vector<std::string> links;
      for (const dyn::Frame& f : plant_model->frames) {
        if (f.body >= 0) links.push_back(f.name);
      }
      check.error("plant.payload.link",
                  "unknown link \"" + s.payload.link + "\" (moving links: " + joined(links) + ")");
    } else if (plant_model->frames[static_cast<std::size_t>(frame)].body < 0) {
      check.error("plant.payload.link",
                  "link \"" + s.payload.link + "\" is fixed to the base: a payload there does not move");
    } else {
      dyn::addInertiaToFrame(*plant_model, frame, s.payload.mass, s.payload.com, s.payload.inertia);
    }
  }

  rmc::robot::readTrajectorySection(root["trajectory"], controller_model, &s.initial_q, true, check, s);
  rmc::robot::readControlSections(root, controller_model, options, check, s);

  if (!check.errors.empty()) throw ScenarioError(check.errors);
  s.controller_model = std::move(*controller_model);
  s.plant_model = std::move(*plant_model);
  if (s.plant_engine == PlantEngineKind::kMujoco) {
    // MuJoCo compiles the URDF with its own parser: what it rejects (e.g. an inertia violating the triangle
    // inequality) is a scenario error too, reported here rather than when the run starts.
    try {
      makePlant(s);
    } catch (const std::exception& e) {
      std::string message = e.what();
      const std::string prefix = "plant engine mujoco: ";
      if (message.rfind(prefix, 0) == 0) message = message.substr(prefix.size());
      for (std::size_t at = message.find('\n'); at != std::string::npos; at = message.find('\n', at))
        message.replace(at, 1, "; ");
      throw ScenarioError({"plant.engine: mujoco: " + message});
    }
  }
  return s;
}

}  // namespace

Scenario loadScenarioFile(const std::string& path, const ScenarioOptions& options) {
  YAML::Node root;
  try {
    root = loadOneDocument(readTextFile(path, "scenario file"), path);
  } catch (const rmc::config::ConfigError& e) {
    throw ScenarioError(e.errors());
  }
  return loadFromNode(root, fs::path(path).parent_path().string(), options, path);
}

Scenario loadScenarioString(const std::string& yaml,
                            const std::string& base_directory,
                            const ScenarioOptions& options,
                            const std::string& source_name) {
  YAML::Node root;
  try {
    root = loadOneDocument(yaml, source_name);
  } catch (const rmc::config::ConfigError& e) {
    throw ScenarioError(e.errors());
  }
  return loadFromNode(root, base_directory, options, source_name);
}

Plant makePlant(const Scenario& scenario) {
  PlantOptions options;
  options.viscous_friction = scenario.viscous_friction;
  options.coulomb_friction = scenario.coulomb_friction;
  options.disturbance_torque = scenario.disturbance_torque;
  options.disturbance_start_s = scenario.disturbance_start_s;
  // effort_limits left empty: the plant clamps to its URDF effort limits (unknown limits: no clamp).
  options.engine = scenario.plant_engine;
  if (scenario.plant_engine == PlantEngineKind::kMujoco) {
    // MuJoCo compiles the plant's URDF itself and carries the payload as a body of its own.
    options.urdf_path = scenario.plant_urdf_path;
    if (scenario.payload.present) {
      const PayloadSpec& payload = scenario.payload;
      options.payload = PlantPayload{payload.link, payload.mass, payload.com, payload.inertia};
    }
  }
  Plant plant(scenario.plant_model, options);
  plant.reset(scenario.initial_q, scenario.initial_qd);
  return plant;
}

Trajectory makeTrajectory(const Scenario& scenario) {
  return Trajectory(scenario.trajectory, scenario.initial_q);
}

ClosedLoopOptions closedLoopOptions(const Scenario& scenario) {
  ClosedLoopOptions options;
  options.rate_hz = scenario.rate_hz;
  options.duration_s = scenario.duration_s;
  options.initial_estimate = scenario.initial_estimate;
  return options;
}

Eigen::VectorXd truePlantParameters(const Scenario& scenario) {
  if (scenario.plant_model.dof() != scenario.controller_model.dof()) return {};
  return dyn::modelParameters(scenario.plant_model);
}

RunRecord runScenario(const Scenario& scenario) { return runScenario(scenario, RunOptions{}); }

std::string checkSimSteps(const Scenario& scenario) {
  const long steps = scenario.steps();
  if (steps >= 1 && steps <= kMaxSimSteps) return {};
  std::ostringstream out;
  out << "duration_s " << scenario.duration_s << " s x rate_hz " << scenario.rate_hz << " Hz = " << steps
      << " steps: expected 1.." << kMaxSimSteps
      << " steps per rmc sim run (its record is kept in memory; rmc launch streams up to 10000000)";
  return out.str();
}

RunRecord runScenario(const Scenario& scenario, const RunOptions& run) {
  if (!scenario.scheme) throw std::invalid_argument("scenario has no scheme");
  if (std::string e = checkSimSteps(scenario); !e.empty()) throw std::invalid_argument(e);
  Plant plant = makePlant(scenario);
  std::unique_ptr<ctl::ControlLaw> law =
      scenario.scheme->make_control_law(scenario.controller_model, scenario.gains);
  if (!law) throw std::runtime_error("scheme " + scenario.scheme->id + ": no control law");
  std::unique_ptr<ctl::EstimationLaw> estimator;
  if (scenario.scheme->make_estimation_law) {
    estimator = scenario.scheme->make_estimation_law(scenario.controller_model, scenario.gains);
  }
  const Trajectory trajectory = makeTrajectory(scenario);
  if (!run.supervised) {
    return runClosedLoop(plant, *law, estimator.get(), trajectory.setpointFunction(),
                         closedLoopOptions(scenario), truePlantParameters(scenario));
  }
  rmc::safety::SafetySupervisor supervisor(scenario.controller_model, makeSupervisorConfig(scenario));
  supervisor.attachBlackBox(run.black_box);
  return runSupervisedLoop(plant, *law, estimator.get(), trajectory.setpointFunction(),
                           closedLoopOptions(scenario), truePlantParameters(scenario), supervisor, run.hooks);
}

}  // namespace rmc::sim
