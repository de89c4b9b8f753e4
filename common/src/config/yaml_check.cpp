#include "rmc/config/yaml_check.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace rmc::config {

namespace fs = std::filesystem;

ConfigError::ConfigError(std::vector<std::string> errors)
    : std::runtime_error(joined(errors, "\n")), errors_(std::move(errors)) {}

std::string joined(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  return "a map";
}

std::string Bound::text() const {
  std::ostringstream out;
  if (std::isfinite(minimum)) out << (exclusive ? " > " : " >= ") << minimum;
  if (std::isfinite(maximum)) out << (std::isfinite(minimum) ? " and <= " : " <= ") << maximum;
  return out.str();
}

bool decodeNumber(const YAML::Node& node, double& out) {
  return node.IsScalar() && YAML::convert<double>::decode(node, out);
}

bool Checker::map(const YAML::Node& node, const std::string& path, const std::vector<std::string>& allowed) {
  if (!node.IsMap()) {
    error(path.empty() ? top_level : path, "expected a map with keys " + joined(allowed) + ", got " + describe(node));
    return false;
  }
  for (const auto& entry : node) {
    const std::string key = entry.first.IsScalar() ? entry.first.Scalar() : "?";
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      error(child(path, key), "unknown key (expected one of: " + joined(allowed) + ")");
    }
  }
  return true;
}

std::optional<double> Checker::number(const YAML::Node& node, const std::string& path, const Bound& bound) {
  double v = 0.0;
  if (decodeNumber(node, v) && bound.accepts(v)) return v;
  error(path, "expected a number" + bound.text() + ", got " + describe(node));
  return std::nullopt;
}

std::optional<std::string> Checker::word(const YAML::Node& node, const std::string& path, const std::string& what) {
  if (node.IsScalar() && !node.Scalar().empty()) return node.Scalar();
  error(path, "expected " + what + ", got " + describe(node));
  return std::nullopt;
}

std::optional<Eigen::VectorXd> Checker::numbers(const YAML::Node& node, const std::string& path, std::size_t size,
                                                const Bound& bound) {
  if (!node.IsSequence() || node.size() != size) {
    error(path, "expected a list of " + std::to_string(size) + " numbers" + bound.text() + ", got " + describe(node));
    return std::nullopt;
  }
  return elements(node, path, bound, {});
}

std::optional<Eigen::VectorXd> Checker::perJoint(const YAML::Node& node, const std::string& path, int dof,
                                                 const std::vector<std::string>& joint_names, const Bound& bound) {
  const std::string expected = "expected a number" + bound.text() + " or a list of " +
                               (dof >= 0 ? std::to_string(dof) : std::string("n")) + " numbers (one per joint" +
                               (joint_names.empty() ? "" : ": " + joined(joint_names)) + ")";
  if (node.IsScalar()) {
    double v = 0.0;
    if (decodeNumber(node, v) && bound.accepts(v)) return Eigen::VectorXd::Constant(std::max(dof, 1), v);
    error(path, expected + ", got " + describe(node));
    return std::nullopt;
  }
  if (!node.IsSequence() || (dof >= 0 && node.size() != static_cast<std::size_t>(dof))) {
    error(path, expected + ", got " + describe(node));
    return std::nullopt;
  }
  return elements(node, path, bound, joint_names);
}

std::optional<Eigen::VectorXd> Checker::elements(const YAML::Node& node, const std::string& path, const Bound& bound,
                                                 const std::vector<std::string>& joint_names) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(node.size()));
  bool ok = true;
  for (std::size_t i = 0; i < node.size(); ++i) {
    double v = 0.0;
    if (decodeNumber(node[i], v) && bound.accepts(v)) {
      out[static_cast<Eigen::Index>(i)] = v;
    } else {
      const std::string where =
          element(path, i) + (i < joint_names.size() ? " (joint " + joint_names[i] + ")" : std::string());
      error(where, "expected a number" + bound.text() + ", got " + describe(node[i]));
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return out;
}

std::optional<std::string> resolveFile(const std::string& file, const std::string& base_directory) {
  const fs::path p(file);
  std::vector<fs::path> candidates;
  if (p.is_absolute()) {
    candidates.push_back(p);
  } else {
    if (!base_directory.empty()) candidates.push_back(fs::path(base_directory) / p);
    candidates.push_back(p);
  }
  for (const fs::path& candidate : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec)) return fs::absolute(candidate).lexically_normal().string();
  }
  return std::nullopt;
}

rmc::control::RawParameter rawParameter(const YAML::Node& node, const std::string& path, Checker& check, bool& ok) {
  rmc::control::RawParameter raw;
  ok = true;
  double v = 0.0;
  if (node.IsScalar()) {
    if (decodeNumber(node, v)) {
      raw.numbers.push_back(v);
    } else {
      raw.is_text = true;
      raw.text = node.Scalar();
    }
  } else if (node.IsSequence() && node.size() > 0) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (decodeNumber(node[i], v)) {
        raw.numbers.push_back(v);
      } else {
        check.error(element(path, i), "expected a number, got " + describe(node[i]));
        ok = false;
      }
    }
  } else {
    check.error(path, "expected a number, a list of numbers (one per joint) or a word, got " + describe(node));
    ok = false;
  }
  return raw;
}

void applyOverride(YAML::Node& root, const std::string& assignment, Checker& check) {
  const std::size_t equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) {
    check.error("--set " + assignment, "expected key.path=value");
    return;
  }
  const std::string key = assignment.substr(0, equals);
  YAML::Node value;
  try {
    value = YAML::Load(assignment.substr(equals + 1));
  } catch (const YAML::Exception& e) {
    check.error("--set " + key, std::string("the value is not valid YAML: ") + e.what());
    return;
  }
  std::vector<std::string> parts;
  std::stringstream stream(key);
  for (std::string part; std::getline(stream, part, '.');) parts.push_back(part);
  if (std::any_of(parts.begin(), parts.end(), [](const std::string& p) { return p.empty(); })) {
    check.error("--set " + key, "empty key in the path");
    return;
  }
  if (!root.IsMap()) root = YAML::Node(YAML::NodeType::Map);
  // yaml-cpp nodes are references: walk with fresh handles (Node::reset), never by assigning one node to
  // another.
  YAML::Node node;
  node.reset(root);
  std::string walked;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    walked = child(walked, parts[i]);
    YAML::Node next = node[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      node[parts[i]] = YAML::Node(YAML::NodeType::Map);
    } else if (!next.IsMap()) {
      check.error("--set " + key, walked + " is not a map (it is " + describe(next) + ")");
      return;
    }
    YAML::Node deeper = node[parts[i]];
    node.reset(deeper);
  }
  node[parts.back()] = value;
}

namespace {
// yaml-cpp keeps a repeated key (the loader would read the first and ignore the other) and loads only the first
// document of a file: both are errors, naming the key path and its line.
void duplicateKeys(const YAML::Node& node, const std::string& where, std::vector<std::string>& errors) {
  if (node.IsMap()) {
    std::set<std::string> seen;
    for (const auto& entry : node) {
      const std::string key = entry.first.Scalar();
      const std::string path = where.empty() ? key : where + "." + key;
      if (!seen.insert(key).second)
        errors.push_back(path + ": the key appears twice in its map (line " +
                         std::to_string(entry.first.Mark().line + 1) + "); expected each key once");
      duplicateKeys(entry.second, path, errors);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      duplicateKeys(node[i], where + "[" + std::to_string(i) + "]", errors);
  }
}
}  // namespace

YAML::Node loadOneDocument(const std::string& text, const std::string& source, const std::string& what) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError({source + ": " + e.what()});
  }
  if (documents.size() > 1)
    throw ConfigError({source + ": " + std::to_string(documents.size()) +
                       " YAML documents (separated by ---); expected one " + what + " per file"});
  YAML::Node root = documents.empty() ? YAML::Node() : documents.front();
  std::vector<std::string> errors;
  duplicateKeys(root, "", errors);
  if (!errors.empty()) {
    for (std::string& e : errors) e = source + ": " + e;
    throw ConfigError(errors);
  }
  return root;
}

std::string readTextFile(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  std::error_code ec;
  if (!in || fs::is_directory(path, ec)) throw ConfigError({path + ": cannot open the " + what});
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace rmc::config
