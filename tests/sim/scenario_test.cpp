// Scenario files: every key, the defaults, the payload in the plant only, --set overrides, errors naming the
// key path (all at once), and runs through the library with a small scheme defined here (so these tests do
// not depend on the registered schemes).
#include "rmc/sim/scenario.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "rmc/control/scheme.hpp"
#include "rmc/dynamics.hpp"
#include "rmc/sim/run_record_csv.hpp"

namespace {

namespace ctl = rmc::control;
namespace dyn = rmc::dynamics;
using rmc::sim::loadScenarioString;
using rmc::sim::Scenario;
using rmc::sim::ScenarioError;
using rmc::sim::ScenarioOptions;

const std::string kRobots = std::string(RMC_SOURCE_DIR) + "/config/robots";

// PD with gravity compensation, (5): tau = K_p e + K_v e_dot + g_hat(q), clipped at tau_max.
class TestPdGravityLaw : public ctl::ControlLaw {
 public:
  TestPdGravityLaw(const dyn::Model& model, const ctl::ParameterValues& values)
      : model_(model),
        data_(model_),
        kp_(values.vector("kp")),
        kv_(values.vector("kv")),
        tau_max_(values.vector("tau_max")) {}
  void reset(const Eigen::VectorXd&) override {}
  void compute(const ctl::ControlInput& in, ctl::ControlOutput& out) override {
    out.tau = dyn::computeGravity(model_, data_, in.q);
    out.tau.array() += kp_.array() * (in.q_d - in.q).array() + kv_.array() * (in.qd_d - in.qd).array();
    out.saturated = ctl::clipTorque(out.tau, tau_max_);
  }

 private:
  dyn::Model model_;
  dyn::Data data_;
  Eigen::VectorXd kp_, kv_, tau_max_;
};

const ctl::SchemeDefinition& testScheme() {
  static const ctl::SchemeDefinition scheme = [] {
    ctl::SchemeDefinition s;
    s.id = "test_pd_gravity";
    s.title = "PD with gravity compensation (test)";
    s.equations = "(5)";
    s.guarantee = "regulation";
    s.parameters.perJoint("kp", "N m/rad", "stiffness", 6.0)
        .perJoint("kv", "N m s/rad", "damping",
                  [](const dyn::Model& m) { return Eigen::VectorXd::LinSpaced(m.dof(), 0.4, 0.15); })
        .perJoint("tau_max", "N m", "clip", [](const dyn::Model& m) { return ctl::effortLimitsOr(m, 5.0); });
    s.make_control_law = [](const dyn::Model& m, const ctl::ParameterValues& v) {
      return std::make_unique<TestPdGravityLaw>(m, v);
    };
    return s;
  }();
  return scheme;
}

ScenarioOptions withTestScheme(std::vector<std::string> overrides = {}) {
  ScenarioOptions options;
  options.overrides = std::move(overrides);
  options.extra_schemes.push_back(&testScheme());
  return options;
}

Scenario load(const std::string& yaml, std::vector<std::string> overrides = {}) {
  return loadScenarioString(yaml, kRobots, withTestScheme(std::move(overrides)));
}

// The errors of a scenario that must not load (empty if it loaded).
std::vector<std::string> errorsOf(const std::string& yaml, std::vector<std::string> overrides = {}) {
  try {
    load(yaml, std::move(overrides));
  } catch (const ScenarioError& e) {
    return e.errors();
  }
  return {};
}

bool anyStartsWith(const std::vector<std::string>& errors, const std::string& prefix) {
  return std::any_of(errors.begin(), errors.end(),
                     [&](const std::string& e) { return e.rfind(prefix, 0) == 0; });
}

std::string joinedErrors(const std::vector<std::string>& errors) {
  std::string out;
  for (const std::string& e : errors) out += e + "\n";
  return out;
}

const char* kMinimalPlanar2 = R"(
robot: planar2.urdf
duration_s: 0.5
trajectory: {hold: {target: [0.2, -0.1]}}
controller: {scheme: test_pd_gravity}
)";

TEST(ScenarioLoading, ReadsEveryKey) {
  const Scenario s = load(R"(
robot: planar2.urdf
gravity: [0, -9.81, 0]
rate_hz: 500
duration_s: 1.5
plant:
  urdf: planar2.urdf
  payload: {link: link2, mass: 0.25, com: [0.01, 0, 0.2], inertia: [1e-4, 2e-4, 3e-4]}
  friction: {viscous: [0.01, 0.02], coulomb: 0.005}
  disturbance_torque: [0.1, -0.05]
  disturbance_start_s: 0.4
  initial_q: [0.3, -0.4]
  initial_qd: [0.1, 0.2]
trajectory:
  sine: {center: [0.5, 0.2], amplitude: 0.3, frequency_hz: [0.5, 0.8]}
controller: {scheme: test_pd_gravity, kp: [3, 2], kv: 0.2, tau_max: [1.5, 0.7]}
estimator: {initial: zero}
)");
  EXPECT_EQ(s.gravity, Eigen::Vector3d(0, -9.81, 0));
  EXPECT_EQ(s.controller_model.gravity, s.gravity);
  EXPECT_EQ(s.plant_model.gravity, s.gravity);
  EXPECT_EQ(s.rate_hz, 500.0);
  EXPECT_EQ(s.duration_s, 1.5);
  EXPECT_EQ(s.steps(), 750);
  EXPECT_EQ(s.robot_path, std::filesystem::path(kRobots + "/planar2.urdf").lexically_normal().string());
  EXPECT_EQ(s.plant_urdf_path, s.robot_path);
  ASSERT_TRUE(s.payload.present);
  EXPECT_EQ(s.payload.link, "link2");
  EXPECT_EQ(s.payload.mass, 0.25);
  EXPECT_EQ(s.payload.com, Eigen::Vector3d(0.01, 0, 0.2));
  EXPECT_EQ(s.payload.inertia, Eigen::Vector3d(1e-4, 2e-4, 3e-4).asDiagonal().toDenseMatrix());
  EXPECT_EQ(s.viscous_friction, Eigen::Vector2d(0.01, 0.02));
  EXPECT_EQ(s.coulomb_friction, Eigen::Vector2d(0.005, 0.005));  // a scalar is broadcast to every joint
  EXPECT_EQ(s.disturbance_torque, Eigen::Vector2d(0.1, -0.05));
  EXPECT_EQ(s.disturbance_start_s, 0.4);
  EXPECT_EQ(s.initial_q, Eigen::Vector2d(0.3, -0.4));
  EXPECT_EQ(s.initial_qd, Eigen::Vector2d(0.1, 0.2));
  EXPECT_EQ(s.trajectory.kind, rmc::sim::TrajectoryKind::kSine);
  EXPECT_EQ(s.trajectory.center, Eigen::Vector2d(0.5, 0.2));
  EXPECT_EQ(s.trajectory.amplitude, Eigen::Vector2d(0.3, 0.3));
  EXPECT_EQ(s.trajectory.frequency_hz, Eigen::Vector2d(0.5, 0.8));
  ASSERT_EQ(s.scheme, &testScheme());
  EXPECT_EQ(s.gains.vector("kp"), Eigen::Vector2d(3, 2));
  EXPECT_EQ(s.gains.vector("kv"), Eigen::Vector2d(0.2, 0.2));
  EXPECT_EQ(s.gains.vector("tau_max"), Eigen::Vector2d(1.5, 0.7));
  EXPECT_EQ(s.initial_estimate, ctl::InitialEstimate::kZero);
  // The simulated plant gets friction, disturbance and the initial state.
  rmc::sim::Plant plant = rmc::sim::makePlant(s);
  EXPECT_EQ(plant.q(), s.initial_q);
  EXPECT_EQ(plant.qd(), s.initial_qd);
  EXPECT_EQ(plant.disturbanceAt(0.3), Eigen::Vector2d::Zero());
  EXPECT_EQ(plant.disturbanceAt(0.5), s.disturbance_torque);
}

TEST(ScenarioLoading, QuinticAndHoldTrajectoriesAndTheirKeys) {
  const Scenario q = load(R"(
robot: planar2.urdf
duration_s: 1
plant: {initial_q: [0.1, 0.2]}
trajectory: {quintic: {target: [1, 2], duration_s: 0.7}}
controller: {scheme: test_pd_gravity}
)");
  EXPECT_EQ(q.trajectory.kind, rmc::sim::TrajectoryKind::kQuintic);
  EXPECT_EQ(q.trajectory.target, Eigen::Vector2d(1, 2));
  EXPECT_EQ(q.trajectory.duration_s, 0.7);
  // The quintic starts at the plant's initial q.
  const rmc::sim::Trajectory trajectory = rmc::sim::makeTrajectory(q);
  Eigen::VectorXd qq(2), qd(2), qdd(2);
  trajectory.evaluate(0.0, qq, qd, qdd);
  EXPECT_EQ(qq, q.initial_q);
  const Scenario h = load(kMinimalPlanar2);
  EXPECT_EQ(h.trajectory.kind, rmc::sim::TrajectoryKind::kHold);
  EXPECT_EQ(h.trajectory.target, Eigen::Vector2d(0.2, -0.1));
}

TEST(ScenarioLoading, MissingKeysTakeTheirDefaults) {
  const Scenario s = load(kMinimalPlanar2);
  EXPECT_EQ(s.gravity, Eigen::Vector3d(0, 0, -9.81));
  EXPECT_EQ(s.rate_hz, 1000.0);
  EXPECT_EQ(s.steps(), 500);
  EXPECT_EQ(s.plant_urdf_path, s.robot_path);
  EXPECT_FALSE(s.payload.present);
  for (const Eigen::VectorXd* v :
       {&s.viscous_friction, &s.coulomb_friction, &s.disturbance_torque, &s.initial_q, &s.initial_qd}) {
    EXPECT_EQ(*v, Eigen::Vector2d::Zero());
  }
  EXPECT_EQ(s.disturbance_start_s, 0.0);
  EXPECT_EQ(s.initial_estimate, ctl::InitialEstimate::kNominal);
  // Gains: constant default, model default, and tau_max = effortLimitsOr (planar2's URDF says 0 = unknown).
  EXPECT_EQ(s.gains.vector("kp"), Eigen::Vector2d(6, 6));
  EXPECT_EQ(s.gains.vector("kv"), Eigen::Vector2d(0.4, 0.15));
  EXPECT_EQ(s.gains.vector("tau_max"), Eigen::Vector2d(5, 5));
  // Without a payload the plant is the controller's model.
  EXPECT_EQ(dyn::modelParameters(s.plant_model), dyn::modelParameters(s.controller_model));
}

TEST(ScenarioLoading, PayloadChangesThePlantsMassButNotTheControllersModel) {
  const std::string yaml = R"(
robot: panda.urdf
duration_s: 1
plant:
  payload: {link: panda_hand_tcp, mass: 2, com: [0.01, -0.02, 0.03], inertia: [0.002, 0.003, 0.004]}
trajectory: {hold: {target: 0}}
controller: {scheme: test_pd_gravity}
)";
  const Scenario s = load(yaml);
  const dyn::Model nominal = dyn::buildModelFromUrdfFile(kRobots + "/panda.urdf");
  const Eigen::VectorXd phi_nominal = dyn::modelParameters(nominal);
  EXPECT_EQ(dyn::modelParameters(s.controller_model), phi_nominal);
  const Eigen::VectorXd delta = dyn::modelParameters(s.plant_model) - phi_nominal;
  // Only the last body (panda_link7, where the TCP frame hangs) changes, by exactly 2 kg.
  EXPECT_LT(delta.head(60).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(delta[60], 2.0, 1e-12);
  // First moment m c with c = the COM given in the TCP frame, expressed in the body frame.
  const dyn::Frame& tcp =
      s.plant_model.frames[static_cast<std::size_t>(s.plant_model.frameIndex("panda_hand_tcp"))];
  const Eigen::Vector3d com_in_body = tcp.rotation * Eigen::Vector3d(0.01, -0.02, 0.03) + tcp.translation;
  EXPECT_LT((delta.segment<3>(61) - 2.0 * com_in_body).cwiseAbs().maxCoeff(), 1e-12);
  // The plant's M(q) is heavier: M_plant - M_controller is positive semi-definite and nonzero.
  const Eigen::VectorXd q = (Eigen::VectorXd(7) << 0, -0.78, 0, -2.36, 0, 1.57, 0.78).finished();
  dyn::Data plant_data(s.plant_model), controller_data(s.controller_model);
  const Eigen::MatrixXd difference =
      dyn::crba(s.plant_model, plant_data, q) - dyn::crba(s.controller_model, controller_data, q);
  const Eigen::VectorXd eigenvalues = difference.selfadjointView<Eigen::Lower>().eigenvalues();
  EXPECT_GT(eigenvalues.maxCoeff(), 1e-3);
  EXPECT_GT(eigenvalues.minCoeff(), -1e-12);
  // --set plant.payload.mass=0 gives back the nominal mass (the inertia stays).
  const Scenario light = load(yaml, {"plant.payload.mass=0", "plant.payload.inertia=[0,0,0]"});
  EXPECT_LT((dyn::modelParameters(light.plant_model) - phi_nominal).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(ScenarioLoading, PayloadInertiaAcceptsThreeSixOrNineNumbers) {
  auto phiWith = [](const std::string& inertia) {
    return dyn::modelParameters(load(std::string(kMinimalPlanar2) +
                                     "plant: {payload: {link: link2, mass: 0.1, inertia: " + inertia + "}}\n")
                                    .plant_model);
  };
  const Eigen::VectorXd diagonal = phiWith("[1e-4, 2e-4, 3e-4]");
  EXPECT_EQ(phiWith("[1e-4, 0, 0, 2e-4, 0, 3e-4]"), diagonal);
  EXPECT_EQ(phiWith("[[1e-4, 0, 0], [0, 2e-4, 0], [0, 0, 3e-4]]"), diagonal);
  // Off-diagonal terms in the 6-number order ixx, ixy, ixz, iyy, iyz, izz are the 3x3's.
  EXPECT_EQ(phiWith("[3e-4, 1e-5, 2e-5, 3e-4, 3e-5, 3e-4]"),
            phiWith("[[3e-4, 1e-5, 2e-5], [1e-5, 3e-4, 3e-5], [2e-5, 3e-5, 3e-4]]"));
}

TEST(ScenarioLoading, SetOverridesValuesByKeyPath) {
  const std::string yaml = std::string(kMinimalPlanar2) + "plant: {payload: {link: link2, mass: 0.1}}\n";
  const Scenario s =
      load(yaml, {"controller.kp=50", "duration_s=2", "plant.payload.mass=2", "controller.kv=[1,2]",
                  "plant.friction.viscous=0.3", "trajectory={quintic: {target: 1, duration_s: 0.5}}"});
  EXPECT_EQ(s.gains.vector("kp"), Eigen::Vector2d(50, 50));
  EXPECT_EQ(s.gains.vector("kv"), Eigen::Vector2d(1, 2));
  EXPECT_EQ(s.duration_s, 2.0);
  EXPECT_EQ(s.steps(), 2000);
  EXPECT_EQ(s.payload.mass, 2.0);
  EXPECT_EQ(s.viscous_friction, Eigen::Vector2d(0.3, 0.3));  // a map that was not in the file is created
  EXPECT_EQ(s.trajectory.kind, rmc::sim::TrajectoryKind::kQuintic);
  EXPECT_EQ(s.trajectory.target, Eigen::Vector2d(1, 1));
  const Eigen::VectorXd plant_phi = dyn::modelParameters(s.plant_model);
  const Eigen::VectorXd nominal_phi = dyn::modelParameters(s.controller_model);
  EXPECT_NEAR(plant_phi[10] - nominal_phi[10], 2.0, 1e-12);
  // Overrides are validated like the file.
  const std::vector<std::string> errors =
      errorsOf(yaml, {"plant.payload.mass=heavy", "duration_s", "duration_s.x=1"});
  EXPECT_TRUE(anyStartsWith(errors, "plant.payload.mass: expected a number >= 0 and <= 1000, got \"heavy\""))
      << joinedErrors(errors);
  EXPECT_TRUE(anyStartsWith(errors, "--set duration_s: expected key.path=value")) << joinedErrors(errors);
  EXPECT_TRUE(anyStartsWith(errors, "--set duration_s.x: duration_s is not a map")) << joinedErrors(errors);
}

TEST(ScenarioErrors, NameTheKeyPathAndAreAllReportedAtOnce) {
  const std::vector<std::string> errors = errorsOf(R"(
robot: planar2.urdf
duration_s: -1
rate_hz: fast
colour: blue
plant:
  paylod: {link: link2}
  payload: {link: link9, mass: heavy}
  initial_q: [0.1, 0.2, 0.3]
  friction: {viscous: [0.1, -0.2]}
trajectory: {quintic: {target: [1, 2]}}
controller: {scheme: test_pd_gravity, kv: [1, 2, 3], kq: 1, kp: soft}
estimator: {initial: maybe}
)");
  const std::vector<std::string> expected{
      "duration_s: expected a number > 0 and <= 1e+06, got \"-1\"",
      "rate_hz: expected a number >= 1 and <= 1e+06, got \"fast\"",
      "colour: unknown key (expected one of: robot, ",
      "plant.paylod: unknown key",
      "plant.payload.mass: expected a number >= 0 and <= 1000, got \"heavy\"",
      "plant.payload.link: unknown link \"link9\" (moving links: link1, link2",
      "plant.initial_q: expected a number >= -1000 and <= 1000 or a list of 2 numbers (one per joint: joint1, "
      "joint2), got a list of 3",
      "plant.friction.viscous[1] (joint joint2): expected a number >= 0 and <= 10000, got \"-0.2\"",
      "trajectory.quintic.duration_s: required",
      "controller.kv: has 3 values, expected 1 or 2 (one per joint)",
      "controller.kq: unknown parameter (expected one of: kp, kv, tau_max)",
      "controller.kp: expected a number or 2 numbers",
      "estimator.initial: expected nominal or zero, got \"maybe\""};
  for (const std::string& e : expected)
    EXPECT_TRUE(anyStartsWith(errors, e)) << e << "\nin:\n" << joinedErrors(errors);
  // One message per problem: the wrongly sized kv is not range-checked element by element as well.
  EXPECT_FALSE(anyStartsWith(errors, "controller.kv[")) << joinedErrors(errors);
  EXPECT_EQ(errors.size(), expected.size()) << joinedErrors(errors);
}

TEST(ScenarioErrors, UnknownSchemeListsTheValidIds) {
  const std::vector<std::string> errors = errorsOf(kMinimalPlanar2, {"controller.scheme=pid_typo"});
  ASSERT_EQ(errors.size(), 1u) << joinedErrors(errors);
  EXPECT_EQ(errors[0].rfind("controller.scheme: unknown scheme \"pid_typo\" (valid: ", 0), 0u) << errors[0];
  EXPECT_NE(errors[0].find("test_pd_gravity"), std::string::npos);
  for (const ctl::SchemeDefinition& s : ctl::schemes())
    EXPECT_NE(errors[0].find(s.id), std::string::npos) << s.id;
}

TEST(ScenarioErrors, MissingRobotFileAndRequiredKeys) {
  const std::vector<std::string> missing_file = errorsOf(R"(
robot: no_such_robot.urdf
duration_s: 1
trajectory: {hold: {target: 0}}
controller: {scheme: test_pd_gravity}
)");
  ASSERT_EQ(missing_file.size(), 1u) << joinedErrors(missing_file);
  EXPECT_EQ(missing_file[0].rfind("robot: file not found: \"no_such_robot.urdf\"", 0), 0u) << missing_file[0];

  const std::vector<std::string> empty = errorsOf("{}");
  for (const char* key :
       {"robot: required", "duration_s: required", "trajectory: required", "controller: required"}) {
    EXPECT_TRUE(anyStartsWith(empty, key)) << key << "\nin:\n" << joinedErrors(empty);
  }
  EXPECT_TRUE(anyStartsWith(errorsOf("[1, 2]"), "scenario: expected a map"));
  EXPECT_TRUE(
      anyStartsWith(errorsOf("robot: [unclosed"), "<string>: "));  // YAML syntax error, with its source
  const std::vector<std::string> two_kinds =
      errorsOf(std::string(kMinimalPlanar2), {"trajectory.sine.center=0"});
  EXPECT_TRUE(anyStartsWith(two_kinds, "trajectory: expected exactly one of hold, quintic, sine, got 2"))
      << joinedErrors(two_kinds);
  const std::vector<std::string> base_payload =
      errorsOf(std::string(kMinimalPlanar2) + "plant: {payload: {link: base_link, mass: 1}}\n");
  EXPECT_TRUE(anyStartsWith(base_payload, "plant.payload.link: link \"base_link\" is fixed to the base"))
      << joinedErrors(base_payload);
}

TEST(ScenarioLoading, RobotPathIsRelativeToTheScenarioFileOrTheCurrentDirectory) {
  // Relative to the scenario file: config/scenarios/*.yaml name ../robots/<robot>.urdf.
  const std::string folder = ::testing::TempDir() + "rmc_scenario_relative/scenarios";
  std::filesystem::create_directories(folder);
  std::filesystem::copy_file(kRobots + "/planar2.urdf", folder + "/../planar2_copy.urdf",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(folder + "/relative.yaml")
      << "robot: ../planar2_copy.urdf\nduration_s: 0.1\n"
         "trajectory: {hold: {target: 0}}\ncontroller: {scheme: test_pd_gravity}\n";
  const Scenario from_file = rmc::sim::loadScenarioFile(folder + "/relative.yaml", withTestScheme());
  EXPECT_TRUE(std::filesystem::equivalent(from_file.robot_path, folder + "/../planar2_copy.urdf"));
  // Relative to the current directory when the scenario's folder does not have it.
  const std::filesystem::path previous = std::filesystem::current_path();
  std::filesystem::current_path(RMC_SOURCE_DIR);
  const Scenario from_cwd = loadScenarioString(
      "robot: config/robots/planar2.urdf\nduration_s: 0.1\ntrajectory: {hold: {target: 0}}\n"
      "controller: {scheme: test_pd_gravity}\n",
      folder, withTestScheme());
  std::filesystem::current_path(previous);
  EXPECT_TRUE(std::filesystem::equivalent(from_cwd.robot_path, kRobots + "/planar2.urdf"));
}

TEST(ScenarioRun, OneRowPerControlStepAndTheLoopConverges) {
  // 0.6 s at 500 Hz: 300 rows; PD + exact gravity regulates planar2 to the target.
  const Scenario s =
      load(std::string(kMinimalPlanar2) + "plant: {initial_q: [0.5, 0.4]}\n",
           {"rate_hz=500", "duration_s=0.6", "controller.kp=[6, 4]", "controller.kv=[0.4, 0.15]"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
  ASSERT_EQ(record.size(), 300u);
  EXPECT_DOUBLE_EQ(record.t[1] - record.t[0], 1.0 / 500.0);
  EXPECT_EQ(record.q.front(), s.initial_q);
  const rmc::sim::RunSummary summary = rmc::sim::summarizeRunRecord(record);
  EXPECT_NEAR(summary.max_error, (s.trajectory.target - s.initial_q).norm(), 1e-12);
  EXPECT_LT(summary.final_error, 1e-2 * summary.max_error);
  // Without an estimation law the optional columns are absent (the safety columns: state, reason, tau_ext.i).
  const std::vector<std::string> header = rmc::sim::runRecordCsvHeader(record);
  EXPECT_EQ(header.size(), 1u + 6u * 2u + 3u + 2u + 2u);
}

TEST(ScenarioRun, PayloadAndDisturbanceReachThePlantOnly) {
  // With exact gravity compensation the arm holds its pose; a plant-only payload or disturbance makes it sag.
  const std::string yaml = std::string(kMinimalPlanar2) + "plant: {initial_q: [0.2, -0.1]}\n";
  const double exact = rmc::sim::summarizeRunRecord(rmc::sim::runScenario(load(yaml))).max_error;
  EXPECT_LT(exact, 1e-9);
  const Scenario payload = load(yaml, {"plant.payload={link: link2, mass: 0.05, com: [0, 0, 0.2]}"});
  EXPECT_GT(rmc::sim::summarizeRunRecord(rmc::sim::runScenario(payload)).final_error, 1e-3);
  const Scenario disturbed =
      load(yaml, {"plant.disturbance_torque=[0.2, 0]", "plant.disturbance_start_s=0.25"});
  const rmc::sim::RunRecord record = rmc::sim::runScenario(disturbed);
  // Before the step nothing moves; after it the steady error is about d / kp = 0.2 / 6 on joint 0.
  EXPECT_LT((record.q[240] - record.q_d[240]).norm(), 1e-9);
  EXPECT_GT(std::abs(record.q.back()[0] - record.q_d.back()[0]), 0.01);
}

}  // namespace

// Issue 10, item 13: a repeated key and a second YAML document were ignored; a non-finite plant state ran on with
// exit 0. Each is an error now.
TEST(ScenarioErrors, ARepeatedKeyIsAnErrorNamingItsPathAndLine) {
  const std::vector<std::string> errors = errorsOf(std::string(kMinimalPlanar2) + "duration_s: 5\n");
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(joinedErrors(errors).find("duration_s: the key appears twice in its map (line 6)"), std::string::npos)
      << joinedErrors(errors);
  const std::vector<std::string> nested =
      errorsOf("robot: planar2.urdf\nduration_s: 0.5\ntrajectory: {hold: {target: [0.2, -0.1], target: [0, 0]}}\n"
               "controller: {scheme: test_pd_gravity}\n");
  EXPECT_NE(joinedErrors(nested).find("trajectory.hold.target: the key appears twice"), std::string::npos)
      << joinedErrors(nested);
}

TEST(ScenarioErrors, ASecondYamlDocumentIsAnError) {
  const std::vector<std::string> errors = errorsOf(std::string(kMinimalPlanar2) + "---\nduration_s: 5\n");
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(joinedErrors(errors).find("2 YAML documents"), std::string::npos) << joinedErrors(errors);
}

TEST(ScenarioErrors, ANonFinitePlantStateEndsTheRunWithAnErrorNamingTheJoint) {
  // The loader refuses a disturbance beyond its plausible range (+-1e4 N m)...
  EXPECT_THROW(load(std::string(kMinimalPlanar2) + "plant: {disturbance_torque: [1e308, 1e308]}\n"), ScenarioError);
  // ...and a plant state that overflows all the same (here set past the loader) ends the run naming the joint.
  Scenario s = load(std::string(kMinimalPlanar2));
  s.disturbance_torque.setConstant(1e308);
  try {
    rmc::sim::RunOptions unsupervised;
    unsupervised.supervised = false;
    rmc::sim::runScenario(s, unsupervised);
    FAIL() << "the run did not stop";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("the plant's state is not finite at step"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("of joint"), std::string::npos) << e.what();
  }
}

// Issue 10 items 12 and 13: every run has at least one step and rmc sim at most kMaxSimSteps; numbers beyond their
// plausible range are refused naming the key and the range (they made states overflow or memory grow).
TEST(ScenarioErrors, RunsOfZeroStepsAndBeyondTheBoundAreRefused) {
  for (const char* duration : {"1e-12", "0.0004"}) {
    const std::vector<std::string> errors = errorsOf(std::string(kMinimalPlanar2), {std::string("duration_s=") + duration});
    EXPECT_TRUE(anyStartsWith(errors, "duration_s: duration_s x rate_hz = ")) << duration << "\n" << joinedErrors(errors);
  }
  Scenario s = load(std::string(kMinimalPlanar2));
  EXPECT_EQ(rmc::sim::checkSimSteps(s), "");
  s.duration_s = 2000.0;  // 2 000 000 steps at 1 kHz
  EXPECT_NE(rmc::sim::checkSimSteps(s).find("expected 1..1000000 steps per rmc sim run"), std::string::npos)
      << rmc::sim::checkSimSteps(s);
  EXPECT_THROW(rmc::sim::runScenario(s), std::invalid_argument);
  const std::vector<std::pair<std::string, std::string>> implausible = {
      {"rate_hz=1e300", "rate_hz: expected a number >= 1 and <= 1e+06"},
      {"rate_hz=1e-9", "rate_hz: expected a number >= 1 and <= 1e+06"},
      {"duration_s=1e308", "duration_s: expected a number > 0 and <= 1e+06"},
      {"gravity=[0,0,1e308]", "gravity[2]: expected a number >= -1000 and <= 1000"},
      {"plant.payload={link: link2, mass: 1e308}", "plant.payload.mass: expected a number >= 0 and <= 1000"},
      {"plant.friction.viscous=1e308", "plant.friction.viscous: expected a number >= 0 and <= 10000"},
      {"plant.disturbance_torque=1e308", "plant.disturbance_torque: expected a number >= -10000 and <= 10000"},
      {"plant.initial_q=1e30", "plant.initial_q: expected a number >= -1000 and <= 1000"},
      {"trajectory.start_time_s=1e300", "trajectory.start_time_s: expected a number >= 0 and <= 1e+06"},
  };
  for (const auto& [set, message] : implausible) {
    const std::vector<std::string> errors = errorsOf(std::string(kMinimalPlanar2), {set});
    EXPECT_TRUE(anyStartsWith(errors, message)) << set << "\n" << joinedErrors(errors);
  }
}
