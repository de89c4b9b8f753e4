// The supervisor in the closed loop of `rmc sim` (runSupervisedLoop), deterministic, on the real panda URDF
// with the plant of rmc::sim: controlled stops with a 2 kg payload the supervisor's model does not know
// (issue 10 A2: a stop never speeds a joint up and reaches rest within its bound), collision detection (issue
// 13 part 2), limits enforced before they are reached (part 3), the tracking-error limit (part 4), and
// transparency: without a stop the supervised loop equals the unsupervised one bit for bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "rmc/dynamics.hpp"
#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/sim/run_record_csv.hpp"
#include "rmc/sim/scenario.hpp"
#include "rmc/transport/messages.hpp"

namespace {

namespace state = rmc::transport::supervisor;
namespace reason = rmc::transport::reason;
using rmc::safety::SafetySupervisor;
using rmc::safety::SupervisorEvent;

const std::string kScenarios = std::string(RMC_SOURCE_DIR) + "/config/scenarios/";

rmc::sim::Scenario load(const std::string& name, const std::vector<std::string>& sets = {}) {
  rmc::sim::ScenarioOptions options;
  options.overrides = sets;
  return rmc::sim::loadScenarioFile(kScenarios + name + ".yaml", options);
}

struct LoopRun {
  rmc::sim::RunRecord record;
  std::vector<SupervisorEvent> events;
  double command_timeout_s = 0.0;
  std::vector<double> stop_bounds;  // stopTimeBound(qd at the start) - command timeout, per stop
};

// runScenario with a supervisor of our own (to read its events) and the hooks.
LoopRun run(const rmc::sim::Scenario& s,
            rmc::sim::SupervisedLoopHooks hooks = {},
            rmc::control::ControlLaw* own_law = nullptr) {
  LoopRun r;
  rmc::sim::Plant plant = rmc::sim::makePlant(s);
  std::unique_ptr<rmc::control::ControlLaw> law = s.scheme->make_control_law(s.controller_model, s.gains);
  std::unique_ptr<rmc::control::EstimationLaw> estimator;
  if (s.scheme->make_estimation_law) estimator = s.scheme->make_estimation_law(s.controller_model, s.gains);
  SafetySupervisor supervisor(s.controller_model, rmc::sim::makeSupervisorConfig(s));
  r.command_timeout_s = supervisor.config().command_timeout_s;
  const rmc::sim::Trajectory trajectory = rmc::sim::makeTrajectory(s);
  auto user = hooks.before_cycle;
  std::uint8_t last = state::kInit;
  hooks.before_cycle = [&](long k, SafetySupervisor& sup) {
    SupervisorEvent e;
    while (sup.popEvent(e)) r.events.push_back(e);
    if (user) user(k, sup);
  };
  // Stop bounds from the velocity at the start of each stop: read after the cycle through the record below.
  r.record = rmc::sim::runSupervisedLoop(plant, own_law ? *own_law : *law, estimator.get(),
                                         trajectory.setpointFunction(), rmc::sim::closedLoopOptions(s),
                                         rmc::sim::truePlantParameters(s), supervisor, hooks);
  SupervisorEvent e;
  while (supervisor.popEvent(e)) r.events.push_back(e);
  for (std::size_t k = 0; k < r.record.size(); ++k) {
    if (r.record.safety_state[k] == state::kStopping && last != state::kStopping) {
      // The stop's profile starts at the first cycle in STOPPING with the velocity measured then.
      r.stop_bounds.push_back(supervisor.stopTimeBound(r.record.qd[k]) - r.command_timeout_s);
    }
    last = r.record.safety_state[k];
  }
  return r;
}

// One controlled stop of a run: from the first row in STOPPING to the first row after it.
struct Stop {
  std::size_t begin = 0, end = 0;  // end: the first row not in STOPPING (or the size)
  std::uint8_t after = state::kStopping;
  std::uint16_t why = reason::kNone;
  double duration_s = 0.0;
  Eigen::VectorXd entry_speed, max_speed;  // per joint
  double max_increase = 0.0;               // max over k, i of |qd_i(k+1)| - |qd_i(k)|
  double max_above_entry = 0.0;            // max over k, i of |qd_i(k)| - |qd_i(begin)|
  double moving_above_entry = 0.0;         // the same over the joints at >= 0.1 rad/s at the start
  int dragged_joint = -1;                  // the joint of max_above_entry
};

std::vector<Stop> stops(const rmc::sim::RunRecord& record) {
  std::vector<Stop> out;
  for (std::size_t k = 0; k < record.size(); ++k) {
    if (record.safety_state[k] != state::kStopping ||
        (k > 0 && record.safety_state[k - 1] == state::kStopping))
      continue;
    Stop s;
    s.begin = k;
    s.why = record.safety_reason[k];
    s.end = k;
    while (s.end < record.size() && record.safety_state[s.end] == state::kStopping) ++s.end;
    s.after = s.end < record.size() ? record.safety_state[s.end] : state::kStopping;
    s.duration_s = record.t[std::min(s.end, record.size() - 1)] - record.t[k];
    s.entry_speed = record.qd[k].cwiseAbs();
    s.max_speed = s.entry_speed;
    for (std::size_t j = k; j <= s.end && j < record.size(); ++j) {
      const Eigen::VectorXd speed = record.qd[j].cwiseAbs();
      s.max_speed = s.max_speed.cwiseMax(speed);
      for (Eigen::Index i = 0; i < speed.size(); ++i) {
        const double above = speed[i] - s.entry_speed[i];
        if (above > s.max_above_entry) s.max_above_entry = above, s.dragged_joint = static_cast<int>(i);
        if (s.entry_speed[i] >= 0.1) s.moving_above_entry = std::max(s.moving_above_entry, above);
      }
      if (j > k) s.max_increase = std::max(s.max_increase, (speed - record.qd[j - 1].cwiseAbs()).maxCoeff());
    }
    out.push_back(s);
  }
  return out;
}

void print(const std::string& what, const Stop& s, double bound) {
  std::cout << what << ": " << rmc::safety::reasonName(s.why) << " stop at t = " << s.begin * 1e-3
            << " s, max |qd| at the start " << s.entry_speed.maxCoeff() << " rad/s, to "
            << rmc::safety::stateName(s.after) << " in " << s.duration_s << " s (bound " << bound
            << " s); largest speed increase in a step " << s.max_increase << " rad/s, above the start "
            << s.max_above_entry << " rad/s (joint " << s.dragged_joint << ", at "
            << (s.dragged_joint >= 0 ? s.entry_speed[s.dragged_joint] : 0.0)
            << " rad/s at the start; joints at >= 0.1 rad/s: " << s.moving_above_entry << ")\n";
}

// The properties every controlled stop must have (issue 10 A2): at rest (HOLD) within its bound, no joint
// faster than at the start by more than `above` (rad/s), no step in which a joint speeds up by more than
// `step`. With the exact model both are numerical noise (< 1e-4 rad/s); an unknown payload couples the joints
// in a way the supervisor's model does not know until its observer has seen it (see the tests below for the
// sizes).
void expectGoodStop(
    const Stop& s, double bound, const std::string& what, double above = 1e-3, double step = 1e-3) {
  EXPECT_EQ(s.after, state::kHold) << what;
  EXPECT_LE(s.duration_s, bound + 1e-3) << what;
  EXPECT_LE(s.max_above_entry, above) << what;
  EXPECT_LE(s.max_increase, step) << what;
}

// The pick-and-place demo: adaptive_slotine_li, 2 kg at the TCP unknown to every model (controller,
// supervisor).
TEST(ControlledStop, OperatorStopAtRestWithAnUnknownPayloadKeepsTheRobotStill) {
  // The grasp dwell at the pick waypoint is [1.5, 2.0] s: at rest, the controller holding the payload.
  const rmc::sim::Scenario s = load("panda_pick_and_place", {"duration_s=3.5"});
  rmc::sim::SupervisedLoopHooks hooks;
  hooks.before_cycle = [](long k, SafetySupervisor& sup) {
    if (k == 1700) sup.requestStop(k);
  };
  const LoopRun r = run(s, hooks);
  const std::vector<Stop> all = stops(r.record);
  ASSERT_EQ(all.size(), 1u);
  const Stop& stop = all[0];
  print("operator stop at rest, 2 kg unknown", stop, r.stop_bounds[0]);
  EXPECT_EQ(stop.why, reason::kOperatorRequest);
  expectGoodStop(stop, r.stop_bounds[0], "operator stop", 2e-3, 1e-3);
  // At rest before, at rest after, through HOLD to the end (the operator stop needs an enable): the payload
  // does not pull the robot (the HOLD and STOPPING torques compensate the observer's estimate of it).
  double max_speed = 0.0, drift = 0.0;
  for (std::size_t k = stop.begin; k < r.record.size(); ++k) {
    max_speed = std::max(max_speed, r.record.qd[k].cwiseAbs().maxCoeff());
    drift = std::max(drift, (r.record.q[k] - r.record.q[stop.begin]).cwiseAbs().maxCoeff());
    EXPECT_NE(r.record.safety_state[k], state::kActive) << "k " << k;
    EXPECT_EQ(r.record.safety_reason[k], reason::kOperatorRequest) << "k " << k;
  }
  std::cout << "  from the stop to the end (1.8 s): max |qd| " << max_speed << " rad/s, max drift " << drift
            << " rad\n";
  EXPECT_LT(max_speed, stop.entry_speed.maxCoeff() + 1e-3);
  EXPECT_LT(drift, 2e-3);
}

TEST(ControlledStop, AfterACommandTimeoutAtSpeedWithAnUnknownPayload) {
  const rmc::sim::Scenario s = load("panda_pick_and_place");
  // Commands stop at several points of the cycle (accelerating, at speed, decelerating, in the dwells); they
  // resume 0.5 s later (the supervisor re-arms after its reactivate delay: a timeout is not a disabling
  // stop).
  for (const long silent_from : {300L, 700L, 1100L, 2300L, 2900L, 3500L, 5000L, 6300L}) {
    rmc::sim::SupervisedLoopHooks hooks;
    hooks.drop_command = [=](long k) { return k >= silent_from && k < silent_from + 500; };
    const LoopRun r = run(s, hooks);
    const std::vector<Stop> all = stops(r.record);
    ASSERT_EQ(all.size(), 1u) << "silent from " << silent_from;
    const Stop& stop = all[0];
    const std::string what = "commands lost at step " + std::to_string(silent_from);
    print(what, stop, r.stop_bounds[0]);
    EXPECT_EQ(stop.why, reason::kCommandDeadlineMissed);
    // The last command is held for the timeout, 20 periods: STOPPING in the 20th or 21st cycle without a
    // command (t_k - t_last > 20 T, with t_k = k T rounded).
    EXPECT_GE(static_cast<long>(stop.begin), silent_from + 19) << what;
    EXPECT_LE(static_cast<long>(stop.begin), silent_from + 20) << what;
    // The held, stale torque leaves the robot accelerating when the stop begins; the payload's coupling then
    // drags joints that were (nearly) at rest for the few tens of ms until the observer has learnt it:
    // measured up to 0.084 rad/s above their start speed (0.028 rad/s for joints moving at >= 0.1 rad/s), at
    // most 0.021 rad/s in one step.
    expectGoodStop(stop, r.stop_bounds[0], what, 0.1, 0.025);
    EXPECT_LE(stop.moving_above_entry, 0.05) << what;
    // Re-armed after the commands return (and reactivate_delay_s in HOLD); the setpoint then holds where the
    // robot came to rest (as rmc-trajectory does), so nothing jumps.
    EXPECT_EQ(r.record.safety_state.back(), state::kActive) << what;
    const Eigen::VectorXd q_rest = r.record.q[stop.end];
    EXPECT_LT((r.record.q_d.back() - q_rest).cwiseAbs().maxCoeff(), 5e-3) << what;
    EXPECT_LT((r.record.q.back() - q_rest).cwiseAbs().maxCoeff(), 5e-3) << what;
  }
}

// Drives one joint at a constant speed towards its lower limit (a velocity servo on the nominal model, which
// does not know the payload); the other joints hold their start.
class JointDriver : public rmc::control::ControlLaw {
 public:
  JointDriver(const rmc::dynamics::Model& model, int joint, double speed)
      : model_(model), data_(model), joint_(joint), speed_(speed) {}
  void reset(const Eigen::VectorXd& q0) override {
    if (q0_.size() == 0) q0_ = q0;
  }
  void compute(const rmc::control::ControlInput& in, rmc::control::ControlOutput& out) override {
    Eigen::VectorXd a = -100.0 * (in.q - q0_) - 20.0 * in.qd;
    a[joint_] = 30.0 * (-speed_ - in.qd[joint_]);
    out.tau = rmc::dynamics::rnea(model_, data_, in.q, in.qd, a);
    out.saturated = rmc::control::clipTorque(out.tau, model_.effortLimits());
  }

 private:
  const rmc::dynamics::Model& model_;
  rmc::dynamics::Data data_;
  int joint_;
  double speed_;
  Eigen::VectorXd q0_;
};

TEST(LimitsBeforeTheyAreReached, AJointDrivenAtUpToItsVelocityLimitStopsInsideItsLimit) {
  // panda_joint4 (index 3), lower limit -3.0718 rad, velocity limit 2.175 rad/s, from -2.356 rad.
  for (const double mass : {0.0, 2.0}) {
    for (const double speed : {0.5, 1.0, 1.5, 2.0, 2.15}) {
      const rmc::sim::Scenario s = load(
          "panda_pd",
          {"duration_s=2.5", "plant.payload={link: panda_hand_tcp, mass: " + std::to_string(mass) + "}"});
      JointDriver driver(s.controller_model, 3, speed);
      const LoopRun r = run(s, {}, &driver);
      const std::vector<Stop> all = stops(r.record);
      const std::string what =
          "speed " + std::to_string(speed) + " rad/s, payload " + std::to_string(mass) + " kg";
      ASSERT_EQ(all.size(), 1u) << what;
      const Stop& stop = all[0];
      print(what, stop, r.stop_bounds[0]);
      // The driver's velocity servo (nominal model) overshoots 2.175 rad/s with the payload: a velocity-limit
      // stop comes first there.
      const bool fast_with_payload = mass > 0.0 && speed >= 2.0;
      EXPECT_EQ(stop.why, fast_with_payload ? reason::kVelocityLimit : reason::kPositionLimit) << what;
      if (mass == 0.0) {
        expectGoodStop(stop, r.stop_bounds[0], what, 1e-4, 1e-4);
      } else {
        expectGoodStop(stop, r.stop_bounds[0], what, 5e-3, 5e-3);
      }
      double lowest = 0.0;
      for (const Eigen::VectorXd& q : r.record.q) lowest = std::min(lowest, q[3]);
      std::cout << "  lowest q: " << lowest << " rad (URDF limit -3.0718, window -3.0618)\n";
      EXPECT_GE(lowest, -3.0718) << what;
      // The event names the joint and where it would have come to rest.
      bool named = false;
      for (const SupervisorEvent& e : r.events) {
        if (e.reason == stop.why && e.joint == 3 && std::strstr(e.detail.data(), "panda_joint4"))
          named = true;
      }
      EXPECT_TRUE(named) << what;
    }
  }
}

TEST(CollisionDetection, ThirtyNewtonMetresOnJoint2AtThreshold10AreDetectedWithin20ms) {
  const std::vector<std::string> push = {"plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]",
                                         "plant.disturbance_start_s=1", "safety.collision.threshold=10"};
  const LoopRun r = run(load("panda_computed_torque", push));
  const std::vector<Stop> all = stops(r.record);
  ASSERT_EQ(all.size(), 1u);
  const Stop& stop = all[0];
  EXPECT_EQ(stop.why, reason::kCollision);
  // The plant applies the push from t = 1 s (the last RK4 stage of [0.999, 1.0) included).
  const double detection_ms = (r.record.t[stop.begin] - 1.0) * 1e3;
  print("30 N m push", stop, r.stop_bounds[0]);
  std::cout << "  detected " << detection_ms << " ms after the push; tau_ext.1 then "
            << r.record.tau_ext[stop.begin][1] << " N m\n";
  EXPECT_GE(detection_ms, 0.0);
  EXPECT_LE(detection_ms, 20.0);
  EXPECT_EQ(stop.after, state::kHold);
  bool named = false;
  for (const SupervisorEvent& e : r.events) {
    if (e.reason == reason::kCollision) {
      named =
          e.joint == 1 && std::strstr(e.detail.data(), "panda_joint2") && e.value > 10.0 && e.limit == 10.0;
    }
  }
  EXPECT_TRUE(named);
  // Without the reaction the push drives the tracking error to ~0.6 rad (the measurement).
  const LoopRun unprotected =
      run(load("panda_computed_torque", {push[0], push[1], "safety.collision.enabled=false"}));
  EXPECT_TRUE(stops(unprotected.record).empty());
  double error = 0.0;
  for (std::size_t k = 0; k < unprotected.record.size(); ++k)
    error = std::max(error, (unprotected.record.q_d[k] - unprotected.record.q[k]).cwiseAbs().maxCoeff());
  std::cout << "  without collision detection: max tracking error " << error << " rad\n";
  EXPECT_GT(error, 0.3);
}

TEST(CollisionDetection, TheEstimateIsRecordedAndMatchesAKnownTorque) {
  // 5 N m below the threshold: no stop, and tau_ext.1 settles on the push.
  const LoopRun r = run(load("panda_computed_torque", {"plant.disturbance_torque=[0, 5, 0, 0, 0, 0, 0]",
                                                       "plant.disturbance_start_s=1"}));
  EXPECT_TRUE(stops(r.record).empty());
  EXPECT_LT(std::abs(r.record.tau_ext[900][1]), 1e-3);
  EXPECT_NEAR(r.record.tau_ext[1200][1], 5.0, 1e-2);
  EXPECT_NEAR(r.record.tau_ext.back()[1], 5.0, 1e-3);
}

// No false trip at the default threshold: every example scenario with the exact model (no payload, friction
// or disturbance: the estimate is then the discretisation error), and every scenario as shipped (unknown
// payloads of up to 2 kg, disturbances of up to 5 N m).
TEST(CollisionDetection, NoFalseTripOnTheExampleScenariosAtTheDefaultThreshold) {
  // worst |tau_ext| while ACTIVE: [exact model, fixed parameters], [exact model, adaptive], [as shipped]
  double worst[3] = {0.0, 0.0, 0.0};
  std::string where[3];
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    if (entry.path().extension() != ".yaml") continue;
    const std::string name = entry.path().stem().string();
    for (const bool exact : {true, false}) {
      rmc::sim::Scenario s;
      try {
        s = load(name);
        if (exact) {
          std::vector<std::string> sets = {"plant.disturbance_torque=0", "plant.friction={}"};
          if (s.payload.present) {
            sets.push_back("plant.payload.mass=0");
            sets.push_back("plant.payload.inertia=[0, 0, 0]");
          }
          s = load(name, sets);
        }
      } catch (const rmc::sim::ScenarioError& e) {
        ADD_FAILURE() << name << ": " << e.what();
        continue;
      }
      const rmc::sim::RunRecord record = rmc::sim::runScenario(s);
      double largest = 0.0;
      for (std::size_t k = 0; k < record.size(); ++k) {
        EXPECT_NE(record.safety_reason[k], reason::kCollision)
            << name << (exact ? " (exact model)" : "") << " k " << k;
        // Until a stop for another reason (velocity limit of the panda PD scenarios, a diverging puma560
        // law).
        if (record.safety_state[k] != state::kActive) break;
        largest = std::max(largest, record.tau_ext[k].cwiseAbs().maxCoeff());
      }
      // Adaptive schemes: the observer uses phi_hat, which (without persistent excitation) need not be the
      // truth.
      const int slot = !exact ? 2 : (record.phi_hat.front().size() ? 1 : 0);
      if (largest > worst[slot]) worst[slot] = largest, where[slot] = name;
    }
  }
  std::cout << "max |tau_ext| while ACTIVE at the default threshold 20 N m: exact model " << worst[0]
            << " N m (" << where[0] << "), exact model with phi_hat " << worst[1] << " N m (" << where[1]
            << "), as shipped " << worst[2] << " N m (" << where[2] << ")\n";
  EXPECT_LT(worst[0], 0.01);  // the discretisation error of the observer
  EXPECT_LT(worst[1], 10.0);
  EXPECT_LT(worst[2], 20.0);
}

TEST(TrackingError, ALimitStopsTheRobotWithItsReasonAndJoint) {
  const LoopRun r =
      run(load("panda_computed_torque",
               {"plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]", "plant.disturbance_start_s=1",
                "safety.collision.enabled=false", "safety.max_tracking_error=0.05"}));
  const std::vector<Stop> all = stops(r.record);
  ASSERT_EQ(all.size(), 1u);
  EXPECT_EQ(all[0].why, reason::kTrackingError);
  EXPECT_GT(r.record.t[all[0].begin], 1.0);
  const Eigen::VectorXd error = r.record.q_d[all[0].begin] - r.record.q[all[0].begin];
  EXPECT_GT(error.cwiseAbs().maxCoeff(), 0.05);
  // The push on panda_joint2 moves panda_joint6 (index 5) furthest from its setpoint (coupling): the event
  // names the joint that passed its limit and its error.
  bool named = false;
  for (const SupervisorEvent& e : r.events) {
    if (e.reason != reason::kTrackingError || e.joint < 0) continue;
    const std::string joint_name = "panda_joint" + std::to_string(e.joint + 1);
    named = std::abs(e.value) > 0.05 && e.limit == 0.05 && std::strstr(e.detail.data(), joint_name.c_str());
  }
  EXPECT_TRUE(named);
  // Per joint: a tight limit on panda_joint5 only (its error stays below 0.01 rad) does not stop the robot.
  const LoopRun other =
      run(load("panda_computed_torque",
               {"plant.disturbance_torque=[0, 30, 0, 0, 0, 0, 0]", "plant.disturbance_start_s=1",
                "safety.collision.enabled=false", "safety.max_tracking_error=[5, 5, 5, 5, 0.05, 5, 5]"}));
  for (const Stop& stop : stops(other.record)) EXPECT_NE(stop.why, reason::kTrackingError);
}

bool sameBits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// Transparency: with the supervisor and without it, every scenario that has no stop gives the same run, bit
// for bit (so today's results, and lockstep `rmc launch` = `rmc sim`, are unchanged by the supervisor).
TEST(SupervisedLoop, WithoutAStopEqualsTheUnsupervisedLoopBitForBit) {
  int compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kScenarios)) {
    if (entry.path().extension() != ".yaml") continue;
    rmc::sim::ScenarioOptions o;
    o.overrides = {"duration_s=1"};
    const rmc::sim::Scenario s = rmc::sim::loadScenarioFile(entry.path().string(), o);
    const rmc::sim::RunRecord supervised = rmc::sim::runScenario(s);
    bool stopped = false;
    for (std::uint8_t st : supervised.safety_state) stopped |= st != state::kActive;
    if (stopped) continue;  // a velocity limit (panda PD scenarios) or a diverging law
    rmc::sim::RunOptions plain;
    plain.supervised = false;
    const rmc::sim::RunRecord unsupervised = rmc::sim::runScenario(s, plain);
    ASSERT_EQ(supervised.size(), unsupervised.size());
    for (std::size_t k = 0; k < supervised.size(); ++k) {
      ASSERT_TRUE(sameBits(supervised.q[k], unsupervised.q[k])) << entry.path() << " k " << k;
      ASSERT_TRUE(sameBits(supervised.qd[k], unsupervised.qd[k])) << entry.path() << " k " << k;
      ASSERT_TRUE(sameBits(supervised.tau[k], unsupervised.tau[k])) << entry.path() << " k " << k;
      ASSERT_TRUE(sameBits(supervised.q_d[k], unsupervised.q_d[k])) << entry.path() << " k " << k;
      ASSERT_TRUE(sameBits(supervised.phi_hat[k], unsupervised.phi_hat[k])) << entry.path() << " k " << k;
      ASSERT_TRUE(sameBits(supervised.d_hat[k], unsupervised.d_hat[k])) << entry.path() << " k " << k;
      ASSERT_EQ(supervised.saturated[k], unsupervised.saturated[k]) << entry.path() << " k " << k;
    }
    ++compared;
  }
  EXPECT_GE(compared, 40);
}

}  // namespace
