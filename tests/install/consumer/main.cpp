// Uses an installed rmc::dynamics: the Panda of the installed share/rmc, inverse dynamics (RNEA) against
// M(q) qdd + C(q, qd) qd + g(q) from CRBA, the Coriolis matrix and the gravity. Prints tau; exit 1 if they differ.
// The driver plugin interface (rmc::driver) compiles from the installed headers too.
#include <cmath>
#include <cstdio>
#include <exception>

#include "rmc/bridge/driver.hpp"
#include "rmc/dynamics.hpp"

static_assert(rmc::bridge::kDriverApiVersion >= 1);

int main() {
  using namespace rmc::dynamics;
  try {
    const Model model = buildModelFromUrdfFile(RMC_CONSUMER_URDF);
    Data data(model);
    const int n = model.dof();
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int i = 0; i < n; ++i) {
      q[i] = 0.1 * (i + 1);
      qd[i] = 0.2 - 0.05 * i;
      qdd[i] = 0.3 * std::cos(i);
    }
    const Eigen::VectorXd tau = rnea(model, data, q, qd, qdd);
    const Eigen::MatrixXd M = crba(model, data, q);
    const Eigen::MatrixXd C = computeCoriolisMatrix(model, data, q, qd);
    const Eigen::VectorXd g = computeGravity(model, data, q);
    const Eigen::VectorXd expected = M * qdd + C * qd + g;
    const double error = (tau - expected).cwiseAbs().maxCoeff();
    std::printf("joints %d, tau", n);
    for (int i = 0; i < n; ++i) std::printf(" %.6f", tau[i]);
    std::printf("\nmax |rnea - (M qdd + C qd + g)| = %.3g\n", error);
    if (!(error < 1e-9 * (1.0 + expected.cwiseAbs().maxCoeff()))) {
      std::fprintf(stderr, "rmc_consumer: RNEA and M qdd + C qd + g differ by %g\n", error);
      return 1;
    }
    return n == 7 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rmc_consumer: %s\n", e.what());
    return 1;
  }
}
