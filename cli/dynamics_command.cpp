#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "commands.hpp"
#include "rmc/dynamics.hpp"

namespace rmc::cli {

namespace {

using nlohmann::json;
namespace dyn = rmc::dynamics;

struct DynamicsOptions {
  std::string urdf;
  std::string base;
  std::string tip;
  std::vector<double> gravity{0.0, 0.0, -9.81};
  bool info = false;
  bool strict = false;
};

dyn::Model loadModel(const DynamicsOptions& o) {
  dyn::ModelOptions options;
  options.base_link = o.base;
  options.tip_link = o.tip;
  options.gravity = Eigen::Vector3d(o.gravity[0], o.gravity[1], o.gravity[2]);
  options.strict_physical_consistency = o.strict;
  dyn::Model model = dyn::buildModelFromUrdfFile(o.urdf, options);
  // Warnings go to stderr: stdout carries only the JSON lines.
  for (const std::string& w : model.warnings) {
    std::cerr << "rmc dynamics: warning: " << o.urdf << ": " << w << "\n";
  }
  return model;
}

json vectorJson(const Eigen::Ref<const Eigen::VectorXd>& v) {
  json out = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

json matrixJson(const Eigen::Ref<const Eigen::MatrixXd>& m) {
  json out = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) out.push_back(vectorJson(m.row(r).transpose()));
  return out;
}

double limitJson(double v) { return v; }

// A limit that may be infinite (null in JSON, which has no infinity).
json finiteOrNull(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The URDF <safety_controller> of a joint, or null.
json safetyControllerJson(const dyn::JointLimits& l) {
  if (!l.has_safety_controller) return nullptr;
  return {{"soft_lower_limit", finiteOrNull(l.soft_lower)},
          {"soft_upper_limit", finiteOrNull(l.soft_upper)},
          {"k_position", l.k_position},
          {"k_velocity", l.k_velocity}};
}

json infoJson(const dyn::Model& model) {
  json joints = json::array();
  for (int i = 0; i < model.dof(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const dyn::JointLimits& l = model.limits[k];
    json joint = {{"index", i},
                  {"name", model.joint_names[k]},
                  {"child_link", model.body_names[k]},
                  {"parent_joint", model.parent[k] < 0 ? json(nullptr) : json(model.joint_names[static_cast<std::size_t>(model.parent[k])])},
                  {"type", model.joint_type[k] == dyn::JointType::kPrismatic    ? "prismatic"
                           : model.joint_type[k] == dyn::JointType::kContinuous ? "continuous"
                                                                               : "revolute"},
                  {"axis", vectorJson(model.axis[k])},
                  {"lower", l.hasPositionLimits() ? json(limitJson(l.lower)) : json(nullptr)},
                  {"upper", l.hasPositionLimits() ? json(limitJson(l.upper)) : json(nullptr)},
                  {"velocity", l.velocityKnown() ? json(l.velocity) : json(nullptr)},
                  {"effort", l.effortKnown() ? json(l.effort) : json(nullptr)},
                  {"damping", l.damping},
                  {"friction", l.friction},
                  {"safety_controller", safetyControllerJson(l)}};
    joints.push_back(joint);
  }
  json phi_names = json::array();
  for (int i = 0; i < model.dof(); ++i) {
    for (const char* p : {"m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz"}) {
      phi_names.push_back(model.body_names[static_cast<std::size_t>(i)] + "." + p);
    }
  }
  return {{"robot", model.robot_name},
          {"base_link", model.base_link},
          {"tip_link", model.tip_link},
          {"dof", model.dof()},
          {"gravity", vectorJson(model.gravity)},
          {"joint_names", model.joint_names},
          {"joints", joints},
          {"phi", vectorJson(dyn::modelParameters(model))},
          {"phi_names", phi_names},
          {"warnings", model.warnings}};
}

// Reads a joint vector; returns an error message (empty when fine).
std::string readVector(const json& line, const char* key, const dyn::Model& model, Eigen::VectorXd& out) {
  const auto it = line.find(key);
  if (it == line.end()) return std::string("missing key \"") + key + "\"";
  if (!it->is_array()) return std::string("\"") + key + "\" must be an array of " + std::to_string(model.dof()) + " numbers";
  if (static_cast<int>(it->size()) != model.dof()) {
    std::string names;
    for (const auto& n : model.joint_names) names += (names.empty() ? "" : ", ") + n;
    return std::string("\"") + key + "\" has " + std::to_string(it->size()) + " entries, expected " +
           std::to_string(model.dof()) + " (joints: " + names + ")";
  }
  out.resize(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const json& v = (*it)[static_cast<std::size_t>(i)];
    if (!v.is_number()) {
      return std::string("\"") + key + "\"[" + std::to_string(i) + "] (joint " +
             model.joint_names[static_cast<std::size_t>(i)] + ") is not a number";
    }
    out[i] = v.get<double>();
    if (!std::isfinite(out[i])) {
      return std::string("\"") + key + "\"[" + std::to_string(i) + "] is not finite";
    }
  }
  return {};
}

json evaluateLine(const dyn::Model& model, dyn::Data& data, const json& line) {
  if (!line.is_object()) return {{"error", "expected a JSON object with keys q, qd, qdd"}};
  Eigen::VectorXd q, qd, qdd, qr_d, qr_dd, tau_in;
  for (auto [key, target] : {std::pair<const char*, Eigen::VectorXd*>{"q", &q}, {"qd", &qd}, {"qdd", &qdd}}) {
    const std::string problem = readVector(line, key, model, *target);
    if (!problem.empty()) return {{"error", problem}};
  }
  qr_d = qd;
  qr_dd = qdd;
  for (auto [key, target] : {std::pair<const char*, Eigen::VectorXd*>{"qr_d", &qr_d}, {"qr_dd", &qr_dd}, {"tau", &tau_in}}) {
    if (!line.contains(key)) continue;
    const std::string problem = readVector(line, key, model, *target);
    if (!problem.empty()) return {{"error", problem}};
  }
  json out;
  const Eigen::VectorXd tau = dyn::rnea(model, data, q, qd, qdd);
  out["tau"] = vectorJson(tau);
  out["nle"] = vectorJson(dyn::nonlinearEffects(model, data, q, qd));
  out["g"] = vectorJson(dyn::computeGravity(model, data, q));
  out["M"] = matrixJson(dyn::crba(model, data, q));
  dyn::computeMassMatrixDerivative(model, data, q, qd);
  out["C"] = matrixJson(data.C);
  out["Mdot"] = matrixJson(data.Mdot);
  out["qdd_fd"] = vectorJson(dyn::aba(model, data, q, qd, tau_in.size() ? tau_in : tau));
  out["Y"] = matrixJson(dyn::computeRegressor(model, data, q, qd, qr_d, qr_dd));
  out["phi"] = vectorJson(dyn::modelParameters(model));
  out["kinetic_energy"] = dyn::kineticEnergy(model, data, q, qd);
  out["potential_energy"] = dyn::potentialEnergy(model, data, q);
  return out;
}

int runDynamics(const DynamicsOptions& o) {
  dyn::Model model;
  try {
    model = loadModel(o);
  } catch (const dyn::ModelError& e) {
    std::cerr << "rmc dynamics: " << e.what() << "\n";
    return 2;
  }
  if (o.info) {
    std::cout << infoJson(model).dump() << "\n";
    return 0;
  }
  dyn::Data data(model);
  std::string text;
  long line_number = 0;
  while (std::getline(std::cin, text)) {
    ++line_number;
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    json result;
    try {
      result = evaluateLine(model, data, json::parse(text));
    } catch (const json::exception& e) {
      result = {{"error", "line " + std::to_string(line_number) + ": invalid JSON: " + e.what()}};
    }
    if (result.contains("error") && result["error"].get<std::string>().rfind("line ", 0) != 0) {
      result["error"] = "line " + std::to_string(line_number) + ": " + result["error"].get<std::string>();
    }
    std::cout << result.dump() << "\n" << std::flush;
  }
  return 0;
}

void printMatrix(const std::string& title, const Eigen::MatrixXd& m) {
  std::cout << title << "\n";
  const Eigen::IOFormat format(6, 0, "  ", "\n", "    [", "]");
  std::cout << std::fixed << std::setprecision(6) << m.format(format) << "\n";
}

int runDemo(const std::string& urdf) {
  dyn::Model model;
  try {
    model = dyn::buildModelFromUrdfFile(urdf);
  } catch (const dyn::ModelError& e) {
    std::cerr << "rmc demo: " << e.what() << "\n";
    return 2;
  }
  dyn::Data data(model);
  const int n = model.dof();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = Eigen::VectorXd::Zero(n), qdd = Eigen::VectorXd::Zero(n);
  // A ready pose (the Panda's "home") and a moderate motion through it.
  const double home[] = {0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398};
  for (int i = 0; i < n; ++i) {
    q[i] = i < 7 ? home[i] : 0.0;
    qd[i] = 0.3 * (i % 2 ? -1.0 : 1.0);
    qdd[i] = 0.5;
  }
  std::cout << "rmc dynamics demo: " << model.robot_name << " (" << n << " DoF) from " << urdf << "\n";
  printMatrix("q [rad]", q.transpose());
  printMatrix("qd [rad/s]", qd.transpose());
  printMatrix("qdd [rad/s^2]", qdd.transpose());
  printMatrix("M(q) [kg m^2]", dyn::crba(model, data, q));
  printMatrix("g(q) [N m]", dyn::computeGravity(model, data, q).transpose());
  printMatrix("tau = M qdd + C qd + g [N m]", dyn::rnea(model, data, q, qd, qdd).transpose());
  const Eigen::VectorXd tau = data.tau;
  printMatrix("forward dynamics of that tau [rad/s^2]", dyn::aba(model, data, q, qd, tau).transpose());
  std::cout << "kinetic energy " << dyn::kineticEnergy(model, data, q, qd) << " J, potential energy "
            << dyn::potentialEnergy(model, data, q) << " J\n";
  return 0;
}

}  // namespace

void registerDynamicsCommands(CLI::App& app) {
  auto options = std::make_shared<DynamicsOptions>();
  CLI::App* dynamics = app.add_subcommand(
      "dynamics",
      "Rigid-body dynamics calculator: reads JSON lines {\"q\":[..],\"qd\":[..],\"qdd\":[..]} (optional qr_d, qr_dd, "
      "tau) on stdin and writes one JSON line per input with tau, nle, g, M, C, Mdot, qdd_fd, Y, phi, "
      "kinetic_energy, potential_energy");
  dynamics->add_option("--urdf", options->urdf, "URDF file")->required()->check(CLI::ExistingFile);
  dynamics->add_option("--base", options->base, "base link (default: the URDF's root link)");
  dynamics->add_option("--tip", options->tip, "tip link: model only the chain base -> tip");
  dynamics->add_option("--gravity", options->gravity, "gravity vector in the base frame [m/s^2]")
      ->expected(3)
      ->delimiter(',');
  dynamics->add_flag("--info", options->info, "print joint names, order, limits and phi as JSON, then exit");
  dynamics->add_flag("--strict", options->strict, "reject physically inconsistent inertias instead of warning");
  dynamics->callback([options]() {
    const int code = runDynamics(*options);
    if (code != 0) throw CLI::RuntimeError(code);
  });

  auto demo_urdf = std::make_shared<std::string>("config/robots/panda.urdf");
  CLI::App* demo = app.add_subcommand("demo", "Print M, g and the inverse-dynamics torque of a Panda pose");
  demo->add_option("--urdf", *demo_urdf, "URDF file")->check(CLI::ExistingFile);
  demo->callback([demo_urdf]() {
    const int code = runDemo(*demo_urdf);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace rmc::cli
