// DDS Security with real participants in separate processes, on Fast DDS alone and on Cyclone DDS alone: a
// secured rmc-bridge in real time (enclave /rmc/bridge of the fixture keystore) and probe processes
// (rmc_security_probe) with other identities, a foreign CA's identity, or none.
//   (a) an unauthenticated participant sees no topic data, and its torque commands never reach the bridge (no
//       HOLD -> ACTIVE, the bridge's received counter stays 0) while the secured observer sees everything;
//       then an authorised controller identity does activate the bridge (the same checks can see a command);
//   (b) an identity whose permissions lack torque_command (trajectory, observer) cannot write it, while the
//       trajectory may write its own setpoint and the controller's torque_command reaches a secured reader;
//   (c) an identity of another CA (second keystore) sees nothing and is never applied;
//   (d) permissions an identity grants itself (re-signed by another CA) are refused at participant creation.
// Domains: 228 (Fast DDS), 229 (Cyclone DDS).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kBin = std::string(RMC_BINARY_DIR) + "/bin/";
const std::string kScenario = std::string(RMC_SOURCE_DIR) + "/config/scenarios/panda_pick_and_place.yaml";

std::string keystore() {
  const char* k = std::getenv("RMC_TEST_KEYSTORE");
  return k ? k : std::string(RMC_BINARY_DIR) + "/tests/security/keystore";
}
std::string foreignKeystore() { return (fs::path(keystore()).parent_path() / "foreign").string(); }

// A child process whose stdout and stderr go to a log file of its own.
class Process {
 public:
  Process(const std::string& label, std::vector<std::string> argv) : label_(label) {
    static int counter = 0;
    log_ = fs::path(RMC_BINARY_DIR) / "tests/security/logs" /
           (std::to_string(getpid()) + "-" + std::to_string(++counter) + "-" + label + ".log");
    fs::create_directories(log_.parent_path());
    std::vector<char*> args;
    for (std::string& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (FILE* f = std::fopen(log_.c_str(), "w")) {
        dup2(fileno(f), STDOUT_FILENO);
        dup2(fileno(f), STDERR_FILENO);
      }
      execv(args[0], args.data());
      _exit(127);
    }
  }
  ~Process() { stop(); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  // Waits for the exit (bounded, then SIGKILL); the exit code.
  int wait(std::chrono::milliseconds timeout) {
    if (pid_ <= 0) return code_;
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        return code_;
      }
      std::this_thread::sleep_for(20ms);
    }
    // Hung: its threads' stacks go into its log (diagnosis), then it is killed.
    const std::string stacks = "gdb -p " + std::to_string(pid_) + " -batch -ex 'thread apply all bt' >> '" +
                               log_.string() + "' 2>&1";
    if (std::system(("command -v gdb >/dev/null && timeout 60 " + stacks).c_str()) != 0) {}
    ::kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
    code_ = -1;
    return code_;
  }
  int stop() {
    if (pid_ > 0) ::kill(pid_, SIGTERM);
    return wait(5s);
  }
  std::string output() const {
    std::ifstream in(log_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // The probe's key=value lines.
  std::map<std::string, std::string> values() const {
    std::map<std::string, std::string> v;
    std::istringstream in(output());
    std::string line;
    while (std::getline(in, line)) {
      const auto eq = line.find('=');
      if (eq != std::string::npos && line.find(' ') > eq) v[line.substr(0, eq)] = line.substr(eq + 1);
    }
    return v;
  }
  long number(const std::string& key) const {
    const auto v = values();
    const auto it = v.find(key);
    return it == v.end() ? -1 : std::atol(it->second.c_str());
  }
  std::string text(const std::string& key) const {
    const auto v = values();
    const auto it = v.find(key);
    return it == v.end() ? std::string() : it->second;
  }
  const std::string& label() const { return label_; }
  std::string describe() const { return label_ + " (" + log_.string() + "):\n" + output(); }

 private:
  std::string label_;
  fs::path log_;
  pid_t pid_ = -1;
  int code_ = -1;
};

struct Vendor {
  const char* name;
  int domain;
};
void PrintTo(const Vendor& v, std::ostream* os) { *os << v.name << " (domain " << v.domain << ")"; }

class SecureDds : public ::testing::TestWithParam<Vendor> {
 protected:
  std::string dds() const { return GetParam().name; }
  std::string domain() const { return std::to_string(GetParam().domain); }

  void SetUp() override {
    ASSERT_TRUE(fs::exists(keystore() + "/keystore.conf")) << "fixture security.keystore_setup: " << keystore();
    ASSERT_TRUE(fs::exists(kBin + "rmc_security_probe"));
  }

  // A probe; identity: "" = no security, else an enclave of `store`.
  std::unique_ptr<Process> probe(const std::string& label, const std::string& mode, const std::string& enclave,
                                 double duration_s, const std::string& topic = "", const std::string& store = keystore()) {
    std::vector<std::string> args = {kBin + "rmc_security_probe", "--dds", dds(), "--domain", domain(), "--mode", mode,
                                     "--duration", std::to_string(duration_s)};
    if (!enclave.empty()) args.insert(args.end(), {"--keystore", store, "--enclave", enclave});
    if (!topic.empty()) args.insert(args.end(), {"--topic", topic});
    return std::make_unique<Process>(label, args);
  }

  // The secured bridge in real time at 1 kHz, holding the arm (nothing commands it but the probes).
  std::unique_ptr<Process> secureBridge() {
    return std::make_unique<Process>(
        "bridge", std::vector<std::string>{kBin + "rmc-bridge", kScenario, "--realtime", "--dds", dds(), "--domain",
                                           domain(), "--loopback", "--duration", "60", "--security", "--keystore",
                                           keystore(), "--log-level", "info"});
  }

  static void finish(Process& p, double duration_s) {
    const int code = p.wait(std::chrono::milliseconds(static_cast<long>(duration_s * 1000) + 15000));
    EXPECT_EQ(code, 0) << p.describe();
  }
};

TEST_P(SecureDds, UnauthenticatedParticipantSeesNoDataAndItsCommandsAreNeverApplied) {
  auto bridge = secureBridge();
  const double t = 8;
  auto observer = probe("observer", "watch", "/rmc/observer", t);
  auto spy = probe("unauthenticated-watch", "watch", "", t);
  auto intruder = probe("unauthenticated-command", "command", "", t);
  finish(*observer, t);
  finish(*spy, t);
  finish(*intruder, t);
  // The secured side works: the observer sees the bridge's state stream and status.
  EXPECT_GT(observer->number("joint_state"), 1000) << observer->describe() << bridge->describe();
  EXPECT_GT(observer->number("bridge_status"), 0) << observer->describe();
  // The unauthenticated participant sees nothing at all.
  EXPECT_EQ(spy->number("joint_state"), 0) << spy->describe();
  EXPECT_EQ(spy->number("safety_events"), 0) << spy->describe();
  EXPECT_EQ(spy->number("bridge_status"), 0) << spy->describe();
  EXPECT_EQ(intruder->number("joint_state"), 0) << intruder->describe();
  // It wrote thousands of commands; none reached the bridge.
  EXPECT_GT(intruder->number("commands"), 1000) << intruder->describe();
  EXPECT_EQ(observer->number("active_events"), 0) << observer->describe() << bridge->describe();
  EXPECT_EQ(observer->number("bridge_received"), 0) << observer->describe();

  // Control: an authorised controller identity does reach the bridge (the checks above can see a command).
  auto controller = probe("controller-command", "command", "/rmc/controller", 4);
  auto observer2 = probe("observer-2", "watch", "/rmc/observer", 5);
  finish(*controller, 4);
  finish(*observer2, 5);
  EXPECT_GT(controller->number("joint_state"), 100) << controller->describe();
  EXPECT_GE(observer2->number("active_events"), 1) << observer2->describe() << bridge->describe();
  EXPECT_GT(observer2->number("bridge_received"), 0) << observer2->describe();
  EXPECT_EQ(bridge->stop(), 0) << bridge->describe();
}

TEST_P(SecureDds, IdentityWithoutTorqueCommandPermissionCannotWriteIt) {
  const double t = 4;
  // The secured reader of torque_command is the bridge's identity.
  auto reader = probe("bridge-read-torque_command", "read", "/rmc/bridge", t + 1, "torque_command");
  auto trajectory = probe("trajectory-write-torque_command", "write", "/rmc/trajectory", t, "torque_command");
  auto observer = probe("observer-write-torque_command", "write", "/rmc/observer", t, "torque_command");
  const int trajectory_code = trajectory->wait(std::chrono::milliseconds(static_cast<long>(t * 1000) + 15000));
  const int observer_code = observer->wait(std::chrono::milliseconds(static_cast<long>(t * 1000) + 15000));
  finish(*reader, t + 1);
  EXPECT_EQ(reader->text("reader"), "created") << reader->describe();
  // Refused at writer creation (both vendors check the permissions locally) ...
  EXPECT_EQ(trajectory_code, 3) << trajectory->describe();
  EXPECT_EQ(trajectory->text("writer"), "refused") << trajectory->describe();
  EXPECT_NE(trajectory->text("error").find("torque_command"), std::string::npos) << trajectory->describe();
  EXPECT_EQ(observer_code, 3) << observer->describe();
  EXPECT_EQ(observer->text("writer"), "refused") << observer->describe();
  // ... and nothing reached the secured reader.
  EXPECT_EQ(reader->number("samples"), 0) << reader->describe();
  std::cout << "[ refused  ] " << dds() << ": " << trajectory->text("error") << "\n";

  // Controls: the trajectory may write its own topic; the controller's torque_command reaches the reader.
  auto setpoint = probe("trajectory-write-setpoint", "write", "/rmc/trajectory", 1, "setpoint");
  finish(*setpoint, 1);
  EXPECT_EQ(setpoint->text("writer"), "created") << setpoint->describe();
  auto reader2 = probe("bridge-read-torque_command-2", "read", "/rmc/bridge", t + 1, "torque_command");
  auto controller = probe("controller-write-torque_command", "write", "/rmc/controller", t, "torque_command");
  finish(*controller, t);
  finish(*reader2, t + 1);
  EXPECT_EQ(controller->text("writer"), "created") << controller->describe();
  EXPECT_GT(reader2->number("samples"), 100) << reader2->describe() << controller->describe();
}

TEST_P(SecureDds, IdentityOfAnotherCaIsRefused) {
  ASSERT_TRUE(fs::exists(foreignKeystore() + "/keystore.conf")) << foreignKeystore();
  auto bridge = secureBridge();
  const double t = 8;
  auto observer = probe("observer", "watch", "/rmc/observer", t);
  // A complete, valid identity with full permissions, but signed by another CA.
  auto spy = probe("foreign-watch", "watch", "/rmc/observer", t, "", foreignKeystore());
  auto intruder = probe("foreign-controller-command", "command", "/rmc/controller", t, "", foreignKeystore());
  finish(*observer, t);
  finish(*spy, t);
  finish(*intruder, t);
  EXPECT_GT(observer->number("joint_state"), 1000) << observer->describe() << bridge->describe();
  EXPECT_EQ(spy->text("participant"), "created") << "the foreign identity is valid on its own: " << spy->describe();
  EXPECT_EQ(spy->number("joint_state"), 0) << spy->describe();
  EXPECT_EQ(spy->number("bridge_status"), 0) << spy->describe();
  EXPECT_EQ(intruder->number("joint_state"), 0) << intruder->describe();
  EXPECT_GT(intruder->number("commands"), 1000) << intruder->describe();
  EXPECT_EQ(observer->number("active_events"), 0) << observer->describe() << bridge->describe();
  EXPECT_EQ(observer->number("bridge_received"), 0) << observer->describe();
  EXPECT_EQ(bridge->stop(), 0) << bridge->describe();
}

// An identity that grants itself torque_command: its permissions re-signed by a CA of its own (the foreign
// keystore's) are refused when the participant is created, so it never gets to write.
TEST_P(SecureDds, SelfGrantedPermissionsAreRefused) {
  const fs::path work = fs::path(RMC_BINARY_DIR) / "tests/security/work" / ("self_granted_" + dds());
  fs::remove_all(work);
  fs::create_directories(work);
  fs::copy(keystore(), work / "ks", fs::copy_options::recursive | fs::copy_options::copy_symlinks);
  const fs::path dir = work / "ks/enclaves/rmc/trajectory";
  std::ifstream in(dir / "permissions.xml");
  std::stringstream text;
  text << in.rdbuf();
  std::string xml = text.str();
  const auto at = xml.find("<topic>rmc/*/setpoint</topic>");
  ASSERT_NE(at, std::string::npos);
  xml.insert(at, "<topic>rmc/*/torque_command</topic>");
  std::ofstream(dir / "permissions.xml") << xml;
  const std::string foreign = foreignKeystore();
  const std::string sign = "openssl smime -sign -text -in '" + (dir / "permissions.xml").string() + "' -out '" +
                           (dir / "permissions.p7s").string() + "' -signer '" + foreign + "/public/ca.cert.pem' -inkey '" +
                           foreign + "/private/ca.key.pem'";
  ASSERT_EQ(std::system(sign.c_str()), 0) << sign;
  auto forged = probe("self-granted-write-torque_command", "write", "/rmc/trajectory", 2, "torque_command",
                      (work / "ks").string());
  const int code = forged->wait(20s);
  EXPECT_EQ(code, 4) << forged->describe();
  EXPECT_EQ(forged->text("participant"), "refused") << forged->describe();
  EXPECT_NE(forged->text("writer"), "created") << forged->describe();
  std::cout << "[ refused  ] " << dds() << ": " << forged->text("error") << "\n";
  fs::remove_all(work);
}

INSTANTIATE_TEST_SUITE_P(Vendors, SecureDds, ::testing::Values(Vendor{"fastdds", 228}, Vendor{"cyclonedds", 229}),
                         [](const ::testing::TestParamInfo<Vendor>& p) { return std::string(p.param.name); });

}  // namespace
