#include "rmc/dynamics/urdf_model_builder.hpp"

#include <console_bridge/console.h>
#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>

#include "rmc/dynamics/inertial_parameters.hpp"
#include "rmc/dynamics/spatial.hpp"

namespace rmc::dynamics {

namespace {

namespace ranges = urdf_ranges;
using tinyxml2::XMLElement;

// A message lists at most this many problems (all stay in ModelError::problems()), and a problem at most this
// many names: a fuzzed file with 10 000 bad links must not produce a megabyte of text.
constexpr std::size_t kMaxListedProblems = 100;
constexpr std::size_t kMaxListedNames = 20;

std::string joinProblems(const std::string& source, const std::vector<std::string>& problems) {
  std::ostringstream out;
  out << source << ": ";
  if (problems.size() == 1) {
    out << problems.front();
  } else {
    out << problems.size() << " problems:";
    for (std::size_t i = 0; i < problems.size() && i < kMaxListedProblems; ++i)
      out << "\n  - " << problems[i];
    if (problems.size() > kMaxListedProblems) {
      out << "\n  - ... and " << problems.size() - kMaxListedProblems << " more";
    }
  }
  return out.str();
}

// 'a', 'b', 'c' (and 12 more)
std::string nameList(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < kMaxListedNames; ++i)
    out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > kMaxListedNames)
    out += " (and " + std::to_string(names.size() - kMaxListedNames) + " more)";
  return out;
}

// urdfdom reports why it rejects a file through console_bridge; capture those lines for our error message.
class CapturingOutputHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text,
           console_bridge::LogLevel level,
           const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

std::mutex& urdfParserMutex() {
  static std::mutex mutex;
  return mutex;
}

Eigen::Matrix3d toRotation(const urdf::Rotation& r) {
  double x = 0.0, y = 0.0, z = 0.0, w = 1.0;
  r.getQuaternion(x, y, z, w);
  return Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
}

Eigen::Vector3d toVector(const urdf::Vector3& v) {
  return {v.x, v.y, v.z};
}

struct Pose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // link frame in body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

// ---- Raw numbers -----------------------------------------------------------------------------------------

// urdfdom splits vectors at spaces only, then reads each piece with strToDouble (a C++ stream that skips
// leading white space and must reach the end). The rules here accept a subset of what urdfdom reads, so every
// value that passes is read by urdfdom to the same double: anything urdfdom cannot read must be refused here,
// because it silently leaves a link massless when the number is in an <inertial>.
bool isLeadingSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f';
}

std::vector<std::string_view> splitAtSpaces(std::string_view text) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && text[i] == ' ') ++i;
    const std::size_t start = i;
    while (i < text.size() && text[i] != ' ') ++i;
    if (i > start) words.push_back(text.substr(start, i - start));
  }
  return words;
}

// The attribute text as it appears in a message: control characters escaped, long values cut.
std::string shown(std::string_view text) {
  std::string out;
  for (std::size_t i = 0; i < text.size() && i < 48; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c == '\t') {
      out += "\\t";
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c < 0x20 || c == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    } else {
      out += static_cast<char>(c);
    }
  }
  if (text.size() > 48) out += "...";
  return out;
}

enum class NumberStatus { kOk, kNotANumber, kTrailingSpace, kNotFinite, kOutOfRange };

// One decimal number: optional leading white space and sign, digits with an optional fraction, an optional
// exponent, and nothing after it. "1,5", "1.5kg", "", hex and "1.5 " are not numbers (urdfdom keeps 0 for
// them in an <inertial>); "nan" and "inf" are not finite; a value beyond the range of a double is out of
// range.
NumberStatus parseNumber(std::string_view word, double& value) {
  while (!word.empty() && isLeadingSpace(word.front())) word.remove_prefix(1);
  if (!word.empty() &&
      word.front() == '+') {  // std::from_chars has no '+'; C++ streams and urdfdom accept it
    word.remove_prefix(1);
    if (word.empty() || word.front() == '-' || word.front() == '+') return NumberStatus::kNotANumber;
  }
  if (word.empty()) return NumberStatus::kNotANumber;
  const char* end = word.data() + word.size();
  const std::from_chars_result result = std::from_chars(word.data(), end, value, std::chars_format::general);
  if (result.ec == std::errc::result_out_of_range) return NumberStatus::kOutOfRange;
  if (result.ec != std::errc()) return NumberStatus::kNotANumber;
  if (result.ptr != end) {
    const bool only_space_left = std::all_of(result.ptr, end, isLeadingSpace);
    return only_space_left && std::isfinite(value) ? NumberStatus::kTrailingSpace : NumberStatus::kNotANumber;
  }
  return std::isfinite(value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

struct Range {
  double min;
  double max;
  const char* expected;  // what the message says was expected, with the unit
};

constexpr Range kLength{-ranges::kMaxAbsLength, ranges::kMaxAbsLength, "a length in [-1e3, 1e3] m"};
constexpr Range kAngle{-ranges::kMaxAbsAngle, ranges::kMaxAbsAngle, "an angle in [-1e3, 1e3] rad"};
constexpr Range kPosition{-ranges::kMaxAbsPosition, ranges::kMaxAbsPosition,
                          "a position in [-1e3, 1e3] rad (revolute) or m (prismatic)"};
constexpr Range kMass{0.0, ranges::kMaxMass, "a mass in [0, 1e6] kg"};
constexpr Range kInertia{-ranges::kMaxAbsInertia, ranges::kMaxAbsInertia,
                         "an inertia entry in [-1e6, 1e6] kg m^2"};
constexpr Range kEffort{0.0, ranges::kMaxRate, "an effort limit in [0, 1e6] N m or N (0 = unknown)"};
constexpr Range kVelocity{0.0, ranges::kMaxRate, "a velocity limit in [0, 1e6] rad/s or m/s (0 = unknown)"};
constexpr Range kDamping{0.0, ranges::kMaxRate, "a viscous damping in [0, 1e6] N m s/rad or N s/m"};
constexpr Range kFriction{0.0, ranges::kMaxRate, "a Coulomb friction in [0, 1e6] N m or N"};
constexpr Range kGain{0.0, ranges::kMaxRate, "a gain in [0, 1e6]"};
constexpr Range kFactor{-ranges::kMaxAbsFactor, ranges::kMaxAbsFactor, "a factor in [-1e3, 1e3]"};
constexpr Range kAxisComponent{-ranges::kMaxAxisNorm, ranges::kMaxAxisNorm, "axis components in [-1e3, 1e3]"};

// Checks the numeric attributes of the raw XML and collects one problem per bad value. `owner` names the link
// or joint ("link 'panda_link3'"), `tag` the element as written in the message ("<inertial><mass").
class AttributeChecker {
 public:
  explicit AttributeChecker(std::vector<std::string>& problems) : problems_(problems) {}

  // The value of a scalar attribute, when it is present and valid.
  std::optional<double> scalar(const std::string& owner,
                               const XMLElement& element,
                               const std::string& tag,
                               const char* attribute,
                               const Range& range,
                               bool required) {
    const char* raw = element.Attribute(attribute);
    if (!raw) {
      if (required) missing(owner, element, tag, attribute, range);
      return std::nullopt;
    }
    double value = 0.0;
    if (!check(owner, element, tag, attribute, raw, raw, "", range, value)) return std::nullopt;
    return value;
  }

  // The value of an "x y z" attribute, when it is present and valid.
  std::optional<Eigen::Vector3d> vector3(const std::string& owner,
                                         const XMLElement& element,
                                         const std::string& tag,
                                         const char* attribute,
                                         const Range& range) {
    const char* raw = element.Attribute(attribute);
    if (!raw) return std::nullopt;
    const std::vector<std::string_view> words = splitAtSpaces(raw);
    if (words.size() != 3) {
      report(owner, element, tag, attribute, raw, std::to_string(words.size()) + " numbers, not 3 (x y z)",
             std::string("three of ") + range.expected);
      return std::nullopt;
    }
    Eigen::Vector3d v;
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
      const char* component = i == 0 ? "x" : i == 1 ? "y" : "z";
      ok &= check(owner, element, tag, attribute, raw, words[static_cast<std::size_t>(i)], component, range,
                  v[i]);
    }
    if (!ok) return std::nullopt;
    return v;
  }

  // An element that may appear at most once (urdfdom silently uses the first).
  void atMostOne(const std::string& owner,
                 const XMLElement& parent,
                 const char* child,
                 const std::string& tag) {
    int count = 0;
    const XMLElement* second = nullptr;
    for (const XMLElement* e = parent.FirstChildElement(child); e; e = e->NextSiblingElement(child)) {
      if (++count == 2) second = e;
    }
    if (count > 1) {
      problems_.push_back(owner + ", line " + std::to_string(second->GetLineNum()) + ": " +
                          std::to_string(count) + " " + tag +
                          " elements; expected at most one (urdfdom would use the first and ignore "
                          "the others)");
    }
  }

  void report(const std::string& owner,
              const XMLElement& element,
              const std::string& tag,
              const char* attribute,
              std::string_view raw,
              const std::string& what,
              const std::string& expected) {
    problems_.push_back(owner + ", line " + std::to_string(element.GetLineNum()) + ": " + tag + " " +
                        attribute + "=\"" + shown(raw) + "\">: " + what + "; expected " + expected);
  }

  void missing(const std::string& owner,
               const XMLElement& element,
               const std::string& tag,
               const char* attribute,
               const Range& range) {
    problems_.push_back(owner + ", line " + std::to_string(element.GetLineNum()) + ": " + tag + "> has no " +
                        attribute + " attribute; expected " + range.expected);
  }

 private:
  bool check(const std::string& owner,
             const XMLElement& element,
             const std::string& tag,
             const char* attribute,
             std::string_view raw,
             std::string_view word,
             const std::string& component,
             const Range& range,
             double& value) {
    const std::string quoted = "\"" + shown(word) + "\"" + (component.empty() ? "" : " (" + component + ")");
    switch (parseNumber(word, value)) {
      case NumberStatus::kOk:
        break;
      case NumberStatus::kNotANumber:
        report(owner, element, tag, attribute, raw,
               quoted + (word.empty() ? " is empty" : " is not a number") +
                   (std::any_of(word.begin(), word.end(), isLeadingSpace) ? " (separate numbers with spaces)"
                                                                          : ""),
               range.expected);
        return false;
      case NumberStatus::kTrailingSpace:
        report(owner, element, tag, attribute, raw,
               quoted + " ends with white space, which urdfdom cannot read", range.expected);
        return false;
      case NumberStatus::kNotFinite:
        report(owner, element, tag, attribute, raw, quoted + " is not finite", range.expected);
        return false;
      case NumberStatus::kOutOfRange:
        report(owner, element, tag, attribute, raw, quoted + " is beyond the range of a double",
               range.expected);
        return false;
    }
    if (value < range.min || value > range.max) {
      report(owner, element, tag, attribute, raw, quoted + " is out of range", range.expected);
      return false;
    }
    return true;
  }

  std::vector<std::string>& problems_;
};

// ---- Raw structure ---------------------------------------------------------------------------------------

struct RawJoint {
  std::string name;
  int line = 0;
  std::string parent;  // link names ("" when missing)
  std::string child;
};

// Checks the URDF text before urdfdom sees it: well-formed XML (with the line), the counts of links and
// joints, names, joint types, every numeric attribute the dynamics or the limits use, and that the joints
// form a tree. Fills `joint_order` (document order of the joints) and returns every problem found.
class RawUrdfCheck {
 public:
  RawUrdfCheck(const ModelOptions& options, std::map<std::string, int>& joint_order)
      : options_(options), joint_order_(joint_order), numbers_(problems_) {}

  std::vector<std::string> run(const std::string& xml) {
    tinyxml2::XMLDocument doc;
    // tinyxml2 also refuses elements nested deeper than TINYXML2_MAX_ELEMENT_DEPTH, which would overflow the
    // stack of urdfdom's recursive TinyXML parser.
    if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS) {
      std::ostringstream out;
      out << "malformed XML at line " << doc.ErrorLineNum() << ": " << doc.ErrorStr();
      problems_.push_back(out.str());
      return problems_;
    }
    const XMLElement* robot = doc.FirstChildElement("robot");
    if (!robot) {
      problems_.push_back("no <robot> element (expected a URDF document)");
      return problems_;
    }
    if (!robot->Attribute("name"))
      problems_.push_back("<robot> has no name attribute; expected <robot name=\"...\">");
    std::size_t num_links = 0, num_joints = 0;
    for (const XMLElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link"))
      ++num_links;
    for (const XMLElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint"))
      ++num_joints;
    const auto max_links = static_cast<std::size_t>(std::max(options_.max_links, 1));
    if (num_links > max_links || num_joints > max_links) {
      problems_.push_back("the file has " + std::to_string(num_links) + " <link> and " +
                          std::to_string(num_joints) + " <joint> elements; rmc loads at most " +
                          std::to_string(max_links) + " of each (ModelOptions::max_links)");
      return problems_;
    }
    if (num_links == 0) {
      problems_.push_back("<robot> has no <link> element; expected at least the root link");
      return problems_;
    }
    for (const XMLElement* e = robot->FirstChildElement("link"); e; e = e->NextSiblingElement("link"))
      checkLink(*e);
    for (const XMLElement* e = robot->FirstChildElement("joint"); e; e = e->NextSiblingElement("joint")) {
      checkJoint(*e);
    }
    checkTree();
    return problems_;
  }

 private:
  void checkLink(const XMLElement& link) {
    const char* name = link.Attribute("name");
    if (!name) {
      problems_.push_back("<link> at line " + std::to_string(link.GetLineNum()) +
                          " has no name attribute; expected <link name=\"...\">");
      return;
    }
    const auto [it, inserted] = link_lines_.emplace(name, link.GetLineNum());
    if (!inserted) {
      problems_.push_back("link '" + std::string(name) + "' is declared twice (lines " +
                          std::to_string(it->second) + " and " + std::to_string(link.GetLineNum()) +
                          "); expected unique link names");
      return;
    }
    link_names_.push_back(name);
    const std::string owner = "link '" + std::string(name) + "'";
    numbers_.atMostOne(owner, link, "inertial", "<inertial>");
    for (const XMLElement* in = link.FirstChildElement("inertial"); in;
         in = in->NextSiblingElement("inertial")) {
      numbers_.atMostOne(owner, *in, "origin", "<inertial><origin>");
      numbers_.atMostOne(owner, *in, "mass", "<inertial><mass>");
      numbers_.atMostOne(owner, *in, "inertia", "<inertial><inertia>");
      for (const XMLElement* o = in->FirstChildElement("origin"); o; o = o->NextSiblingElement("origin")) {
        numbers_.vector3(owner, *o, "<inertial><origin", "xyz", kLength);
        numbers_.vector3(owner, *o, "<inertial><origin", "rpy", kAngle);
      }
      // urdfdom ignores a failed <inertial> and leaves the link massless: a missing mass or inertia is an
      // error.
      const XMLElement* mass = in->FirstChildElement("mass");
      if (!mass) {
        problems_.push_back(
            owner + ", line " + std::to_string(in->GetLineNum()) +
            ": <inertial> has no <mass> element; expected <mass value=\"...\"/> in [0, 1e6] kg");
      }
      for (; mass; mass = mass->NextSiblingElement("mass")) {
        numbers_.scalar(owner, *mass, "<inertial><mass", "value", kMass, true);
      }
      const XMLElement* inertia = in->FirstChildElement("inertia");
      if (!inertia) {
        problems_.push_back(
            owner + ", line " + std::to_string(in->GetLineNum()) +
            ": <inertial> has no <inertia> element; expected <inertia ixx=.. ixy=.. ixz=.. iyy=.. "
            "iyz=.. izz=../> in kg m^2");
      }
      for (; inertia; inertia = inertia->NextSiblingElement("inertia")) {
        for (const char* a : {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"}) {
          numbers_.scalar(owner, *inertia, "<inertial><inertia", a, kInertia, true);
        }
      }
    }
  }

  void checkJoint(const XMLElement& joint) {
    const char* name = joint.Attribute("name");
    const int line = joint.GetLineNum();
    if (!name) {
      problems_.push_back("<joint> at line " + std::to_string(line) +
                          " has no name attribute; expected <joint name=\"...\" type=\"...\">");
      return;
    }
    const std::string owner = "joint '" + std::string(name) + "'";
    if (!joint_order_.emplace(name, static_cast<int>(joint_order_.size())).second) {
      problems_.push_back(owner + " is declared twice (line " + std::to_string(line) +
                          " and before); expected unique joint names");
      return;
    }
    const char* type_attribute = joint.Attribute("type");
    const std::string type = type_attribute ? type_attribute : "";
    const bool movable = type == "revolute" || type == "continuous" || type == "prismatic";
    if (type == "floating" || type == "planar") {
      problems_.push_back(owner + " (line " + std::to_string(line) + "): type '" + type +
                          "' is not supported; expected revolute, continuous, prismatic or fixed (rmc models "
                          "fixed-base robots)");
    } else if (!movable && type != "fixed") {
      problems_.push_back(owner + " (line " + std::to_string(line) + "): type '" + shown(type) +
                          "' is unknown; expected revolute, continuous, prismatic or fixed");
    }

    RawJoint raw;
    raw.name = name;
    raw.line = line;
    for (const char* side : {"parent", "child"}) {
      const XMLElement* e = joint.FirstChildElement(side);
      const char* link = e ? e->Attribute("link") : nullptr;
      if (!link) {
        problems_.push_back(owner + " (line " + std::to_string(line) + "): no <" + side +
                            " link=\"...\"/>; expected the name of its " + side + " link");
        continue;
      }
      numbers_.atMostOne(owner, joint, side, std::string("<") + side + ">");
      (std::string_view(side) == "parent" ? raw.parent : raw.child) = link;
    }
    joints_.push_back(raw);

    numbers_.atMostOne(owner, joint, "origin", "<origin>");
    for (const XMLElement* o = joint.FirstChildElement("origin"); o; o = o->NextSiblingElement("origin")) {
      numbers_.vector3(owner, *o, "<origin", "xyz", kLength);
      numbers_.vector3(owner, *o, "<origin", "rpy", kAngle);
    }
    // urdfdom reads the axis of movable joints only (exporters write axis="0 0 0" on fixed joints).
    if (movable) {
      numbers_.atMostOne(owner, joint, "axis", "<axis>");
      for (const XMLElement* a = joint.FirstChildElement("axis"); a; a = a->NextSiblingElement("axis")) {
        const std::optional<Eigen::Vector3d> axis =
            numbers_.vector3(owner, *a, "<axis", "xyz", kAxisComponent);
        if (axis && !(axis->norm() >= ranges::kMinAxisNorm && axis->norm() <= ranges::kMaxAxisNorm)) {
          std::ostringstream what;
          what << "its length " << axis->norm() << " is out of range";
          numbers_.report(owner, *a, "<axis", "xyz", a->Attribute("xyz"), what.str(),
                          "a direction of length in [1e-3, 1e3] (it is normalised)");
        }
      }
    }
    // The other elements are read by urdfdom for every joint type.
    numbers_.atMostOne(owner, joint, "limit", "<limit>");
    const XMLElement* limit = joint.FirstChildElement("limit");
    if (!limit && (type == "revolute" || type == "prismatic")) {
      problems_.push_back(owner + " (line " + std::to_string(line) + "): a " + type +
                          " joint needs <limit lower=.. upper=.. effort=.. velocity=../>");
    }
    for (; limit; limit = limit->NextSiblingElement("limit")) {
      numbers_.scalar(owner, *limit, "<limit", "lower", kPosition, false);
      numbers_.scalar(owner, *limit, "<limit", "upper", kPosition, false);
      numbers_.scalar(owner, *limit, "<limit", "effort", kEffort, true);
      numbers_.scalar(owner, *limit, "<limit", "velocity", kVelocity, true);
    }
    numbers_.atMostOne(owner, joint, "dynamics", "<dynamics>");
    for (const XMLElement* d = joint.FirstChildElement("dynamics"); d;
         d = d->NextSiblingElement("dynamics")) {
      numbers_.scalar(owner, *d, "<dynamics", "damping", kDamping, false);
      numbers_.scalar(owner, *d, "<dynamics", "friction", kFriction, false);
      if (!d->Attribute("damping") && !d->Attribute("friction")) {
        problems_.push_back(owner + ", line " + std::to_string(d->GetLineNum()) +
                            ": <dynamics> has neither damping nor friction; expected at least one of them");
      }
    }
    numbers_.atMostOne(owner, joint, "safety_controller", "<safety_controller>");
    for (const XMLElement* s = joint.FirstChildElement("safety_controller"); s;
         s = s->NextSiblingElement("safety_controller")) {
      numbers_.scalar(owner, *s, "<safety_controller", "soft_lower_limit", kPosition, false);
      numbers_.scalar(owner, *s, "<safety_controller", "soft_upper_limit", kPosition, false);
      numbers_.scalar(owner, *s, "<safety_controller", "k_position", kGain, false);
      numbers_.scalar(owner, *s, "<safety_controller", "k_velocity", kGain, true);
    }
    numbers_.atMostOne(owner, joint, "calibration", "<calibration>");
    for (const XMLElement* c = joint.FirstChildElement("calibration"); c;
         c = c->NextSiblingElement("calibration")) {
      numbers_.scalar(owner, *c, "<calibration", "rising", kPosition, false);
      numbers_.scalar(owner, *c, "<calibration", "falling", kPosition, false);
    }
    numbers_.atMostOne(owner, joint, "mimic", "<mimic>");
    for (const XMLElement* m = joint.FirstChildElement("mimic"); m; m = m->NextSiblingElement("mimic")) {
      if (!m->Attribute("joint")) {
        problems_.push_back(owner + ", line " + std::to_string(m->GetLineNum()) +
                            ": <mimic> has no joint attribute; expected the name of the joint it follows");
      }
      numbers_.scalar(owner, *m, "<mimic", "multiplier", kFactor, false);
      numbers_.scalar(owner, *m, "<mimic", "offset", kPosition, false);
    }
  }

  // The joints must make the links one tree: every joint between two declared links, no joint from a link to
  // itself, at most one parent joint per link, exactly one root, no cycle, every link reachable from the
  // root. All iterative: a chain may be as long as ModelOptions::max_links.
  void checkTree() {
    std::map<std::string, std::size_t> index;
    for (std::size_t i = 0; i < link_names_.size(); ++i) index.emplace(link_names_[i], i);
    const std::size_t n = link_names_.size();
    std::vector<std::vector<std::size_t>> parent_joints(n);  // joints whose child is link i
    std::vector<std::vector<std::pair<std::size_t, std::size_t>>> children(n);  // (joint, child link)
    for (std::size_t j = 0; j < joints_.size(); ++j) {
      const RawJoint& joint = joints_[j];
      if (joint.parent.empty() || joint.child.empty()) continue;  // reported
      bool declared = true;
      for (const std::string* link : {&joint.parent, &joint.child}) {
        if (!index.count(*link)) {
          problems_.push_back("joint '" + joint.name + "' (line " + std::to_string(joint.line) +
                              "): " + (link == &joint.parent ? "parent" : "child") + " link '" + *link +
                              "' is not declared; expected one of the file's <link> names");
          declared = false;
        }
      }
      if (!declared) continue;
      const std::size_t p = index[joint.parent], c = index[joint.child];
      parent_joints[c].push_back(j);
      if (p == c) {
        problems_.push_back("joint '" + joint.name + "' (line " + std::to_string(joint.line) +
                            ") has link '" + joint.parent +
                            "' as both parent and child; expected a joint between two links");
        continue;
      }
      children[p].emplace_back(j, c);
    }
    std::vector<std::string> roots;
    for (std::size_t i = 0; i < n; ++i) {
      if (parent_joints[i].empty()) roots.push_back(link_names_[i]);
      if (parent_joints[i].size() < 2) continue;
      std::string joints;
      for (std::size_t k = 0; k < parent_joints[i].size(); ++k) {
        const RawJoint& joint = joints_[parent_joints[i][k]];
        joints += (k ? ", '" : "'") + joint.name + "' (from '" + joint.parent + "')";
      }
      problems_.push_back("link '" + link_names_[i] + "' is the child of " +
                          std::to_string(parent_joints[i].size()) + " joints, " + joints +
                          "; expected one parent joint per link (a URDF is a tree)");
    }
    if (roots.empty()) {
      problems_.push_back(
          "no root link: every link is the child of a joint, so the joints form a cycle; expected "
          "one link without a parent joint");
    } else if (roots.size() > 1) {
      problems_.push_back(std::to_string(roots.size()) + " links have no parent joint, " + nameList(roots) +
                          "; expected exactly one root link (connect the others with joints)");
    }
    reportCycles(children);
    if (roots.size() != 1) return;
    // Links the root does not reach hang below a cycle or a self-loop.
    std::vector<bool> reached(n, false);
    std::vector<std::size_t> stack{index[roots.front()]};
    reached[stack.back()] = true;
    while (!stack.empty()) {
      const std::size_t link = stack.back();
      stack.pop_back();
      for (const auto& [joint, child] : children[link]) {
        if (!reached[child]) {
          reached[child] = true;
          stack.push_back(child);
        }
      }
    }
    std::vector<std::string> unreached;
    for (std::size_t i = 0; i < n; ++i) {
      if (!reached[i]) unreached.push_back(link_names_[i]);
    }
    if (!unreached.empty()) {
      problems_.push_back(
          std::to_string(unreached.size()) + " links are not connected to the root link '" + roots.front() +
          "', " + nameList(unreached) +
          " (their parent joints lead to a cycle or a self-loop); expected every link below the root");
    }
  }

  // Depth-first search without recursion; every edge back to a link on the current path closes a cycle.
  void reportCycles(const std::vector<std::vector<std::pair<std::size_t, std::size_t>>>& children) {
    const std::size_t n = children.size();
    enum class Mark { kNew, kOnPath, kDone };
    std::vector<Mark> mark(n, Mark::kNew);
    struct Step {
      std::size_t link;
      std::size_t next_child;
      std::size_t via_joint;  // the joint from the previous link on the path
    };
    std::size_t cycles = 0;
    for (std::size_t start = 0; start < n; ++start) {
      if (mark[start] != Mark::kNew) continue;
      std::vector<Step> path{{start, 0, 0}};
      mark[start] = Mark::kOnPath;
      while (!path.empty()) {
        Step& top = path.back();
        if (top.next_child == children[top.link].size()) {
          mark[top.link] = Mark::kDone;
          path.pop_back();
          continue;
        }
        const auto [joint, child] = children[top.link][top.next_child++];
        if (mark[child] == Mark::kNew) {
          mark[child] = Mark::kOnPath;
          path.push_back({child, 0, joint});
        } else if (mark[child] == Mark::kOnPath && ++cycles <= kMaxListedNames) {
          std::size_t first = path.size() - 1;
          while (path[first].link != child) --first;
          std::vector<std::string> joints;
          std::string links = "'" + link_names_[child] + "'";
          for (std::size_t k = first + 1; k < path.size(); ++k) {
            joints.push_back(joints_[path[k].via_joint].name);
            links += " -> '" + link_names_[path[k].link] + "'";
          }
          joints.push_back(joints_[joint].name);
          links += " -> '" + link_names_[child] + "'";
          problems_.push_back("joints " + nameList(joints) + " form a cycle, " + links +
                              "; expected a tree (no link below itself)");
        }
      }
    }
  }

  const ModelOptions& options_;
  std::map<std::string, int>& joint_order_;
  std::vector<std::string> problems_;
  AttributeChecker numbers_;
  std::map<std::string, int> link_lines_;
  std::vector<std::string> link_names_;  // document order
  std::vector<RawJoint> joints_;         // document order
};

// ---- urdfdom model -> Model ------------------------------------------------------------------------------

class Builder {
 public:
  Builder(const std::string& source, const ModelOptions& options) : source_(source), options_(options) {}

  Model build(const std::string& xml) {
    problems_ = RawUrdfCheck(options_, joint_order_).run(xml);
    if (!problems_.empty()) throw ModelError(source_, problems_);
    urdf::ModelInterfaceSharedPtr urdf_model;
    {
      const std::lock_guard<std::mutex> lock(urdfParserMutex());
      CapturingOutputHandler handler;
      console_bridge::useOutputHandler(&handler);
      urdf_model = urdf::parseURDF(xml);
      console_bridge::restorePreviousOutputHandler();
      if (!urdf_model) {
        std::string detail = handler.messages.empty() ? std::string("urdfdom rejected the file") : "";
        for (std::size_t i = 0; i < handler.messages.size(); ++i)
          detail += (i ? "; " : "") + handler.messages[i];
        throw ModelError(source_, {"invalid URDF: " + detail});
      }
      // What urdfdom complained about but accepted (e.g. a <visual> it could not read) is kept as a warning.
      for (const std::string& message : handler.messages) model_.warnings.push_back("urdfdom: " + message);
    }
    model_.robot_name = urdf_model->getName();
    model_.source = source_;
    model_.gravity = options_.gravity;
    if (!options_.gravity.allFinite() || options_.gravity.cwiseAbs().maxCoeff() > ranges::kMaxAbsGravity) {
      std::ostringstream out;
      out << "gravity (" << options_.gravity.x() << ", " << options_.gravity.y() << ", "
          << options_.gravity.z()
          << ") m/s^2 is not finite or out of range; expected components in [-1e3, 1e3] m/s^2";
      problems_.push_back(out.str());
    }

    urdf::LinkConstSharedPtr base =
        options_.base_link.empty() ? urdf_model->getRoot() : urdf_model->getLink(options_.base_link);
    if (!base) {
      problems_.push_back("base link '" + options_.base_link +
                          "' not found (links: " + linkList(*urdf_model) + ")");
      throw ModelError(source_, problems_);
    }
    model_.base_link = base->name;
    if (!options_.tip_link.empty()) {
      urdf::LinkConstSharedPtr tip = urdf_model->getLink(options_.tip_link);
      if (!tip) {
        problems_.push_back("tip link '" + options_.tip_link +
                            "' not found (links: " + linkList(*urdf_model) + ")");
        throw ModelError(source_, problems_);
      }
      // The tree was checked (no cycle), so the walk to the root ends; the bound only guards that promise.
      std::size_t steps = 0;
      for (urdf::LinkConstSharedPtr l = tip; l && steps <= urdf_model->links_.size();
           l = l->getParent(), ++steps) {
        path_.insert(l->name);
        if (l->name == base->name) break;
      }
      if (!path_.count(base->name)) {
        problems_.push_back("tip link '" + options_.tip_link + "' is not below base link '" + base->name +
                            "'");
        throw ModelError(source_, problems_);
      }
      model_.tip_link = tip->name;
    }
    addFrame(base->name, -1, Pose{});
    checkLinkInertial(*base);
    traverse(*base);
    if (model_.num_bodies == 0) {
      problems_.push_back("no revolute, continuous or prismatic joint below base link '" + base->name + "'");
    }
    if (model_.num_bodies > options_.max_degrees_of_freedom) {
      problems_.push_back("the model below base link '" + base->name + "' has " +
                          std::to_string(model_.num_bodies) + " degrees of freedom (joints '" +
                          model_.joint_names.front() + "' to '" + model_.joint_names.back() +
                          "'); rmc models at most " + std::to_string(options_.max_degrees_of_freedom) +
                          " (ModelOptions::max_degrees_of_freedom: a Data needs about 160 n^2 bytes)");
    }
    if (!problems_.empty()) throw ModelError(source_, problems_);
    return std::move(model_);
  }

 private:
  static std::string linkList(const urdf::ModelInterface& m) {
    std::vector<std::string> names;
    for (const auto& [name, link] : m.links_) names.push_back(name);
    return nameList(names);
  }

  // Inertia about the COM in the inertial frame, checked and converted to the link frame.
  // Returns false when the link has no <inertial> element.
  bool checkLinkInertial(const urdf::Link& link) {
    if (!link.inertial) return false;
    const urdf::Inertial& in = *link.inertial;
    const std::string where = "link '" + link.name + "'";
    // The raw check refused unparseable, non-finite and out-of-range numbers; these are the physical checks.
    if (!std::isfinite(in.mass) || in.mass < 0.0) {
      std::ostringstream out;
      out << where << ": mass " << in.mass << " kg is invalid; expected a finite value >= 0";
      problems_.push_back(out.str());
      return true;
    }
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    if (!inertia.allFinite()) {
      problems_.push_back(where + ": inertia has non-finite entries");
      return true;
    }
    if (in.mass == 0.0 && inertia.isZero(0.0)) return true;  // an explicitly massless frame
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(inertia, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d moments = solver.eigenvalues();
    std::ostringstream values;
    values << "ixx=" << in.ixx << " ixy=" << in.ixy << " ixz=" << in.ixz << " iyy=" << in.iyy
           << " iyz=" << in.iyz << " izz=" << in.izz << ", principal moments " << moments[0] << ", "
           << moments[1] << ", " << moments[2];
    if (!(moments[0] > 0.0)) {
      problems_.push_back(where + ": inertia is not positive definite (" + values.str() +
                          " kg m^2); expected all principal moments > 0");
      return true;
    }
    if (moments[0] + moments[1] < moments[2] * (1.0 - 1e-9)) {
      const std::string message = where + ": inertia violates the triangle inequality (" + values.str() +
                                  " kg m^2): no physical body has it";
      if (options_.strict_physical_consistency) {
        problems_.push_back(message + " (strict mode)");
      } else {
        model_.warnings.push_back(message);
      }
    }
    return true;
  }

  RigidBodyInertia linkInertiaInBody(const urdf::Link& link, const Pose& pose) const {
    if (!link.inertial) return {};
    const urdf::Inertial& in = *link.inertial;
    Eigen::Matrix3d inertia;
    inertia << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    const RigidBodyInertia in_link =
        fromUrdfInertial(in.mass, toVector(in.origin.position), toRotation(in.origin.rotation), inertia);
    SpatialTransform link_to_body;  // E: body -> link coordinates, p: link origin in body
    link_to_body.rotation = pose.rotation.transpose();
    link_to_body.translation = pose.translation;
    return transformInertiaToParent(link_to_body, in_link);
  }

  void addFrame(const std::string& name, int body, const Pose& pose) {
    Frame f;
    f.name = name;
    f.body = body;
    f.rotation = pose.rotation;
    f.translation = pose.translation;
    model_.frames.push_back(std::move(f));
  }

  std::vector<urdf::JointSharedPtr> orderedChildJoints(const urdf::Link& link) const {
    std::vector<urdf::JointSharedPtr> joints = link.child_joints;
    std::stable_sort(joints.begin(), joints.end(), [this](const auto& a, const auto& b) {
      const auto ia = joint_order_.find(a->name);
      const auto ib = joint_order_.find(b->name);
      const int oa = ia == joint_order_.end() ? 0 : ia->second;
      const int ob = ib == joint_order_.end() ? 0 : ib->second;
      return oa < ob;
    });
    return joints;
  }

  // A link whose child joints are being visited.
  struct PendingLink {
    const urdf::Link* link = nullptr;
    int body = -1;  // the moving body the link belongs to (-1: the base)
    Pose pose;      // link frame in body coordinates
    std::vector<urdf::JointSharedPtr> joints;
    std::size_t next = 0;  // next child joint to visit
    const urdf::Joint* moving_joint =
        nullptr;  // set when the link is the child of a movable joint (= `body`)
  };

  // Depth first, children in file order of their joints (the body numbering of model.hpp), with an explicit
  // stack: a chain of max_links links must not overflow the thread's stack.
  void traverse(const urdf::Link& base) {
    std::vector<PendingLink> stack;
    stack.push_back({&base, -1, Pose{}, orderedChildJoints(base), 0, nullptr});
    std::set<std::string> visited{base.name};
    while (!stack.empty()) {
      PendingLink& top = stack.back();
      if (top.next == top.joints.size()) {
        if (top.moving_joint) closeBody(top.body, *top.moving_joint, *top.link);
        stack.pop_back();
        continue;
      }
      const urdf::JointSharedPtr joint = top.joints[top.next++];
      const int body = top.body;  // copies: push_back below invalidates `top`
      const Pose link_pose = top.pose;
      if (!path_.empty() && !path_.count(joint->child_link_name)) continue;
      urdf::LinkConstSharedPtr child;
      for (const auto& l : top.link->child_links) {
        if (l->name == joint->child_link_name) child = l;
      }
      if (!child) continue;
      if (!visited.insert(child->name)
               .second) {  // the raw check proved a tree; never loop on a broken promise
        problems_.push_back("link '" + child->name + "' is reached twice (through joint '" + joint->name +
                            "'); expected a tree");
        continue;
      }
      const Pose origin{toRotation(joint->parent_to_joint_origin_transform.rotation),
                        toVector(joint->parent_to_joint_origin_transform.position)};
      Pose joint_pose;  // joint frame (= child link frame at q = 0) in body coordinates
      joint_pose.rotation = link_pose.rotation * origin.rotation;
      joint_pose.translation = link_pose.translation + link_pose.rotation * origin.translation;
      const bool has_inertial = checkLinkInertial(*child);
      if (joint->type == urdf::Joint::FIXED) {
        if (body >= 0)
          model_.inertia[static_cast<std::size_t>(body)] += linkInertiaInBody(*child, joint_pose);
        if (body >= 0 && has_inertial) body_has_inertial_[static_cast<std::size_t>(body)] = true;
        addFrame(child->name, body, joint_pose);
        stack.push_back({child.get(), body, joint_pose, orderedChildJoints(*child), 0, nullptr});
        continue;
      }
      if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS &&
          joint->type != urdf::Joint::PRISMATIC) {
        continue;  // floating / planar / unknown were reported by the raw check
      }
      const int index = addBody(*joint, *child, body, joint_pose, has_inertial);
      addFrame(child->name, index, Pose{});
      stack.push_back({child.get(), index, Pose{}, orderedChildJoints(*child), 0, joint.get()});
    }
  }

  // After the subtree of body `index` (moved by `joint`, child link `child`): its extent and its inertia.
  void closeBody(int index, const urdf::Joint& joint, const urdf::Link& child) {
    const auto k = static_cast<std::size_t>(index);
    model_.subtree_end[k] = model_.num_bodies;
    if (!body_has_inertial_[k]) {
      problems_.push_back(
          "link '" + child.name + "', moved by joint '" + joint.name +
          "', has no <inertial> element (nor any link fixed to it); expected mass and inertia");
    } else if (model_.inertia[k].mass == 0.0 && model_.inertia[k].rotational_inertia.isZero(0.0)) {
      model_.warnings.push_back("link '" + child.name + "', moved by joint '" + joint.name +
                                "', is massless: M(q) may be singular");
    }
  }

  int addBody(const urdf::Joint& joint,
              const urdf::Link& child,
              int parent,
              const Pose& joint_pose,
              bool has_inertial) {
    const int index = model_.num_bodies++;
    const std::string where = "joint '" + joint.name + "'";
    model_.parent.push_back(parent);
    model_.subtree_end.push_back(index + 1);
    model_.joint_names.push_back(joint.name);
    model_.body_names.push_back(child.name);
    model_.joint_type.push_back(joint.type == urdf::Joint::PRISMATIC    ? JointType::kPrismatic
                                : joint.type == urdf::Joint::CONTINUOUS ? JointType::kContinuous
                                                                        : JointType::kRevolute);
    Eigen::Vector3d axis = toVector(joint.axis);
    if (!axis.allFinite() || axis.norm() < ranges::kMinAxisNorm) {  // refused by the raw check already
      problems_.push_back(where + ": axis (" + std::to_string(axis.x()) + ", " + std::to_string(axis.y()) +
                          ", " + std::to_string(axis.z()) + ") is not a nonzero finite vector");
      axis = Eigen::Vector3d::UnitZ();
    }
    axis.normalize();
    AxisKind kind = AxisKind::kGeneral;
    double sign = 1.0;
    for (int d = 0; d < 3; ++d) {
      if (std::abs(std::abs(axis[d]) - 1.0) < 1e-15) {
        kind = d == 0 ? AxisKind::kX : d == 1 ? AxisKind::kY : AxisKind::kZ;
        sign = axis[d] > 0.0 ? 1.0 : -1.0;
        axis = Eigen::Vector3d::Zero();
        axis[d] = sign;
      }
    }
    model_.axis.push_back(axis);
    model_.axis_kind.push_back(kind);
    model_.axis_sign.push_back(sign);
    SpatialTransform tree;
    tree.rotation = joint_pose.rotation.transpose();
    tree.translation = joint_pose.translation;
    model_.tree_transform.push_back(tree);

    JointLimits limits;
    if (joint.limits) {
      if (joint.type != urdf::Joint::CONTINUOUS) {
        limits.lower = joint.limits->lower;
        limits.upper = joint.limits->upper;
        if (!(limits.lower <= limits.upper)) {
          std::ostringstream out;
          out << where << ": position limits lower=" << limits.lower << " > upper=" << limits.upper
              << "; expected lower <= upper";
          problems_.push_back(out.str());
        }
      }
      limits.velocity = joint.limits->velocity;
      limits.effort = joint.limits->effort;
    }
    if (limits.velocity < 0.0 || limits.effort < 0.0) {
      problems_.push_back(where + ": negative velocity or effort limit; expected >= 0 (0 = unknown)");
    }
    if (!(limits.effort > 0.0)) {
      model_.warnings.push_back(where +
                                ": effort limit is 0 or missing, treated as unknown (no torque clamp)");
    }
    if (!(limits.velocity > 0.0)) {
      model_.warnings.push_back(where + ": velocity limit is 0 or missing, treated as unknown");
    }
    if (joint.dynamics) {
      limits.damping = joint.dynamics->damping;
      limits.friction = joint.dynamics->friction;
    }
    if (joint.safety) readSafetyController(joint, where, limits);
    if (joint.mimic) {
      model_.warnings.push_back(where +
                                ": <mimic> is ignored; the joint is an independent degree of freedom");
    }
    model_.limits.push_back(limits);
    model_.inertia.push_back(linkInertiaInBody(child, Pose{}));
    body_has_inertial_.push_back(has_inertial);
    return index;
  }

  // <safety_controller>: the raw check made every number finite and in range; here the soft limits are
  // related to the hard ones. Soft limits beyond the hard limits are clamped to them (a limit enforced
  // "before it is reached" must not be beyond it), with a warning; inverted soft limits are an error.
  // Continuous joints have no position limits: their soft limits are ignored, as ROS does.
  void readSafetyController(const urdf::Joint& joint, const std::string& where, JointLimits& limits) {
    const urdf::JointSafety& safety = *joint.safety;
    limits.has_safety_controller = true;
    limits.k_position = safety.k_position;
    limits.k_velocity = safety.k_velocity;
    if (joint.type == urdf::Joint::CONTINUOUS) return;
    std::ostringstream soft;
    soft << "[" << safety.soft_lower_limit << ", " << safety.soft_upper_limit << "]";
    if (!(safety.soft_lower_limit <= safety.soft_upper_limit)) {
      problems_.push_back(where + ": <safety_controller> soft limits " + soft.str() +
                          " are inverted; expected soft_lower_limit <= soft_upper_limit");
      return;
    }
    limits.soft_lower = std::max(safety.soft_lower_limit, limits.lower);
    limits.soft_upper = std::min(safety.soft_upper_limit, limits.upper);
    if (limits.soft_lower != safety.soft_lower_limit || limits.soft_upper != safety.soft_upper_limit) {
      std::ostringstream out;
      out << where << ": <safety_controller> soft limits " << soft.str()
          << " are not inside the position limits [" << limits.lower << ", " << limits.upper
          << "]; clamped to [" << limits.soft_lower << ", " << limits.soft_upper << "]";
      if (limits.soft_lower > limits.soft_upper) {
        problems_.push_back(
            where + ": <safety_controller> soft limits " + soft.str() +
            " do not overlap the position limits; expected soft limits inside [lower, upper]");
        return;
      }
      model_.warnings.push_back(out.str());
    }
  }

  std::string source_;
  ModelOptions options_;
  Model model_;
  std::vector<std::string> problems_;
  std::map<std::string, int> joint_order_;
  std::set<std::string> path_;
  std::vector<bool> body_has_inertial_;
};

}  // namespace

ModelError::ModelError(const std::string& source, std::vector<std::string> problems)
    : std::runtime_error(joinProblems(source, problems)), problems_(std::move(problems)) {}

Model buildModelFromUrdfString(const std::string& xml,
                               const ModelOptions& options,
                               const std::string& source_name) {
  return Builder(source_name, options).build(xml);
}

Model buildModelFromUrdfFile(const std::string& path, const ModelOptions& options) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw ModelError(path, {"cannot open the file (missing or unreadable); expected a URDF file"});
  std::ostringstream content;
  content << file.rdbuf();
  return buildModelFromUrdfString(content.str(), options, path);
}

}  // namespace rmc::dynamics
