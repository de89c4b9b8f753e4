#include "rmc/core/live_parameters.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <charconv>
#include <cmath>
#include <sstream>

#include "rmc/dynamics/model_edit.hpp"

namespace rmc::core {

namespace ctl = rmc::control;

namespace {

std::string trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\n");
  return std::string(s.substr(first, last - first + 1));
}

bool number(const YAML::Node& node, double& out) {
  if (!node.IsScalar()) return false;
  const std::string& text = node.Scalar();
  const char* begin = text.data();
  const char* end = begin + text.size();
  auto [ptr, ec] = std::from_chars(begin, end, out);
  if (ec == std::errc() && ptr == end) return true;
  if (text == ".inf" || text == "inf") return out = INFINITY, true;
  if (text == "-.inf" || text == "-inf") return out = -INFINITY, true;
  if (text == ".nan" || text == "nan") return out = NAN, true;
  return false;
}

std::string shortest(double v) {
  char buffer[64];
  auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, v);
  return ec == std::errc() ? std::string(buffer, ptr) : std::string("nan");
}

std::string rangeOf(const ctl::ParameterSpec& spec) {
  std::ostringstream out;
  const bool has_min = std::isfinite(spec.minimum), has_max = std::isfinite(spec.maximum);
  if (has_min && has_max)
    out << (spec.minimum_exclusive ? "in (" : "in [") << spec.minimum << ", " << spec.maximum << "]";
  else if (has_min)
    out << (spec.minimum_exclusive ? "> " : ">= ") << spec.minimum;
  else if (has_max)
    out << "<= " << spec.maximum;
  else
    out << "finite";
  return out.str();
}

}  // namespace

bool parseParameterValue(std::string_view key, std::string_view text, ctl::RawParameter& out, std::string& error) {
  out = {};
  const std::string value = trimmed(text);
  if (value.empty()) {
    error = std::string(key) + ": no value given (expected a number, a list [a,b,...] or a word)";
    return false;
  }
  YAML::Node node;
  try {
    node = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    error = std::string(key) + ": '" + value + "' is not a number, a list or a word (" + e.msg + ")";
    return false;
  }
  double v = 0.0;
  if (node.IsScalar()) {
    if (number(node, v)) {
      out.numbers.push_back(v);
    } else {
      out.is_text = true;
      out.text = node.Scalar();
    }
    return true;
  }
  if (node.IsSequence() && node.size() > 0) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      if (!number(node[i], v)) {
        error = std::string(key) + "[" + std::to_string(i) + "]: expected a number, got '" +
                (node[i].IsScalar() ? node[i].Scalar() : std::string("a list or map")) + "'";
        return false;
      }
      out.numbers.push_back(v);
    }
    return true;
  }
  error = std::string(key) + ": expected a number, a list of numbers (one per joint) or a word, got '" + value + "'";
  return false;
}

std::map<std::string, ctl::RawParameter> parseAssignments(std::string_view text, std::vector<std::string>& errors) {
  std::map<std::string, ctl::RawParameter> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(';', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string entry = trimmed(text.substr(start, end - start));
    start = end + 1;
    if (entry.empty()) continue;
    const std::size_t eq = entry.find('=');
    if (eq == std::string::npos || eq == 0) {
      errors.push_back("'" + entry + "': expected key=value");
      continue;
    }
    std::string key = trimmed(std::string_view(entry).substr(0, eq));
    if (key.rfind("controller.", 0) == 0) key = key.substr(11);
    ctl::RawParameter raw;
    std::string error;
    if (!parseParameterValue("controller." + key, std::string_view(entry).substr(eq + 1), raw, error))
      errors.push_back(error);
    else
      out[key] = std::move(raw);
  }
  return out;
}

std::string formatNumbers(const Eigen::VectorXd& v, bool as_list) {
  if (!as_list && v.size() == 1) return shortest(v[0]);
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? "," : "") + shortest(v[i]);
  return out + "]";
}

std::string formatParameter(const ctl::ParameterValues& values, const ctl::ParameterSpec& spec) {
  if (spec.shape == ctl::ParameterShape::kChoice) return values.choice(spec.name);
  return formatNumbers(values.vector(spec.name), spec.shape == ctl::ParameterShape::kPerJoint);
}

std::string describeParameter(const ctl::ParameterSpec& spec) {
  if (spec.shape == ctl::ParameterShape::kChoice) {
    std::string choices;
    for (const std::string& c : spec.choices) choices += (choices.empty() ? "" : ", ") + c;
    return "one of " + choices + ": " + spec.description;
  }
  return "[" + spec.unit + "] " + rangeOf(spec) + (spec.shape == ctl::ParameterShape::kPerJoint ? ", per joint" : "") +
         ": " + spec.description;
}

std::optional<ctl::ParameterValues> applyChanges(const ctl::SchemeDefinition& scheme, const ctl::ParameterValues& current,
                                                 const std::map<std::string, ctl::RawParameter>& changes,
                                                 const rmc::dynamics::Model& model, std::vector<std::string>& errors) {
  const std::size_t errors_before = errors.size();
  std::map<std::string, ctl::RawParameter> given;
  for (const ctl::ParameterSpec& spec : scheme.parameters.specs()) {
    if (!current.has(spec.name)) continue;
    ctl::RawParameter raw;
    if (spec.shape == ctl::ParameterShape::kChoice) {
      raw.is_text = true;
      raw.text = current.choice(spec.name);
    } else {
      const Eigen::VectorXd& v = current.vector(spec.name);
      raw.numbers.assign(v.data(), v.data() + v.size());
    }
    given[spec.name] = std::move(raw);
  }
  for (const auto& [key, raw] : changes) {
    const ctl::ParameterSpec* spec = scheme.parameters.find(key);
    if (spec && !spec->live) {
      errors.push_back("controller." + key + ": not a live parameter of " + scheme.id +
                       " (it changes only with a restart of the controller)");
      continue;
    }
    given[key] = raw;
  }
  ctl::ParameterValues values = ctl::resolveParameters(scheme.parameters, given, model, "controller", errors, {"scheme"});
  if (errors.size() != errors_before) {
    for (std::size_t i = errors_before; i < errors.size(); ++i)
      if (errors[i].find("unknown parameter") != std::string::npos)
        errors[i] += " of scheme " + scheme.id;
    return std::nullopt;
  }
  return values;
}

bool parsePayload(std::string_view link, std::string_view text, Payload& out, std::string& error) {
  out = {};
  out.link = std::string(link);
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = text.find(';', start);
    parts.push_back(trimmed(text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  auto numbers = [&](const std::string& part, const char* what, std::size_t count, std::vector<double>& values) {
    values.clear();
    std::size_t s = 0;
    while (s <= part.size()) {
      std::size_t e = part.find(',', s);
      if (e == std::string::npos) e = part.size();
      const std::string item = trimmed(std::string_view(part).substr(s, e - s));
      double v = 0.0;
      auto [ptr, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
      if (item.empty() || ec != std::errc() || ptr != item.data() + item.size() || !std::isfinite(v)) {
        error = std::string("payload ") + what + ": '" + item + "' is not a finite number";
        return false;
      }
      values.push_back(v);
      s = e + 1;
    }
    if (values.size() != count) {
      error = std::string("payload ") + what + ": expected " + std::to_string(count) + " numbers, got " +
              std::to_string(values.size());
      return false;
    }
    return true;
  };
  if (parts.size() < 2 || parts.size() > 3) {
    error = "payload: expected mass;cx,cy,cz[;ixx,ixy,ixz,iyy,iyz,izz], got '" + std::string(text) + "'";
    return false;
  }
  std::vector<double> v;
  if (!numbers(parts[0], "mass [kg]", 1, v)) return false;
  if (v[0] < 0.0) {
    error = "payload mass [kg]: expected a number >= 0, got " + shortest(v[0]);
    return false;
  }
  out.mass = v[0];
  if (!numbers(parts[1], "com [m] (x,y,z in the link's frame)", 3, v)) return false;
  out.com = Eigen::Vector3d(v[0], v[1], v[2]);
  if (parts.size() == 3 && !parts[2].empty()) {
    if (!numbers(parts[2], "inertia [kg m^2] (ixx,ixy,ixz,iyy,iyz,izz about the COM)", 6, v)) return false;
    out.inertia << v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5];
    const double smallest = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(out.inertia).eigenvalues().minCoeff();
    if (smallest < -1e-12 * std::max(1.0, out.inertia.norm())) {
      error = "payload inertia [kg m^2]: expected a positive semi-definite inertia about the COM (smallest "
              "eigenvalue " + shortest(smallest) + ")";
      return false;
    }
  }
  return true;
}

std::string formatPayload(const Payload& p) {
  const Eigen::Matrix3d& i = p.inertia;
  return shortest(p.mass) + ";" + shortest(p.com.x()) + "," + shortest(p.com.y()) + "," + shortest(p.com.z()) + ";" +
         shortest(i(0, 0)) + "," + shortest(i(0, 1)) + "," + shortest(i(0, 2)) + "," + shortest(i(1, 1)) + "," +
         shortest(i(1, 2)) + "," + shortest(i(2, 2));
}

bool modelWithPayload(const rmc::dynamics::Model& base, const Payload& p, rmc::dynamics::Model& out,
                      std::string& error) {
  const int frame = base.frameIndex(p.link);
  if (frame < 0) {
    std::string links;
    for (const auto& f : base.frames)
      if (f.body >= 0) links += (links.empty() ? "" : ", ") + f.name;
    error = "payload --link: unknown link \"" + p.link + "\" (moving links: " + links + ")";
    return false;
  }
  if (base.frames[static_cast<std::size_t>(frame)].body < 0) {
    error = "payload --link: link \"" + p.link + "\" is fixed to the base: a payload there does not move";
    return false;
  }
  out = base;
  rmc::dynamics::addInertiaToFrame(out, frame, p.mass, p.com, p.inertia);
  return true;
}

void carryOverEstimate(const ctl::Estimate& previous, ctl::Estimate& fresh) {
  if (previous.phi_hat.size() == fresh.phi_hat.size() && fresh.phi_hat.size() > 0) fresh.phi_hat = previous.phi_hat;
  if (previous.d_hat.size() == fresh.d_hat.size() && fresh.d_hat.size() > 0) fresh.d_hat = previous.d_hat;
  if (previous.delta_hat.size() == fresh.delta_hat.size() && fresh.delta_hat.size() > 0) {
    fresh.delta_hat = previous.delta_hat;
    fresh.epsilon = previous.epsilon;
  }
  fresh.step = previous.step;
}

}  // namespace rmc::core
