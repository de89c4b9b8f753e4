// Network and security options: every bad value is refused before a vendor sees it, with the key and the
// expected form in the message; keystore lookup names each missing file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "rmc/transport/transport.hpp"

namespace tr = rmc::transport;

namespace {

std::string joined(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

}  // namespace

TEST(NetworkOptions, ValidUnicastAndDiscoveryServerPass) {
  tr::ParticipantOptions options;
  options.backend = "fastdds";
  options.peers = {"10.0.0.1", "10.0.0.2"};
  options.interface_address = "10.0.0.2";
  options.fastdds_discovery_server = "10.0.0.1:11811";
  EXPECT_TRUE(tr::checkNetworkOptions(options).empty()) << joined(tr::checkNetworkOptions(options));
}

TEST(NetworkOptions, BadAddressesAreNamedWithTheirKey) {
  tr::ParticipantOptions options;
  options.backend = "fastdds";
  options.peers = {"10.0.0.1", "robot.local", "10.0.0.300"};
  options.interface_address = "eth0";
  options.fastdds_discovery_server = "10.0.0.1";
  const std::vector<std::string> errors = tr::checkNetworkOptions(options);
  ASSERT_EQ(errors.size(), 4u) << joined(errors);
  EXPECT_NE(errors[0].find("transport.peers: \"robot.local\" is not an IPv4 address"), std::string::npos);
  EXPECT_NE(errors[1].find("\"10.0.0.300\""), std::string::npos);
  EXPECT_NE(errors[2].find("transport.interface: \"eth0\""), std::string::npos);
  EXPECT_NE(errors[3].find("transport.fastdds_discovery_server: \"10.0.0.1\" is not IPv4:PORT"), std::string::npos);
}

TEST(NetworkOptions, DiscoveryServerIsFastDdsOnly) {
  tr::ParticipantOptions options;
  options.backend = "cyclonedds";
  options.name = "controller";
  options.fastdds_discovery_server = "10.0.0.1:11811";
  const std::string text = joined(tr::checkNetworkOptions(options));
  EXPECT_NE(text.find("Fast DDS protocol"), std::string::npos) << text;
  EXPECT_NE(text.find("\"controller\" uses cyclonedds"), std::string::npos) << text;
}

TEST(NetworkOptions, SecuredDomainsEndAt230) {
  tr::ParticipantOptions options;
  options.backend = "cyclonedds";
  options.security.identity_certificate = "/k/cert.pem";
  options.domain_id = 230;
  EXPECT_TRUE(tr::checkNetworkOptions(options).empty());
  options.domain_id = 231;
  EXPECT_NE(joined(tr::checkNetworkOptions(options)).find("domain 231"), std::string::npos);
}

TEST(NetworkOptions, PortRange) {
  std::string host;
  int port = 0;
  EXPECT_TRUE(tr::splitHostPort("192.168.1.5:11811", host, port));
  EXPECT_EQ(host, "192.168.1.5");
  EXPECT_EQ(port, 11811);
  EXPECT_FALSE(tr::splitHostPort("192.168.1.5:0", host, port));
  EXPECT_FALSE(tr::splitHostPort("192.168.1.5:65536", host, port));
  EXPECT_FALSE(tr::splitHostPort("192.168.1.5:-1", host, port));
  EXPECT_FALSE(tr::splitHostPort("host:11811", host, port));
}

TEST(NetworkOptions, LoopbackExcludesPeers) {
  tr::ParticipantOptions options;
  options.loopback_only = true;
  options.peers = {"10.0.0.1"};
  EXPECT_NE(joined(tr::checkNetworkOptions(options)).find("transport.loopback_only"), std::string::npos);
}

TEST(NetworkOptions, MakeParticipantRefusesBadPeersBeforeTheVendor) {
  tr::ParticipantOptions options;
  options.backend = "inprocess";
  options.peers = {"not-an-address"};
  try {
    (void)tr::makeParticipant(options);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"not-an-address\""), std::string::npos) << e.what();
  }
}

TEST(Keystore, FilesOfAnEnclaveAndEveryMissingOneNamed) {
  namespace fs = std::filesystem;
  const fs::path root = fs::temp_directory_path() / ("rmc_keystore_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::remove_all(root);
  const fs::path enclave = root / "enclaves" / "rmc" / "bridge";
  fs::create_directories(enclave);
  for (const char* name : {"identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem"})
    std::ofstream(enclave / name) << "x";
  try {
    (void)tr::securityFilesFromKeystore(root.string(), "/rmc/bridge");
    FAIL() << "expected a missing-file error";
  } catch (const std::runtime_error& e) {
    const std::string text = e.what();
    EXPECT_NE(text.find("enclave /rmc/bridge"), std::string::npos) << text;
    EXPECT_NE(text.find("governance.p7s"), std::string::npos) << text;
    EXPECT_NE(text.find("permissions.p7s"), std::string::npos) << text;
    EXPECT_EQ(text.find("key.pem"), std::string::npos) << text;
  }
  std::ofstream(enclave / "governance.p7s") << "x";
  std::ofstream(enclave / "permissions.p7s") << "x";
  const tr::SecurityFiles files = tr::securityFilesFromKeystore(root.string(), "/rmc/bridge");
  EXPECT_TRUE(files.enabled());
  EXPECT_EQ(files.identity_certificate, (enclave / "cert.pem").string());
  EXPECT_EQ(files.permissions, (enclave / "permissions.p7s").string());
  EXPECT_TRUE(fs::path(files.governance).is_absolute());
  EXPECT_THROW((void)tr::securityFilesFromKeystore(root.string(), "rmc/bridge"), std::runtime_error);
  EXPECT_THROW((void)tr::securityFilesFromKeystore("", "/rmc/bridge"), std::runtime_error);
  fs::remove_all(root);
}
