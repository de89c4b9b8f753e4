#include <algorithm>
#include <cmath>

#include "rmc/control/scheme.hpp"
#include "schemes/scheme_groups.hpp"

namespace rmc::control {

const std::vector<SchemeDefinition>& schemes() {
  static const std::vector<SchemeDefinition> all = [] {
    std::vector<SchemeDefinition> list;
    detail::addPdFamilySchemes(list);
    detail::addAdaptiveSchemes(list);
    detail::addRobustSchemes(list);
    // Chapter order, whatever order the groups register in.
    static const std::vector<std::string> order{"pd",
                                                "pd_gravity",
                                                "pd_plus",
                                                "pid",
                                                "saturated_pid",
                                                "computed_torque",
                                                "computed_torque_compensated",
                                                "adaptive_computed_torque",
                                                "adaptive_slotine_li",
                                                "adaptive_passivity",
                                                "robust_passivity",
                                                "sliding_mode",
                                                "adaptive_robust",
                                                "dob",
                                                "nonlinear_dob"};
    auto rank = [](const std::string& id) {
      return std::find(order.begin(), order.end(), id) - order.begin();
    };
    std::stable_sort(list.begin(), list.end(),
                     [&](const SchemeDefinition& a, const SchemeDefinition& b) { return rank(a.id) < rank(b.id); });
    return list;
  }();
  return all;
}

const SchemeDefinition* findScheme(const std::string& id) {
  for (const SchemeDefinition& s : schemes()) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

bool clipTorque(Eigen::Ref<Eigen::VectorXd> tau, const Eigen::VectorXd& tau_max) {
  bool clipped = false;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    if (!std::isfinite(tau[i])) {
      clipped = true;   // left as it is: a non-finite law output is a fault, never a made-up torque
    } else if (tau[i] > tau_max[i]) {
      tau[i] = tau_max[i];
      clipped = true;
    } else if (tau[i] < -tau_max[i]) {
      tau[i] = -tau_max[i];
      clipped = true;
    }
  }
  return clipped;
}

Eigen::VectorXd effortLimitsOr(const rmc::dynamics::Model& model, double fallback) {
  Eigen::VectorXd limits(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const auto& l = model.limits[static_cast<std::size_t>(i)];
    limits[i] = l.effortKnown() ? l.effort : fallback;
  }
  return limits;
}

}  // namespace rmc::control
