#include "rmc/sim/mujoco_plant_engine.hpp"

#include <mujoco/mujoco.h>
#include <tinyxml2.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace rmc::sim {

namespace {

constexpr const char* kVirtualFileName = "rmc_plant.urdf";
constexpr const char* kPayloadLink = "rmc_payload";
constexpr const char* kPayloadJoint = "rmc_payload_weld";

// The engine whose mj_step is running on this thread: the passive-force callback is one process-wide function
// pointer, so it finds the plant's friction and disturbance through this.
thread_local const MujocoPlantEngine* tls_active_engine = nullptr;
mjfGeneric previous_passive_callback = nullptr;

void passiveForces(const mjModel* m, mjData* d) {
  if (tls_active_engine) {
    tls_active_engine->addPlantForces(m, d);
  } else if (previous_passive_callback) {
    previous_passive_callback(m, d);
  }
}

// MuJoCo prints warnings to stdout by default; stdout carries the program's output only.
void warningToStderr(const char* message) {
  std::fprintf(stderr, "mujoco: warning: %s\n", message);
}

void installCallbacksOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (mjcb_passive != &passiveForces) {
      previous_passive_callback = mjcb_passive;
      mjcb_passive = &passiveForces;
    }
    if (!mju_user_warning) mju_user_warning = &warningToStderr;
  });
}

std::string number(double v) {
  std::ostringstream out;
  out.precision(std::numeric_limits<double>::max_digits10);
  out << v;
  return out.str();
}

// Rotation of URDF rpy (fixed axes x, y, z: R = Rz(yaw) Ry(pitch) Rx(roll)).
Eigen::Matrix3d rpyToRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rotationToRpy(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}

Eigen::Vector3d readTriple(const tinyxml2::XMLElement* element, const char* attribute) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  if (const char* text = element ? element->Attribute(attribute) : nullptr) {
    std::istringstream in(text);
    in >> v.x() >> v.y() >> v.z();
  }
  return v;
}

std::string triple(const Eigen::Vector3d& v) {
  return number(v.x()) + " " + number(v.y()) + " " + number(v.z());
}

// Writes <inertial> with the inertia in its principal axes (the rotation in the origin's rpy, the inertia
// diagonal). MuJoCo diagonalises a full inertia itself, by Jacobi iterations that stop once the next rotation
// is below ~1.4e-6 rad (mju_eig3: cosine > 1 - 1e-12), which leaves relative errors of ~1e-8 in M(q) on the
// panda; Eigen's solver is accurate to round-off, and MuJoCo takes a diagonal inertia as it is.
void writePrincipalInertial(tinyxml2::XMLElement* inertial,
                            const Eigen::Vector3d& xyz,
                            const Eigen::Matrix3d& origin,
                            const Eigen::Matrix3d& inertia) {
  tinyxml2::XMLElement* origin_element = inertial->FirstChildElement("origin");
  if (!origin_element)
    origin_element = inertial->InsertFirstChild(inertial->GetDocument()->NewElement("origin"))->ToElement();
  tinyxml2::XMLElement* inertia_element = inertial->FirstChildElement("inertia");
  if (!inertia_element)
    inertia_element = inertial->InsertEndChild(inertial->GetDocument()->NewElement("inertia"))->ToElement();
  Eigen::Matrix3d axes = origin;
  Eigen::Vector3d moments = inertia.diagonal();
  if (inertia(0, 1) != 0.0 || inertia(0, 2) != 0.0 || inertia(1, 2) != 0.0) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia);
    // Of the axis orders, the one farthest from the rpy singularity (pitch = +-pi/2).
    const int orders[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
    double best = 2.0;
    for (const auto& order : orders) {
      Eigen::Matrix3d V;
      for (int c = 0; c < 3; ++c) V.col(c) = solver.eigenvectors().col(order[c]);
      if (V.determinant() < 0.0) V.col(2) = -V.col(2);
      const Eigen::Matrix3d candidate = origin * V;
      if (std::abs(candidate(2, 0)) < best) {
        best = std::abs(candidate(2, 0));
        axes = candidate;
        for (int c = 0; c < 3; ++c) moments[c] = solver.eigenvalues()[order[c]];
      }
    }
  }
  origin_element->SetAttribute("xyz", triple(xyz).c_str());
  origin_element->SetAttribute("rpy", triple(rotationToRpy(axes)).c_str());
  const char* names[6] = {"ixx", "iyy", "izz", "ixy", "ixz", "iyz"};
  const double values[6] = {moments[0], moments[1], moments[2], 0.0, 0.0, 0.0};
  for (int k = 0; k < 6; ++k) inertia_element->SetAttribute(names[k], number(values[k]).c_str());
}

// A link's <inertial> in principal axes (see writePrincipalInertial); a diagonal one is left as it is.
void diagonaliseInertial(tinyxml2::XMLElement* inertial) {
  tinyxml2::XMLElement* inertia_element = inertial->FirstChildElement("inertia");
  if (!inertia_element) return;  // MuJoCo's parser reports it
  const auto value = [&](const char* name) { return inertia_element->DoubleAttribute(name, 0.0); };
  Eigen::Matrix3d inertia;
  inertia << value("ixx"), value("ixy"), value("ixz"), value("ixy"), value("iyy"), value("iyz"), value("ixz"),
      value("iyz"), value("izz");
  if (inertia(0, 1) == 0.0 && inertia(0, 2) == 0.0 && inertia(1, 2) == 0.0) return;
  const tinyxml2::XMLElement* origin = inertial->FirstChildElement("origin");
  writePrincipalInertial(inertial, readTriple(origin, "xyz"), rpyToRotation(readTriple(origin, "rpy")),
                         inertia);
}

// The URDF as MuJoCo should compile it for rmc's plant (see the header): no geometry, every link a body of
// its own, inertias only from <inertial> (in principal axes), and the payload as a welded link.
std::string editedUrdf(const std::string& path, const std::optional<PlantPayload>& payload) {
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    throw std::invalid_argument("plant engine mujoco: cannot read the URDF \"" + path +
                                "\": " + doc.ErrorStr());
  }
  tinyxml2::XMLElement* robot = doc.FirstChildElement("robot");
  if (!robot) throw std::invalid_argument("plant engine mujoco: " + path + ": no <robot> element");
  bool payload_link_found = false;
  for (tinyxml2::XMLElement* link = robot->FirstChildElement("link"); link;
       link = link->NextSiblingElement("link")) {
    const char* name = link->Attribute("name");
    if (name && std::string(name) == kPayloadLink) {
      throw std::invalid_argument("plant engine mujoco: " + path + ": the URDF has a link named \"" +
                                  kPayloadLink + "\", the name the payload body takes");
    }
    if (payload && name && payload->link == name) payload_link_found = true;
    for (const char* kind : {"visual", "collision"}) {
      while (tinyxml2::XMLElement* e = link->FirstChildElement(kind)) link->DeleteChild(e);
    }
    if (tinyxml2::XMLElement* inertial = link->FirstChildElement("inertial")) diagonaliseInertial(inertial);
  }
  while (tinyxml2::XMLElement* e = robot->FirstChildElement("mujoco")) robot->DeleteChild(e);
  tinyxml2::XMLElement* mujoco = doc.NewElement("mujoco");
  tinyxml2::XMLElement* compiler = doc.NewElement("compiler");
  compiler->SetAttribute("fusestatic", "false");
  compiler->SetAttribute("inertiafromgeom", "false");
  compiler->SetAttribute("discardvisual", "true");
  compiler->SetAttribute("balanceinertia", "false");
  compiler->SetAttribute("boundmass", "0");
  compiler->SetAttribute("boundinertia", "0");
  mujoco->InsertEndChild(compiler);
  robot->InsertFirstChild(mujoco);

  const bool empty_payload = payload && payload->mass == 0.0 && payload->inertia.isZero(0.0);
  if (payload && !empty_payload) {
    if (!payload_link_found) {
      throw std::invalid_argument("plant engine mujoco: " + path + ": payload link \"" + payload->link +
                                  "\" is not a link of the URDF");
    }
    tinyxml2::XMLElement* link = doc.NewElement("link");
    link->SetAttribute("name", kPayloadLink);
    tinyxml2::XMLElement* inertial = doc.NewElement("inertial");
    tinyxml2::XMLElement* mass = doc.NewElement("mass");
    mass->SetAttribute("value", number(payload->mass).c_str());
    inertial->InsertEndChild(mass);
    // About the COM in the link's axes: the payload link's frame is the link's, moved to the COM.
    const Eigen::Matrix3d symmetric = 0.5 * (payload->inertia + payload->inertia.transpose());
    writePrincipalInertial(inertial, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), symmetric);
    link->InsertEndChild(inertial);
    robot->InsertEndChild(link);

    tinyxml2::XMLElement* joint = doc.NewElement("joint");
    joint->SetAttribute("name", kPayloadJoint);
    joint->SetAttribute("type", "fixed");
    tinyxml2::XMLElement* parent = doc.NewElement("parent");
    parent->SetAttribute("link", payload->link.c_str());
    joint->InsertEndChild(parent);
    tinyxml2::XMLElement* child = doc.NewElement("child");
    child->SetAttribute("link", kPayloadLink);
    joint->InsertEndChild(child);
    tinyxml2::XMLElement* joint_origin = doc.NewElement("origin");
    joint_origin->SetAttribute("xyz", triple(payload->com).c_str());
    joint_origin->SetAttribute("rpy", "0 0 0");
    joint->InsertEndChild(joint_origin);
    robot->InsertEndChild(joint);
  }
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return std::string(printer.CStr());
}

mjModel* compile(const std::string& urdf_text, const std::string& path) {
  auto vfs = std::make_unique<mjVFS>();  // 2 MB of file table: on the heap
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(urdf_text.size());
  if (mj_makeEmptyFileVFS(vfs.get(), kVirtualFileName, size) != 0) {
    throw std::invalid_argument("plant engine mujoco: " + path + ": cannot create MuJoCo's in-memory file");
  }
  const int index = mj_findFileVFS(vfs.get(), kVirtualFileName);
  std::memcpy(vfs->filedata[index], urdf_text.data(), urdf_text.size());
  char error[1000] = "";
  mjModel* m = mj_loadXML(kVirtualFileName, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!m) {
    std::string message = error;
    if (message.find(std::string("Object name = ") + kPayloadLink) != std::string::npos) {
      message += " (" + std::string(kPayloadLink) + " is the body of the payload)";
    }
    throw std::invalid_argument("plant engine mujoco: MuJoCo " + std::string(mj_versionString()) +
                                " cannot compile the URDF \"" + path + "\": " + message);
  }
  return m;
}

// rmc's plant semantics on the compiled model (see the header).
void configure(mjModel* m, const Eigen::Vector3d& gravity) {
  for (int k = 0; k < 3; ++k) m->opt.gravity[k] = gravity[k];
  m->opt.integrator = mjINT_RK4;
  m->opt.disableflags |= mjDSBL_CONSTRAINT | mjDSBL_CONTACT;
  m->opt.disableflags &= ~mjDSBL_PASSIVE;  // the friction and disturbance are passive forces
  m->opt.density = 0.0;
  m->opt.viscosity = 0.0;
  for (int j = 0; j < m->njnt; ++j) {
    m->jnt_limited[j] = 0;
    m->jnt_stiffness[j] = 0.0;
  }
  for (int v = 0; v < m->nv; ++v) {
    m->dof_damping[v] = 0.0;
    m->dof_frictionloss[v] = 0.0;
    m->dof_armature[v] = 0.0;
  }
}

double rmcMovingMass(const rmc::dynamics::Model& model) {
  double mass = 0.0;
  for (const rmc::dynamics::RigidBodyInertia& body : model.inertia) mass += body.mass;
  return mass;
}

double mujocoMovingMass(const mjModel* m) {
  double mass = 0.0;
  for (int b = 1; b < m->nbody; ++b) {
    if (m->body_weldid[b] != 0) mass += m->body_mass[b];  // welded to the world: not part of the dynamics
  }
  return mass;
}

}  // namespace

MujocoPlantEngine::MujocoPlantEngine(const rmc::dynamics::Model& model, const PlantOptions& options)
    : options_(options) {
  if (mj_version() != mjVERSION_HEADER) {
    throw std::invalid_argument("plant engine mujoco: the MuJoCo library is version " +
                                std::string(mj_versionString()) + " but rmc was built with the headers of " +
                                std::to_string(mjVERSION_HEADER));
  }
  installCallbacksOnce();
  const std::string path = options.urdf_path.empty() ? model.source : options.urdf_path;
  urdf_text_ = editedUrdf(path, options.payload);
  mj_model_ = compile(urdf_text_, path);
  try {
    configure(mj_model_, model.gravity);
    const int n = model.dof();
    if (mj_model_->nv != n || mj_model_->njnt != n) {
      throw std::invalid_argument("plant engine mujoco: MuJoCo's model of \"" + path + "\" has " +
                                  std::to_string(mj_model_->njnt) + " joints, rmc's has " +
                                  std::to_string(n) +
                                  " (the MuJoCo engine models the whole URDF: no base or tip sub-chains)");
    }
    qpos_address_.resize(n);
    dof_address_.resize(n);
    for (int i = 0; i < n; ++i) {
      const std::string& name = model.joint_names[static_cast<std::size_t>(i)];
      const int j = mj_name2id(mj_model_, mjOBJ_JOINT, name.c_str());
      if (j < 0) {
        throw std::invalid_argument("plant engine mujoco: joint \"" + name +
                                    "\" of rmc's model is not in MuJoCo's model of \"" + path + "\"");
      }
      const int expected = model.isPrismatic(i) ? mjJNT_SLIDE : mjJNT_HINGE;
      if (mj_model_->jnt_type[j] != expected) {
        throw std::invalid_argument("plant engine mujoco: joint \"" + name + "\" is " +
                                    (model.isPrismatic(i) ? "prismatic" : "revolute") +
                                    " in rmc's model but not in MuJoCo's model of \"" + path + "\"");
      }
      qpos_address_[i] = mj_model_->jnt_qposadr[j];
      dof_address_[i] = mj_model_->jnt_dofadr[j];
    }
    const double rmc_mass = rmcMovingMass(model), mujoco_mass = mujocoMovingMass(mj_model_);
    if (std::abs(rmc_mass - mujoco_mass) > 1e-9 * std::max(1.0, rmc_mass)) {
      throw std::invalid_argument("plant engine mujoco: the moving mass of MuJoCo's model of \"" + path +
                                  "\" is " + number(mujoco_mass) + " kg, rmc's model has " +
                                  number(rmc_mass) +
                                  " kg (give the payload to both: PlantOptions::payload and the model)");
    }
    mj_data_ = mj_makeData(mj_model_);
    if (!mj_data_) throw std::invalid_argument("plant engine mujoco: cannot allocate MuJoCo's data");
  } catch (...) {
    mj_deleteModel(mj_model_);
    mj_model_ = nullptr;
    throw;
  }
}

MujocoPlantEngine::MujocoPlantEngine(const MujocoPlantEngine& other)
    : options_(other.options_),
      urdf_text_(other.urdf_text_),
      qpos_address_(other.qpos_address_),
      dof_address_(other.dof_address_) {
  mj_model_ = mj_copyModel(nullptr, other.mj_model_);
  mj_data_ = mj_model_ ? mj_makeData(mj_model_) : nullptr;
  if (!mj_data_) {
    if (mj_model_) mj_deleteModel(mj_model_);
    throw std::bad_alloc();
  }
}

MujocoPlantEngine::~MujocoPlantEngine() {
  if (mj_data_) mj_deleteData(mj_data_);
  if (mj_model_) mj_deleteModel(mj_model_);
}

std::unique_ptr<PlantEngine> MujocoPlantEngine::clone() const {
  return std::make_unique<MujocoPlantEngine>(*this);
}

std::string MujocoPlantEngine::version() {
  return mj_versionString();
}

void MujocoPlantEngine::setState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  mj_resetData(mj_model_, mj_data_);
  for (Eigen::Index i = 0; i < q.size(); ++i) mj_data_->qpos[qpos_address_[i]] = q[i];
  for (Eigen::Index i = 0; i < qd.size(); ++i) mj_data_->qvel[dof_address_[i]] = qd[i];
}

void MujocoPlantEngine::addPlantForces(const mjModel_* m, mjData_* d) const {
  if (m != mj_model_ || d != mj_data_) return;
  const bool disturbed = d->time >= options_.disturbance_start_s;
  for (Eigen::Index i = 0; i < dof_address_.size(); ++i) {
    const int v = dof_address_[i];
    const double qd = d->qvel[v];
    const double disturbance = disturbed ? options_.disturbance_torque[i] : 0.0;
    d->qfrc_passive[v] +=
        disturbance - (options_.viscous_friction[i] * qd +
                       options_.coulomb_friction[i] * std::tanh(qd / options_.coulomb_velocity));
  }
}

void MujocoPlantEngine::advance(
    double time, double dt, const Eigen::VectorXd& applied, Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (!q.allFinite() || !qd.allFinite()) {  // diverged before: stays diverged
    q.setConstant(kNaN);
    qd.setConstant(kNaN);
    return;
  }
  const int n = static_cast<int>(q.size());
  const double h = dt / options_.substeps;
  mj_model_->opt.timestep = h;
  for (int i = 0; i < n; ++i) {
    mj_data_->qpos[qpos_address_[i]] = q[i];
    mj_data_->qvel[dof_address_[i]] = qd[i];
    mj_data_->qfrc_applied[dof_address_[i]] = applied[i];
  }
  const auto rejected = [this] {
    return mj_data_->warning[mjWARN_BADQPOS].number + mj_data_->warning[mjWARN_BADQVEL].number +
           mj_data_->warning[mjWARN_BADQACC].number;
  };
  const int rejected_before = rejected();
  const MujocoPlantEngine* previous = tls_active_engine;
  tls_active_engine = this;
  for (int s = 0; s < options_.substeps; ++s) {
    mj_data_->time = time + s * h;  // the stage times of engine rmc: t + s h, + h/2, + h
    mj_step(mj_model_, mj_data_);
    if (rejected() != rejected_before) break;
  }
  tls_active_engine = previous;
  if (rejected() != rejected_before) {  // MuJoCo reset the state to the initial pose: report the divergence
    mj_data_->warning[mjWARN_BADQPOS].number = mj_data_->warning[mjWARN_BADQVEL].number =
        mj_data_->warning[mjWARN_BADQACC].number = 0;
    q.setConstant(kNaN);
    qd.setConstant(kNaN);
    return;
  }
  for (int i = 0; i < n; ++i) {
    q[i] = mj_data_->qpos[qpos_address_[i]];
    qd[i] = mj_data_->qvel[dof_address_[i]];
  }
}

Eigen::MatrixXd MujocoPlantEngine::massMatrix(const Eigen::VectorXd& q) {
  setState(q, Eigen::VectorXd::Zero(q.size()));
  mj_forward(mj_model_, mj_data_);
  std::vector<mjtNum> dense(static_cast<std::size_t>(mj_model_->nv * mj_model_->nv));
  mj_fullM(mj_model_, dense.data(), mj_data_->qM);
  const Eigen::Index n = q.size();
  Eigen::MatrixXd M(n, n);
  for (Eigen::Index r = 0; r < n; ++r) {
    for (Eigen::Index c = 0; c < n; ++c)
      M(r, c) = dense[static_cast<std::size_t>(dof_address_[r] * mj_model_->nv + dof_address_[c])];
  }
  return M;
}

Eigen::VectorXd MujocoPlantEngine::bias(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  setState(q, qd);
  mj_forward(mj_model_, mj_data_);
  Eigen::VectorXd b(q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) b[i] = mj_data_->qfrc_bias[dof_address_[i]];
  return b;
}

Eigen::VectorXd MujocoPlantEngine::inverseDynamics(const Eigen::VectorXd& q,
                                                   const Eigen::VectorXd& qd,
                                                   const Eigen::VectorXd& qdd) {
  setState(q, qd);
  for (Eigen::Index i = 0; i < qdd.size(); ++i) mj_data_->qacc[dof_address_[i]] = qdd[i];
  mj_inverse(mj_model_, mj_data_);  // no callback forces: tls_active_engine is not this engine here
  Eigen::VectorXd tau(q.size());
  for (Eigen::Index i = 0; i < q.size(); ++i) tau[i] = mj_data_->qfrc_inverse[dof_address_[i]];
  return tau;
}

// MuJoCo computes energies only with mjENBL_ENERGY, which the plant's steps do not need.
double MujocoPlantEngine::kineticEnergy(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  setState(q, qd);
  mj_model_->opt.enableflags |= mjENBL_ENERGY;
  mj_forward(mj_model_, mj_data_);
  mj_energyPos(mj_model_, mj_data_);
  mj_energyVel(mj_model_, mj_data_);
  mj_model_->opt.enableflags &= ~mjENBL_ENERGY;
  return mj_data_->energy[1];
}

double MujocoPlantEngine::potentialEnergy(const Eigen::VectorXd& q) {
  setState(q, Eigen::VectorXd::Zero(q.size()));
  mj_model_->opt.enableflags |= mjENBL_ENERGY;
  mj_forward(mj_model_, mj_data_);
  mj_energyPos(mj_model_, mj_data_);
  mj_model_->opt.enableflags &= ~mjENBL_ENERGY;
  return mj_data_->energy[0];
}

}  // namespace rmc::sim
