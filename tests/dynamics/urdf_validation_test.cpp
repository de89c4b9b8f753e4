// Regression tests of issue 10, part C: URDFs the loader used to crash on or to accept silently. Every one
// must be a ModelError naming the file, the element (link or joint), the attribute and the value found, or
// (for long chains) load with correct dynamics.
#include <gtest/gtest.h>
#include <tinyxml2.h>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "test_robots.hpp"

namespace {

using namespace rmc::dynamics;

std::string readFile(const std::string& path) {
  std::ifstream file(path);
  std::ostringstream out;
  out << file.rdbuf();
  return out.str();
}

// The message of the ModelError thrown for `xml`, or "" when it loads.
std::string errorOf(const std::string& xml,
                    const std::string& source = "test.urdf",
                    const ModelOptions& options = {}) {
  try {
    buildModelFromUrdfString(xml, options, source);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "";
}

// `robot`'s URDF with one attribute set: on the element at `path` ("inertial/mass", "axis", "limit", ...)
// below the <link> or <joint> named `owner`. The element is created when missing.
std::string withAttributeIn(const std::string& xml,
                            const std::string& owner,
                            const std::string& path,
                            const std::string& attribute,
                            const std::string& value) {
  tinyxml2::XMLDocument doc;
  EXPECT_EQ(doc.Parse(xml.c_str(), xml.size()), tinyxml2::XML_SUCCESS);
  tinyxml2::XMLElement* element = nullptr;
  for (tinyxml2::XMLElement* e = doc.RootElement()->FirstChildElement(); e; e = e->NextSiblingElement()) {
    const char* name = e->Attribute("name");
    if (name && owner == name) element = e;
  }
  EXPECT_NE(element, nullptr) << owner;
  if (!element) return xml;
  std::istringstream parts(path);
  std::string part;
  while (std::getline(parts, part, '/')) {
    tinyxml2::XMLElement* child = element->FirstChildElement(part.c_str());
    if (!child) child = element->InsertNewChildElement(part.c_str());
    element = child;
  }
  element->SetAttribute(attribute.c_str(), value.c_str());
  tinyxml2::XMLPrinter printer;
  doc.Print(&printer);
  return printer.CStr();
}

std::string withAttribute(const std::string& robot,
                          const std::string& owner,
                          const std::string& path,
                          const std::string& attribute,
                          const std::string& value) {
  return withAttributeIn(readFile(rmc::test::robotPath(robot)), owner, path, attribute, value);
}

void expectNamed(const std::string& message, const std::vector<std::string>& parts) {
  EXPECT_FALSE(message.empty()) << "the model was accepted";
  for (const std::string& part : parts)
    EXPECT_NE(message.find(part), std::string::npos) << part << "\n" << message;
}

const char* kInertial = R"(<inertial><origin xyz="0.1 0 0.05" rpy="0 0 0"/><mass value="1.5"/>)"
                        R"(<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.025"/></inertial>)";

std::string link(const std::string& name) {
  return "<link name=\"" + name + "\">" + kInertial + "</link>\n";
}

std::string joint(const std::string& name,
                  const std::string& parent,
                  const std::string& child,
                  const std::string& type = "revolute") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/>" +
         "<limit lower=\"-1\" upper=\"1\" effort=\"10\" velocity=\"1\"/></joint>\n";
}

std::string robot(const std::string& body) {
  return "<?xml version=\"1.0\"?><robot name=\"r\">" + body + "</robot>";
}

// ---- Item 9: crashes -------------------------------------------------------------------------------------

TEST(UrdfStructure, CycleNotThroughTheRootIsReportedByName) {
  // base -> a -> b -> a: the old recursive traversal never ended (exit 139).
  const std::string message =
      errorOf(robot("<link name=\"base\"/>" + link("a") + link("b") + joint("j_base_a", "base", "a") +
                    joint("j_a_b", "a", "b") + joint("j_b_a", "b", "a")));
  expectNamed(message, {"test.urdf", "link 'a'", "'j_base_a'", "'j_b_a'", "cycle"});
}

TEST(UrdfStructure, CycleAwayFromTheTreeIsReportedByName) {
  // c <-> d is not connected to base: the old loader dropped both links without a word.
  const std::string message =
      errorOf(robot("<link name=\"base\"/>" + link("a") + link("c") + link("d") + joint("j_a", "base", "a") +
                    joint("j_cd", "c", "d") + joint("j_dc", "d", "c")));
  expectNamed(message, {"test.urdf", "cycle", "'j_cd'", "'j_dc'"});
}

// ---- Item 10: invalid models accepted --------------------------------------------------------------------

TEST(UrdfStructure, SelfLoopJointIsReportedByName) {
  // c -> c, with d below c: the old loader dropped c and d silently.
  const std::string message =
      errorOf(robot("<link name=\"base\"/>" + link("a") + link("c") + link("d") + joint("j_a", "base", "a") +
                    joint("j_self", "c", "c") + joint("j_cd", "c", "d")));
  expectNamed(message, {"test.urdf", "joint 'j_self'", "link 'c'", "both parent and child", "'d'"});
}

TEST(UrdfStructure, SelfLoopInsideTheTreeIsReportedByName) {
  const std::string message =
      errorOf(robot("<link name=\"base\"/>" + link("a") + link("b") + joint("j_a", "base", "a") +
                    joint("j_b", "a", "b") + joint("j_self", "b", "b")));
  expectNamed(message, {"test.urdf", "joint 'j_self'", "link 'b'", "both parent and child"});
}

TEST(UrdfStructure, LinkWithTwoParentsIsReportedByName) {
  const std::string message =
      errorOf(robot("<link name=\"base\"/>" + link("a") + link("b") + joint("j_a", "base", "a") +
                    joint("j_b", "base", "b") + joint("j_ba", "b", "a")));
  expectNamed(message, {"test.urdf", "link 'a'", "'j_a'", "'j_ba'", "parent"});
}

TEST(UrdfStructure, UndeclaredLinksAndDuplicateNamesAreReported) {
  expectNamed(errorOf(robot("<link name=\"base\"/>" + link("a") + joint("j_a", "base", "a") +
                            joint("j_x", "a", "nowhere"))),
              {"test.urdf", "joint 'j_x'", "'nowhere'"});
  expectNamed(errorOf(robot("<link name=\"base\"/>" + link("a") + link("a") + joint("j_a", "base", "a"))),
              {"test.urdf", "link 'a'", "twice"});
  expectNamed(errorOf(robot("<link name=\"base\"/>" + link("a") + link("b") + joint("j", "base", "a") +
                            joint("j", "a", "b"))),
              {"test.urdf", "joint 'j'", "twice"});
}

struct BadNumber {
  std::string owner;  // link or joint name in panda.urdf
  std::string path;   // element below it
  std::string attribute;
  std::string value;
};

// Unparseable, non-finite and huge finite numbers in every numeric attribute urdfdom reads.
TEST(UrdfNumbers, EveryBadNumberIsAModelErrorNamingElementAttributeAndValue) {
  const std::vector<BadNumber> cases{
      // The issue's examples: panda_link3 (3.23 kg) became massless.
      {"panda_link3", "inertial/mass", "value", "NaN"},
      {"panda_link3", "inertial/mass", "value", "inf"},
      {"panda_link3", "inertial/mass", "value", "1,5"},
      {"panda_link3", "inertial/mass", "value", ""},
      {"panda_link3", "inertial/mass", "value", "3.2kg"},
      {"panda_link3", "inertial/mass", "value", "1e308"},
      {"panda_link3", "inertial/mass", "value", "-1e-9"},
      {"panda_link3", "inertial/mass", "value", "3.2 "},  // urdfdom cannot read it: massless before
      {"panda_link3", "inertial/mass", "value", "0x10"},
      {"panda_link3", "inertial/mass", "value", "1e400"},
      {"panda_link3", "inertial/mass", "value", "3 2"},
      {"panda_link3", "inertial/inertia", "ixx", "nan"},
      {"panda_link3", "inertial/inertia", "ixx", "1e308"},
      {"panda_link3", "inertial/inertia", "iyz", "0,01"},
      {"panda_link3", "inertial/origin", "xyz", "1e200 0 0"},
      {"panda_link3", "inertial/origin", "xyz", "0 NaN 0"},
      {"panda_link3", "inertial/origin", "xyz", "0 0"},
      {"panda_link3", "inertial/origin", "rpy", "0 inf 0"},
      {"panda_joint3", "origin", "xyz", "1e200 0 0"},
      {"panda_joint3", "origin", "xyz", "0 -0.316 0 1"},
      {"panda_joint3", "origin", "xyz", "0\t-0.316 0"},  // urdfdom splits at spaces only
      {"panda_joint3", "origin", "rpy", "1e300 0 0"},
      {"panda_joint3", "axis", "xyz", "1e200 0 0"},
      {"panda_joint3", "axis", "xyz", "0 0 0"},
      {"panda_joint3", "axis", "xyz", "0 0 nan"},
      {"panda_joint3", "limit", "lower", "-inf"},
      {"panda_joint3", "limit", "upper", "1e308"},
      {"panda_joint3", "limit", "effort", "-87"},
      {"panda_joint3", "limit", "effort", "1,5"},
      {"panda_joint3", "limit", "velocity", "NaN"},
      {"panda_joint3", "dynamics", "damping", "-0.003"},
      {"panda_joint3", "dynamics", "friction", "-1"},
      {"panda_joint3", "dynamics", "damping", "inf"},
      {"panda_joint3", "safety_controller", "soft_lower_limit", "nan"},
      {"panda_joint3", "safety_controller", "soft_upper_limit", "1e300"},
      {"panda_joint3", "safety_controller", "k_position", "-100"},
      {"panda_joint3", "safety_controller", "k_velocity", "x"},
  };
  for (const BadNumber& c : cases) {
    const std::string xml = withAttribute("panda", c.owner, c.path, c.attribute, c.value);
    const std::string message = errorOf(xml, "panda.urdf");
    const std::string element = c.path.substr(c.path.rfind('/') + 1);
    SCOPED_TRACE(c.owner + " " + c.path + " " + c.attribute + "=\"" + c.value + "\"");
    std::string shown;  // as the message writes it: control characters escaped
    for (const char ch : c.value) shown += ch == '\t' ? std::string("\\t") : std::string(1, ch);
    expectNamed(message, {"panda.urdf", "'" + c.owner + "'", "<" + element,
                          c.attribute + "=\"" + shown + "\"", "expected"});
  }
}

TEST(UrdfNumbers, NanInertiaIsNotReportedAsZero) {
  const std::string message =
      errorOf(withAttribute("panda", "panda_link3", "inertial/inertia", "ixx", "nan"), "panda.urdf");
  expectNamed(message, {"link 'panda_link3'", "ixx=\"nan\""});
  EXPECT_EQ(message.find("ixx=0"), std::string::npos) << message;
}

TEST(UrdfNumbers, MassOfTheIssueExampleIsNotSilentlyZero) {
  // Before the fix this loaded, with panda_link3 massless.
  for (const std::string value : {"NaN", "inf", "1,5"}) {
    EXPECT_THROW(buildModelFromUrdfString(
                     withAttribute("panda", "panda_link3", "inertial/mass", "value", value), {}, "p"),
                 ModelError)
        << value;
  }
}

TEST(UrdfNumbers, MissingMassOrInertiaIsAnErrorNotAMasslessLink) {
  // urdfdom ignores the failed <inertial> and leaves the link with zero mass and inertia.
  std::string xml = readFile(rmc::test::robotPath("panda"));
  const std::string mass = "<mass value=\"3.228604\" />";
  xml.replace(xml.find(mass), mass.size(), "");
  expectNamed(errorOf(xml, "panda.urdf"), {"panda.urdf", "link 'panda_link3'", "<mass>"});
  xml = readFile(rmc::test::robotPath("panda"));
  const std::string ixx = "ixx=\"0.037242\"";
  xml.replace(xml.find(ixx), ixx.size(), "");
  expectNamed(errorOf(xml, "panda.urdf"), {"panda.urdf", "link 'panda_link3'", "ixx"});
}

TEST(UrdfNumbers, DuplicatedInertialIsAnError) {
  // urdfdom would use the first and ignore the second silently.
  std::string xml = readFile(rmc::test::robotPath("panda"));
  const std::string anchor = "<link name=\"panda_link3\">";
  xml.insert(xml.find(anchor) + anchor.size(), kInertial);
  expectNamed(errorOf(xml, "panda.urdf"), {"panda.urdf", "link 'panda_link3'", "<inertial>"});
}

TEST(UrdfNumbers, EveryProblemIsReportedAtOnce) {
  std::string xml = withAttribute("panda", "panda_link3", "inertial/mass", "value", "NaN");
  const std::string damping = "damping=\"0.003\"";
  xml.replace(xml.rfind(damping), damping.size(), "damping=\"-1\"");
  try {
    buildModelFromUrdfString(xml, {}, "panda.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.problems().size(), 2u) << e.what();
    expectNamed(e.what(), {"panda_link3", "panda_joint7", "damping=\"-1\""});
  }
}

// ---- Item 9 again: long chains ---------------------------------------------------------------------------

// A serial chain of `num_links` links "l<k>" (l0 the root, without inertial); joint k attaches l<k> to
// l<k-1>, 1 mm along x; joints with (k - 1) % movable_every == 0 are revolute about y, the others fixed.
// Every link but l0 is a 10 g point-like mass at its origin (isotropic 1e-6 kg m^2).
std::string longChain(int num_links, int movable_every) {
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"long_chain\">\n<link name=\"l0\"/>\n";
  xml.reserve(static_cast<std::size_t>(num_links) * 420);
  for (int k = 1; k < num_links; ++k) {
    std::string name = "l";  // (not "l" + to_string: GCC 12 warns falsely, -Wrestrict)
    name += std::to_string(k);
    xml +=
        "<link name=\"" + name +
        "\"><inertial><mass value=\"0.01\"/><inertia ixx=\"1e-6\" ixy=\"0\" ixz=\"0\" iyy=\"1e-6\" iyz=\"0\" "
        "izz=\"1e-6\"/></inertial></link>\n";
    const bool movable = (k - 1) % movable_every == 0;
    xml += "<joint name=\"j" + std::to_string(k) + "\" type=\"" + (movable ? "revolute" : "fixed") +
           "\"><parent link=\"l" + std::to_string(k - 1) + "\"/><child link=\"" + name +
           "\"/><origin xyz=\"0.001 0 0\"/>" +
           (movable ? "<axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" velocity=\"2\"/>"
                    : "") +
           "</joint>\n";
  }
  return xml + "</robot>\n";
}

// The same robot with every fixed group merged by hand: body i is links 1 + i m .. min(i m + m, n - 1), point
// masses at x = 0, 1, ... mm from the body origin.
std::string mergedChain(int num_links, int movable_every) {
  std::string xml = "<?xml version=\"1.0\"?>\n<robot name=\"merged\">\n<link name=\"b0\"/>\n";
  const int bodies = (num_links - 2) / movable_every + 1;
  for (int i = 0; i < bodies; ++i) {
    const int first = 1 + i * movable_every;
    const int last = std::min(first + movable_every - 1, num_links - 1);
    const int count = last - first + 1;
    const double m = 0.01;
    const double c = 0.001 * (count - 1) / 2.0;
    double spread = 0.0;  // sum of m (x - c)^2
    for (int j = 0; j < count; ++j) spread += m * (0.001 * j - c) * (0.001 * j - c);
    char inertial[512];
    std::snprintf(
        inertial, sizeof inertial,
        "<inertial><origin xyz=\"%.17g 0 0\"/><mass value=\"%.17g\"/><inertia ixx=\"%.17g\" ixy=\"0\" "
        "ixz=\"0\" iyy=\"%.17g\" iyz=\"0\" izz=\"%.17g\"/></inertial>",
        c, m * count, 1e-6 * count, 1e-6 * count + spread, 1e-6 * count + spread);
    xml += "<link name=\"b" + std::to_string(i + 1) + "\">" + inertial + "</link>\n";
    char origin[64];
    std::snprintf(origin, sizeof origin, "%.17g", i == 0 ? 0.001 : 0.001 * movable_every);
    xml += "<joint name=\"j" + std::to_string(i + 1) + "\" type=\"revolute\"><parent link=\"b" +
           std::to_string(i) + "\"/><child link=\"b" + std::to_string(i + 1) + "\"/><origin xyz=\"" + origin +
           " 0 0\"/><axis xyz=\"0 1 0\"/><limit lower=\"-3\" upper=\"3\" effort=\"100\" "
           "velocity=\"2\"/></joint>\n";
  }
  return xml + "</robot>\n";
}

TEST(UrdfLongChain, SevenThousandLinksLoadWithTheDynamicsOfTheMergedChain) {
  // 7000 links, 7 revolute joints, 6992 fixed joints: the old recursive traversal overflowed the stack.
  const Model chain = buildModelFromUrdfString(longChain(7000, 1000), {}, "long_chain.urdf");
  const Model merged = buildModelFromUrdfString(mergedChain(7000, 1000), {}, "merged.urdf");
  ASSERT_EQ(chain.dof(), 7);
  ASSERT_EQ(merged.dof(), 7);
  EXPECT_EQ(chain.frames.size(), 7000u);
  EXPECT_NEAR(chain.inertia[6].mass, 0.01 * 999, 1e-12);
  Data dc(chain), dm(merged);
  std::mt19937_64 rng(7000);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = rmc::test::randomVector(rng, 7, 2.0);
    const Eigen::VectorXd qd = rmc::test::randomVector(rng, 7, 2.0);
    const Eigen::VectorXd qdd = rmc::test::randomVector(rng, 7, 2.0);
    EXPECT_LT(rmc::test::relativeError(rnea(chain, dc, q, qd, qdd), rnea(merged, dm, q, qd, qdd)), 1e-9);
    EXPECT_LT(rmc::test::relativeError(crba(chain, dc, q), crba(merged, dm, q)), 1e-9);
    EXPECT_LT(rmc::test::relativeError(computeGravity(chain, dc, q), computeGravity(merged, dm, q)), 1e-9);
  }
}

TEST(UrdfLongChain, SevenThousandMovableJointsLoadWhenTheLimitAllowsThem) {
  const std::string xml = longChain(7000, 1);
  // The default limit refuses 6999 degrees of freedom with a clear message (a Data would need gigabytes) ...
  expectNamed(errorOf(xml, "chain.urdf"),
              {"chain.urdf", "6999 degrees of freedom", "max_degrees_of_freedom"});
  // ... a raised one loads it, in tree order.
  ModelOptions options;
  options.max_degrees_of_freedom = 7000;
  const Model model = buildModelFromUrdfString(xml, options, "chain.urdf");
  ASSERT_EQ(model.dof(), 6999);
  for (int i = 0; i < model.dof(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    ASSERT_EQ(model.parent[k], i - 1);
    ASSERT_EQ(model.subtree_end[k], 6999);
    ASSERT_EQ(model.joint_names[k], std::string("j").append(std::to_string(i + 1)));
  }
}

TEST(UrdfLongChain, ChainAtTheLinkLimitLoadsInEitherNameOrder) {
  // 10 000 links, the default limit. Names in reverse order make urdfdom free the chain from its root (the
  // deepest release of shared pointers); both orders must load.
  std::string forward = longChain(10000, 2000);
  const Model model = buildModelFromUrdfString(forward, {}, "chain.urdf");
  EXPECT_EQ(model.dof(), 5);
  EXPECT_EQ(model.frames.size(), 10000u);
  std::string reversed;
  reversed.reserve(forward.size());
  // l<k> -> m<9999 - k>, zero-padded so that the map order of urdfdom is the reverse of the chain.
  for (std::size_t i = 0; i < forward.size(); ++i) {
    if ((forward.compare(i, 7, "link=\"l") == 0 || forward.compare(i, 7, "name=\"l") == 0) &&
        std::isdigit(static_cast<unsigned char>(forward[i + 7]))) {
      std::size_t end = i + 7;
      while (std::isdigit(static_cast<unsigned char>(forward[end]))) ++end;
      const int k = std::stoi(forward.substr(i + 7, end - i - 7));
      char name[16];
      std::snprintf(name, sizeof name, "m%05d", 9999 - k);
      reversed += forward.substr(i, 6) + name;
      i = end - 1;
    } else {
      reversed += forward[i];
    }
  }
  const Model reversed_model = buildModelFromUrdfString(reversed, {}, "reversed.urdf");
  EXPECT_EQ(reversed_model.dof(), 5);
  EXPECT_EQ(reversed_model.base_link, "m09999");
}

TEST(UrdfLongChain, MoreLinksThanTheLimitAreRefusedWithTheLimit) {
  expectNamed(errorOf(longChain(10001, 1000), "big.urdf"),
              {"big.urdf", "10001 <link>", "at most 10000", "max_links"});
  ModelOptions options;
  options.max_links = 100;
  expectNamed(errorOf(longChain(101, 10), "big.urdf", options), {"101 <link>", "at most 100"});
}

TEST(UrdfStructure, UnknownJointTypeIsNamed) {
  expectNamed(errorOf(robot("<link name=\"base\"/>" + link("a") + joint("j_a", "base", "a", "hinge"))),
              {"test.urdf", "joint 'j_a'", "'hinge'", "expected revolute, continuous, prismatic or fixed"});
}

TEST(UrdfNumbers, PlausibleExtremesStillLoad) {
  // The ranges are generous: values at their edges are accepted, with finite dynamics.
  std::string xml = withAttribute("panda", "panda_link3", "inertial/mass", "value", "1e6");
  const Model model = buildModelFromUrdfString(xml, {}, "panda.urdf");
  EXPECT_EQ(model.inertia[2].mass, 1e6);
  xml = withAttribute("panda", "panda_joint3", "axis", "xyz", "+0 0 1e3");  // normalised
  const Model scaled_axis = buildModelFromUrdfString(xml, {}, "panda.urdf");
  EXPECT_EQ(scaled_axis.axis[2], Eigen::Vector3d::UnitZ());
  xml = withAttribute("panda", "panda_joint3", "origin", "xyz", " 0  -0.316   0");  // spaces anywhere
  EXPECT_NO_THROW(buildModelFromUrdfString(xml, {}, "panda.urdf"));
  // A fixed joint's axis is not read (exporters write axis="0 0 0" there).
  xml = withAttribute("panda", "panda_joint8", "axis", "xyz", "0 0 0");
  EXPECT_NO_THROW(buildModelFromUrdfString(xml, {}, "panda.urdf"));
}

TEST(UrdfNumbers, ManyProblemsAreAllKeptAndTheMessageStaysReadable) {
  std::string xml = longChain(300, 10);
  for (std::size_t at = xml.find("\"0.01\""); at != std::string::npos; at = xml.find("\"0.01\"", at)) {
    xml.replace(at, 6, "\"NaN\"");
  }
  try {
    buildModelFromUrdfString(xml, {}, "nan.urdf");
    FAIL() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(e.problems().size(), 299u);
    expectNamed(e.what(), {"nan.urdf: 299 problems", "link 'l1'", "and 199 more"});
    EXPECT_EQ(std::string(e.what()).find("link 'l299'"), std::string::npos);
  }
}

TEST(UrdfNumbers, GravityMustBeFiniteAndPlausible) {
  for (const double g : {std::nan(""), 1e308, -2e3}) {
    ModelOptions options;
    options.gravity = Eigen::Vector3d(0, 0, g);
    expectNamed(errorOf(readFile(rmc::test::robotPath("panda")), "panda.urdf", options),
                {"panda.urdf", "gravity"});
  }
}

TEST(UrdfStructure, DeeplyNestedXmlIsMalformedNotACrash) {
  // urdfdom's TinyXML parses recursively; the depth limit of tinyxml2 (checked first) refuses such a file.
  std::string nested;
  for (int i = 0; i < 100000; ++i) nested += "<a>";
  for (int i = 0; i < 100000; ++i) nested += "</a>";
  expectNamed(errorOf(robot("<link name=\"base\">" + nested + "</link>")),
              {"test.urdf", "malformed XML", "line"});
}

// ---- Safety controller (issue 13) ------------------------------------------------------------------------

TEST(UrdfSafetyController, PandaSoftLimitsAndGainsAreRead) {
  const Model model = buildModelFromUrdfFile(rmc::test::robotPath("panda"));
  for (int i = 0; i < 7; ++i) {
    const JointLimits& l = model.limits[static_cast<std::size_t>(i)];
    EXPECT_TRUE(l.has_safety_controller) << i;
    EXPECT_EQ(l.k_position, 100.0);
    EXPECT_EQ(l.k_velocity, 40.0);
    EXPECT_EQ(l.soft_lower, l.lower) << i;  // franka_description puts the soft limits at the hard ones
    EXPECT_EQ(l.soft_upper, l.upper) << i;
  }
  EXPECT_EQ(model.limits[3].soft_lower, -3.0718);
  EXPECT_EQ(model.limits[3].soft_upper, -0.0698);
  // The other robots have none: soft limits are infinite.
  const Model ur5 = buildModelFromUrdfFile(rmc::test::robotPath("ur5"));
  EXPECT_FALSE(ur5.limits[0].has_safety_controller);
  EXPECT_TRUE(std::isinf(ur5.limits[0].soft_lower));
  EXPECT_TRUE(std::isinf(ur5.limits[0].soft_upper));
}

TEST(UrdfSafetyController, SoftLimitsInsideAreKeptOutsideAreClampedWithAWarning) {
  std::string xml = withAttribute("panda", "panda_joint3", "safety_controller", "soft_lower_limit", "-2.5");
  Model model = buildModelFromUrdfString(xml, {}, "panda.urdf");
  EXPECT_EQ(model.limits[2].soft_lower, -2.5);
  EXPECT_EQ(model.limits[2].soft_upper, 2.8973);
  xml = withAttribute("panda", "panda_joint3", "safety_controller", "soft_upper_limit", "3.5");
  model = buildModelFromUrdfString(xml, {}, "panda.urdf");
  EXPECT_EQ(model.limits[2].soft_upper, 2.8973);
  bool warned = false;
  for (const std::string& w : model.warnings)
    warned |= w.find("'panda_joint3'") != std::string::npos && w.find("clamped") != std::string::npos;
  EXPECT_TRUE(warned);
  // Inverted, or entirely outside the hard limits: errors.
  xml = withAttribute("panda", "panda_joint3", "safety_controller", "soft_lower_limit", "2");
  xml = withAttributeIn(xml, "panda_joint3", "safety_controller", "soft_upper_limit", "1");
  expectNamed(errorOf(xml, "panda.urdf"),
              {"panda.urdf", "joint 'panda_joint3'", "<safety_controller>", "inverted"});
  xml = withAttribute("panda", "panda_joint3", "safety_controller", "soft_lower_limit", "3");
  xml = withAttributeIn(xml, "panda_joint3", "safety_controller", "soft_upper_limit", "4");
  expectNamed(errorOf(xml, "panda.urdf"), {"panda.urdf", "joint 'panda_joint3'", "do not overlap"});
}

TEST(UrdfSafetyController, ContinuousJointsKeepOnlyTheGains) {
  std::string xml = readFile(rmc::test::robotPath("planar2"));
  xml = withAttributeIn(xml, "joint1", "safety_controller", "k_velocity", "5");
  xml = withAttributeIn(xml, "joint1", "safety_controller", "soft_upper_limit", "1");
  const Model model = buildModelFromUrdfString(xml, {}, "planar2.urdf");
  EXPECT_TRUE(model.limits[0].has_safety_controller);
  EXPECT_EQ(model.limits[0].k_velocity, 5.0);
  EXPECT_TRUE(std::isinf(model.limits[0].soft_upper));
  EXPECT_FALSE(model.limits[1].has_safety_controller);
}

}  // namespace
