// Live operation in the cores (issue 14), deterministic: a prepared law change installed at a step boundary,
// the bumpless torque blend, the estimate carried over between schemes, the estimator idle under a scheme
// without an estimation law, and the checks of `rmc param set` / `rmc payload set` (no DDS, injected clock).
#include <gtest/gtest.h>

#include <cmath>

#include "core_test_support.hpp"
#include "rmc/core/controller_core.hpp"
#include "rmc/core/estimator_core.hpp"
#include "rmc/core/live_parameters.hpp"
#include "rmc/dynamics/gravity.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"

namespace {

using namespace rmc::core;
using namespace rmc::core::testing;
namespace ctl = rmc::control;

ControllerCoreConfig controllerConfig(const rmc::sim::Scenario& s) {
  ControllerCoreConfig c;
  c.model = &s.controller_model;
  c.scheme = s.scheme;
  c.gains = s.gains;
  c.initial_estimate = s.initial_estimate;
  c.robot = "panda";
  c.period_s = kPeriod;
  return c;
}

EstimatorCoreConfig estimatorConfig(const rmc::sim::Scenario& s) {
  EstimatorCoreConfig c;
  c.model = &s.controller_model;
  c.scheme = s.scheme;
  c.gains = s.gains;
  c.initial_estimate = s.initial_estimate;
  c.robot = "panda";
  c.period_s = kPeriod;
  c.input_timeout_ns = 1'000'000'000;
  return c;
}

ctl::ParameterValues defaults(const ctl::SchemeDefinition& scheme, const rmc::dynamics::Model& model) {
  std::vector<std::string> errors;
  ctl::ParameterValues v = ctl::resolveParameters(scheme.parameters, {}, model, "controller", errors);
  EXPECT_TRUE(errors.empty());
  return v;
}

Eigen::VectorXd tauOf(const tr::TorqueCommand& c) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(c.tau.size()));
  for (std::size_t i = 0; i < c.tau.size(); ++i) v[static_cast<Eigen::Index>(i)] = c.tau[i];
  return v;
}

struct LiveChange : ::testing::Test {
  rmc::sim::Scenario adaptive = scenario("panda_adaptive_slotine_li");
  tr::TorqueCommand command{};
  tr::Diagnostics diagnostics{};
  Eigen::VectorXd q = pandaHome();
  Eigen::VectorXd target = [] {
    Eigen::VectorXd t = pandaHome();
    t[1] += 0.05;
    t[3] -= 0.05;
    return t;
  }();

  // One real-time step of `core`: the bridge reports the torque the controller commanded last (tau_measured).
  Eigen::VectorXd step(ControllerCore& core, std::int64_t k, const Eigen::VectorXd& applied) {
    tr::JointState js = jointState(3, k, q);
    js.tau_measured.assign(applied);
    EXPECT_TRUE(core.onSetpoint(setpoint(3, k, target), 2, k * kMs).accepted());
    EXPECT_TRUE(core.onJointState(js, 1, k * kMs).accepted());
    EXPECT_TRUE(core.step(k * kMs, command, diagnostics));
    return tauOf(command);
  }
};

TEST_F(LiveChange, ASwitchTakesEffectAtItsStepAndTheTorqueDoesNotStep) {
  ControllerCore core(controllerConfig(adaptive));
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(7);
  for (std::int64_t k = 0; k < 10; ++k) applied = step(core, k, applied);
  const ctl::SchemeDefinition& pd_gravity = *ctl::findScheme("pd_gravity");
  std::string error;
  auto change = core.prepareChange(pd_gravity, defaults(pd_gravity, adaptive.controller_model), nullptr, 12, 41,
                                   "switched", error);
  ASSERT_TRUE(change) << error;
  ASSERT_TRUE(core.scheduleChange(std::move(change)));
  EXPECT_FALSE(core.scheduleChange(core.prepareChange(pd_gravity, defaults(pd_gravity, adaptive.controller_model),
                                                      nullptr, 12, 42, "again", error)))
      << "one change at a time";
  std::uint64_t tag = 0;
  std::int64_t at = -1;
  for (std::int64_t k = 10; k < 12; ++k) applied = step(core, k, applied);
  EXPECT_FALSE(core.takeApplied(tag, at)) << "not before its step";
  EXPECT_EQ(core.scheme().id, "adaptive_slotine_li");
  const Eigen::VectorXd before = applied;
  applied = step(core, 12, applied);
  ASSERT_TRUE(core.takeApplied(tag, at));
  EXPECT_EQ(tag, 41u);
  EXPECT_EQ(at, 12);
  EXPECT_EQ(core.scheme().id, "pd_gravity");
  // At the switch the torque is the last applied one (the offset is the whole difference)...
  EXPECT_LT((applied - before).cwiseAbs().maxCoeff(), 1e-9);
  // ... and then it moves towards the new law's in equal small steps, reaching it after blend_s (0.2 s).
  auto reference = pd_gravity.make_control_law(adaptive.controller_model, defaults(pd_gravity, adaptive.controller_model));
  ctl::Estimate none;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(7);
  const ctl::ControlInput input{0, 0.0, kPeriod, q, zero, target, zero, zero, none};
  ctl::ControlOutput out;
  out.tau = zero;
  reference->compute(input, out);
  const double offset = (before - out.tau).cwiseAbs().maxCoeff();
  ASSERT_GT(offset, 0.5) << "the two laws differ here, so the blend is visible";
  double largest_step = 0.0;
  for (std::int64_t k = 13; k < 13 + 200; ++k) {
    const Eigen::VectorXd next = step(core, k, applied);
    largest_step = std::max(largest_step, (next - applied).cwiseAbs().maxCoeff());
    applied = next;
  }
  EXPECT_LE(largest_step, offset / 200 * 1.0001);
  EXPECT_LT((applied - out.tau).cwiseAbs().maxCoeff(), 1e-9) << "after the blend: the new law's torque";
  EXPECT_EQ(core.blendStepsLeft(), 0);
}

TEST_F(LiveChange, BeforeTheFirstJointStateAChangeIsInstalledAtOnce) {
  ControllerCore core(controllerConfig(adaptive));
  const ctl::SchemeDefinition& pd = *ctl::findScheme("pd");
  std::string error;
  ASSERT_TRUE(core.scheduleChange(core.prepareChange(pd, defaults(pd, adaptive.controller_model), nullptr, 100, 7, "", error)));
  std::uint64_t tag = 0;
  std::int64_t at = 0;
  ASSERT_TRUE(core.takeApplied(tag, at));
  EXPECT_EQ(at, -1);
  EXPECT_EQ(core.scheme().id, "pd");
  EXPECT_FALSE(core.hasEstimator());
}

TEST_F(LiveChange, EstimatesOfThePreviousSchemeAreTakenWhileTheirSizesMatch) {
  ControllerCore core(controllerConfig(adaptive));
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(7);
  for (std::int64_t k = 0; k < 3; ++k) applied = step(core, k, applied);
  const ctl::SchemeDefinition& act = *ctl::findScheme("adaptive_computed_torque");
  std::string error;
  ASSERT_TRUE(core.scheduleChange(core.prepareChange(act, defaults(act, adaptive.controller_model), nullptr, 3, 1, "", error)));
  applied = step(core, 3, applied);
  tr::Estimate e{};
  e.robot.assign("panda");
  e.session = 3;
  e.step = 3;
  e.scheme.assign("adaptive_slotine_li");
  e.phi_hat.assign(rmc::dynamics::modelParameters(adaptive.controller_model));
  EXPECT_TRUE(core.onEstimate(e, 5, 3 * kMs).accepted()) << "same phi_hat: carried over";
  e.scheme.assign("dob");
  EXPECT_FALSE(core.onEstimate(e, 5, 3 * kMs).accepted()) << "neither the running nor the previous scheme";
}

TEST_F(LiveChange, TheEstimatorCarriesPhiHatOverAndIdlesWithoutAnEstimationLaw) {
  EstimatorCore core(estimatorConfig(adaptive));
  tr::Estimate out{};
  auto feed = [&](std::int64_t k) {
    tr::JointState js = jointState(3, k, q);
    EXPECT_TRUE(core.onSetpoint(setpoint(3, k, target), 2, k * kMs).accepted());
    EXPECT_TRUE(core.onJointState(js, 1, k * kMs).accepted());
    return core.step(k * kMs, out);
  };
  for (std::int64_t k = 0; k < 50; ++k) ASSERT_TRUE(feed(k));
  const Eigen::VectorXd adapted = core.estimate().phi_hat;
  Eigen::VectorXd initial;
  {
    auto law = adaptive.scheme->make_estimation_law(adaptive.controller_model, adaptive.gains);
    ctl::Estimate e;
    law->initialize(adaptive.initial_estimate, e);
    initial = e.phi_hat;
  }
  ASSERT_GT((adapted - initial).norm(), 0.0) << "the estimate moved away from its initial value";
  const ctl::SchemeDefinition& act = *ctl::findScheme("adaptive_computed_torque");
  std::string error;
  ASSERT_TRUE(core.scheduleChange(core.prepareChange(act, defaults(act, adaptive.controller_model), nullptr, 50, 9, error)));
  ASSERT_TRUE(feed(50));
  std::uint64_t tag = 0;
  std::int64_t at = -1;
  ASSERT_TRUE(core.takeApplied(tag, at));
  EXPECT_EQ(at, 50);
  EXPECT_EQ(out.scheme.view(), "adaptive_computed_torque");
  Eigen::VectorXd published(static_cast<Eigen::Index>(out.phi_hat.size()));
  for (std::size_t i = 0; i < out.phi_hat.size(); ++i) published[static_cast<Eigen::Index>(i)] = out.phi_hat[i];
  EXPECT_LT((published - adapted).norm(), (published - initial).norm()) << "continued from the adapted estimate";

  const ctl::SchemeDefinition& pd_gravity = *ctl::findScheme("pd_gravity");
  ASSERT_TRUE(core.scheduleChange(core.prepareChange(pd_gravity, defaults(pd_gravity, adaptive.controller_model), nullptr, 52, 10, error)));
  ASSERT_TRUE(feed(51));
  EXPECT_FALSE(feed(52)) << "idle: nothing to publish";
  EXPECT_TRUE(core.idle());
  EXPECT_EQ(core.lastStep(), 52) << "the steps still count (the lockstep end)";
  EXPECT_NE(core.detail().view().find("idle"), std::string::npos) << core.detail().c_str();
}

TEST(LiveParameters, ASetOutOfRangeIsRefusedNamingTheKeyTheJointAndTheRange) {
  const rmc::sim::Scenario s = scenario("panda_computed_torque");
  ctl::RawParameter raw;
  std::string error;
  ASSERT_TRUE(parseParameterValue("controller.kv", "[50,50,50,-50,5,5,1.5]", raw, error)) << error;
  std::vector<std::string> errors;
  EXPECT_FALSE(applyChanges(*s.scheme, s.gains, {{"kv", raw}}, s.controller_model, errors));
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("controller.kv[3] (joint panda_joint4)"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("expected > 0"), std::string::npos) << errors[0];

  errors.clear();
  ASSERT_TRUE(parseParameterValue("controller.kv", "[1,2,3]", raw, error));
  EXPECT_FALSE(applyChanges(*s.scheme, s.gains, {{"kv", raw}}, s.controller_model, errors));
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors[0].find("has 3 values, expected 1 or 7"), std::string::npos) << errors[0];

  errors.clear();
  ASSERT_TRUE(parseParameterValue("controller.kv", ".nan", raw, error));
  EXPECT_FALSE(applyChanges(*s.scheme, s.gains, {{"kv", raw}}, s.controller_model, errors));

  errors.clear();
  ASSERT_TRUE(parseParameterValue("controller.kv", "[50,50,50,50,5,5,1.5]", raw, error));
  const auto values = applyChanges(*s.scheme, s.gains, {{"kv", raw}}, s.controller_model, errors);
  ASSERT_TRUE(values) << errors[0];
  EXPECT_EQ(formatParameter(*values, *s.scheme->parameters.find("kv")), "[50,50,50,50,5,5,1.5]");
  EXPECT_EQ(formatParameter(*values, *s.scheme->parameters.find("kp")),
            formatParameter(s.gains, *s.scheme->parameters.find("kp")))
      << "the other parameters keep their values";

  EXPECT_FALSE(parseParameterValue("controller.kv", "[1, x]", raw, error));
  EXPECT_NE(error.find("controller.kv[1]: expected a number, got 'x'"), std::string::npos) << error;
  EXPECT_FALSE(parseParameterValue("controller.kv", "", raw, error));
}

TEST(LiveParameters, AssignmentsAndPayloadsAreParsedAndChecked) {
  std::vector<std::string> errors;
  const auto sets = parseAssignments("kp=[1,2];controller.kv=3;lambda = 4", errors);
  EXPECT_TRUE(errors.empty());
  ASSERT_EQ(sets.size(), 3u);
  EXPECT_EQ(sets.at("kp").numbers.size(), 2u);
  EXPECT_EQ(sets.at("kv").numbers[0], 3.0);
  parseAssignments("kp", errors);
  EXPECT_EQ(errors.size(), 1u);

  Payload p;
  std::string error;
  ASSERT_TRUE(parsePayload("panda_link8", "2;0,0,0.05", p, error)) << error;
  EXPECT_EQ(p.mass, 2.0);
  EXPECT_EQ(p.com.z(), 0.05);
  EXPECT_FALSE(parsePayload("panda_link8", "-1;0,0,0", p, error));
  EXPECT_NE(error.find("expected a number >= 0"), std::string::npos) << error;
  EXPECT_FALSE(parsePayload("panda_link8", "1;0,0", p, error));
  EXPECT_NE(error.find("expected 3 numbers"), std::string::npos) << error;
  EXPECT_FALSE(parsePayload("panda_link8", "1;0,0,0;1,0,0,-1,0,1", p, error));
  EXPECT_NE(error.find("positive semi-definite"), std::string::npos) << error;

  const rmc::sim::Scenario s = scenario("panda_computed_torque");
  rmc::dynamics::Model with;
  ASSERT_TRUE(parsePayload("nosuch_link", "2;0,0,0", p, error));
  EXPECT_FALSE(modelWithPayload(s.controller_model, p, with, error));
  EXPECT_NE(error.find("unknown link \"nosuch_link\" (moving links: "), std::string::npos) << error;
  ASSERT_TRUE(parsePayload("panda_link8", "2;0,0,0", p, error));
  ASSERT_TRUE(modelWithPayload(s.controller_model, p, with, error)) << error;
  rmc::dynamics::Data d0(s.controller_model), d1(with);
  const Eigen::VectorXd g0 = rmc::dynamics::computeGravity(s.controller_model, d0, pandaHome());
  const Eigen::VectorXd g1 = rmc::dynamics::computeGravity(with, d1, pandaHome());
  EXPECT_GT((g1 - g0).cwiseAbs().maxCoeff(), 1.0) << "2 kg at the flange changes the gravity torque";
}

TEST_F(LiveChange, APayloadChangesTheControllersModel) {
  const rmc::sim::Scenario pdg = scenario("panda_pd_gravity");
  ControllerCore core(controllerConfig(pdg));
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(7);
  for (std::int64_t k = 0; k < 5; ++k) applied = step(core, k, applied);
  Payload p;
  std::string error;
  ASSERT_TRUE(parsePayload("panda_link8", "2;0,0,0.05", p, error));
  auto with = std::make_shared<rmc::dynamics::Model>();
  ASSERT_TRUE(modelWithPayload(pdg.controller_model, p, *with, error));
  ASSERT_TRUE(core.scheduleChange(core.prepareChange(core.scheme(), core.gains(), with, 5, 1, "payload", error)));
  const Eigen::VectorXd before = applied;
  for (std::int64_t k = 5; k < 5 + 250; ++k) applied = step(core, k, applied);
  rmc::dynamics::Data d0(pdg.controller_model), d1(*with);
  const Eigen::VectorXd expected = rmc::dynamics::computeGravity(*with, d1, q) - rmc::dynamics::computeGravity(pdg.controller_model, d0, q);
  EXPECT_LT(((applied - before) - expected).cwiseAbs().maxCoeff(), 1e-9)
      << "pd_gravity now compensates the payload's gravity too";
  EXPECT_EQ(core.model().dof(), 7);
}

}  // namespace
