// BM_Pin<Algorithm>/<robot>: Pinocchio's algorithms on the robots of rmc_bench_dynamics, registered beside
// rmc's own benchmarks so that every rmc/Pinocchio ratio is taken in one binary and one run, with the
// repetitions interleaved (scripts/bench_table.py --pinocchio). Pinocchio is compiled header-only in this
// translation unit with rmc's flags (Release: -O3 -DNDEBUG, baseline x86-64 unless RMC_NATIVE) and its models
// come from its own URDF parser, as a Pinocchio user would build them.
//
// Each call is Pinocchio's documented entry point with its default arguments:
//   Rnea              rnea(model, data, q, v, a)
//   NonlinearEffects  nonLinearEffects(model, data, q, v)
//   Gravity           computeGeneralizedGravity(model, data, q)
//   Crba              crba(model, data, q)                (LOCAL convention; fills the upper triangle only,
//                                                          rmc fills both)
//   Aba               aba(model, data, q, v, tau)         (LOCAL convention)
//   CoriolisMatrix    computeCoriolisMatrix(model, data, q, v)
//   Regressor         computeJointTorqueRegressor(model, data, q, v, a)   (Y(q, v, a); rmc's Slotine-Li
//                                                          regressor with q̇_r = q̇ computes the same matrix)
//   KineticEnergy     computeKineticEnergy(model, data, q, v)
//   ForwardKinematics forwardKinematics(model, data, q)
#include <benchmark/benchmark.h>

#include <cmath>
#include <iostream>
#include <memory>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/energy.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include "pinocchio_benchmarks.hpp"
#include "rmc/dynamics.hpp"

namespace rmc::bench {

namespace {

struct PinocchioRobot {
  pinocchio::Model model;
  // Pinocchio's configuration of each state: continuous joints are unit complex numbers (cos q, sin q).
  std::vector<Eigen::VectorXd> q, qd, qdd, tau;
};

std::vector<std::unique_ptr<PinocchioRobot>>& pinocchioRobots() {
  static std::vector<std::unique_ptr<PinocchioRobot>> list;
  return list;
}

Eigen::VectorXd toPinocchioConfiguration(const pinocchio::Model& model, const Eigen::VectorXd& q) {
  Eigen::VectorXd out(model.nq);
  for (pinocchio::JointIndex j = 1; j < static_cast<pinocchio::JointIndex>(model.njoints); ++j) {
    const int iq = model.joints[j].idx_q(), iv = model.joints[j].idx_v();
    if (model.joints[j].nq() == 2) {
      out[iq] = std::cos(q[iv]);
      out[iq + 1] = std::sin(q[iv]);
    } else {
      out[iq] = q[iv];
    }
  }
  return out;
}

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

template <typename Step>
void registerPin(const std::string& algorithm, const std::string& robot, PinocchioRobot* r, Step step) {
  benchmark::RegisterBenchmark(("BM_Pin" + algorithm + "/" + robot).c_str(),
                               [r, step](benchmark::State& state) {
                                 pinocchio::Data data(r->model);
                                 const int pool = static_cast<int>(r->q.size());
                                 int k = 0;
                                 for (auto _ : state) {
                                   step(r->model, data, *r, k);
                                   benchmark::ClobberMemory();
                                   k = (k + 1) % pool;
                                 }
                               });
}

}  // namespace

bool registerPinocchioBenchmarks(const std::string& name,
                                 const std::string& urdf_xml,
                                 const rmc::dynamics::Model& model,
                                 const std::vector<Eigen::VectorXd>& q,
                                 const std::vector<Eigen::VectorXd>& qd,
                                 const std::vector<Eigen::VectorXd>& qdd) {
  auto r = std::make_unique<PinocchioRobot>();
  try {
    pinocchio::urdf::buildModelFromXML(urdf_xml, r->model);
  } catch (const std::exception& e) {
    std::cerr << "BM_Pin*/" << name << " skipped: Pinocchio cannot load the URDF: " << e.what() << "\n";
    return false;
  }
  if (r->model.nv != model.dof() || r->model.njoints != model.dof() + 1) {
    std::cerr << "BM_Pin*/" << name << " skipped: Pinocchio has " << r->model.nv << " velocities, rmc "
              << model.dof() << " joints\n";
    return false;
  }
  for (int i = 0; i < model.dof(); ++i) {
    const auto j = static_cast<pinocchio::JointIndex>(i + 1);
    if (r->model.names[j] != model.joint_names[static_cast<std::size_t>(i)] ||
        r->model.joints[j].idx_v() != i) {
      std::cerr << "BM_Pin*/" << name << " skipped: joint order differs at " << i << " (Pinocchio "
                << r->model.names[j] << ", rmc " << model.joint_names[static_cast<std::size_t>(i)] << ")\n";
      return false;
    }
  }
  for (std::size_t s = 0; s < q.size(); ++s) {
    r->q.push_back(toPinocchioConfiguration(r->model, q[s]));
    r->qd.push_back(qd[s]);
    r->qdd.push_back(qdd[s]);
  }
  // Same dynamics on the first state, else the comparison would be meaningless.
  {
    rmc::dynamics::Data rd(model);
    pinocchio::Data pd(r->model);
    const Eigen::VectorXd& tau = rmc::dynamics::rnea(model, rd, q[0], qd[0], qdd[0]);
    pinocchio::rnea(r->model, pd, r->q[0], qd[0], qdd[0]);
    double worst = relativeError(pd.tau, tau);
    pinocchio::crba(r->model, pd, r->q[0]);
    Eigen::MatrixXd pin_m = pd.M;
    pin_m.triangularView<Eigen::StrictlyLower>() = pin_m.transpose().triangularView<Eigen::StrictlyLower>();
    worst = std::max(worst, relativeError(pin_m, rmc::dynamics::crba(model, rd, q[0])));
    pinocchio::computeGeneralizedGravity(r->model, pd, r->q[0]);
    worst = std::max(worst, relativeError(pd.g, rmc::dynamics::computeGravity(model, rd, q[0])));
    pinocchio::aba(r->model, pd, r->q[0], qd[0], tau);
    worst = std::max(worst, relativeError(pd.ddq, qdd[0]));
    pinocchio::computeCoriolisMatrix(r->model, pd, r->q[0], qd[0]);
    const Eigen::VectorXd pin_cqd = pd.C * qd[0];
    const Eigen::VectorXd rmc_cqd = rmc::dynamics::computeCoriolisMatrix(model, rd, q[0], qd[0]) * qd[0];
    worst = std::max(worst, relativeError(pin_cqd, rmc_cqd));
    if (!(worst < 1e-9)) {
      std::cerr << "BM_Pin*/" << name << " skipped: Pinocchio and rmc disagree (relative error " << worst
                << ")\n";
      return false;
    }
    for (std::size_t s = 0; s < q.size(); ++s)
      r->tau.push_back(rmc::dynamics::rnea(model, rd, q[s], qd[s], qdd[s]));
  }
  PinocchioRobot* p = r.get();
  pinocchioRobots().push_back(std::move(r));

  using PModel = pinocchio::Model;
  using PData = pinocchio::Data;
  registerPin("Rnea", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::rnea(m, d, x.q[k], x.qd[k], x.qdd[k]).data());
  });
  registerPin("NonlinearEffects", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::nonLinearEffects(m, d, x.q[k], x.qd[k]).data());
  });
  registerPin("Gravity", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::computeGeneralizedGravity(m, d, x.q[k]).data());
  });
  registerPin("Crba", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::crba(m, d, x.q[k]).data());
  });
  registerPin("Aba", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::aba(m, d, x.q[k], x.qd[k], x.tau[k]).data());
  });
  registerPin("CoriolisMatrix", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::computeCoriolisMatrix(m, d, x.q[k], x.qd[k]).data());
  });
  registerPin("Regressor", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::computeJointTorqueRegressor(m, d, x.q[k], x.qd[k], x.qdd[k]).data());
  });
  registerPin("KineticEnergy", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    benchmark::DoNotOptimize(pinocchio::computeKineticEnergy(m, d, x.q[k], x.qd[k]));
  });
  registerPin("ForwardKinematics", name, p, [](const PModel& m, PData& d, const PinocchioRobot& x, int k) {
    pinocchio::forwardKinematics(m, d, x.q[k]);
    benchmark::DoNotOptimize(d.oMi.back().translation().data());
  });
  return true;
}

}  // namespace rmc::bench
