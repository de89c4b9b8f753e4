// Live parameters (`rmc param`, `rmc switch`, `rmc payload`): the text forms of a parameter_request and the
// checks behind them, shared by the services that own keys (controller, estimator) and by their tests. None of
// this runs on the hot path: a request is parsed, checked and turned into a prepared change on the service's
// housekeeping thread; the core installs the prepared change at a step boundary without allocating.
//
// Keys are the scenario's: `controller.scheme`, `controller.<parameter>` for every parameter of the running
// scheme's ParameterSchema (those declared `live`). Values use the syntax of a scenario's `--set`: a number
// (broadcast to every joint), a list `[50,50,50,50,5,5,1.5]`, or a word.
#pragma once

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rmc/control/parameters.hpp"
#include "rmc/control/scheme.hpp"
#include "rmc/dynamics/model.hpp"

namespace rmc::core {

// "50", "[50, 50, 5]", "nominal" -> a RawParameter; false with `error` (naming `key`) otherwise.
bool parseParameterValue(std::string_view key, std::string_view text, rmc::control::RawParameter& out,
                         std::string& error);

// "kp=[100,100];kv=20" (entries separated by ';' or whitespace-free ',' outside brackets is NOT a separator:
// only ';') -> {kp: ..., kv: ...}. Keys may carry the "controller." prefix. Errors are appended.
std::map<std::string, rmc::control::RawParameter> parseAssignments(std::string_view text,
                                                                  std::vector<std::string>& errors);

// The shortest text that reads back to the same doubles: "1.5", "[50,50,50,50,5,5,1.5]".
std::string formatNumbers(const Eigen::VectorXd& v, bool as_list);
// A resolved parameter as text (a list for per-joint parameters, a number for scalars, the word for choices).
std::string formatParameter(const rmc::control::ParameterValues& values, const rmc::control::ParameterSpec& spec);
// "[N m/rad] > 0, per joint: proportional gain" (the unit, the range, the shape and the description).
std::string describeParameter(const rmc::control::ParameterSpec& spec);

// The scheme's parameters resolved from `current` with `changes` applied on top (same scheme). Every error
// names "controller.<key>" (and the joint), the allowed range and what was given; keys not declared live are
// refused. Returns nullopt when any error was found (nothing changes then).
std::optional<rmc::control::ParameterValues> applyChanges(const rmc::control::SchemeDefinition& scheme,
                                                          const rmc::control::ParameterValues& current,
                                                          const std::map<std::string, rmc::control::RawParameter>& changes,
                                                          const rmc::dynamics::Model& model,
                                                          std::vector<std::string>& errors);

// A payload as `rmc payload set` sends it: "mass;cx,cy,cz;ixx,ixy,ixz,iyy,iyz,izz" (the inertia part optional:
// a point mass). Parsed and checked (mass >= 0 finite, a positive semi-definite inertia).
struct Payload {
  std::string link;
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};
bool parsePayload(std::string_view link, std::string_view text, Payload& out, std::string& error);
std::string formatPayload(const Payload& p);
// `base` with the payload added to the body `p.link` is attached to; false with `error` naming the link.
bool modelWithPayload(const rmc::dynamics::Model& base, const Payload& p, rmc::dynamics::Model& out, std::string& error);

// The estimate a new law starts from: `fresh` (the new estimation law's initial one, sized for the new scheme)
// with every member of `previous` whose size matches carried over (phi_hat between adaptive schemes, d_hat
// between the disturbance observers, delta_hat/epsilon when both have bounds). No allocation.
void carryOverEstimate(const rmc::control::Estimate& previous, rmc::control::Estimate& fresh);

}  // namespace rmc::core
