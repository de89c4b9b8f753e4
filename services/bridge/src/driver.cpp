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

#include <yaml-cpp/yaml.h>

#include "rmc/bridge/sim_driver_options.hpp"

namespace rmc::bridge {

std::string simDriverOptions(const std::string& scenario, const std::vector<std::string>& overrides) {
  YAML::Emitter out;
  out << YAML::Flow << YAML::BeginMap << YAML::Key << "scenario" << YAML::Value << scenario;
  out << YAML::Key << "overrides" << YAML::Value << YAML::BeginSeq;
  for (const std::string& o : overrides) out << o;
  out << YAML::EndSeq << YAML::EndMap;
  return out.c_str();
}

}  // namespace rmc::bridge
