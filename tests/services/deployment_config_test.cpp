// The deployment config declared once (services/common/deployment_config.cpp): config/rmc.yaml is generated from
// the declarations, and their defaults are the ones the code applies.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/deployment_config.hpp"
#include "common/service.hpp"
#include "rmc/safety/safety_supervisor.hpp"

namespace {

namespace svc = rmc::services;
namespace tr = rmc::transport;
const std::string kSource = RMC_SOURCE_DIR;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(DeploymentConfig, TheReferenceFileIsGeneratedFromTheDeclarations) {
  const std::string generated = svc::deploymentReferenceYaml();
  const std::string checked_in = readFile(kSource + "/config/rmc.yaml");
  if (generated != checked_in) {
    const std::string out = std::string(RMC_BINARY_DIR) + "/rmc.yaml.generated";
    std::ofstream(out) << generated;
    FAIL() << "config/rmc.yaml differs from the declarations in services/common/deployment_config.cpp; the generated "
              "file is "
           << out << " (cp it to config/rmc.yaml)";
  }
  // It is a valid deployment config whose every value is the default.
  const YAML::Node root = YAML::Load(generated);
  for (const svc::DeploymentKey& key : svc::deploymentKeys()) {
    YAML::Node node = YAML::Clone(root);
    std::stringstream path(key.path);
    for (std::string part; std::getline(path, part, '.');) node = node[part];
    ASSERT_TRUE(node.IsDefined()) << key.path;
    EXPECT_EQ(YAML::Dump(node), YAML::Dump(YAML::Load(key.default_yaml))) << key.path;
  }
}

TEST(DeploymentConfig, TheBridgeSupervisorDefaultsAreTheCodes) {
  const rmc::safety::SupervisorConfig c = rmc::safety::bridgeSupervisorDefaults(1e-3, false);
  auto number = [](const char* key) { return svc::deploymentDefault(std::string("bridge.supervisor.") + key).as<double>(); };
  auto flag = [](const char* key) { return svc::deploymentDefault(std::string("bridge.supervisor.") + key).as<bool>(); };
  EXPECT_DOUBLE_EQ(number("command_timeout_ms"), c.command_timeout_s * 1e3);
  EXPECT_DOUBLE_EQ(number("max_torque_rate"), c.max_torque_rate);
  EXPECT_DOUBLE_EQ(number("stop_gain"), c.stop_gain);
  EXPECT_DOUBLE_EQ(number("stop_velocity_tolerance"), c.stop_velocity_tolerance);
  EXPECT_DOUBLE_EQ(number("hold_kp"), c.hold_kp);
  EXPECT_DOUBLE_EQ(number("hold_kd"), c.hold_kd);
  EXPECT_DOUBLE_EQ(number("fallback_effort"), c.fallback_effort);
  EXPECT_DOUBLE_EQ(number("position_limit_margin"), c.position_limit_margin);
  EXPECT_DOUBLE_EQ(number("velocity_limit_factor"), c.velocity_limit_factor);
  EXPECT_DOUBLE_EQ(number("reactivate_delay_ms"), c.reactivate_delay_s * 1e3);
  EXPECT_EQ(flag("check_position_limits"), c.check_position_limits);
  EXPECT_EQ(flag("check_velocity_limits"), c.check_velocity_limits);
  EXPECT_EQ(flag("auto_enable"), c.auto_enable);
  EXPECT_DOUBLE_EQ(number("stop_deceleration"), rmc::safety::kDefaultStopDeceleration);
  // One value everywhere: the struct's own default is the bridge's (was 100 in the header, 1000 in the bridge).
  EXPECT_DOUBLE_EQ(rmc::safety::SupervisorConfig{}.fallback_effort, c.fallback_effort);
}

svc::ServiceSetup setupWith(const std::string& config) {
  svc::CommonOptions o;
  o.scenario = kSource + "/config/scenarios/planar2_pd_gravity.yaml";
  o.config = config;
  return svc::makeServiceSetup(o, tr::role::kController);
}

TEST(DeploymentConfig, TheTransportDefaultsAreTheCodesAndTheReferenceFileChangesNothing) {
  for (const char* env : {"RMC_DDS", "RMC_DDS_DOMAIN", "RMC_DDS_LOOPBACK", "RMC_SECURITY_ENABLE"}) unsetenv(env);
  const svc::ServiceSetup none = setupWith("");
  EXPECT_EQ(none.participant.backend, svc::deploymentDefault("transport.dds").as<std::string>());
  EXPECT_EQ(none.participant.backend, tr::ParticipantOptions{}.backend);
  EXPECT_EQ(none.participant.domain_id, svc::deploymentDefault("transport.domain").as<int>());
  EXPECT_EQ(none.participant.loopback_only, svc::deploymentDefault("transport.loopback_only").as<bool>());
  EXPECT_EQ(none.participant.fastdds_shared_memory, tr::ParticipantOptions{}.fastdds_shared_memory);
  EXPECT_EQ(none.participant.fastdds_shared_memory,
            svc::deploymentDefault("transport.fastdds_shared_memory").as<bool>());
  EXPECT_EQ(none.qos_settings.estimate_deadline_periods,
            svc::deploymentDefault("transport.estimate_deadline_periods").as<int>());
  EXPECT_EQ(none.qos_settings.lockstep_step_timeout_s,
            svc::deploymentDefault("transport.lockstep_step_timeout_s").as<double>());

  const svc::ServiceSetup reference = setupWith(kSource + "/config/rmc.yaml");
  EXPECT_EQ(reference.participant.backend, none.participant.backend);
  EXPECT_EQ(reference.participant.domain_id, none.participant.domain_id);
  EXPECT_EQ(reference.participant.loopback_only, none.participant.loopback_only);
  EXPECT_EQ(reference.participant.fastdds_shared_memory, none.participant.fastdds_shared_memory);
  EXPECT_EQ(reference.participant.peers, none.participant.peers);
  EXPECT_EQ(reference.security_enclave, none.security_enclave);
  EXPECT_EQ(reference.qos_settings.estimate_deadline_periods, none.qos_settings.estimate_deadline_periods);
  for (std::size_t t = 0; t < tr::kTopicCount; ++t) {
    const auto topic = static_cast<tr::TopicId>(t);
    EXPECT_EQ(reference.qos[topic].deadline, none.qos[topic].deadline) << t;
    EXPECT_EQ(reference.qos[topic].depth, none.qos[topic].depth) << t;
  }
}

TEST(DeploymentConfig, AnUnknownKeyListsTheDeclaredOnes) {
  const std::string path = std::string(RMC_BINARY_DIR) + "/deployment_unknown_key.yaml";
  std::ofstream(path) << "transport: {domian: 3, security: {enabeld: true}}\n";
  try {
    setupWith(path);
    FAIL() << "accepted";
  } catch (const std::exception& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("transport.domian: unknown key, expected dds, domain, loopback_only"), std::string::npos) << what;
    EXPECT_NE(what.find("security or qos"), std::string::npos) << what;
    EXPECT_NE(what.find("transport.security.enabeld: unknown key, expected enabled, keystore or enclave"),
              std::string::npos)
        << what;
  }
}

}  // namespace
