// The MuJoCo plant engine's model of a URDF against rmc's model of the same URDF: M(q), C(q, qd) qd + g(q),
// inverse dynamics and energies on every robot MuJoCo compiles, the payload body against
// rmc::dynamics::addInertiaToFrame, and the errors (a URDF MuJoCo rejects, a payload given to one model only,
// a bad plant.engine value).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "rmc/dynamics/crba.hpp"
#include "rmc/dynamics/energy.hpp"
#include "rmc/dynamics/model_edit.hpp"
#include "rmc/dynamics/rnea.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/sim/mujoco_plant_engine.hpp"
#include "rmc/sim/plant.hpp"
#include "rmc/sim/scenario.hpp"

namespace {

using rmc::dynamics::Model;
using rmc::sim::MujocoPlantEngine;
using rmc::sim::PlantOptions;

std::string robotPath(const std::string& name) {
  return std::string(RMC_SOURCE_DIR) + "/config/robots/" + name + ".urdf";
}

// Per-joint vectors sized as the Plant's constructor sizes them.
PlantOptions sizedOptions(const Model& model) {
  PlantOptions options;
  options.engine = rmc::sim::PlantEngineKind::kMujoco;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  options.viscous_friction = options.coulomb_friction = options.disturbance_torque = zero;
  options.effort_limits = model.effortLimits();
  return options;
}

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

// M, C qd + g, M qdd + C qd + g and T at random states, U up to its constant. The two libraries share no code
// (URDF parsers, rotations, recursions, factorisations), so agreement to round-off means both read the URDF
// the same way and compute the same rigid-body dynamics.
void expectSameDynamics(const Model& model, MujocoPlantEngine& engine, double tolerance) {
  rmc::dynamics::Data data(model);
  std::mt19937 random(12);
  std::uniform_real_distribution<double> angle(-2.5, 2.5), rate(-2.0, 2.0);
  const int n = model.dof();
  const Eigen::VectorXd q_zero = Eigen::VectorXd::Zero(n);
  const double u_offset =
      engine.potentialEnergy(q_zero) - rmc::dynamics::potentialEnergy(model, data, q_zero);
  double worst_m = 0.0, worst_bias = 0.0, worst_tau = 0.0, worst_energy = 0.0;
  for (int sample = 0; sample < 20; ++sample) {
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int i = 0; i < n; ++i) q[i] = angle(random), qd[i] = rate(random), qdd[i] = 3.0 * rate(random);
    const Eigen::MatrixXd M = rmc::dynamics::crba(model, data, q).selfadjointView<Eigen::Lower>();
    worst_m = std::max(worst_m, relativeError(engine.massMatrix(q), M));
    const Eigen::VectorXd nle = rmc::dynamics::nonlinearEffects(model, data, q, qd);
    worst_bias = std::max(worst_bias, relativeError(engine.bias(q, qd), nle));
    const Eigen::VectorXd tau = rmc::dynamics::rnea(model, data, q, qd, qdd);
    worst_tau = std::max(worst_tau, relativeError(engine.inverseDynamics(q, qd, qdd), tau));
    const double t_rmc = rmc::dynamics::kineticEnergy(model, data, q, qd);
    const double u_rmc = rmc::dynamics::potentialEnergy(model, data, q) + u_offset;
    worst_energy =
        std::max(worst_energy, std::abs(engine.kineticEnergy(q, qd) - t_rmc) / std::max(1.0, t_rmc));
    worst_energy = std::max(worst_energy, std::abs(engine.potentialEnergy(q) - u_rmc) / std::max(1.0, u_rmc));
  }
  std::printf("[%s] max relative difference: M %.2e, C qd + g %.2e, tau %.2e, energy %.2e\n",
              model.robot_name.c_str(), worst_m, worst_bias, worst_tau, worst_energy);
  EXPECT_LT(worst_m, tolerance);
  EXPECT_LT(worst_bias, tolerance);
  EXPECT_LT(worst_tau, tolerance);
  EXPECT_LT(worst_energy, tolerance);
}

TEST(MujocoModel, SameDynamicsAsRmcOnEveryRobotMujocoCompiles) {
  for (const std::string name : {"panda", "planar2", "ur5", "iiwa14"}) {
    SCOPED_TRACE(name);
    const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath(name));
    MujocoPlantEngine engine(model, sizedOptions(model));
    expectSameDynamics(model, engine, 1e-12);
  }
}

TEST(MujocoModel, PayloadBodyEqualsAddInertiaToFrame) {
  Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("panda"));
  rmc::sim::PlantPayload payload;
  payload.link = "panda_hand_tcp";  // merged into panda_link7 by fixed joints in rmc's model
  payload.mass = 2.0;
  payload.com = Eigen::Vector3d(0.01, -0.02, 0.05);
  payload.inertia << 0.004, 0.0005, -0.0003, 0.0005, 0.003, 0.0002, -0.0003, 0.0002, 0.002;
  rmc::dynamics::addInertiaToFrame(model, model.frameIndex(payload.link), payload.mass, payload.com,
                                   payload.inertia);
  PlantOptions options = sizedOptions(model);
  options.payload = payload;
  MujocoPlantEngine engine(model, options);
  EXPECT_NE(engine.compiledUrdf().find("rmc_payload"), std::string::npos);
  expectSameDynamics(model, engine, 1e-12);
}

TEST(MujocoModel, PointMassPayloadAndZeroPayload) {
  for (const double mass : {0.5, 0.0}) {
    SCOPED_TRACE(mass);
    Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("planar2"));
    rmc::sim::PlantPayload payload;
    payload.link = "link2";
    payload.mass = mass;
    payload.com = Eigen::Vector3d(0.0, 0.0, 0.2);
    rmc::dynamics::addInertiaToFrame(model, model.frameIndex("link2"), mass, payload.com,
                                     Eigen::Matrix3d::Zero());
    PlantOptions options = sizedOptions(model);
    options.payload = payload;
    MujocoPlantEngine engine(model, options);
    expectSameDynamics(model, engine, 1e-12);
  }
}

TEST(MujocoModel, CompiledUrdfHasNoGeometryAndKeepsEveryLink) {
  const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("panda"));
  MujocoPlantEngine engine(model, sizedOptions(model));
  const std::string& urdf = engine.compiledUrdf();
  EXPECT_EQ(urdf.find("<visual"), std::string::npos);
  EXPECT_EQ(urdf.find("<collision"), std::string::npos);
  EXPECT_NE(urdf.find("fusestatic=\"false\""), std::string::npos);
  EXPECT_NE(urdf.find("inertiafromgeom=\"false\""), std::string::npos);
  EXPECT_EQ(MujocoPlantEngine::version(), "2.2.2");
}

TEST(MujocoModel, PayloadGivenToOneModelOnlyIsAnError) {
  const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("panda"));
  PlantOptions options = sizedOptions(model);
  options.payload =
      rmc::sim::PlantPayload{"panda_hand_tcp", 2.0, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero()};
  try {
    MujocoPlantEngine engine(model, options);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("moving mass"), std::string::npos) << message;
    EXPECT_NE(message.find("payload"), std::string::npos) << message;
  }
  options.payload->link = "no_such_link";
  try {
    MujocoPlantEngine engine(model, options);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"no_such_link\""), std::string::npos) << e.what();
  }
}

TEST(MujocoModel, MissingUrdfIsAnErrorNamingTheFile) {
  const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("planar2"));
  PlantOptions options = sizedOptions(model);
  options.urdf_path = "/nonexistent/robot.urdf";
  try {
    MujocoPlantEngine engine(model, options);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.urdf"), std::string::npos) << e.what();
  }
}

std::string scenarioText(const std::string& robot, const std::string& plant_extra) {
  return "robot: " + robotPath(robot) + "\nduration_s: 0.1\nplant:\n" + plant_extra +
         "\ntrajectory:\n  hold:\n    target: 0\ncontroller:\n  scheme: pd_gravity\n";
}

TEST(MujocoScenario, BadPlantEngineIsAnErrorNamingTheKeyAndTheExpectedValues) {
  for (const std::string value : {"bullet", "[rmc, mujoco]", "{a: 1}", "MuJoCo"}) {
    SCOPED_TRACE(value);
    try {
      rmc::sim::loadScenarioString(scenarioText("planar2", "  engine: " + value), "");
      FAIL() << "expected an error";
    } catch (const rmc::sim::ScenarioError& e) {
      ASSERT_EQ(e.errors().size(), 1u) << e.what();
      EXPECT_EQ(e.errors()[0].rfind("plant.engine: expected one of: rmc, mujoco, got ", 0), 0u) << e.what();
    }
  }
  // And through --set, as the command line gives it.
  rmc::sim::ScenarioOptions options;
  options.overrides = {"plant.engine=ode"};
  try {
    rmc::sim::loadScenarioString(scenarioText("planar2", "  initial_q: 0"), "", options);
    FAIL() << "expected an error";
  } catch (const rmc::sim::ScenarioError& e) {
    EXPECT_EQ(e.errors().at(0), "plant.engine: expected one of: rmc, mujoco, got \"ode\"");
  }
}

TEST(MujocoScenario, EngineKeyPicksThePlantEngine) {
  const rmc::sim::Scenario rmc_scenario =
      rmc::sim::loadScenarioString(scenarioText("planar2", "  initial_q: 0"), "");
  EXPECT_EQ(rmc_scenario.plant_engine, rmc::sim::PlantEngineKind::kRmc);
  EXPECT_EQ(rmc::sim::makePlant(rmc_scenario).engineKind(), rmc::sim::PlantEngineKind::kRmc);
  const rmc::sim::Scenario mujoco_scenario =
      rmc::sim::loadScenarioString(scenarioText("planar2", "  engine: mujoco"), "");
  EXPECT_EQ(mujoco_scenario.plant_engine, rmc::sim::PlantEngineKind::kMujoco);
  EXPECT_EQ(rmc::sim::makePlant(mujoco_scenario).engineKind(), rmc::sim::PlantEngineKind::kMujoco);
}

// MuJoCo refuses an inertia that violates the triangle inequality (the published PUMA 560 link 3; rmc warns):
// a scenario error at load time that names the key, the URDF and the link.
TEST(MujocoScenario, UrdfMujocoRejectsIsAScenarioErrorNamingTheLink) {
  try {
    rmc::sim::loadScenarioString(scenarioText("puma560", "  engine: mujoco"), "");
    FAIL() << "expected an error";
  } catch (const rmc::sim::ScenarioError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("plant.engine: mujoco: ", 0), 0u) << message;
    EXPECT_NE(message.find("puma560.urdf"), std::string::npos) << message;
    EXPECT_NE(message.find("link3"), std::string::npos) << message;
    EXPECT_NE(message.find("A + B >= C"), std::string::npos) << message;
  }
}

}  // namespace

namespace {

// MuJoCo resets a state it finds bad to the initial pose; the engine reports NaN instead, as a diverged rmc
// plant, and stays there (so `rmc sim` reports inf and the sim driver stops with an error).
TEST(MujocoPlant, DivergedStateIsNaNAndStaysNaN) {
  const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("planar2"));  // no effort limits
  PlantOptions options;
  options.engine = rmc::sim::PlantEngineKind::kMujoco;
  rmc::sim::Plant plant(model, options);
  plant.reset(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2));
  plant.step(Eigen::VectorXd::Constant(2, 1e14), 1e-3);
  EXPECT_TRUE(plant.q().array().isNaN().all()) << plant.q().transpose();
  EXPECT_TRUE(plant.qd().array().isNaN().all());
  plant.step(Eigen::VectorXd::Zero(2), 1e-3);
  EXPECT_TRUE(plant.q().array().isNaN().all()) << "must not restart from the initial pose";
  EXPECT_DOUBLE_EQ(plant.time(), 2e-3);
}

// A copy of a plant is a plant of its own: stepping one does not move the other, and both step alike.
TEST(MujocoPlant, CopiesAreIndependentAndStepAlike) {
  const Model model = rmc::dynamics::buildModelFromUrdfFile(robotPath("panda"));
  PlantOptions options;
  options.engine = rmc::sim::PlantEngineKind::kMujoco;
  options.viscous_friction = Eigen::VectorXd::Constant(7, 0.2);
  rmc::sim::Plant plant(model, options);
  plant.reset(Eigen::VectorXd::Constant(7, -0.5), Eigen::VectorXd::Zero(7));
  rmc::sim::Plant copy = plant;
  const Eigen::VectorXd tau = Eigen::VectorXd::Constant(7, 1.0);
  for (int k = 0; k < 10; ++k) plant.step(tau, 1e-3);
  EXPECT_EQ(copy.q(), Eigen::VectorXd::Constant(7, -0.5));
  for (int k = 0; k < 10; ++k) copy.step(tau, 1e-3);
  EXPECT_EQ(copy.q(), plant.q());
  EXPECT_EQ(copy.qd(), plant.qd());
  EXPECT_EQ(copy.engineKind(), rmc::sim::PlantEngineKind::kMujoco);
}

}  // namespace

namespace {

// rmc accepts any positive semi-definite payload inertia; MuJoCo also wants the triangle inequality. The
// error says that the body is the payload.
TEST(MujocoScenario, PayloadInertiaMujocoRejectsIsAScenarioError) {
  const std::string plant =
      "  engine: mujoco\n  payload:\n    link: link2\n    mass: 0.1\n    inertia: [1e-3, 0, 0]";
  try {
    rmc::sim::loadScenarioString(scenarioText("planar2", plant), "");
    FAIL() << "expected an error";
  } catch (const rmc::sim::ScenarioError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("plant.engine: mujoco: ", 0), 0u) << message;
    EXPECT_NE(message.find("rmc_payload is the body of the payload"), std::string::npos) << message;
  }
  // The same payload on engine rmc is fine.
  EXPECT_NO_THROW(rmc::sim::loadScenarioString(
      scenarioText("planar2", "  payload:\n    link: link2\n    mass: 0.1\n    inertia: [1e-3, 0, 0]"), ""));
}

}  // namespace
