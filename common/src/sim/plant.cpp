#include "rmc/sim/plant.hpp"

#include <cmath>
#include <stdexcept>

#include "rmc/sim/rmc_plant_engine.hpp"
#if RMC_WITH_MUJOCO
#include "rmc/sim/mujoco_plant_engine.hpp"
#endif

namespace rmc::sim {

namespace {
Eigen::VectorXd sizedOrZero(const Eigen::VectorXd& v, int n, const char* name) {
  if (v.size() == 0) return Eigen::VectorXd::Zero(n);
  if (v.size() != n) {
    throw std::invalid_argument(std::string("plant ") + name + ": " + std::to_string(v.size()) +
                                " values, expected " + std::to_string(n));
  }
  return v;
}

std::unique_ptr<PlantEngine> makeEngine(const rmc::dynamics::Model& model, const PlantOptions& options) {
  switch (options.engine) {
    case PlantEngineKind::kRmc:
      return makeRmcPlantEngine(model, options);
    case PlantEngineKind::kMujoco:
#if RMC_WITH_MUJOCO
      return std::make_unique<MujocoPlantEngine>(model, options);
#else
      throw std::invalid_argument(
          "plant engine mujoco: rmc was built without MuJoCo "
          "(install libmujoco-dev, e.g. with scripts/setup.sh, and configure again)");
#endif
  }
  throw std::invalid_argument(
      "plant engine: unknown kind (expected one of: " + std::string(plantEngineNames()) + ")");
}
}  // namespace

const char* plantEngineName(PlantEngineKind kind) {
  return kind == PlantEngineKind::kMujoco ? "mujoco" : "rmc";
}

std::optional<PlantEngineKind> plantEngineFromName(std::string_view name) {
  if (name == "rmc") return PlantEngineKind::kRmc;
  if (name == "mujoco") return PlantEngineKind::kMujoco;
  return std::nullopt;
}

const char* plantEngineNames() {
  return "rmc, mujoco";
}

bool plantEngineAvailable(PlantEngineKind kind) {
#if RMC_WITH_MUJOCO
  (void)kind;
  return true;
#else
  return kind == PlantEngineKind::kRmc;
#endif
}

Plant::Plant(rmc::dynamics::Model model, PlantOptions options)
    : model_(std::move(model)), data_(model_), options_(std::move(options)) {
  const int n = model_.dof();
  options_.viscous_friction = sizedOrZero(options_.viscous_friction, n, "viscous friction");
  options_.coulomb_friction = sizedOrZero(options_.coulomb_friction, n, "coulomb friction");
  options_.disturbance_torque = sizedOrZero(options_.disturbance_torque, n, "disturbance torque");
  if (options_.effort_limits.size() == 0) options_.effort_limits = model_.effortLimits();
  sizedOrZero(options_.effort_limits, n, "effort limits");
  if (options_.substeps < 1) throw std::invalid_argument("plant substeps must be >= 1");
  for (Eigen::VectorXd* v : {&q_, &qd_, &applied_, &disturbance_}) *v = Eigen::VectorXd::Zero(n);
  engine_ = makeEngine(model_, options_);
}

Plant::Plant(const Plant& other)
    : model_(other.model_),
      data_(model_),
      options_(other.options_),
      engine_(other.engine_->clone()),
      q_(other.q_),
      qd_(other.qd_),
      applied_(other.applied_),
      disturbance_(other.disturbance_),
      time_(other.time_),
      clamped_(other.clamped_) {}

Plant& Plant::operator=(const Plant& other) {
  if (this != &other) *this = Plant(other);
  return *this;
}

Plant::~Plant() = default;

void Plant::reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  q_ = q;
  qd_ = qd;
  time_ = 0.0;
  applied_.setZero();
}

const Eigen::VectorXd& Plant::disturbanceAt(double t) {
  if (t >= options_.disturbance_start_s) {
    disturbance_ = options_.disturbance_torque;
  } else {
    disturbance_.setZero();
  }
  return disturbance_;
}

const Eigen::VectorXd& Plant::step(const Eigen::VectorXd& tau, double dt) {
  clamped_ = false;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    const double limit = options_.effort_limits[i];
    double value = std::isfinite(tau[i]) ? tau[i] : 0.0;
    if (value > limit) value = limit, clamped_ = true;
    if (value < -limit) value = -limit, clamped_ = true;
    applied_[i] = value;
  }
  engine_->advance(time_, dt, applied_, q_, qd_);
  time_ += dt;
  return applied_;
}

}  // namespace rmc::sim
