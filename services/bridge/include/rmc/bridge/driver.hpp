// The hardware boundary of the bridge, as a lifecycle (ros2_control style):
//   configure -> activate -> (read, write)* -> deactivate
// Every call returns a DriverStatus; on any error the bridge stops calling read/write and calls deactivate(),
// which must leave the hardware safe (zero torque, brakes engaged) whatever state it is in.
//
// Drivers are plugins: a shared library exporting the two C symbols below, loaded by the bridge with
// `--driver NAME` (librmc_driver_NAME.so in the lib/ folder beside the bridge's bin/, e.g. build/lib/) or
// `--driver /path/to/plugin.so` (any value with a / or ending in .so is a path).
// A driver knows this interface and its robot's SDK only: nothing of DDS, controllers or the supervisor.
// services/README.md ("Writing a driver plugin") walks through adding one.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "rmc/dynamics/model.hpp"

namespace rmc::bridge {

inline constexpr int kDriverApiVersion = 1;

enum class DriverStatus : int {
  kOk = 0,
  kError = 1,          // hardware / SDK error (message in lastError())
  kInvalidConfig = 2,  // configure(): bad or missing configuration
  kNotReady = 3,       // called in the wrong lifecycle state
  kTimeout = 4,        // no answer from the hardware in time
};
const char* toString(DriverStatus status);

struct DriverConfig {
  const rmc::dynamics::Model* model = nullptr;  // the robot as the bridge knows it (joint order, limits)
  double period_s = 1e-3;                        // control period
  // The driver's own options as a YAML map: the robot file's `driver.options`, or the bridge config's
  // `bridge.driver_options` (which wins). The sim driver's (its plant) are documented in docs/robot.md and built by
  // rmc::bridge::simDriverOptions().
  std::string options_yaml;
  std::string config_directory;                  // the robot file's folder: relative paths in the options
};

// One measurement. The bridge sizes the vectors to the model's dof before the first read.
struct DriverState {
  double t = 0.0;                  // hardware time of the measurement [s] (sim: plant time)
  Eigen::VectorXd q, qd;           // [rad | m], [rad/s | m/s]
  Eigen::VectorXd tau_measured;    // torque applied over the last period [N m | N]
  bool tau_clamped = false;        // the driver (or hardware) clamped the last written torque
};

class Driver {
 public:
  virtual ~Driver() = default;
  virtual const char* name() const = 0;
  virtual DriverStatus configure(const DriverConfig& config) = 0;
  virtual DriverStatus activate() = 0;
  // The newest measurement. The sim driver advances its plant over one period with the torque of the last
  // write() here (the first read after activate() returns the initial state without advancing).
  virtual DriverStatus read(DriverState& state) = 0;
  // Torque for the coming period. The bridge calls it only with finite, clamped, rate-limited torques.
  virtual DriverStatus write(const Eigen::VectorXd& tau) = 0;
  // Zero torque, brakes. Must be safe to call in any state, repeatedly.
  virtual DriverStatus deactivate() = 0;
  virtual std::string lastError() const = 0;
};

}  // namespace rmc::bridge

// The plugin's exports (extern "C": found by name with dlsym). Build the plugin with the same compiler and
// rmc headers as the bridge; the bridge refuses a plugin whose rmc_driver_api_version() differs.
extern "C" {
int rmc_driver_api_version();
rmc::bridge::Driver* rmc_create_driver();   // ownership passes to the bridge (deleted with `delete`)
}
