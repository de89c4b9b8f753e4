// Closed-loop tests of the adaptive schemes (doc §4.8-§4.10): a payload unknown to the controller's model is
// learnt (tracking error -> 0 where the non-adaptive computed torque keeps an error), the Lyapunov functions
// (53), (64), (74) do not increase and satisfy their energy balance, and Y phi_hat approaches Y phi_true.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "rmc/control/parameters.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/crba.hpp"
#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/dynamics/model_edit.hpp"
#include "rmc/dynamics/regressor.hpp"
#include "rmc/dynamics/rnea.hpp"
#include "rmc/dynamics/urdf_model_builder.hpp"
#include "rmc/sim/closed_loop.hpp"
#include "rmc/sim/plant.hpp"

namespace {

using rmc::control::ControlLaw;
using rmc::control::EstimationLaw;
using rmc::control::ParameterValues;
using rmc::control::RawParameter;
using rmc::dynamics::Model;
using rmc::sim::RunRecord;

Model loadRobot(const std::string& name) {
  return rmc::dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/" + name +
                                               ".urdf");
}

// The plant's model: the nominal model plus a payload (point-like box) rigidly attached to `frame`.
Model withPayload(const Model& nominal, const std::string& frame, double mass, const Eigen::Vector3d& com) {
  Model plant_model = nominal;
  const int index = plant_model.frameIndex(frame);
  EXPECT_GE(index, 0) << frame;
  rmc::dynamics::addInertiaToFrame(plant_model, index, mass, com, 1e-3 * mass * Eigen::Matrix3d::Identity());
  return plant_model;
}

RawParameter number(double value) {
  RawParameter raw;
  raw.numbers = {value};
  return raw;
}
RawParameter word(const std::string& text) {
  RawParameter raw;
  raw.text = text;
  raw.is_text = true;
  return raw;
}

struct Scheme {
  ParameterValues values;
  std::unique_ptr<ControlLaw> law;
  std::unique_ptr<EstimationLaw> estimator;
};

Scheme makeScheme(const std::string& id,
                  const Model& model,
                  const std::map<std::string, RawParameter>& given) {
  const rmc::control::SchemeDefinition* definition = rmc::control::findScheme(id);
  EXPECT_NE(definition, nullptr) << id;
  std::vector<std::string> errors;
  Scheme scheme;
  scheme.values = rmc::control::resolveParameters(definition->parameters, given, model, id, errors);
  for (const std::string& error : errors) ADD_FAILURE() << error;
  scheme.law = definition->make_control_law(model, scheme.values);
  scheme.estimator = definition->make_estimation_law(model, scheme.values);
  return scheme;
}

// A persistently exciting multi-sine per joint around q0: three incommensurate frequencies per joint.
struct MultiSine {
  Eigen::VectorXd q0;
  double amplitude = 0.2;  // [rad] per component
  double base_hz = 0.25;
  void operator()(double t, Eigen::VectorXd& q, Eigen::VectorXd& qd, Eigen::VectorXd& qdd) const {
    const Eigen::Index n = q0.size();
    q = q0;
    qd.setZero(n);
    qdd.setZero(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (int m = 0; m < 3; ++m) {
        const double w = 2.0 * M_PI * base_hz * (1.0 + 0.37 * static_cast<double>(i) + 1.13 * m);
        const double phase = 0.7 * static_cast<double>(i) + 1.9 * m;
        const double a = amplitude / (1.0 + m);
        q[i] += a * std::sin(w * t + phase);
        qd[i] += a * w * std::cos(w * t + phase);
        qdd[i] -= a * w * w * std::sin(w * t + phase);
      }
    }
  }
};

// The non-adaptive comparison: computed torque on the nominal model, tau = rnea(q, qd, qdd_d + kv ed + kp e).
class NominalComputedTorque final : public ControlLaw {
 public:
  NominalComputedTorque(const Model& model, double kp, double kv)
      : model_(model), data_(model), kp_(kp), kv_(kv), a_(Eigen::VectorXd::Zero(model.dof())) {}
  void reset(const Eigen::VectorXd&) override {}
  void compute(const rmc::control::ControlInput& in, rmc::control::ControlOutput& out) override {
    a_ = in.qdd_d + kv_ * (in.qd_d - in.qd) + kp_ * (in.q_d - in.q);
    out.tau = rmc::dynamics::rnea(model_, data_, in.q, in.qd, a_);
    out.saturated = rmc::control::clipTorque(out.tau, rmc::control::effortLimitsOr(model_, 100.0));
  }

 private:
  Model model_;
  rmc::dynamics::Data data_;
  double kp_, kv_;
  Eigen::VectorXd a_;
};

// RMS of |e| over the records with t in [t0, t1).
double rmsError(const RunRecord& run, double t0, double t1) {
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < run.size(); ++k) {
    if (run.t[k] < t0 || run.t[k] >= t1) continue;
    sum += (run.q_d[k] - run.q[k]).squaredNorm();
    ++count;
  }
  return std::sqrt(sum / std::max(count, 1));
}

// Mean over [t0, t1) of |Y_d (phi_hat - phi_true)| / |Y_d phi_true|, Y_d = Y(q_d, qd_d, qd_d, qdd_d): the
// feed-forward torque error of the estimated model along the desired trajectory.
double predictionError(
    const Model& model, const RunRecord& run, const Eigen::VectorXd& phi_true, double t0, double t1) {
  rmc::dynamics::Data data(model);
  double sum = 0.0;
  int count = 0;
  for (std::size_t k = 0; k < run.size(); k += 10) {
    if (run.t[k] < t0 || run.t[k] >= t1) continue;
    const Eigen::MatrixXd& y =
        rmc::dynamics::computeRegressor(model, data, run.q_d[k], run.qd_d[k], run.qd_d[k], run.qdd_d[k]);
    sum += (y * (run.phi_hat[k] - phi_true)).norm() / (y * phi_true).norm();
    ++count;
  }
  return sum / std::max(count, 1);
}

int saturatedSteps(const RunRecord& run) {
  int count = 0;
  for (int s : run.saturated) count += s;
  return count;
}

// Panda with a 2 kg payload 8 cm beyond the hand flange: the nominal controller model does not know it.
struct PandaPayload {
  Model nominal = loadRobot("panda");
  Model truth = withPayload(nominal, "panda_hand", 2.0, Eigen::Vector3d(0.0, 0.0, 0.08));
  Eigen::VectorXd phi_true = rmc::dynamics::modelParameters(truth);
  MultiSine reference;
  PandaPayload() {
    reference.q0.resize(7);
    reference.q0 << 0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4;
    reference.amplitude = 0.15;
  }
  RunRecord run(ControlLaw& law,
                EstimationLaw* estimator,
                double duration,
                rmc::control::InitialEstimate initial = rmc::control::InitialEstimate::kNominal) {
    rmc::sim::Plant plant(truth, {});
    Eigen::VectorXd q, qd, qdd;
    reference(0.0, q, qd, qdd);
    plant.reset(q, qd);
    rmc::sim::ClosedLoopOptions options;
    options.duration_s = duration;
    options.initial_estimate = initial;
    return rmc::sim::runClosedLoop(plant, law, estimator, reference, options, phi_true);
  }
};

// Planar2 with a 0.1 kg payload 20 cm out along link2 (a third of the link's mass), unknown to the model.
struct Planar2Payload {
  Model nominal = loadRobot("planar2");
  Model truth = withPayload(nominal, "link2", 0.1, Eigen::Vector3d(0.0, 0.0, 0.2));
  Eigen::VectorXd phi_true = rmc::dynamics::modelParameters(truth);
  MultiSine reference;
  Planar2Payload() {
    reference.q0 = Eigen::Vector2d(0.3, -0.5);
    reference.amplitude = 0.3;
  }
  // Starts 0.05 rad off the reference on both joints, so that V(0) has an error part.
  RunRecord run(ControlLaw& law, EstimationLaw* estimator, double duration) {
    rmc::sim::Plant plant(truth, {});
    Eigen::VectorXd q, qd, qdd;
    reference(0.0, q, qd, qdd);
    plant.reset(q + Eigen::Vector2d(0.05, -0.05), qd);
    rmc::sim::ClosedLoopOptions options;
    options.duration_s = duration;
    return rmc::sim::runClosedLoop(plant, law, estimator, reference, options, phi_true);
  }
};

// D_k of V' = -D (doc §1.6), recomputed from the record: E^T Q E for Craig's (56), r^T K_v r for (65) and
// (75). For adaptive_passivity r contains the K(s) states, which the test re-integrates with the
// discretisation of doc §4.10 (z_I <- z_I + T e, z_f <- e^{-aT} z_f + (1 - e^{-aT})/a e).
std::vector<double> dissipation(const std::string& id,
                                const ParameterValues& values,
                                const RunRecord& run,
                                double dt) {
  std::vector<double> d(run.size());
  const Eigen::Index n = run.q[0].size();
  Eigen::VectorXd z_integral = Eigen::VectorXd::Zero(n), z_filter = Eigen::VectorXd::Zero(n);
  for (std::size_t k = 0; k < run.size(); ++k) {
    const Eigen::VectorXd e = run.q_d[k] - run.q[k];
    const Eigen::VectorXd ed = run.qd_d[k] - run.qd[k];
    if (id == "adaptive_computed_torque") {
      const Eigen::VectorXd& kp = values.vector("kp");
      const Eigen::VectorXd& kv = values.vector("kv");
      const Eigen::VectorXd psi = kp.cwiseQuotient(kv);  // craig_psi default
      d[k] = (2.0 * kp.cwiseProduct(psi).cwiseProduct(e.cwiseAbs2()) +
              2.0 * (kv - psi).cwiseProduct(ed.cwiseAbs2()))
                 .sum();
      continue;
    }
    Eigen::VectorXd r = ed + values.vector("lambda").cwiseProduct(e);
    if (id == "adaptive_passivity") {
      const Eigen::VectorXd& a = values.vector("k_filter_pole");
      r += values.vector("k_integral").cwiseProduct(z_integral) +
           values.vector("k_filter").cwiseProduct(z_filter);
      z_integral += dt * e;
      for (Eigen::Index i = 0; i < n; ++i) {
        const double decay = std::exp(-a[i] * dt);
        z_filter[i] = decay * z_filter[i] + (1.0 - decay) / a[i] * e[i];
      }
    }
    d[k] = r.dot(values.vector("kv").cwiseProduct(r));
  }
  return d;
}

struct LyapunovCheck {
  double v0 = 0.0, v_end = 0.0;
  double max_step_increase = 0.0;  // max_k V_{k+1} - V_k
  double max_balance_error = 0.0;  // max_k |V_k - V_0 + T sum_{j<k} D_j| (trapezoid)
  double dissipated = 0.0;         // T sum D over the run
};

LyapunovCheck checkLyapunov(const RunRecord& run, const std::vector<double>& d, double dt) {
  LyapunovCheck check;
  check.v0 = run.lyapunov.front();
  check.v_end = run.lyapunov.back();
  double integral = 0.0;
  for (std::size_t k = 1; k < run.size(); ++k) {
    check.max_step_increase = std::max(check.max_step_increase, run.lyapunov[k] - run.lyapunov[k - 1]);
    integral += 0.5 * dt * (d[k - 1] + d[k]);
    check.max_balance_error =
        std::max(check.max_balance_error, std::abs(run.lyapunov[k] - check.v0 + integral));
  }
  check.dissipated = integral;
  return check;
}

void expectAllFinite(const RunRecord& run) {
  for (std::size_t k = 0; k < run.size(); ++k) {
    ASSERT_TRUE(run.tau[k].allFinite()) << "step " << k;
    ASSERT_TRUE(run.phi_hat[k].allFinite()) << "step " << k;
    ASSERT_TRUE(run.q[k].allFinite()) << "step " << k;
  }
}

// The chapter's claim for all three: with an unknown payload the adaptive law drives the tracking error
// towards zero on a persistently exciting trajectory, where the fixed nominal computed torque keeps an error;
// and the estimated model's torque Y phi_hat approaches Y phi_true.
TEST(AdaptiveSchemes, PandaLearnsAnUnknownPayloadWhereComputedTorqueKeepsAnError) {
  PandaPayload panda;
  constexpr double kDuration = 8.0;
  NominalComputedTorque computed_torque(panda.nominal, 100.0, 20.0);
  const RunRecord reference_run = panda.run(computed_torque, nullptr, kDuration);
  const double ct_error = rmsError(reference_run, kDuration - 2.0, kDuration);
  EXPECT_GT(ct_error, 0.1) << "the payload must matter for the non-adaptive law";  // measured 0.19 rad

  struct Case {
    std::string id;
    std::map<std::string, RawParameter> given;
    double max_ratio_to_computed_torque;  // final RMS error / computed torque's
  };
  const std::vector<Case> cases{
      {"adaptive_slotine_li", {}, 0.1},
      {"adaptive_passivity", {{"k_integral", number(5.0)}}, 0.1},
      // Craig (default: qdd from the central difference of qd). The projection box must contain the true phi
      // for the proof to hold: the 2 kg payload on a 1.5 kg last body needs +-200 % instead of the default
      // +-50 %. Without any box the wrist inertias drift until M_hat hits the mu_min floor and the loop
      // bursts.
      {"adaptive_computed_torque", {{"phi_box_fraction", number(2.0)}}, 0.25},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.id);
    Scheme scheme = makeScheme(c.id, panda.nominal, c.given);
    const RunRecord run = panda.run(*scheme.law, scheme.estimator.get(), kDuration);
    expectAllFinite(run);
    const double first_error = rmsError(run, 0.0, 2.0);
    const double final_error = rmsError(run, kDuration - 2.0, kDuration);
    const double first_prediction = predictionError(panda.nominal, run, panda.phi_true, 0.2, 1.2);
    const double final_prediction =
        predictionError(panda.nominal, run, panda.phi_true, kDuration - 1.0, kDuration);
    std::printf(
        "[%s] rms |e| first 2 s %.3g, last 2 s %.3g (computed torque %.3g); |Y(phi_hat - phi)|/|Y phi| "
        "%.3g -> %.3g; %d clipped steps\n",
        c.id.c_str(), first_error, final_error, ct_error, first_prediction, final_prediction,
        saturatedSteps(run));
    EXPECT_LT(final_error, c.max_ratio_to_computed_torque * ct_error);
    EXPECT_LT(final_error, 0.6 * first_error) << "the tracking error must keep falling";
    EXPECT_LT(final_prediction, 0.5 * first_prediction) << "Y phi_hat must approach Y phi_true";
  }
}

// (64): V = 1/2 r^T M r + 1/2 phi_tilde^T Gamma^-1 phi_tilde with V' = -r^T K_v r, on planar2 (no clipping,
// exact rigid plant; the projection is off so it cannot break the identity).
TEST(AdaptiveSchemes, SlotineLiLyapunovFunctionDecreasesWithItsEnergyBalance) {
  Planar2Payload planar2;
  Scheme scheme = makeScheme("adaptive_slotine_li", planar2.nominal, {});
  const RunRecord run = planar2.run(*scheme.law, scheme.estimator.get(), 4.0);
  ASSERT_EQ(saturatedSteps(run), 0);
  const LyapunovCheck check =
      checkLyapunov(run, dissipation("adaptive_slotine_li", scheme.values, run, 1e-3), 1e-3);
  std::printf(
      "[slotine_li planar2] V0 %.4g Vend %.4g, T sum D %.4g, max step increase %.3g, max balance error "
      "%.3g\n",
      check.v0, check.v_end, check.dissipated, check.max_step_increase, check.max_balance_error);
  EXPECT_LE(check.max_step_increase, 1e-6 * check.v0);
  EXPECT_LE(check.max_balance_error, 5e-3 * check.v0);
  EXPECT_GT(check.dissipated, 0.1 * (check.v0 - check.v_end)) << "V must actually dissipate";
  EXPECT_LT(rmsError(run, 3.0, 4.0), 0.5 * rmsError(run, 0.0, 1.0));
}

// (74) in closed form with integral action inside r and a proportional adaptation part: V' = -r^T K_v r.
TEST(AdaptiveSchemes, PassivityLyapunovFunctionWithIntegralFilterAndProportionalPart) {
  Planar2Payload planar2;
  const std::map<std::string, RawParameter> given{
      {"k_integral", number(20.0)}, {"k_filter", number(10.0)}, {"gamma_p", number(0.01)}};
  Scheme scheme = makeScheme("adaptive_passivity", planar2.nominal, given);
  const RunRecord run = planar2.run(*scheme.law, scheme.estimator.get(), 4.0);
  ASSERT_EQ(saturatedSteps(run), 0);
  const LyapunovCheck check =
      checkLyapunov(run, dissipation("adaptive_passivity", scheme.values, run, 1e-3), 1e-3);
  std::printf(
      "[passivity planar2] V0 %.4g Vend %.4g, T sum D %.4g, max step increase %.3g, max balance error %.3g\n",
      check.v0, check.v_end, check.dissipated, check.max_step_increase, check.max_balance_error);
  EXPECT_LE(check.max_step_increase, 1e-6 * check.v0);
  EXPECT_LE(check.max_balance_error, 5e-3 * check.v0);
  EXPECT_LT(rmsError(run, 3.0, 4.0), 0.5 * rmsError(run, 0.0, 1.0));
}

// (53)/(56): V = E^T P E + phi_tilde^T Gamma^-1 phi_tilde with V' = -E^T Q E, on panda with the payload. A
// small Gamma keeps M_hat far from the mu_min floor (no fallback), the box is off and nothing clips.
TEST(AdaptiveSchemes, CraigLyapunovFunctionDecreasesWithItsEnergyBalance) {
  PandaPayload panda;
  const std::map<std::string, RawParameter> given{{"phi_box", word("none")}, {"gamma", number(0.01)}};
  Scheme scheme = makeScheme("adaptive_computed_torque", panda.nominal, given);
  const RunRecord run = panda.run(*scheme.law, scheme.estimator.get(), 4.0);
  ASSERT_EQ(saturatedSteps(run), 0);
  const LyapunovCheck check =
      checkLyapunov(run, dissipation("adaptive_computed_torque", scheme.values, run, 1e-3), 1e-3);
  std::printf(
      "[craig panda] V0 %.4g Vend %.4g, T sum D %.4g, max step increase %.3g, max balance error %.3g\n",
      check.v0, check.v_end, check.dissipated, check.max_step_increase, check.max_balance_error);
  EXPECT_LE(check.max_step_increase, 1e-6 * check.v0);
  EXPECT_LE(check.max_balance_error, 5e-3 * check.v0);
  EXPECT_GT(check.dissipated, 0.5 * (check.v0 - check.v_end));
}

// Doc §4.10 MUST: with k_integral = k_filter = gamma_p = 0, adaptive_passivity's torque is
// adaptive_slotine_li's.
TEST(AdaptiveSchemes, PassivityPresetReproducesSlotineLi) {
  const Model panda = loadRobot("panda");
  Scheme slotine_li = makeScheme("adaptive_slotine_li", panda, {});
  Scheme passivity = makeScheme("adaptive_passivity", panda, {});
  rmc::control::Estimate estimate;
  estimate.phi_hat = rmc::dynamics::modelParameters(panda) + 0.1 * Eigen::VectorXd::Random(70);
  rmc::control::ControlOutput out_slotine_li, out_passivity;
  out_slotine_li.tau = Eigen::VectorXd::Zero(7);
  out_passivity.tau = Eigen::VectorXd::Zero(7);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = Eigen::VectorXd::Random(7), qd = Eigen::VectorXd::Random(7);
    const Eigen::VectorXd q_d = q + 0.1 * Eigen::VectorXd::Random(7), qd_d = Eigen::VectorXd::Random(7);
    const Eigen::VectorXd qdd_d = Eigen::VectorXd::Random(7);
    const rmc::control::ControlInput input{trial, 1e-3 * trial, 1e-3, q, qd, q_d, qd_d, qdd_d, estimate};
    slotine_li.law->compute(input, out_slotine_li);
    passivity.law->compute(input, out_passivity);
    EXPECT_LE((out_slotine_li.tau - out_passivity.tau).norm(), 1e-12 * out_slotine_li.tau.norm());
  }
}

// From the zero initial estimate the laws stay well-defined: Slotine-Li needs no M_hat^-1 and learns the arm
// from scratch; Craig's estimator keeps M_hat >= mu_min I (its estimates are pulled towards the nominal until
// they are).
TEST(AdaptiveSchemes, ZeroInitialEstimateStaysWellDefined) {
  Planar2Payload planar2;
  {
    // From zero the whole arm (gravity included) must be learnt: Gamma 100x the planar2 default.
    Scheme scheme = makeScheme("adaptive_slotine_li", planar2.nominal, {{"gamma", number(10.0)}});
    rmc::sim::Plant plant(planar2.truth, {});
    Eigen::VectorXd q, qd, qdd;
    planar2.reference(0.0, q, qd, qdd);
    plant.reset(q, qd);
    rmc::sim::ClosedLoopOptions options;
    options.duration_s = 6.0;
    options.initial_estimate = rmc::control::InitialEstimate::kZero;
    const RunRecord run =
        rmc::sim::runClosedLoop(plant, *scheme.law, scheme.estimator.get(), planar2.reference, options, {});
    expectAllFinite(run);
    EXPECT_EQ(run.phi_hat.front().size(), 20);
    const double first = rmsError(run, 0.0, 1.0), last = rmsError(run, 5.0, 6.0);
    std::printf("[slotine_li from zero] rms |e| first s %.3g, last s %.3g\n", first, last);
    EXPECT_LT(last, 0.5 * first);
  }
  {
    PandaPayload panda;
    Scheme scheme = makeScheme("adaptive_computed_torque", panda.nominal, {});
    const RunRecord run =
        panda.run(*scheme.law, scheme.estimator.get(), 2.0, rmc::control::InitialEstimate::kZero);
    expectAllFinite(run);
    EXPECT_TRUE(run.phi_hat.front().isZero() == false) << "the first update must leave the zero estimate";
    Model at_estimate = panda.nominal;
    rmc::dynamics::Data data(at_estimate);
    const double mu_min = scheme.values.scalar("min_mass_eig");
    for (std::size_t k = 1; k < run.size(); k += 50) {
      rmc::dynamics::setModelParameters(at_estimate, run.phi_hat[k]);
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(rmc::dynamics::crba(at_estimate, data, run.q[k]));
      ASSERT_GT(eigen.eigenvalues()[0], 0.5 * mu_min) << "step " << k;
    }
    std::printf("[craig from zero] rms |e| last 0.5 s %.3g\n", rmsError(run, 1.5, 2.0));
  }
}

// The defaults (gains from the model, Gamma of doc §2.2 and Craig's per-body cap) track on every robot
// of config/robots: exact model, 0.05 rad initial error on every joint, a slow multi-sine.
TEST(AdaptiveSchemes, DefaultsTrackOnEveryRobot) {
  for (const std::string robot : {"panda", "puma560", "planar2", "ur5", "iiwa14"}) {
    const Model model = loadRobot(robot);
    const int n = model.dof();
    MultiSine reference;
    reference.q0 = Eigen::VectorXd::Constant(n, 0.3);
    reference.amplitude = 0.1;
    for (const std::string id : {"adaptive_computed_torque", "adaptive_slotine_li", "adaptive_passivity"}) {
      SCOPED_TRACE(robot + " " + id);
      Scheme scheme = makeScheme(id, model, {});
      rmc::sim::Plant plant(model, {});
      Eigen::VectorXd q, qd, qdd;
      reference(0.0, q, qd, qdd);
      plant.reset(q + Eigen::VectorXd::Constant(n, 0.05), qd);
      rmc::sim::ClosedLoopOptions options;
      options.duration_s = 2.0;
      const RunRecord run =
          rmc::sim::runClosedLoop(plant, *scheme.law, scheme.estimator.get(), reference, options, {});
      expectAllFinite(run);
      const double initial = (run.q_d.front() - run.q.front()).norm();
      const double final_error = rmsError(run, 1.5, 2.0);
      std::printf("[defaults %s %s] |e(0)| %.3g, rms |e| last 0.5 s %.3g, %d clipped steps\n", robot.c_str(),
                  id.c_str(), initial, final_error, saturatedSteps(run));
      EXPECT_LT(final_error, 0.1 * initial);
    }
  }
}

TEST(AdaptiveSchemes, CraigRejectsPsiOutsideZeroToKv) {
  const Model planar2 = loadRobot("planar2");
  const rmc::control::SchemeDefinition* craig = rmc::control::findScheme("adaptive_computed_torque");
  ASSERT_NE(craig, nullptr);
  std::vector<std::string> errors;
  const ParameterValues values = rmc::control::resolveParameters(
      craig->parameters, {{"kv", number(20.0)}, {"craig_psi", number(25.0)}}, planar2, "controller", errors);
  ASSERT_TRUE(errors.empty());
  EXPECT_THROW(craig->make_control_law(planar2, values), std::invalid_argument);
}

// Nothing non-finite leaves a law or an estimator, whatever the input.
// A non-finite measurement makes the law's output non-finite (a fault the controller turns into a stop, issue 10),
// never a made-up zero torque under which the arm would fall; the estimate stays finite (the update is skipped).
TEST(AdaptiveSchemes, NonFiniteInputsGiveAFaultNotAMadeUpTorqueAndFiniteEstimates) {
  const Model planar2 = loadRobot("planar2");
  for (const std::string id : {"adaptive_computed_torque", "adaptive_slotine_li", "adaptive_passivity"}) {
    SCOPED_TRACE(id);
    Scheme scheme = makeScheme(id, planar2, {});
    rmc::control::Estimate estimate;
    scheme.estimator->initialize(rmc::control::InitialEstimate::kNominal, estimate);
    const Eigen::VectorXd good = Eigen::VectorXd::Zero(2);
    const Eigen::VectorXd bad = Eigen::VectorXd::Constant(2, std::nan(""));
    rmc::control::ControlOutput output;
    output.tau = Eigen::VectorXd::Zero(2);
    for (int k = 0; k < 5; ++k) {
      const rmc::control::ControlInput input{k, 1e-3 * k, 1e-3, bad, good, good, good, good, estimate};
      scheme.law->compute(input, output);
      EXPECT_FALSE(output.tau.allFinite()) << "a non-finite q must not become a finite (zero) torque";
      const rmc::control::EstimationInput estimation{k, 1e-3 * k, 1e-3, bad, bad, good, good, good, good};
      scheme.estimator->update(estimation, estimate);
      EXPECT_TRUE(estimate.phi_hat.allFinite());
    }
  }
}

}  // namespace
