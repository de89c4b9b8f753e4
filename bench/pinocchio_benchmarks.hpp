// Pinocchio's algorithms as BM_Pin<Algorithm>/<robot> in rmc_bench_dynamics (built only with
// -DRMC_PINOCCHIO_SOURCE=..., see bench/CMakeLists.txt). Declared here so that bench_dynamics.cpp never
// includes a Pinocchio header: only bench_pinocchio.cpp does.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"

namespace rmc::bench {

// Loads the URDF with Pinocchio's own parser, checks on the first state that Pinocchio and rmc compute the
// same dynamics (same joint order, tau, M, g, qdd and C qd to 1e-9 relative; a mismatch is reported on stderr
// and the robot gets no BM_Pin* benchmarks), and registers BM_Pin<Algorithm>/<name> over the given states,
// cycled exactly as rmc's benchmarks cycle them. `urdf_xml` is the file's text. Returns false when skipped.
bool registerPinocchioBenchmarks(const std::string& name,
                                 const std::string& urdf_xml,
                                 const rmc::dynamics::Model& model,
                                 const std::vector<Eigen::VectorXd>& q,
                                 const std::vector<Eigen::VectorXd>& qd,
                                 const std::vector<Eigen::VectorXd>& qdd);

}  // namespace rmc::bench
