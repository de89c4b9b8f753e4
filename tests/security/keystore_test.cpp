// deploy/security/rmc-keystore: the keystore it creates (SROS2 layout), what `verify` catches, the permissions
// it grants (parsed from the XML: exactly the rules of issue 5, and what the code of each service uses),
// add-enclave, rotate, and its errors on bad input. The shared keystore comes from the ctest fixture
// security.keystore_setup (RMC_TEST_KEYSTORE); tests that modify a keystore work on a copy.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "run_command.hpp"

namespace {

namespace fs = std::filesystem;
using rmc::test::runCommand;
using Topics = std::set<std::string>;

const std::string kTool = std::string(RMC_SOURCE_DIR) + "/deploy/security/rmc-keystore";
const std::string kEnclaveFiles[] = {"cert.pem", "key.pem", "identity_ca.cert.pem", "permissions_ca.cert.pem",
                                     "governance.p7s", "permissions.xml", "permissions.p7s"};
const std::string kServices[] = {"bridge", "controller", "trajectory", "estimator", "recorder", "cli", "observer"};

std::string keystore() {
  const char* k = std::getenv("RMC_TEST_KEYSTORE");
  return k ? k : std::string(RMC_BINARY_DIR) + "/tests/security/keystore";
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

// Runs the tool with stderr merged into the output.
rmc::test::CommandResult tool(const std::string& args) { return runCommand(kTool + " " + args + " 2>&1"); }

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A private copy of the fixture keystore (symlinks kept).
class KeystoreCopy {
 public:
  explicit KeystoreCopy(const std::string& name) {
    dir_ = fs::path(RMC_BINARY_DIR) / "tests/security/work" / name;
    fs::remove_all(dir_);
    fs::create_directories(dir_.parent_path());
    fs::copy(keystore(), dir_, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  }
  ~KeystoreCopy() { fs::remove_all(dir_); }
  std::string str() const { return dir_.string(); }
  fs::path enclave(const std::string& name) const { return dir_ / "enclaves/rmc" / name; }

 private:
  fs::path dir_;
};

struct Grants {
  Topics publish, subscribe;
  std::string subject, default_rule;
  int allow_rules = 0, deny_rules = 0;
};

// Parses permissions.xml: the topics of the publish and subscribe sections of every allow rule.
Grants parsePermissions(const fs::path& file) {
  tinyxml2::XMLDocument doc;
  Grants g;
  EXPECT_EQ(doc.LoadFile(file.c_str()), tinyxml2::XML_SUCCESS) << file;
  auto* grant = doc.FirstChildElement("dds") ? doc.FirstChildElement("dds")->FirstChildElement("permissions") : nullptr;
  grant = grant ? grant->FirstChildElement("grant") : nullptr;
  EXPECT_NE(grant, nullptr) << file << ": no dds/permissions/grant";
  if (!grant) return g;
  EXPECT_EQ(grant->NextSiblingElement("grant"), nullptr) << file << ": more than one grant";
  if (auto* s = grant->FirstChildElement("subject_name")) g.subject = s->GetText() ? s->GetText() : "";
  if (auto* d = grant->FirstChildElement("default")) g.default_rule = d->GetText() ? d->GetText() : "";
  for (auto* rule = grant->FirstChildElement("allow_rule"); rule; rule = rule->NextSiblingElement("allow_rule")) {
    ++g.allow_rules;
    for (const char* section : {"publish", "subscribe"})
      for (auto* s = rule->FirstChildElement(section); s; s = s->NextSiblingElement(section))
        for (auto* topics = s->FirstChildElement("topics"); topics; topics = topics->NextSiblingElement("topics"))
          for (auto* t = topics->FirstChildElement("topic"); t; t = t->NextSiblingElement("topic"))
            (std::string(section) == "publish" ? g.publish : g.subscribe).insert(t->GetText() ? t->GetText() : "");
  }
  for (auto* rule = grant->FirstChildElement("deny_rule"); rule; rule = rule->NextSiblingElement("deny_rule")) ++g.deny_rules;
  return g;
}

Topics topics(std::initializer_list<const char*> keys, const std::string& robot = "*") {
  Topics t;
  for (const char* k : keys) t.insert("rmc/" + robot + "/" + k);
  return t;
}

const Topics kAll = topics({"joint_state", "setpoint", "estimate", "torque_command", "goal", "status", "safety_event",
                            "safety_request", "diagnostics", "parameter_request", "parameter_reply"});

// ---- layout and verify -------------------------------------------------------------------------------------

TEST(Keystore, HasTheSros2LayoutWithOneEnclavePerService) {
  const fs::path ks = keystore();
  for (const char* f : {"public/ca.cert.pem", "public/identity_ca.cert.pem", "public/permissions_ca.cert.pem",
                        "private/ca.key.pem", "enclaves/governance.xml", "enclaves/governance.p7s"})
    EXPECT_TRUE(fs::is_regular_file(ks / f)) << (ks / f);
  for (const std::string& s : kServices)
    for (const std::string& f : kEnclaveFiles)
      EXPECT_TRUE(fs::is_regular_file(ks / "enclaves/rmc" / s / f)) << (ks / "enclaves/rmc" / s / f);
  // Private keys are readable by the owner only.
  const auto perms = fs::status(ks / "enclaves/rmc/bridge/key.pem").permissions();
  EXPECT_EQ(perms & (fs::perms::group_all | fs::perms::others_all), fs::perms::none);
  // EC P-256 identities.
  const auto key = runCommand("openssl pkey -in " + quote((ks / "enclaves/rmc/controller/key.pem").string()) +
                              " -noout -text 2>&1");
  EXPECT_NE(key.out.find("prime256v1"), std::string::npos) << key.out;
}

TEST(Keystore, VerifyPassesOnAFreshKeystore) {
  const auto r = tool("verify " + quote(keystore()));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("OK"), std::string::npos) << r.out;
}

TEST(Keystore, VerifyNamesATamperedPermissionsXml) {
  KeystoreCopy ks("tampered_xml");
  const fs::path xml = ks.enclave("trajectory") / "permissions.xml";
  std::string text = readFile(xml);
  const auto at = text.find("rmc/*/setpoint");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 14, "rmc/*/torque_command");
  std::ofstream(xml) << text;
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find(xml.string() + ": differs from the document signed in"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("bridge/"), std::string::npos) << "only the tampered enclave is reported:\n" << r.out;
}

TEST(Keystore, VerifyNamesATamperedPermissionsSignature) {
  KeystoreCopy ks("tampered_p7s");
  const fs::path p7s = ks.enclave("trajectory") / "permissions.p7s";
  std::string text = readFile(p7s);
  const auto at = text.find("rmc/*/setpoint");
  ASSERT_NE(at, std::string::npos) << "the signed document is in clear text (smime -text)";
  text.replace(at, 14, "rmc/*/torque_command");
  std::ofstream(p7s) << text;
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find(p7s.string() + ": signature does not verify"), std::string::npos) << r.out;
}

TEST(Keystore, VerifyNamesATamperedGovernance) {
  KeystoreCopy ks("tampered_governance");
  const fs::path p7s = fs::path(ks.str()) / "enclaves/governance.p7s";
  std::string text = readFile(p7s);
  const auto at = text.find("<allow_unauthenticated_participants>false");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 41, "<allow_unauthenticated_participants>true");
  std::ofstream(p7s) << text;
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find(p7s.string() + ": signature does not verify"), std::string::npos) << r.out;
  // Every enclave's copy now differs from the keystore's governance.
  EXPECT_NE(r.out.find((ks.enclave("bridge") / "governance.p7s").string() + ": differs"), std::string::npos) << r.out;
}

TEST(Keystore, VerifyNamesACertificateOfAnotherCa) {
  KeystoreCopy ks("foreign_cert");
  const fs::path foreign = fs::path(keystore()).parent_path() / "foreign/enclaves/rmc/controller";
  ASSERT_TRUE(fs::exists(foreign / "cert.pem")) << "fixture: the second keystore " << foreign;
  fs::copy_file(foreign / "cert.pem", ks.enclave("controller") / "cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(foreign / "key.pem", ks.enclave("controller") / "key.pem", fs::copy_options::overwrite_existing);
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find((ks.enclave("controller") / "cert.pem").string() + ": does not chain to the keystore CA"),
            std::string::npos)
      << r.out;
}

TEST(Keystore, VerifyNamesAKeyThatIsNotTheCertificates) {
  KeystoreCopy ks("swapped_key");
  fs::copy_file(ks.enclave("bridge") / "key.pem", ks.enclave("controller") / "key.pem", fs::copy_options::overwrite_existing);
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find((ks.enclave("controller") / "key.pem").string() + ": does not belong to"), std::string::npos) << r.out;
}

TEST(Keystore, VerifyNamesExpiredPermissions) {
  KeystoreCopy ks("expired_permissions");
  const fs::path dir = ks.enclave("estimator");
  std::string text = readFile(dir / "permissions.xml");
  const std::regex not_after("<not_after>[^<]*</not_after>");
  text = std::regex_replace(text, not_after, "<not_after>2020-01-01T00:00:00</not_after>");
  std::ofstream(dir / "permissions.xml") << text;
  // Re-signed with the keystore's own CA: the signature is good, the validity is not.
  const std::string sign = "openssl smime -sign -text -in " + quote((dir / "permissions.xml").string()) + " -out " +
                           quote((dir / "permissions.p7s").string()) + " -signer " +
                           quote(ks.str() + "/public/ca.cert.pem") + " -inkey " + quote(ks.str() + "/private/ca.key.pem");
  ASSERT_EQ(runCommand(sign + " 2>&1").exit_code, 0);
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find((dir / "permissions.p7s").string() + ": validity not_after \"2020-01-01T00:00:00\" has passed"),
            std::string::npos)
      << r.out;
}

TEST(Keystore, VerifyNamesAMissingFile) {
  KeystoreCopy ks("missing_file");
  fs::remove(ks.enclave("recorder") / "permissions.p7s");
  const auto r = tool("verify " + quote(ks.str()));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find((ks.enclave("recorder") / "permissions.p7s").string() + ": missing"), std::string::npos) << r.out;
}

// ---- permissions ------------------------------------------------------------------------------------------

TEST(Keystore, PermissionsGrantExactlyTheRulesOfEachService) {
  const std::map<std::string, std::pair<Topics, Topics>> expected = {
      {"bridge", {topics({"joint_state", "safety_event", "status", "parameter_reply"}),
                  topics({"torque_command", "estimate", "safety_request", "status", "parameter_request"})}},
      {"controller", {topics({"torque_command", "diagnostics", "status", "parameter_reply"}),
                      topics({"joint_state", "setpoint", "estimate", "status", "parameter_request"})}},
      {"trajectory", {topics({"setpoint", "status", "parameter_reply"}),
                      topics({"joint_state", "goal", "status", "parameter_request"})}},
      {"estimator", {topics({"estimate", "status", "parameter_reply"}),
                     topics({"joint_state", "setpoint", "status", "parameter_request"})}},
      {"recorder", {topics({"status"}), topics({"joint_state", "setpoint", "estimate", "torque_command", "diagnostics", "status"})}},
      {"cli", {topics({"goal", "safety_request", "parameter_request"}), kAll}},
      {"observer", {{}, kAll}},
  };
  for (const auto& [service, rules] : expected) {
    SCOPED_TRACE(service);
    const Grants g = parsePermissions(fs::path(keystore()) / "enclaves/rmc" / service / "permissions.xml");
    EXPECT_EQ(g.publish, rules.first);
    EXPECT_EQ(g.subscribe, rules.second);
    EXPECT_EQ(g.default_rule, "DENY");
    EXPECT_EQ(g.allow_rules, 1);
    EXPECT_EQ(g.deny_rules, 0);
  }
}

// The rules of issue 5, stated per topic: who may publish it.
TEST(Keystore, OnlyTheOwnerOfEachTopicMayPublishIt) {
  std::map<std::string, std::set<std::string>> publishers;
  for (const std::string& s : kServices)
    for (const std::string& t : parsePermissions(fs::path(keystore()) / "enclaves/rmc" / s / "permissions.xml").publish)
      publishers[t].insert(s);
  using S = std::set<std::string>;
  EXPECT_EQ(publishers["rmc/*/joint_state"], S{"bridge"});
  EXPECT_EQ(publishers["rmc/*/safety_event"], S{"bridge"});
  EXPECT_EQ(publishers["rmc/*/torque_command"], S{"controller"});
  EXPECT_EQ(publishers["rmc/*/setpoint"], S{"trajectory"});
  EXPECT_EQ(publishers["rmc/*/estimate"], S{"estimator"});
  EXPECT_EQ(publishers["rmc/*/diagnostics"], S{"controller"});
  EXPECT_EQ(publishers["rmc/*/goal"], S{"cli"});
  EXPECT_EQ(publishers["rmc/*/safety_request"], S{"cli"});
  EXPECT_EQ(publishers["rmc/*/status"], (S{"bridge", "controller", "trajectory", "estimator", "recorder"}));
  EXPECT_EQ(publishers["rmc/*/parameter_request"], S{"cli"});
  EXPECT_EQ(publishers["rmc/*/parameter_reply"], (S{"bridge", "controller", "estimator", "trajectory"}));
  EXPECT_EQ(publishers.size(), 11u);
}

// What each service's code creates (Publisher<TopicId::k...> / Subscriber<...>, StatusReporter = status out,
// StatusBoard = status in, SafetyEventWriter = safety_event out) must be granted, or the service fails at start
// under security; for the four services, nothing more is granted (least privilege).
TEST(Keystore, PermissionsCoverWhatTheCodeUses) {
  auto snake = [](const std::string& camel) {
    std::string out;
    for (char c : camel) {
      if (std::isupper(static_cast<unsigned char>(c)) && !out.empty()) out += '_';
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    return out;
  };
  auto scan = [&](std::initializer_list<const char*> files) {
    std::pair<Topics, Topics> used;
    const std::regex typed("(Publisher|Subscriber)<(?:tr::|rmc::transport::)?TopicId::k([A-Za-z]+)>");
    for (const char* f : files) {
      const std::string text = readFile(fs::path(RMC_SOURCE_DIR) / f);
      EXPECT_FALSE(text.empty()) << f;
      for (std::sregex_iterator it(text.begin(), text.end(), typed), end; it != end; ++it)
        ((*it)[1] == "Publisher" ? used.first : used.second).insert("rmc/*/" + snake((*it)[2]));
      if (std::regex_search(text, std::regex("\\bStatusReporter\\s+\\w+_;"))) used.first.insert("rmc/*/status");
      if (std::regex_search(text, std::regex("\\bStatusBoard\\s+\\w+_;"))) used.second.insert("rmc/*/status");
      if (std::regex_search(text, std::regex("\\bSafetyEventWriter\\s+\\w+_;"))) used.first.insert("rmc/*/safety_event");
      // The service kit (services/kit/kit.hpp) owns every service's status writer and status board.
      if (std::regex_search(text, std::regex("\\bServiceKit\\s+\\w+_;"))) {
        used.first.insert("rmc/*/status");
        used.second.insert("rmc/*/status");
      }
    }
    return used;
  };
  const std::map<std::string, std::pair<Topics, Topics>> code = {
      {"bridge", scan({"services/bridge/bridge_main.cpp", "services/kit/parameter_channel.hpp"})},
      {"controller", scan({"services/controller/controller_main.cpp", "services/kit/parameter_channel.hpp"})},
      {"trajectory", scan({"services/trajectory/trajectory_main.cpp", "services/kit/parameter_channel.hpp"})},
      {"estimator", scan({"services/estimator/estimator_main.cpp", "services/kit/parameter_channel.hpp"})},
      {"recorder", scan({"services/recorder/recorder.hpp"})},
      {"cli", scan({"cli/goal_command.cpp", "cli/param_command.cpp"})},
  };
  for (const auto& [service, used] : code) {
    SCOPED_TRACE(service);
    EXPECT_FALSE(used.first.empty() && used.second.empty()) << "the scan found nothing: did the code move?";
    const Grants g = parsePermissions(fs::path(keystore()) / "enclaves/rmc" / service / "permissions.xml");
    for (const std::string& t : used.first) EXPECT_TRUE(g.publish.count(t)) << "the code publishes " << t;
    for (const std::string& t : used.second) EXPECT_TRUE(g.subscribe.count(t)) << "the code subscribes " << t;
    if (service != "recorder" && service != "cli") {
      EXPECT_EQ(g.publish, used.first) << "granted beyond what the code publishes";
      EXPECT_EQ(g.subscribe, used.second) << "granted beyond what the code subscribes";
    }
  }
}

TEST(Keystore, PermissionsSubjectIsTheCertificatesSubjectInRfc2253Order) {
  for (const std::string& s : kServices) {
    const fs::path dir = fs::path(keystore()) / "enclaves/rmc" / s;
    const auto subject = runCommand("openssl x509 -in " + quote((dir / "cert.pem").string()) +
                                    " -noout -subject -nameopt RFC2253");
    ASSERT_EQ(subject.exit_code, 0);
    const std::string expected = "CN=/rmc/" + s + ",O=rmc";
    EXPECT_EQ(subject.out, "subject=" + expected + "\n");
    EXPECT_EQ(parsePermissions(dir / "permissions.xml").subject, expected);
  }
}

TEST(Keystore, GovernanceLocksTheDomain) {
  tinyxml2::XMLDocument doc;
  ASSERT_EQ(doc.LoadFile((keystore() + "/enclaves/governance.xml").c_str()), tinyxml2::XML_SUCCESS);
  auto* rule = doc.FirstChildElement("dds")->FirstChildElement("domain_access_rules")->FirstChildElement("domain_rule");
  ASSERT_NE(rule, nullptr);
  auto text = [&](tinyxml2::XMLElement* e, const char* name) {
    auto* c = e->FirstChildElement(name);
    return std::string(c && c->GetText() ? c->GetText() : "");
  };
  EXPECT_EQ(text(rule, "allow_unauthenticated_participants"), "false");
  EXPECT_EQ(text(rule, "enable_join_access_control"), "true");
  EXPECT_EQ(text(rule, "discovery_protection_kind"), "ENCRYPT");
  EXPECT_EQ(text(rule, "liveliness_protection_kind"), "ENCRYPT");
  auto* topic = rule->FirstChildElement("topic_access_rules")->FirstChildElement("topic_rule");
  ASSERT_NE(topic, nullptr);
  EXPECT_EQ(text(topic, "enable_read_access_control"), "true");
  EXPECT_EQ(text(topic, "enable_write_access_control"), "true");
  EXPECT_EQ(text(topic, "data_protection_kind"), "ENCRYPT");
  EXPECT_EQ(text(topic, "metadata_protection_kind"), "ENCRYPT");
}

// ---- add-enclave, rotate ---------------------------------------------------------------------------------

TEST(Keystore, AddEnclaveCreatesACustomIdentity) {
  KeystoreCopy ks("add_enclave");
  const auto r = tool("add-enclave " + quote(ks.str()) +
                      " /rmc/controller-b --publish torque_command,status --subscribe joint_state,setpoint,status");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Grants g = parsePermissions(fs::path(ks.str()) / "enclaves/rmc/controller-b/permissions.xml");
  EXPECT_EQ(g.publish, topics({"torque_command", "status"}));
  EXPECT_EQ(g.subscribe, topics({"joint_state", "setpoint", "status"}));
  EXPECT_EQ(g.subject, "CN=/rmc/controller-b,O=rmc");
  const auto v = tool("verify " + quote(ks.str()));
  EXPECT_EQ(v.exit_code, 0) << v.out;
  EXPECT_NE(v.out.find("8 enclaves"), std::string::npos) << v.out;
  // A second time: refused without --force.
  const auto again = tool("add-enclave " + quote(ks.str()) + " /rmc/controller-b --publish status");
  EXPECT_EQ(again.exit_code, 2);
  EXPECT_NE(again.out.find("enclave /rmc/controller-b exists"), std::string::npos) << again.out;
}

TEST(Keystore, AddEnclaveRejectsBadInput) {
  KeystoreCopy ks("add_enclave_bad");
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"rmc/x --publish status", "enclave \"rmc/x\": expected an absolute enclave path"},
      {"/rmc/../x --publish status", "enclave \"/rmc/../x\": expected an absolute enclave path"},
      {"'/rmc/a b' --publish status", "enclave \"/rmc/a b\": expected an absolute enclave path"},
      {"/rmc/x --publish torque", "--publish: unknown topic key \"torque\"; expected a comma-separated list of: joint_state,"},
      {"/rmc/x", "give --publish and/or --subscribe"},
      {"/rmc/x --publish status --color red", "unknown option \"--color\""},
  };
  for (const Case& c : cases) {
    const auto r = tool("add-enclave " + quote(ks.str()) + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(fs::path(ks.str()) / "enclaves/rmc/x"));
}

std::string fingerprint(const fs::path& cert) {
  return runCommand("openssl x509 -in '" + cert.string() + "' -noout -fingerprint -sha256").out;
}

TEST(Keystore, RotateRenewsKeysAndCertificatesFromTheSameCa) {
  KeystoreCopy ks("rotate");
  const std::string ca_before = readFile(fs::path(ks.str()) / "public/ca.cert.pem");
  const std::string controller_before = fingerprint(ks.enclave("controller") / "cert.pem");
  const std::string key_before = readFile(ks.enclave("controller") / "key.pem");
  const std::string bridge_before = fingerprint(ks.enclave("bridge") / "cert.pem");
  const Grants grants_before = parsePermissions(ks.enclave("controller") / "permissions.xml");
  const auto r = tool("rotate " + quote(ks.str()) + " /rmc/controller");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("restart the services"), std::string::npos) << r.out;
  EXPECT_EQ(readFile(fs::path(ks.str()) / "public/ca.cert.pem"), ca_before);
  EXPECT_NE(fingerprint(ks.enclave("controller") / "cert.pem"), controller_before);
  EXPECT_NE(readFile(ks.enclave("controller") / "key.pem"), key_before);
  EXPECT_EQ(fingerprint(ks.enclave("bridge") / "cert.pem"), bridge_before) << "only the named enclave rotates";
  const Grants grants_after = parsePermissions(ks.enclave("controller") / "permissions.xml");
  EXPECT_EQ(grants_after.publish, grants_before.publish);
  EXPECT_EQ(grants_after.subscribe, grants_before.subscribe);
  const auto v = tool("verify " + quote(ks.str()));
  EXPECT_EQ(v.exit_code, 0) << v.out;
  const auto unknown = tool("rotate " + quote(ks.str()) + " /rmc/nobody");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.out.find("enclave /rmc/nobody is not in"), std::string::npos) << unknown.out;
}

// ---- create ------------------------------------------------------------------------------------------------

TEST(Keystore, CreateRefusesANonEmptyDirectoryWithoutForce) {
  const fs::path dir = fs::path(RMC_BINARY_DIR) / "tests/security/work/non_empty";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "notes.txt") << "mine";
  const auto r = tool("create " + quote(dir.string()));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find(dir.string() + ": exists and is not empty; use --force"), std::string::npos) << r.out;
  // Not a keystore: not deleted even with --force.
  const auto forced = tool("create " + quote(dir.string()) + " --force");
  EXPECT_EQ(forced.exit_code, 2) << forced.out;
  EXPECT_NE(forced.out.find("not an rmc keystore"), std::string::npos) << forced.out;
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
  fs::remove_all(dir);
}

TEST(Keystore, CreateRejectsBadOptions) {
  const fs::path dir = fs::path(RMC_BINARY_DIR) / "tests/security/work/bad_options";
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"--domain 231", "--domain: \"231\": expected an integer in 0..230"},
      {"--domain x", "--domain: \"x\": expected an integer in 0..230"},
      {"--domain 5 --all-domains", "--domain and --all-domains exclude each other"},
      {"--robot 'pan da'", "--robot \"pan da\": expected a robot name"},
      {"--days 0", "--days: \"0\": expected an integer in 1..36500"},
      {"--protection strong", "--protection \"strong\": expected encrypt, sign or none"},
      {"--days 400 --ca-days 300", "identities cannot outlive their CA"},
  };
  for (const Case& c : cases) {
    fs::remove_all(dir);
    const auto r = tool("create " + quote(dir.string()) + " " + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.message), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_FALSE(fs::exists(dir / "keystore.conf")) << c.args;
  }
  fs::remove_all(dir);
}

TEST(Keystore, CreateWithoutOpensslSaysSo) {
  const fs::path dir = fs::path(RMC_BINARY_DIR) / "tests/security/work/no_openssl";
  fs::remove_all(dir);
  // A PATH without openssl (bash itself is started by absolute path).
  const auto r = runCommand("env PATH=/nonexistent /bin/bash " + kTool + " create " + quote(dir.string()) + " 2>&1");
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("openssl not found on PATH"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "keystore.conf"));
}

TEST(Keystore, CreateForOneRobotAndDomain) {
  const fs::path dir = fs::path(RMC_BINARY_DIR) / "tests/security/work/one_robot";
  fs::remove_all(dir);
  const auto r = tool("create " + quote(dir.string()) + " --robot ur5 --domain 7 --protection sign");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Grants g = parsePermissions(dir / "enclaves/rmc/controller/permissions.xml");
  EXPECT_EQ(g.publish, topics({"torque_command", "diagnostics", "status", "parameter_reply"}, "ur5"));
  const std::string governance = readFile(dir / "enclaves/governance.xml");
  EXPECT_NE(governance.find("<id>7</id>"), std::string::npos) << governance;
  EXPECT_NE(governance.find("<data_protection_kind>SIGN</data_protection_kind>"), std::string::npos);
  EXPECT_NE(readFile(dir / "enclaves/rmc/controller/permissions.xml").find("<id>7</id>"), std::string::npos);
  EXPECT_EQ(tool("verify " + quote(dir.string())).exit_code, 0);
  fs::remove_all(dir);
}

}  // namespace
