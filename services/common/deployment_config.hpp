// The deployment config (--config FILE; config/rmc.yaml): every key declared once here, with its default, unit or
// range and description. config/rmc.yaml is generated from this table (ctest
// DeploymentConfig.TheReferenceFileIsGeneratedFromTheDeclarations fails when the checked-in file differs and writes
// the generated one into the build folder), the transport loader takes its defaults and its "unknown key, expected
// ..." lists from it, and tests check the defaults against the code that applies them (bridgeSupervisorDefaults,
// the transport's ParticipantOptions) and that the reference file changes nothing.
#pragma once

#include <yaml-cpp/yaml.h>

#include <string>
#include <string_view>
#include <vector>

namespace rmc::services {

struct DeploymentKey {
  std::string path;          // "transport.dds", "bridge.supervisor.hold_kp"
  std::string default_yaml;  // the default as YAML ("cyclonedds", "0", "[]", "\"\"")
  std::string comment;       // unit or range, meaning, the flag that overrides it
};

// In the order of config/rmc.yaml.
const std::vector<DeploymentKey>& deploymentKeys();

// The default of `path` (throws std::out_of_range naming the key when it is not declared).
YAML::Node deploymentDefault(std::string_view path);

// The keys directly under `section` ("transport", "bridge.supervisor"), for "unknown key, expected ..." messages.
std::vector<std::string> deploymentKeysUnder(std::string_view section);
// "a, b, c or d"
std::string deploymentKeyList(std::string_view section);

// The text of config/rmc.yaml.
std::string deploymentReferenceYaml();

}  // namespace rmc::services
