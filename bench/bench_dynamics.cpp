// rmc_bench_dynamics: every dynamics algorithm on the five robots and on random chains of 2..64 bodies, with
// Orocos KDL's RNEA, mass matrix, Coriolis vector and gravity in the same binary (BM_Kdl*).
//   build/bin/rmc_bench_dynamics --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Names: BM_<Algorithm>/<robot>, e.g. BM_Rnea/panda, BM_KdlRnea/panda, BM_Aba/chain32. Configured with
// -DRMC_PINOCCHIO_SOURCE=<Pinocchio source tree>, it also has Pinocchio's algorithms as BM_Pin<Algorithm>/<robot>
// (bench_pinocchio.cpp), so that rmc/Pinocchio ratios come from one run.
#include <benchmark/benchmark.h>

#include <fstream>
#include <functional>
#include <iostream>
#include <sstream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "kdl_reference.hpp"
#include "random_urdf.hpp"
#include "rmc/dynamics.hpp"
#ifdef RMC_WITH_PINOCCHIO
#include "pinocchio_benchmarks.hpp"
#endif

namespace {

using namespace rmc::dynamics;

constexpr int kStatePool = 16;   // cycle through several states so branch predictors see varied inputs

struct Robot {
  std::string name;
  std::string xml;
  std::string path;
  std::unique_ptr<Model> model;
  std::unique_ptr<rmc::test::KdlReference> kdl;
  std::vector<Eigen::VectorXd> q, qd, qdd;
};

std::vector<std::unique_ptr<Robot>>& robots() {
  static std::vector<std::unique_ptr<Robot>> list;
  return list;
}

void addStates(Robot& robot) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  const int n = robot.model->dof();
  for (int s = 0; s < kStatePool; ++s) {
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int i = 0; i < n; ++i) {
      q[i] = dist(rng);
      qd[i] = dist(rng);
      qdd[i] = dist(rng);
    }
    robot.q.push_back(q);
    robot.qd.push_back(qd);
    robot.qdd.push_back(qdd);
  }
}

template <typename Step>
void registerAlgorithm(const std::string& algorithm, Robot* robot, Step step) {
  benchmark::RegisterBenchmark(("BM_" + algorithm + "/" + robot->name).c_str(), [robot, step](benchmark::State& state) {
    Data data(*robot->model);
    int k = 0;
    for (auto _ : state) {
      step(*robot->model, data, *robot, k);
      benchmark::ClobberMemory();
      k = (k + 1) % kStatePool;
    }
  });
}

void registerKdl(const std::string& algorithm, Robot* robot,
                 std::function<void(rmc::test::KdlReference::Solvers&, const Robot&, int)> step) {
  if (!robot->kdl) return;
  benchmark::RegisterBenchmark(("BM_Kdl" + algorithm + "/" + robot->name).c_str(), [robot, step](benchmark::State& state) {
    auto& solvers = robot->kdl->solvers();
    int k = 0;
    for (auto _ : state) {
      step(solvers, *robot, k);
      benchmark::ClobberMemory();
      k = (k + 1) % kStatePool;
    }
  });
}

void registerAll(Robot* r) {
  registerAlgorithm("Rnea", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(rnea(m, d, x.q[k], x.qd[k], x.qdd[k]).data());
  });
  registerAlgorithm("NonlinearEffects", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(nonlinearEffects(m, d, x.q[k], x.qd[k]).data());
  });
  registerAlgorithm("Gravity", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(computeGravity(m, d, x.q[k]).data());
  });
  registerAlgorithm("Crba", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(crba(m, d, x.q[k]).data());
  });
  registerAlgorithm("CholeskyFactorSolve", r, [](const Model& m, Data& d, const Robot& x, int k) {
    if (k == 0) crba(m, d, x.q[k]);   // a valid M, refreshed now and then
    choleskyFactor(m, d);
    d.scratch = x.qdd[k];
    choleskySolve(m, d, d.scratch);
    benchmark::DoNotOptimize(d.scratch.data());
  });
  registerAlgorithm("CoriolisMatrix", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(computeCoriolisMatrix(m, d, x.q[k], x.qd[k]).data());
  });
  registerAlgorithm("MassMatrixDerivative", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(computeMassMatrixDerivative(m, d, x.q[k], x.qd[k]).data());
  });
  registerAlgorithm("Aba", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(aba(m, d, x.q[k], x.qd[k], x.qdd[k]).data());
  });
  registerAlgorithm("Regressor", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(computeRegressor(m, d, x.q[k], x.qd[k], x.qdd[k], x.qd[k]).data());
  });
  registerAlgorithm("RegressorTransposeTimes", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(regressorTransposeTimes(m, d, x.q[k], x.qd[k], x.qdd[k], x.qd[k], x.qdd[k]).data());
  });
  registerAlgorithm("MomentumAndCoriolisTranspose", r, [](const Model& m, Data& d, const Robot& x, int k) {
    computeMomentumAndCoriolisTranspose(m, d, x.q[k], x.qd[k]);
    benchmark::DoNotOptimize(d.coriolis_transpose_qd.data());
  });
  registerAlgorithm("SlotineLiTorque", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(slotineLiTorque(m, d, x.q[k], x.qd[k], x.qdd[k], x.qd[k]).data());
  });
  registerAlgorithm("KineticEnergy", r, [](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(kineticEnergy(m, d, x.q[k], x.qd[k]));
  });
  registerAlgorithm("ForwardKinematics", r, [](const Model& m, Data& d, const Robot& x, int k) {
    forwardKinematics(m, d, x.q[k]);
    benchmark::DoNotOptimize(d.world_translation.back().data());
  });
  const int tip_frame = static_cast<int>(r->model->frames.size()) - 1;
  registerAlgorithm("FrameJacobian", r, [tip_frame](const Model& m, Data& d, const Robot& x, int k) {
    benchmark::DoNotOptimize(computeFrameJacobian(m, d, x.q[k], tip_frame).data());
  });

  registerKdl("Rnea", r, [](rmc::test::KdlReference::Solvers& s, const Robot& x, int k) {
    s.q.data = x.q[k];
    s.qd.data = x.qd[k];
    s.qdd.data = x.qdd[k];
    s.rne.CartToJnt(s.q, s.qd, s.qdd, s.f_ext, s.tau);
    benchmark::DoNotOptimize(s.tau.data.data());
  });
  registerKdl("MassMatrix", r, [](rmc::test::KdlReference::Solvers& s, const Robot& x, int k) {
    s.q.data = x.q[k];
    s.dyn.JntToMass(s.q, s.M);
    benchmark::DoNotOptimize(s.M.data.data());
  });
  registerKdl("Coriolis", r, [](rmc::test::KdlReference::Solvers& s, const Robot& x, int k) {
    s.q.data = x.q[k];
    s.qd.data = x.qd[k];
    s.dyn.JntToCoriolis(s.q, s.qd, s.coriolis);
    benchmark::DoNotOptimize(s.coriolis.data.data());
  });
  registerKdl("Gravity", r, [](rmc::test::KdlReference::Solvers& s, const Robot& x, int k) {
    s.q.data = x.q[k];
    s.dyn.JntToGravity(s.q, s.gravity_torque);
    benchmark::DoNotOptimize(s.gravity_torque.data.data());
  });
}

void setUp() {
  for (const std::string name : {"panda", "ur5", "iiwa14", "puma560", "planar2"}) {
    auto r = std::make_unique<Robot>();
    r->name = name;
    r->path = std::string(RMC_SOURCE_DIR) + "/config/robots/" + name + ".urdf";
    r->model = std::make_unique<Model>(buildModelFromUrdfFile(r->path));
    std::ifstream file(r->path);
    std::stringstream text;
    text << file.rdbuf();
    r->xml = text.str();
    r->kdl = std::make_unique<rmc::test::KdlReference>(rmc::test::KdlReference::fromFile(r->path));
    robots().push_back(std::move(r));
  }
  std::mt19937_64 rng(5);
  rmc::test::RandomUrdfOptions options;
  options.prob_fixed_link = 0.0;
  options.prob_base_mount = 0.0;
  options.prob_prismatic = 0.0;
  for (int bodies : {2, 4, 8, 16, 32, 64}) {
    auto r = std::make_unique<Robot>();
    r->name = "chain" + std::to_string(bodies);
    r->xml = rmc::test::randomUrdf(rng, bodies, false, options).xml;
    r->model = std::make_unique<Model>(buildModelFromUrdfString(r->xml, {}, r->name));
    r->kdl = std::make_unique<rmc::test::KdlReference>(rmc::test::KdlReference::fromString(r->xml));
    robots().push_back(std::move(r));
  }
  for (auto& r : robots()) addStates(*r);
  for (auto& r : robots()) {
    registerAll(r.get());
#ifdef RMC_WITH_PINOCCHIO
    rmc::bench::registerPinocchioBenchmarks(r->name, r->xml, *r->model, r->q, r->qd, r->qdd);
#endif
  }
}

}  // namespace

int main(int argc, char** argv) {
  setUp();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
