// Every registered scheme: control step, estimation step and Lyapunov function do not touch the heap after
// construction (every malloc of the process is counted, operator new and Eigen's aligned_malloc alike).
#include <gtest/gtest.h>


#include "rmc/control/scheme.hpp"
#include "rmc/dynamics.hpp"
#include "rmc/sim/trajectory.hpp"

#include "allocation_counter.hpp"

namespace {

using namespace rmc;

TEST(ControlNoAllocation, CounterIsLive) {
  const long before = rmc::test::heapAllocations();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(50);
  EXPECT_GT(rmc::test::heapAllocations() - before, 0);
  EXPECT_EQ(v.size(), 50);
}

TEST(ControlNoAllocation, EverySchemeOnPandaAndPlanar2) {
  ASSERT_FALSE(control::schemes().empty());
  for (const char* robot : {"panda", "planar2"}) {
    const dynamics::Model model =
        dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/" + robot + ".urdf");
    dynamics::Model truth = model;
    dynamics::Data truth_data(truth);
    const Eigen::VectorXd phi_true = dynamics::modelParameters(truth);
    const int n = model.dof();
    for (const control::SchemeDefinition& scheme : control::schemes()) {
      std::vector<std::string> errors;
      const control::ParameterValues values = control::resolveParameters(scheme.parameters, {}, model, "controller", errors);
      ASSERT_TRUE(errors.empty()) << scheme.id << ": " << errors.front();
      auto law = scheme.make_control_law(model, values);
      auto estimator = scheme.make_estimation_law ? scheme.make_estimation_law(model, values) : nullptr;
      control::Estimate estimate;
      if (estimator) estimator->initialize(control::InitialEstimate::kNominal, estimate);
      Eigen::VectorXd q = Eigen::VectorXd::Constant(n, 0.3), qd = Eigen::VectorXd::Constant(n, 0.1);
      Eigen::VectorXd q_d = Eigen::VectorXd::Constant(n, 0.35), qd_d = Eigen::VectorXd::Constant(n, 0.05);
      Eigen::VectorXd qdd_d = Eigen::VectorXd::Constant(n, 0.2), tau_applied = Eigen::VectorXd::Zero(n);
      control::ControlOutput output;
      output.tau = Eigen::VectorXd::Zero(n);
      law->reset(q);
      const long before = rmc::test::heapAllocations();
      for (long k = 0; k < 5; ++k) {
        const double t = 1e-3 * static_cast<double>(k);
        const control::ControlInput input{k, t, 1e-3, q, qd, q_d, qd_d, qdd_d, estimate};
        const control::LyapunovInput lyapunov{input, truth, truth_data, phi_true};
        (void)law->lyapunov(lyapunov);
        law->compute(input, output);
        if (estimator) {
          const control::EstimationInput estimation{k, t, 1e-3, q, qd, q_d, qd_d, qdd_d, tau_applied};
          estimator->update(estimation, estimate);
        }
        tau_applied = output.tau;
        q += 1e-3 * qd;
      }
      EXPECT_EQ(rmc::test::heapAllocations() - before, 0) << scheme.id << " on " << robot;
      EXPECT_TRUE(output.tau.allFinite()) << scheme.id;
    }
  }
}

// The reference trajectories (the closed loop's and the trajectory service's set-point) evaluate without the
// heap: every kind, limits-stretched and with a start time.
TEST(ControlNoAllocation, TrajectoryEvaluate) {
  const dynamics::Model model =
      dynamics::buildModelFromUrdfFile(std::string(RMC_SOURCE_DIR) + "/config/robots/panda.urdf");
  const Eigen::VectorXd home =
      (Eigen::VectorXd(7) << 0, -0.785398, 0, -2.35619, 0, 1.5708, 0.785398).finished();
  std::vector<sim::TrajectorySpec> specs(4);
  specs[0].kind = sim::TrajectoryKind::kHold;
  specs[0].target = home;
  specs[1].kind = sim::TrajectoryKind::kQuintic;
  specs[1].target = home + Eigen::VectorXd::Constant(7, 0.5);
  specs[1].duration_s = 0.1;  // stretched
  specs[2].kind = sim::TrajectoryKind::kSine;
  specs[2].center = home;
  specs[2].amplitude = Eigen::VectorXd::Constant(7, 0.1);
  specs[2].frequency_hz = Eigen::VectorXd::Constant(7, 0.5);
  specs[3].kind = sim::TrajectoryKind::kWaypoints;
  specs[3].waypoints = {home + Eigen::VectorXd::Constant(7, 0.3), home - Eigen::VectorXd::Constant(7, 0.2),
                        home};
  specs[3].segment_durations_s = {0.5, 0.2, 1.0};
  specs[3].dwell_s = {0.1, 0.0, 0.0};
  for (sim::TrajectorySpec& spec : specs) {
    spec.limits = sim::trajectoryLimits(model);
    spec.start_time_s = 0.25;
    const sim::Trajectory trajectory(spec, home);
    Eigen::VectorXd q = Eigen::VectorXd::Zero(7), qd = q, qdd = q;
    const long before = rmc::test::heapAllocations();
    for (int k = 0; k < 4000; ++k) trajectory.evaluate(1e-3 * k, q, qd, qdd);
    EXPECT_EQ(rmc::test::heapAllocations() - before, 0) << "kind " << static_cast<int>(spec.kind);
    EXPECT_TRUE(q.allFinite());
  }
}

}  // namespace
