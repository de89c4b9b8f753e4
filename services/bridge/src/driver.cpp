#include "rmc/bridge/driver.hpp"

namespace rmc::bridge {

const char* toString(DriverStatus status) {
  switch (status) {
    case DriverStatus::kOk: return "ok";
    case DriverStatus::kError: return "error";
    case DriverStatus::kInvalidConfig: return "invalid configuration";
    case DriverStatus::kNotReady: return "not ready";
    case DriverStatus::kTimeout: return "timeout";
  }
  return "unknown status";
}

}  // namespace rmc::bridge
