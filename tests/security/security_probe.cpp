// rmc_security_probe: one DDS participant, secured with an enclave of a keystore or not secured at all, that
// plays one part in the security tests (tests/security/security_test.cpp) and prints what it saw as
// `key=value` lines on stdout when it ends. Separate processes, so that every participant has its own identity.
//
//   rmc_security_probe --dds fastdds|cyclonedds --domain N [--keystore DIR --enclave /rmc/NAME] --mode MODE
//                      [--robot panda] [--duration S] [--topic KEY]
//   modes:
//     watch    reads joint_state, safety_event, status for S seconds. Prints joint_state=N safety_events=N
//              active_events=N (supervisor transitions to ACTIVE) bridge_status=N bridge_received=N
//              (the bridge's samples_received counter: torque commands + safety requests it took)
//     command  a fake controller: answers every joint_state with a torque_command for that session and step
//              (tau = the measured torque: harmless), and without joint_state sends commands blind at 1 kHz.
//              Prints writer=created joint_state=N commands=N
//     write    creates a writer of --topic and writes default samples at 1 kHz. Prints writer=created written=N,
//              or writer=refused error=... (exit 3)
//     read     creates a reader of --topic and counts samples. Prints reader=created samples=N, or
//              reader=refused error=... (exit 3)
// Exit codes: 0 done, 2 usage, 3 entity refused, 4 participant refused (error=... printed).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"

namespace {

namespace tr = rmc::transport;
using namespace std::chrono_literals;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void onSignal(int) { g_stop = 1; }

struct Args {
  std::string dds = "cyclonedds", keystore, enclave, mode, robot = "panda", topic;
  int domain = -1;
  double duration_s = 5.0;
};

[[noreturn]] void usage(const std::string& why) {
  std::cerr << "rmc_security_probe: " << why
            << "\nusage: rmc_security_probe --dds fastdds|cyclonedds --domain N [--keystore DIR --enclave /rmc/NAME]"
               " --mode watch|command|write|read [--robot panda] [--duration S] [--topic KEY]\n";
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) usage("option " + k + " needs a value");
    const std::string v = argv[++i];
    if (k == "--dds") a.dds = v;
    else if (k == "--domain") a.domain = std::atoi(v.c_str());
    else if (k == "--keystore") a.keystore = v;
    else if (k == "--enclave") a.enclave = v;
    else if (k == "--mode") a.mode = v;
    else if (k == "--robot") a.robot = v;
    else if (k == "--duration") a.duration_s = std::atof(v.c_str());
    else if (k == "--topic") a.topic = v;
    else usage("unknown option " + k);
  }
  if (a.domain < 0 || a.domain > 232) usage("--domain: expected 0..232");
  if (a.mode.empty()) usage("--mode is required");
  if (a.keystore.empty() != a.enclave.empty()) usage("--keystore and --enclave go together");
  return a;
}

// Deep readers that match the writers of either mode (no deadline, no liveliness lease): the probe counts, it
// does not judge timing.
tr::QosProfile watchQos(tr::TopicId topic) {
  tr::QosProfile q = tr::qosFor(topic, tr::Mode::kRealTime);
  if (q.reliability == tr::Reliability::kBestEffort) q.depth = std::max(q.depth, 64);
  q.deadline = tr::Nanoseconds(0);
  q.liveliness_lease = tr::Nanoseconds(0);
  q.watchdog = tr::Nanoseconds(0);
  return q;
}

std::string oneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

bool timeUp(std::int64_t end_ns) { return g_stop || tr::monotonicNs() >= end_ns; }

int watch(tr::Participant& p, const Args& a, std::int64_t end_ns) {
  tr::Subscriber<tr::TopicId::kJointState> states(p, a.robot, watchQos(tr::TopicId::kJointState));
  tr::Subscriber<tr::TopicId::kSafetyEvent> events(p, a.robot, watchQos(tr::TopicId::kSafetyEvent));
  tr::Subscriber<tr::TopicId::kStatus> statuses(p, a.robot, watchQos(tr::TopicId::kStatus));
  tr::JointState state;
  tr::SafetyEvent event;
  tr::ServiceStatus status;
  long n_states = 0, n_events = 0, n_active = 0, n_bridge = 0;
  std::uint64_t bridge_received = 0;
  std::string last_event;
  while (!timeUp(end_ns)) {
    states.waitForData(5ms);
    while (states.take(state)) ++n_states;
    while (events.take(event)) {
      ++n_events;
      if (event.to_state == tr::supervisor::kActive) ++n_active;
      last_event = std::string(tr::supervisor::name(event.from_state)) + "->" + tr::supervisor::name(event.to_state) +
                   "(" + tr::reason::name(event.reason) + ")";
    }
    while (statuses.take(status)) {
      if (status.role != tr::role::kBridge) continue;
      ++n_bridge;
      bridge_received = std::max(bridge_received, static_cast<std::uint64_t>(status.samples_received));
    }
  }
  std::cout << "joint_state=" << n_states << "\nsafety_events=" << n_events << "\nactive_events=" << n_active
            << "\nlast_event=" << last_event << "\nbridge_status=" << n_bridge << "\nbridge_received=" << bridge_received
            << "\n";
  return 0;
}

int command(tr::Participant& p, const Args& a, std::int64_t end_ns) {
  std::unique_ptr<tr::Publisher<tr::TopicId::kTorqueCommand>> commands;
  try {
    commands = std::make_unique<tr::Publisher<tr::TopicId::kTorqueCommand>>(
        p, a.robot, tr::qosFor(tr::TopicId::kTorqueCommand, tr::Mode::kRealTime));
  } catch (const std::exception& e) {
    std::cout << "writer=refused\nerror=" << oneLine(e.what()) << "\n";
    return 3;
  }
  std::cout << "writer=created" << std::endl;
  tr::Subscriber<tr::TopicId::kJointState> states(p, a.robot, watchQos(tr::TopicId::kJointState));
  tr::JointState state;
  tr::TorqueCommand cmd;
  cmd.robot.assign(a.robot);
  cmd.controller_id.assign("controller");   // the id the bridge accepts: only DDS Security keeps an intruder out
  cmd.strength = 1000;   // stronger than any real controller
  long n_states = 0, n_commands = 0;
  std::int64_t blind_step = 0;
  while (!timeUp(end_ns)) {
    bool got = false;
    if (states.waitForData(1ms)) {
      while (states.take(state)) {
        ++n_states;
        got = true;
      }
    }
    if (got) {
      cmd.session = state.session;
      cmd.step = state.step;
      cmd.tau = state.tau_measured;
      cmd.state_stamp_ns = state.stamp_ns;
    } else {
      // Nothing to answer: blind commands of zero torque for a 7-joint arm, counting steps.
      cmd.session = 0;
      cmd.step = blind_step++;
      const double zeros[7] = {};
      cmd.tau.assign(zeros, 7);
    }
    cmd.stamp_ns = tr::wallClockNs();
    if (commands->write(cmd)) ++n_commands;
  }
  std::cout << "joint_state=" << n_states << "\ncommands=" << n_commands << "\n";
  return 0;
}

template <tr::TopicId kTopic>
int writeTopic(tr::Participant& p, const Args& a, std::int64_t end_ns) {
  std::unique_ptr<tr::Publisher<kTopic>> writer;
  try {
    writer = std::make_unique<tr::Publisher<kTopic>>(p, a.robot, tr::qosFor(kTopic, tr::Mode::kRealTime));
  } catch (const std::exception& e) {
    std::cout << "writer=refused\nerror=" << oneLine(e.what()) << "\n";
    return 3;
  }
  std::cout << "writer=created" << std::endl;
  tr::MessageOf<kTopic> m{};
  m.robot.assign(a.robot);
  long n = 0;
  while (!timeUp(end_ns)) {
    if (writer->write(m)) ++n;
    std::this_thread::sleep_for(1ms);
  }
  std::cout << "written=" << n << "\nmatched=" << writer->matched() << "\n";
  return 0;
}

template <tr::TopicId kTopic>
int readTopic(tr::Participant& p, const Args& a, std::int64_t end_ns) {
  std::unique_ptr<tr::Subscriber<kTopic>> reader;
  try {
    reader = std::make_unique<tr::Subscriber<kTopic>>(p, a.robot, watchQos(kTopic));
  } catch (const std::exception& e) {
    std::cout << "reader=refused\nerror=" << oneLine(e.what()) << "\n";
    return 3;
  }
  std::cout << "reader=created" << std::endl;
  tr::MessageOf<kTopic> m{};
  long n = 0;
  while (!timeUp(end_ns)) {
    reader->waitForData(5ms);
    while (reader->take(m)) ++n;
  }
  std::cout << "samples=" << n << "\nmatched=" << reader->matched() << "\n";
  return 0;
}

template <template <tr::TopicId> class Op>
int dispatch(tr::TopicId t, tr::Participant& p, const Args& a, std::int64_t end_ns) {
  switch (t) {
    case tr::TopicId::kJointState: return Op<tr::TopicId::kJointState>::run(p, a, end_ns);
    case tr::TopicId::kSetpoint: return Op<tr::TopicId::kSetpoint>::run(p, a, end_ns);
    case tr::TopicId::kEstimate: return Op<tr::TopicId::kEstimate>::run(p, a, end_ns);
    case tr::TopicId::kTorqueCommand: return Op<tr::TopicId::kTorqueCommand>::run(p, a, end_ns);
    case tr::TopicId::kGoal: return Op<tr::TopicId::kGoal>::run(p, a, end_ns);
    case tr::TopicId::kStatus: return Op<tr::TopicId::kStatus>::run(p, a, end_ns);
    case tr::TopicId::kSafetyEvent: return Op<tr::TopicId::kSafetyEvent>::run(p, a, end_ns);
    case tr::TopicId::kSafetyRequest: return Op<tr::TopicId::kSafetyRequest>::run(p, a, end_ns);
    case tr::TopicId::kDiagnostics: return Op<tr::TopicId::kDiagnostics>::run(p, a, end_ns);
  }
  return 2;
}
template <tr::TopicId t> struct WriteOp { static int run(tr::Participant& p, const Args& a, std::int64_t e) { return writeTopic<t>(p, a, e); } };
template <tr::TopicId t> struct ReadOp { static int run(tr::Participant& p, const Args& a, std::int64_t e) { return readTopic<t>(p, a, e); } };

}  // namespace

int main(int argc, char** argv) {
  const Args a = parse(argc, argv);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  tr::ParticipantOptions o;
  o.backend = a.dds;
  o.domain_id = a.domain;
  o.name = "security-probe-" + a.mode;
  o.loopback_only = true;
  o.fastdds_shared_memory = false;
  std::unique_ptr<tr::Participant> participant;
  try {
    if (!a.keystore.empty()) o.security = tr::securityFilesFromKeystore(a.keystore, a.enclave);
    participant = tr::makeParticipant(o);
  } catch (const std::exception& e) {
    std::cout << "participant=refused\nerror=" << oneLine(e.what()) << "\n";
    return 4;
  }
  std::cout << "participant=created" << std::endl;
  const std::int64_t end_ns = tr::monotonicNs() + static_cast<std::int64_t>(a.duration_s * 1e9);
  tr::TopicId topic = tr::TopicId::kJointState;
  if ((a.mode == "write" || a.mode == "read") && !tr::parseTopicKey(a.topic, topic))
    usage("--topic \"" + a.topic + "\": expected a topic key (joint_state, torque_command, ...)");
  int code = 2;
  if (a.mode == "watch") code = watch(*participant, a, end_ns);
  else if (a.mode == "command") code = command(*participant, a, end_ns);
  else if (a.mode == "write") code = dispatch<WriteOp>(topic, *participant, a, end_ns);
  else if (a.mode == "read") code = dispatch<ReadOp>(topic, *participant, a, end_ns);
  else usage("--mode \"" + a.mode + "\": expected watch, command, write or read");
  std::cout.flush();
  return code;
}
