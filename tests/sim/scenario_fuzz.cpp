// Seeded, time-bounded scenario fuzzing (issue 10, the adversarial suite; label fuzz): mutations of the example
// scenarios -- numbers replaced by extremes (nan, inf, 1e308, -1, 0, 1e-300), keys dropped or repeated, values
// replaced by strings, lists resized, a second document -- are loaded and, when they load, run for a few steps in
// `rmc sim`'s supervised loop. Every case must end in one of three ways: a ScenarioError naming a key path, a
// std::exception with a message (a factory's check, a non-finite plant state), or a run whose every recorded
// state and torque is finite and whose torques are within the URDF's effort limits. A crash fails the binary.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rmc/sim/scenario.hpp"

namespace {

namespace fs = std::filesystem;

std::string readFile(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// One mutation of a YAML text, chosen by the generator.
std::string mutate(const std::string& yaml, std::mt19937_64& random) {
  static const char* const kExtremes[] = {"nan", ".nan", ".inf", "-.inf", "1e308", "-1e308", "-1", "0", "1e-300",
                                          "1e30", "\"abc\"", "[]", "[1, 2]", "{}", "null", "true"};
  std::vector<std::string> lines;
  std::stringstream in(yaml);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (lines.empty()) return yaml;
  std::uniform_int_distribution<std::size_t> pick_line(0, lines.size() - 1);
  std::uniform_int_distribution<int> pick_kind(0, 5);
  std::uniform_int_distribution<std::size_t> pick_extreme(0, std::size(kExtremes) - 1);
  std::string& line = lines[pick_line(random)];
  switch (pick_kind(random)) {
    case 0:
    case 1: {   // a number becomes an extreme
      std::vector<std::size_t> starts;
      for (std::size_t i = 0; i < line.size(); ++i)
        if ((std::isdigit(static_cast<unsigned char>(line[i])) || line[i] == '-') &&
            (i == 0 || std::string(" [,:").find(line[i - 1]) != std::string::npos))
          starts.push_back(i);
      if (starts.empty()) break;
      const std::size_t at = starts[std::uniform_int_distribution<std::size_t>(0, starts.size() - 1)(random)];
      std::size_t end = at;
      while (end < line.size() && std::string(",]} #").find(line[end]) == std::string::npos) ++end;
      line = line.substr(0, at) + kExtremes[pick_extreme(random)] + line.substr(end);
      break;
    }
    case 2:   // a line dropped
      line.clear();
      break;
    case 3:   // a line repeated (a repeated key, or a list item more)
      lines.push_back(line);
      break;
    case 4: {   // a value replaced
      const std::size_t colon = line.find(':');
      if (colon != std::string::npos) line = line.substr(0, colon + 1) + " " + kExtremes[pick_extreme(random)];
      break;
    }
    default:   // a second document
      lines.push_back("---");
      lines.push_back("duration_s: 1");
      break;
  }
  std::string out;
  for (const std::string& l : lines) out += l + "\n";
  return out;
}

TEST(ScenarioFuzz, EveryMutationIsRefusedWithAMessageOrRunsWithFiniteTorquesWithinTheLimits) {
  const fs::path dir = fs::path(RMC_SOURCE_DIR) / "config/scenarios";
  std::vector<std::pair<std::string, std::string>> seeds;
  for (const char* name : {"planar2_pd_gravity.yaml", "planar2_adaptive_slotine_li.yaml", "panda_computed_torque.yaml",
                           "panda_pick_and_place.yaml", "puma560_dob.yaml", "planar2_adaptive_robust.yaml"})
    seeds.emplace_back(name, readFile(dir / name));
  std::mt19937_64 random(20261221);
  const auto start = std::chrono::steady_clock::now();
  int loaded = 0, refused = 0, stopped = 0, cases = 0;
  for (; cases < 600; ++cases) {
    if (std::chrono::steady_clock::now() - start > std::chrono::seconds(60)) break;   // time-bounded
    const auto& [name, text] = seeds[static_cast<std::size_t>(cases) % seeds.size()];
    std::string yaml = mutate(text, random);
    if (cases % 3 == 0) yaml = mutate(yaml, random);
    SCOPED_TRACE(name + " case " + std::to_string(cases) + ":\n" + yaml);
    rmc::sim::Scenario scenario;
    try {
      scenario = rmc::sim::loadScenarioString(yaml, dir.string(), {}, name);
    } catch (const rmc::sim::ScenarioError& e) {
      ++refused;
      ASSERT_FALSE(e.errors().empty());
      for (const std::string& error : e.errors()) EXPECT_FALSE(error.empty());
      continue;
    }
    // What loaded is a run rmc sim accepts: at least one step, at most kMaxSimSteps (the loader refuses zero-step
    // runs; rmc sim refuses longer ones, checkSimSteps).
    ASSERT_GE(scenario.steps(), 1);
    if (!rmc::sim::checkSimSteps(scenario).empty()) {
      ++refused;
      continue;
    }
    // Bounded test time: the first 20 steps of it.
    scenario.duration_s = std::min(scenario.duration_s, 20.0 / scenario.rate_hz);
    ASSERT_GE(scenario.steps(), 1);
    rmc::sim::RunRecord record;
    try {
      record = rmc::sim::runScenario(scenario);
    } catch (const std::exception& e) {
      ++stopped;
      EXPECT_GT(std::string(e.what()).size(), 10u);
      continue;
    }
    ++loaded;
    const auto& limits = scenario.controller_model.limits;
    for (std::size_t k = 0; k < record.tau.size(); ++k) {
      ASSERT_TRUE(record.tau[k].allFinite()) << "step " << k;
      ASSERT_TRUE(record.q[k].allFinite()) << "step " << k;
      for (Eigen::Index i = 0; i < record.tau[k].size(); ++i) {
        if (!limits[static_cast<std::size_t>(i)].effortKnown()) continue;
        ASSERT_LE(std::abs(record.tau[k][i]), limits[static_cast<std::size_t>(i)].effort * (1 + 1e-9))
            << "step " << k << " joint " << i;
      }
    }
  }
  std::printf("scenario fuzz: %d cases: %d refused with errors, %d stopped with a message, %d ran\n", cases, refused,
              stopped, loaded);
  EXPECT_GT(cases, 100);
  EXPECT_GT(refused, 10);
  EXPECT_GT(loaded, 10);
}

}  // namespace
