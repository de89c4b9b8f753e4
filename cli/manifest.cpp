#include "manifest.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

namespace rmc::cli {

namespace fs = std::filesystem;

const char* restartPolicyName(RestartPolicy policy) {
  switch (policy) {
    case RestartPolicy::kNever: return "never";
    case RestartPolicy::kOnFailure: return "on-failure";
    case RestartPolicy::kAlways: return "always";
  }
  return "?";
}

const char* discoveryName(Discovery discovery) {
  switch (discovery) {
    case Discovery::kMulticast: return "multicast";
    case Discovery::kUnicast: return "unicast";
    case Discovery::kServer: return "server";
  }
  return "?";
}

const ManifestHost* Manifest::host(const std::string& name) const {
  for (const ManifestHost& h : hosts)
    if (h.name == name) return &h;
  return nullptr;
}

const ManifestService* Manifest::bridge() const {
  for (const ManifestService& s : services)
    if (s.service == "bridge") return &s;
  return nullptr;
}

std::string Manifest::discoveryServerAddress() const {
  if (discovery != Discovery::kServer) return "";
  const ManifestHost* h = host(server_host);
  return h ? h->address + ":" + std::to_string(server_port) : "";
}

namespace {

std::string joinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& l : lines) text += (text.empty() ? "" : "\n") + l;
  return text;
}

}  // namespace

ManifestError::ManifestError(std::vector<std::string> errors)
    : std::runtime_error(joinLines(errors)), errors_(std::move(errors)) {}

bool isIpv4(const std::string& text) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= text.size()) {
    std::size_t j = i;
    while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
    if (j == i || j - i > 3 || std::stoi(text.substr(i, j - i)) > 255) return false;
    ++parts;
    if (j == text.size()) break;
    if (text[j] != '.') return false;
    i = j + 1;
  }
  return parts == 4;
}

namespace {

// Reads one map with known keys: every unknown key and every wrong type is an error naming file and key path.
class Reader {
 public:
  Reader(std::string file, std::vector<std::string>& errors) : file_(std::move(file)), errors_(errors) {}

  void error(const std::string& key, const std::string& message) { errors_.push_back(file_ + ": " + key + ": " + message); }

  // Checks that `node` (at `path`) is a map whose keys are all in `allowed`.
  bool checkMap(const YAML::Node& node, const std::string& path, const std::vector<std::string>& allowed) {
    if (!node.IsMap()) {
      error(path.empty() ? "(top level)" : path, "expected a map");
      return false;
    }
    std::string names;
    for (std::size_t i = 0; i < allowed.size(); ++i)
      names += (i == 0 ? "" : i + 1 == allowed.size() ? " or " : ", ") + allowed[i];
    for (const auto& entry : node) {
      const std::string key = entry.first.Scalar();
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        error(join(path, key), "unknown key, expected " + names);
    }
    return true;
  }

  static std::string join(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

  static std::string shown(const YAML::Node& node) {
    if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
    if (node.IsMap()) return "a map";
    if (node.IsSequence()) return "a list";
    return "nothing";
  }

  bool string(const YAML::Node& map, const std::string& path, const std::string& key, std::string& out) {
    const YAML::Node node = map[key];
    if (!node) return false;
    if (!node.IsScalar() || node.Scalar().empty()) {
      error(join(path, key), "expected a non-empty string, got " + shown(node));
      return false;
    }
    out = node.Scalar();
    return true;
  }

  bool integer(const YAML::Node& map, const std::string& path, const std::string& key, int& out, int low, int high) {
    const YAML::Node node = map[key];
    if (!node) return false;
    int value = 0;
    try {
      if (!node.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      value = node.as<int>();
    } catch (const YAML::Exception&) {
      error(join(path, key), "expected an integer " + std::to_string(low) + ".." + std::to_string(high) + ", got " +
                                 shown(node));
      return false;
    }
    if (value < low || value > high) {
      error(join(path, key), "expected an integer " + std::to_string(low) + ".." + std::to_string(high) + ", got " +
                                 std::to_string(value));
      return false;
    }
    out = value;
    return true;
  }

  // A finite number above `low` (exclusive).
  bool positiveNumber(
      const YAML::Node& map, const std::string& path, const std::string& key, double& out, double low) {
    const YAML::Node node = map[key];
    if (!node) return false;
    const std::string expected = "expected a finite number > " + shownNumber(low) + ", got " + shown(node);
    try {
      if (!node.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      const double value = node.as<double>();
      if (!(std::isfinite(value) && value > low)) {
        error(join(path, key), expected);
        return false;
      }
      out = value;
      return true;
    } catch (const YAML::Exception&) {
      error(join(path, key), expected);
      return false;
    }
  }
  static std::string shownNumber(double x) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", x);
    return text;
  }

  bool boolean(const YAML::Node& map, const std::string& path, const std::string& key, bool& out) {
    const YAML::Node node = map[key];
    if (!node) return false;
    try {
      if (!node.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
      out = node.as<bool>();
      return true;
    } catch (const YAML::Exception&) {
      error(join(path, key), "expected true or false, got " + shown(node));
      return false;
    }
  }

  bool oneOf(const YAML::Node& map, const std::string& path, const std::string& key, std::string& out,
             const std::vector<std::string>& allowed) {
    std::string value;
    if (!string(map, path, key, value)) return false;
    if (std::find(allowed.begin(), allowed.end(), value) == allowed.end()) {
      std::string names;
      for (std::size_t i = 0; i < allowed.size(); ++i)
        names += (i == 0 ? "" : i + 1 == allowed.size() ? " or " : ", ") + allowed[i];
      error(join(path, key), "expected " + names + ", got \"" + value + "\"");
      return false;
    }
    out = value;
    return true;
  }

  bool stringList(const YAML::Node& map, const std::string& path, const std::string& key, std::vector<std::string>& out) {
    const YAML::Node node = map[key];
    if (!node) return false;
    if (!node.IsSequence()) {
      error(join(path, key), "expected a list of strings, got " + shown(node));
      return false;
    }
    out.clear();
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (!node[i].IsScalar()) {
        error(join(path, key) + "[" + std::to_string(i) + "]", "expected a string, got " + shown(node[i]));
        continue;
      }
      out.push_back(node[i].Scalar());
    }
    return true;
  }

 private:
  std::string file_;
  std::vector<std::string>& errors_;
};

bool validName(const std::string& name) {
  if (name.empty() || name.size() > 63) return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  });
}

const std::vector<std::string> kVendors = {"cyclonedds", "fastdds"};

}  // namespace

std::vector<std::string> vendorProblems(const std::vector<std::pair<std::string, std::string>>& vendors, bool security,
                                        bool discovery_server) {
  std::vector<std::string> problems;
  auto list = [&](const std::string& vendor) {
    std::string names;
    for (const auto& [instance, v] : vendors)
      if (v == vendor) names += (names.empty() ? "" : ", ") + instance;
    return names;
  };
  std::set<std::string> used;
  for (const auto& entry : vendors) used.insert(entry.second);
  if (security && used.size() > 1) {
    std::string groups;
    for (const std::string& v : used) groups += (groups.empty() ? "" : "; ") + v + ": " + list(v);
    problems.push_back(
        "DDS Security with more than one vendor (" + groups +
        "): not supported. The secure handshakes of Fast DDS 2.9 and Cyclone DDS 0.10 do not interoperate (a "
        "Fast DDS participant initiating it fails with \"Failed to convert octet sequence to ASN1 integer\"; "
        "see ../shared/design/dds-facts.md, \"DDS Security\", and deploy/README.md). Run every service and the "
        "recorder on one vendor, or turn security off.");
  }
  if (discovery_server && used.count("cyclonedds")) {
    problems.push_back("Fast DDS discovery server with Cyclone DDS participants (cyclonedds: " + list("cyclonedds") +
                       "): not supported. Cyclone DDS has no discovery-server client; run these on fastdds, or use "
                       "unicast peers (discovery mode unicast), which both vendors support (deploy/README.md).");
  }
  return problems;
}

Manifest loadManifest(const std::string& path) {
  Manifest m;
  m.path = path;
  std::vector<std::string> errors;
  Reader r(path, errors);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ManifestError({path + ": cannot read the manifest file"});
  } catch (const YAML::Exception& e) {
    throw ManifestError({path + ": not valid YAML: " + e.what()});
  }
  std::error_code ec;
  m.directory = fs::absolute(fs::path(path), ec).parent_path().lexically_normal().string();
  auto resolve = [&](const std::string& p) {
    const fs::path file(p);
    return (file.is_absolute() ? file : fs::path(m.directory) / file).lexically_normal().string();
  };
  if (!r.checkMap(root, "", {"scenario", "config", "overrides", "duration_s", "mode", "domain", "dds", "loopback",
                              "discovery", "security", "hosts", "services"}))
    throw ManifestError(errors);

  if (r.string(root, "", "scenario", m.scenario)) {
    m.scenario = resolve(m.scenario);
    if (!fs::is_regular_file(m.scenario))
      r.error("scenario", "expected an existing scenario file (relative to the manifest), got \"" + m.scenario +
                              "\": no such file");
  } else if (!root["scenario"]) {
    r.error("scenario", "required: the scenario file (relative to the manifest)");
  }
  if (r.string(root, "", "config", m.config)) {
    m.config = resolve(m.config);
    if (!fs::is_regular_file(m.config))
      r.error("config", "expected an existing config file (relative to the manifest), got \"" + m.config +
                            "\": no such file");
  }
  if (r.stringList(root, "", "overrides", m.overrides))
    for (std::size_t i = 0; i < m.overrides.size(); ++i)
      if (m.overrides[i].find('=') == std::string::npos)
        r.error("overrides[" + std::to_string(i) + "]", "expected key.path=value, got \"" + m.overrides[i] + "\"");
  r.positiveNumber(root, "", "duration_s", m.duration_s, 0.0);
  std::string mode = "realtime";
  r.oneOf(root, "", "mode", mode, {"lockstep", "realtime"});
  m.lockstep = mode == "lockstep";
  r.integer(root, "", "domain", m.domain, 0, 232);
  r.oneOf(root, "", "dds", m.dds, kVendors);
  r.boolean(root, "", "loopback", m.loopback);

  // hosts
  const YAML::Node hosts = root["hosts"];
  if (!hosts) {
    r.error("hosts", "required: a map of host name -> {address: IPv4, interface: IPv4 (optional)}");
  } else if (!hosts.IsMap() || hosts.size() == 0) {
    r.error("hosts", "expected a non-empty map of host name -> {address: IPv4, interface: IPv4 (optional)}");
  } else {
    for (const auto& entry : hosts) {
      ManifestHost h;
      h.name = entry.first.Scalar();
      const std::string where = "hosts." + h.name;
      if (!validName(h.name)) r.error(where, "host name: expected letters, digits, '-' or '_' (at most 63)");
      if (!r.checkMap(entry.second, where, {"address", "interface"})) continue;
      if (r.string(entry.second, where, "address", h.address)) {
        if (!isIpv4(h.address)) r.error(where + ".address", "expected an IPv4 address (a.b.c.d), got \"" + h.address + "\"");
      } else if (!entry.second["address"]) {
        r.error(where + ".address", "required: the host's IPv4 address");
      }
      if (r.string(entry.second, where, "interface", h.interface_address) && !isIpv4(h.interface_address))
        r.error(where + ".interface", "expected an IPv4 address (a.b.c.d), got \"" + h.interface_address + "\"");
      m.hosts.push_back(h);
    }
  }

  // discovery
  if (const YAML::Node d = root["discovery"]; d) {
    if (r.checkMap(d, "discovery", {"mode", "server"})) {
      std::string value = "multicast";
      r.oneOf(d, "discovery", "mode", value, {"multicast", "unicast", "server"});
      m.discovery = value == "unicast" ? Discovery::kUnicast : value == "server" ? Discovery::kServer : Discovery::kMulticast;
      if (const YAML::Node s = d["server"]; s) {
        if (m.discovery != Discovery::kServer) {
          r.error("discovery.server", "only with discovery.mode: server (mode is " + value + ")");
        } else if (r.checkMap(s, "discovery.server", {"host", "port", "start"})) {
          if (r.string(s, "discovery.server", "host", m.server_host) && !m.hosts.empty() && !m.host(m.server_host))
            r.error("discovery.server.host", "expected one of the hosts, got \"" + m.server_host + "\"");
          r.integer(s, "discovery.server", "port", m.server_port, 1, 65535);
          r.boolean(s, "discovery.server", "start", m.server_start);
        }
      }
      if (m.discovery == Discovery::kServer && m.server_host.empty()) {
        if (m.hosts.size() == 1) m.server_host = m.hosts.front().name;
        else r.error("discovery.server.host", "required with discovery.mode: server and more than one host");
      }
      if (m.discovery == Discovery::kUnicast && m.loopback)
        r.error("discovery.mode", "unicast peers and loopback: true exclude each other (loopback is one host's "
                                  "127.0.0.1 with multicast); use mode multicast, or give the hosts' addresses");
    }
  }

  // security
  if (const YAML::Node s = root["security"]; s) {
    if (r.checkMap(s, "security", {"enabled", "keystore"})) {
      r.boolean(s, "security", "enabled", m.security);
      if (r.string(s, "security", "keystore", m.keystore)) m.keystore = resolve(m.keystore);
      if (m.security && m.keystore.empty())
        r.error("security.keystore", "required when security.enabled is true: the keystore directory (SROS2 "
                                     "layout, relative to the manifest; deploy/security/)");
    }
  }

  // services
  const YAML::Node services = root["services"];
  auto hostOf = [&](const YAML::Node& node, const std::string& where, std::string& host) {
    if (r.string(node, where, "host", host)) {
      if (!m.hosts.empty() && !m.host(host)) {
        std::string names;
        for (const ManifestHost& h : m.hosts) names += (names.empty() ? "" : ", ") + h.name;
        r.error(where + ".host", "expected one of the hosts (" + names + "), got \"" + host + "\"");
      }
    } else if (!node["host"]) {
      if (m.hosts.size() == 1) host = m.hosts.front().name;
      else if (m.hosts.size() > 1) r.error(where + ".host", "required: the manifest has more than one host");
    }
  };
  auto readService = [&](const YAML::Node& node, const std::string& where, const std::string& service, bool controller) {
    ManifestService s;
    s.service = service;
    s.instance = service;
    s.dds = m.dds;
    s.enclave = "/rmc/" + service;
    std::vector<std::string> keys = {"host", "dds", "restart", "max_restarts", "restart_delay_ms", "enclave", "args"};
    if (controller) keys.insert(keys.begin(), {"name", "strength"});
    if (!r.checkMap(node, where, keys)) return s;
    hostOf(node, where, s.host);
    r.oneOf(node, where, "dds", s.dds, kVendors);
    std::string policy;
    if (r.oneOf(node, where, "restart", policy, {"never", "on-failure", "always"}))
      s.restart = policy == "always" ? RestartPolicy::kAlways : policy == "on-failure" ? RestartPolicy::kOnFailure
                                                                                       : RestartPolicy::kNever;
    r.integer(node, where, "max_restarts", s.max_restarts, 0, 1000000);
    r.integer(node, where, "restart_delay_ms", s.restart_delay_ms, 0, 3600000);
    if (r.string(node, where, "enclave", s.enclave) && s.enclave.front() != '/')
      r.error(where + ".enclave", "expected an enclave path starting with /, e.g. /rmc/" + service + ", got \"" +
                                      s.enclave + "\"");
    r.stringList(node, where, "args", s.args);
    if (controller) {
      s.strength = 100;
      if (r.string(node, where, "name", s.instance) && !validName(s.instance))
        r.error(where + ".name", "expected letters, digits, '-' or '_' (at most 63), got \"" + s.instance + "\"");
      r.integer(node, where, "strength", s.strength, 0, 1000000);
    }
    return s;
  };
  if (!services) {
    r.error("services", "required: a map with bridge, trajectory, controller (and estimator, recorder)");
  } else if (r.checkMap(services, "services", {"bridge", "trajectory", "estimator", "controller", "recorder", "ros2"})) {
    for (const char* service : {"bridge", "trajectory", "estimator", "ros2"}) {   // ros2: the ROS 2 mirror (optional)
      const YAML::Node node = services[service];
      if (!node) {
        if (std::string(service) != "estimator" && std::string(service) != "ros2")
          r.error(std::string("services.") + service, "required: where and how the " + std::string(service) + " runs");
        continue;
      }
      m.services.push_back(readService(node, std::string("services.") + service, service, false));
    }
    const YAML::Node controllers = services["controller"];
    if (!controllers) {
      r.error("services.controller", "required: a map (one controller) or a list of maps (hot standby)");
    } else if (controllers.IsSequence()) {
      if (controllers.size() == 0) r.error("services.controller", "expected at least one controller");
      if (controllers.size() > 16)
        r.error("services.controller",
                "expected at most 16 controllers (the bridge binds at most 16 controller "
                "ids), got " +
                    std::to_string(controllers.size()));
      std::set<std::string> names;
      for (std::size_t i = 0; i < controllers.size(); ++i) {
        const std::string where = "services.controller[" + std::to_string(i) + "]";
        ManifestService s = readService(controllers[i], where, "controller", true);
        if (controllers.size() > 1 && controllers[i].IsMap() && !controllers[i]["name"])
          r.error(where + ".name", "required when there are several controllers (distinct instance names)");
        if (!names.insert(s.instance).second) r.error(where + ".name", "duplicate controller name \"" + s.instance + "\"");
        m.services.push_back(s);
      }
    } else {
      m.services.push_back(readService(controllers, "services.controller", "controller", true));
    }
    if (const YAML::Node rec = services["recorder"]; rec) {
      m.recorder.present = true;
      m.recorder.dds = m.dds;
      m.recorder.enclave = "/rmc/recorder";
      if (r.checkMap(rec, "services.recorder", {"host", "dds", "enclave"})) {
        hostOf(rec, "services.recorder", m.recorder.host);
        r.oneOf(rec, "services.recorder", "dds", m.recorder.dds, kVendors);
        if (r.string(rec, "services.recorder", "enclave", m.recorder.enclave) && m.recorder.enclave.front() != '/')
          r.error("services.recorder.enclave", "expected an enclave path starting with /, e.g. /rmc/recorder, got \"" +
                                                   m.recorder.enclave + "\"");
      }
    }
  }
  if (m.lockstep && !m.services.empty()) {
    // The lockstep bridge waits for the instances named "controller" (and "trajectory", "estimator", "recorder").
    const bool named = std::any_of(m.services.begin(), m.services.end(), [](const ManifestService& s) {
      return s.service == "controller" && s.instance == "controller";
    });
    if (!named && std::any_of(m.services.begin(), m.services.end(), [](auto& s) { return s.service == "controller"; }))
      r.error("services.controller", "lockstep: one controller must be named \"controller\" (the lockstep bridge "
                                     "waits for that instance)");
  }

  // Vendor combinations the implementations cannot run.
  std::vector<std::pair<std::string, std::string>> vendors;
  for (const ManifestService& s : m.services) vendors.emplace_back(s.instance, s.dds);
  if (m.recorder.present) vendors.emplace_back("recorder", m.recorder.dds);
  for (const std::string& p : vendorProblems(vendors, m.security, m.discovery == Discovery::kServer))
    errors.push_back(path + ": " + p);
  if (!errors.empty()) throw ManifestError(errors);
  return m;
}

}  // namespace rmc::cli
