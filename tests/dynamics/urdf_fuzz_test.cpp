// Seeded, bounded fuzzing of the URDF loader (issue 10, part C): the real robots of config/robots/, mutated
// (numbers replaced by NaN, inf, 1e308, -1, "1,5", empty; elements removed or duplicated; joints re-parented
// into cycles and self-loops; unknown joint types; duplicate names; thousands of extra links). For every case
// the loader either throws a ModelError whose message names the file and something in it (a link, a joint or
// an element), or returns a model whose bodies weigh what the file's moving links weigh (read independently)
// and whose dynamics are finite. It never crashes, hangs or throws anything else.
//
// Deterministic: case k is generated from kSeed + k alone (no std distributions, whose output depends on the
// standard library), so a failure names the case and it replays on its own (RMC_URDF_FUZZ_CASE=k). Bounded:
// kMaxCases cases or kTimeBudget of wall time, whichever comes first; the time bound only decides how many of
// the same cases run, never their outcome.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "test_robots.hpp"

namespace {

using namespace rmc::dynamics;
using tinyxml2::XMLElement;

constexpr std::uint64_t kSeed = 20261221;
constexpr int kMaxCases = 2000;
constexpr std::chrono::seconds kTimeBudget{20};
// Models with more degrees of freedom are checked for structure only (a Data of n DoF holds ~160 n^2 bytes).
constexpr int kMaxDofForDynamics = 400;

class Rand {
 public:
  explicit Rand(std::uint64_t seed) : rng_(seed) {}
  double u01() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  int index(int n) { return std::min(static_cast<int>(u01() * n), n - 1); }
  bool chance(double p) { return u01() < p; }
  template <typename T>
  const T& pick(const std::vector<T>& v) {
    return v[static_cast<std::size_t>(index(static_cast<int>(v.size())))];
  }

 private:
  std::mt19937_64 rng_;
};

std::string readFile(const std::string& path) {
  std::ifstream file(path);
  std::ostringstream out;
  out << file.rdbuf();
  return out.str();
}

std::vector<XMLElement*> allElements(XMLElement* root) {
  std::vector<XMLElement*> out;
  std::vector<XMLElement*> stack{root};
  while (!stack.empty()) {
    XMLElement* e = stack.back();
    stack.pop_back();
    if (e != root) out.push_back(e);
    for (XMLElement* c = e->LastChildElement(); c; c = c->PreviousSiblingElement()) stack.push_back(c);
  }
  return out;
}

std::vector<XMLElement*> children(XMLElement* robot, const char* tag) {
  std::vector<XMLElement*> out;
  for (XMLElement* e = robot->FirstChildElement(tag); e; e = e->NextSiblingElement(tag)) out.push_back(e);
  return out;
}

std::string nameOf(const XMLElement* e) {
  const char* name = e->Attribute("name");
  return name ? name : "";
}

const std::vector<std::string>& badWords() {
  static const std::vector<std::string> words{
      "NaN",   "nan",    "-nan",   "inf",    "-inf",   "Infinity", "1e308", "-1e308", "1e200", "-1e200",
      "1e400", "1e-400", "-1",     "-1e-9",  "0",      "-0",       "1,5",   "",       " ",     "abc",
      "0x10",  "1e",     "+",      ".",      "1.5kg",  "1.5 ",     "\t1",   "1e-310", "1e3",   "-1e3",
      "1e6",   "-1e6",   "1000.5", "999999", "1e-300", "+2",       "7"};
  return words;
}

// A plausible or extreme-but-allowed number, to probe that accepted models stay finite.
std::string edgeNumber(Rand& r) {
  static const std::vector<std::string> values{"0",    "1e-300", "1e-12", "0.5", "1",    "3.14159",   "999",
                                               "1000", "-1000",  "1e5",   "1e6", "-1e6", "123456.789"};
  return r.pick(values);
}

struct Mutator {
  Rand& r;
  tinyxml2::XMLDocument& doc;
  XMLElement* robot;
  std::vector<std::string> log;  // what was done, for the failure message

  std::vector<std::string> linkNames() {
    std::vector<std::string> names;
    for (XMLElement* e : children(robot, "link")) names.push_back(nameOf(e));
    return names;
  }

  void badValue() {
    std::vector<XMLElement*> elements = allElements(robot);
    std::vector<std::pair<XMLElement*, const tinyxml2::XMLAttribute*>> attributes;
    for (XMLElement* e : elements) {
      for (const tinyxml2::XMLAttribute* a = e->FirstAttribute(); a; a = a->Next())
        attributes.emplace_back(e, a);
    }
    if (attributes.empty()) return;
    const auto [element, attribute] = r.pick(attributes);
    const std::string name = attribute->Name();
    std::string value;
    const std::string old = attribute->Value();
    std::vector<std::string> words;
    std::istringstream in(old);
    for (std::string w; in >> w;) words.push_back(w);
    if (words.size() == 3 && r.chance(0.6)) {  // one component of a vector
      words[static_cast<std::size_t>(r.index(3))] = r.chance(0.7) ? r.pick(badWords()) : edgeNumber(r);
      value = words[0] + " " + words[1] + " " + words[2];
    } else {
      value = r.chance(0.7) ? r.pick(badWords()) : edgeNumber(r);
    }
    element->SetAttribute(name.c_str(), value.c_str());
    log.push_back("<" + std::string(element->Name()) + " " + name + "=\"" + value + "\"> (was \"" + old +
                  "\")");
  }

  void removeElement() {
    std::vector<XMLElement*> elements = allElements(robot);
    if (elements.empty()) return;
    XMLElement* e = r.pick(elements);
    log.push_back("removed <" + std::string(e->Name()) + "> " + nameOf(e) + " at line " +
                  std::to_string(e->GetLineNum()));
    e->Parent()->DeleteChild(e);
  }

  void duplicateElement() {
    std::vector<XMLElement*> elements = allElements(robot);
    if (elements.empty()) return;
    XMLElement* e = r.pick(elements);
    tinyxml2::XMLNode* copy = e->DeepClone(&doc);
    e->Parent()->InsertAfterChild(e, copy);
    log.push_back("duplicated <" + std::string(e->Name()) + "> " + nameOf(e));
  }

  void relink(const char* side) {
    std::vector<XMLElement*> joints = children(robot, "joint");
    std::vector<std::string> links = linkNames();
    if (joints.empty() || links.empty()) return;
    XMLElement* joint = r.pick(joints);
    XMLElement* end = joint->FirstChildElement(side);
    if (!end) return;
    const std::string target = r.chance(0.2) ? (r.chance(0.5) ? "no_such_link" : "") : r.pick(links);
    end->SetAttribute("link", target.c_str());
    log.push_back("joint " + nameOf(joint) + ": " + side + " link = '" + target + "'");
  }

  void selfLoop() {
    std::vector<XMLElement*> joints = children(robot, "joint");
    if (joints.empty()) return;
    XMLElement* joint = r.pick(joints);
    XMLElement* parent = joint->FirstChildElement("parent");
    XMLElement* child = joint->FirstChildElement("child");
    if (!parent || !child || !child->Attribute("link")) return;
    parent->SetAttribute("link", child->Attribute("link"));
    log.push_back("joint " + nameOf(joint) + ": self-loop");
  }

  void jointType() {
    static const std::vector<std::string> types{"revolute", "continuous", "prismatic", "fixed",   "floating",
                                                "planar",   "hinge",      "",          "REVOLUTE"};
    std::vector<XMLElement*> joints = children(robot, "joint");
    if (joints.empty()) return;
    XMLElement* joint = r.pick(joints);
    const std::string type = r.pick(types);
    joint->SetAttribute("type", type.c_str());
    log.push_back("joint " + nameOf(joint) + ": type '" + type + "'");
  }

  void rename() {
    std::vector<XMLElement*> named = children(robot, "link");
    for (XMLElement* j : children(robot, "joint")) named.push_back(j);
    if (named.size() < 2) return;
    XMLElement* e = r.pick(named);
    const std::string name = r.chance(0.7) ? nameOf(r.pick(named)) : (r.chance(0.5) ? "" : "renamed");
    e->SetAttribute("name", name.c_str());
    log.push_back("<" + std::string(e->Name()) + "> renamed '" + name + "'");
  }

  // Safety controller, dynamics, calibration, mimic or limit elements with random values on a joint.
  void addJointElement() {
    std::vector<XMLElement*> joints = children(robot, "joint");
    if (joints.empty()) return;
    XMLElement* joint = r.pick(joints);
    static const std::vector<std::vector<std::string>> kinds{
        {"safety_controller", "soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity"},
        {"dynamics", "damping", "friction"},
        {"calibration", "rising", "falling"},
        {"mimic", "joint", "multiplier", "offset"},
        {"limit", "lower", "upper", "effort", "velocity"}};
    const std::vector<std::string>& kind = r.pick(kinds);
    XMLElement* e = joint->InsertNewChildElement(kind[0].c_str());
    std::string text = "joint " + nameOf(joint) + ": <" + kind[0];
    for (std::size_t i = 1; i < kind.size(); ++i) {
      if (r.chance(0.2)) continue;
      std::string value = r.chance(0.5) ? edgeNumber(r) : r.pick(badWords());
      if (kind[i] == "joint") value = nameOf(r.pick(joints));
      e->SetAttribute(kind[i].c_str(), value.c_str());
      text += " " + kind[i] + "=\"" + value + "\"";
    }
    log.push_back(text + ">");
  }

  // Thousands of links: a chain of `count` new links below an existing one, fixed joints or movable ones.
  void hugeCount() {
    static const std::vector<int> counts{50, 300, 2000, 6000, 10001};
    std::vector<std::string> links = linkNames();
    std::vector<XMLElement*> inertials;
    for (XMLElement* l : children(robot, "link")) {
      if (XMLElement* in = l->FirstChildElement("inertial")) inertials.push_back(in);
    }
    if (links.empty()) return;
    const int count = r.pick(counts);
    const double movable_fraction = r.chance(0.5) ? 0.0 : (r.chance(0.5) ? 0.01 : 0.5);
    std::string parent = r.pick(links);
    for (int k = 0; k < count; ++k) {
      const std::string name = "fuzz_link_" + std::to_string(k);
      XMLElement* link = robot->InsertNewChildElement("link");
      link->SetAttribute("name", name.c_str());
      if (!inertials.empty()) link->InsertEndChild(r.pick(inertials)->DeepClone(&doc));
      XMLElement* joint = robot->InsertNewChildElement("joint");
      joint->SetAttribute("name", ("fuzz_joint_" + std::to_string(k)).c_str());
      const bool movable = r.chance(movable_fraction);
      joint->SetAttribute("type", movable ? "revolute" : "fixed");
      joint->InsertNewChildElement("parent")->SetAttribute("link", parent.c_str());
      joint->InsertNewChildElement("child")->SetAttribute("link", name.c_str());
      joint->InsertNewChildElement("origin")->SetAttribute("xyz", "0.01 0 0.02");
      if (movable) {
        joint->InsertNewChildElement("axis")->SetAttribute("xyz", "0 1 0");
        XMLElement* limit = joint->InsertNewChildElement("limit");
        limit->SetAttribute("lower", "-1");
        limit->SetAttribute("upper", "1");
        limit->SetAttribute("effort", "10");
        limit->SetAttribute("velocity", "1");
      }
      parent = name;
    }
    log.push_back("chain of " + std::to_string(count) + " links, movable fraction " +
                  std::to_string(movable_fraction));
  }

  void mutate() {
    const int op = r.index(100);
    if (op < 30)
      badValue();
    else if (op < 42)
      removeElement();
    else if (op < 52)
      duplicateElement();
    else if (op < 62)
      relink("parent");
    else if (op < 67)
      relink("child");
    else if (op < 72)
      selfLoop();
    else if (op < 80)
      jointType();
    else if (op < 86)
      rename();
    else if (op < 96)
      addJointElement();
    else
      hugeCount();
  }
};

// Does the message name something of the file: a link, a joint, an element or a line?
bool namesSomethingOfTheFile(const std::string& message, XMLElement* robot) {
  for (const char* tag :
       {"<robot", "<link", "<joint", "<inertial", "<mass", "<inertia", "<origin", "<axis", "<limit",
        "<dynamics", "<safety_controller", "<calibration", "<mimic", "<parent", "<child", "line "}) {
    if (message.find(tag) != std::string::npos) return true;
  }
  for (const char* tag : {"link", "joint"}) {
    for (XMLElement* e = robot->FirstChildElement(tag); e; e = e->NextSiblingElement(tag)) {
      const std::string name = nameOf(e);
      if (!name.empty() && message.find("'" + name + "'") != std::string::npos) return true;
      if (!name.empty() && message.find("[" + name + "]") != std::string::npos)
        return true;  // urdfdom's style
    }
  }
  return false;
}

// An independent look at what the loader must have read: the masses written in the file. Every link of the
// model that moves (frame on a body) contributes its <mass value>, which must be one finite number (strtod to
// the end); their sum is the mass of the model's bodies. A loader that silently drops an unreadable mass
// fails this.
std::string massMismatch(const Model& model, XMLElement* robot) {
  std::map<std::string, std::vector<XMLElement*>> links;
  for (XMLElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link")) {
    links[nameOf(e)].push_back(e);
  }
  double file_mass = 0.0;
  for (const Frame& frame : model.frames) {
    if (frame.body < 0) continue;
    const auto it = links.find(frame.name);
    if (it == links.end() || it->second.size() != 1)
      return "link '" + frame.name + "' is not declared exactly once";
    const XMLElement* inertial = it->second.front()->FirstChildElement("inertial");
    if (!inertial) continue;
    const XMLElement* mass = inertial->FirstChildElement("mass");
    const char* text = mass ? mass->Attribute("value") : nullptr;
    if (!text) return "link '" + frame.name + "' has an <inertial> without a mass value";
    char* end = nullptr;
    const double value = std::strtod(text, &end);
    if (end == text || *end != '\0' || !std::isfinite(value)) {
      return "link '" + frame.name + "': mass value=\"" + text + "\" is not one finite number";
    }
    file_mass += value;
  }
  double model_mass = 0.0;
  for (const RigidBodyInertia& inertia : model.inertia) model_mass += inertia.mass;
  if (std::abs(model_mass - file_mass) > 1e-9 * std::max(1.0, std::abs(file_mass))) {
    return "the bodies weigh " + std::to_string(model_mass) + " kg, the file's moving links " +
           std::to_string(file_mass) + " kg";
  }
  return "";
}

// Every dynamics quantity the check asks for is finite at a few states.
std::string nonFiniteDynamics(const Model& model, Rand& r) {
  Data data(model);
  const int n = model.dof();
  for (int state = 0; state < 3; ++state) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = Eigen::VectorXd::Zero(n),
                    qdd = Eigen::VectorXd::Zero(n);
    if (state > 0) {
      for (int i = 0; i < n; ++i) {
        const JointLimits& l = model.limits[static_cast<std::size_t>(i)];
        const double lo = l.hasPositionLimits() ? l.lower : -3.14159;
        const double hi = l.hasPositionLimits() ? l.upper : 3.14159;
        q[i] = lo + (hi - lo) * r.u01();
        qd[i] = 2.0 * r.u01() - 1.0;
        qdd[i] = 2.0 * r.u01() - 1.0;
      }
    }
    if (!rnea(model, data, q, qd, qdd).allFinite()) return "rnea";
    if (!nonlinearEffects(model, data, q, qd).allFinite()) return "nonlinearEffects";
    if (!computeGravity(model, data, q).allFinite()) return "computeGravity";
    if (!crba(model, data, q).allFinite()) return "crba";
    if (!std::isfinite(kineticEnergy(model, data, q, qd)) ||
        !std::isfinite(potentialEnergy(model, data, q))) {
      return "energy";
    }
  }
  return "";
}

TEST(UrdfFuzz, MutatedRealRobotsAreRefusedByNameOrLoadWithFiniteDynamics) {
  struct Source {
    std::string name;
    std::unique_ptr<tinyxml2::XMLDocument> doc;
  };
  std::vector<Source> sources;
  for (const std::string& robot : rmc::test::robotNames()) {
    auto doc = std::make_unique<tinyxml2::XMLDocument>();
    const std::string xml = readFile(rmc::test::robotPath(robot));
    ASSERT_EQ(doc->Parse(xml.c_str(), xml.size()), tinyxml2::XML_SUCCESS) << robot;
    sources.push_back({robot, std::move(doc)});
  }
  int first = 0, last = kMaxCases;
  if (const char* only = std::getenv("RMC_URDF_FUZZ_CASE")) {  // replay one case
    first = std::atoi(only);
    last = first + 1;
  }
  const auto start = std::chrono::steady_clock::now();
  int ran = 0, loaded = 0, refused = 0, dynamics_checked = 0;
  double slowest_ms = 0.0;
  int slowest_case = -1;
  for (int k = first; k < last; ++k) {
    if (std::chrono::steady_clock::now() - start > kTimeBudget) break;
    const auto case_start = std::chrono::steady_clock::now();
    Rand r(kSeed + static_cast<std::uint64_t>(k));
    const Source& source = sources[static_cast<std::size_t>(r.index(static_cast<int>(sources.size())))];
    tinyxml2::XMLDocument doc;
    source.doc->DeepCopy(&doc);
    Mutator mutator{r, doc, doc.FirstChildElement("robot"), {}};
    const int mutations = 1 + r.index(3);
    for (int m = 0; m < mutations; ++m) mutator.mutate();
    tinyxml2::XMLPrinter printer;
    doc.Print(&printer);
    const std::string xml = printer.CStr();
    const std::string file = "fuzz_" + source.name + "_" + std::to_string(k) + ".urdf";
    std::string what;
    for (const std::string& l : mutator.log) what += "\n  " + l;
    SCOPED_TRACE("case " + std::to_string(k) + " (replay: RMC_URDF_FUZZ_CASE=" + std::to_string(k) + "), " +
                 source.name + ":" + what);
    ++ran;
    try {
      const Model model = buildModelFromUrdfString(xml, {}, file);
      ++loaded;
      ASSERT_GT(model.dof(), 0);
      ASSERT_EQ(model.limits.size(), static_cast<std::size_t>(model.dof()));
      for (int i = 0; i < model.dof(); ++i) ASSERT_LT(model.parent[static_cast<std::size_t>(i)], i);
      ASSERT_EQ(massMismatch(model, doc.FirstChildElement("robot")), "");
      if (model.dof() <= kMaxDofForDynamics) {
        ++dynamics_checked;
        const std::string bad = nonFiniteDynamics(model, r);
        ASSERT_EQ(bad, "") << "non-finite " << bad;
      }
    } catch (const ModelError& e) {
      ++refused;
      const std::string message = e.what();
      ASSERT_FALSE(e.problems().empty());
      ASSERT_EQ(message.rfind(file + ": ", 0), 0u) << message;
      ASSERT_GT(message.size(), file.size() + 2);
      ASSERT_TRUE(namesSomethingOfTheFile(message, doc.FirstChildElement("robot"))) << message;
    } catch (const std::exception& e) {
      FAIL() << "not a ModelError: " << e.what();
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - case_start).count();
    if (ms > slowest_ms) {
      slowest_ms = ms;
      slowest_case = k;
    }
  }
  std::printf(
      "urdf fuzz: %d cases (seed %llu), %d loaded (%d with dynamics checked), %d refused; slowest case %d: "
      "%.1f ms\n",
      ran, static_cast<unsigned long long>(kSeed), loaded, dynamics_checked, refused, slowest_case,
      slowest_ms);
  EXPECT_GT(ran, 0);
}

}  // namespace
