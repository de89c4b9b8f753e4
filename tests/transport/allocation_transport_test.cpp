// The message-handling hot path allocates nothing: the checks and copies every service does per sample
// (validate, BoundedVector <-> Eigen, StepBuffer, estimate copies), the in-process transport's write + take,
// and the DDS backends' take() on the calling thread. The DDS vendors' own write paths allocate internally
// (history entries; measured and printed here, not asserted: it is vendor code on the middleware's terms).
#include <gtest/gtest.h>

#include <cstdio>
#include <thread>

#include "common/service.hpp"
#include "rmc/core/step_buffer.hpp"
#include "rmc/transport/qos.hpp"
#include "rmc/transport/transport.hpp"
// Last: it replaces malloc and must see the system headers first.
#include "allocation_counter.hpp"

namespace {

namespace tr = rmc::transport;
using rmc::test::threadHeapAllocations;

tr::JointState sampleState(std::int64_t step) {
  tr::JointState s;
  s.robot.assign("panda");   // <= 15 characters: fastddsgen's string deserialisation stays in the small buffer
  s.session = 7;
  s.step = step;
  double v[7] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7};
  s.q.assign(v, 7);
  s.qd.assign(v, 7);
  s.tau_measured.assign(v, 7);
  return s;
}

TEST(TransportAllocation, PerSampleChecksAndCopiesDoNotAllocate) {
  Eigen::VectorXd q(7), phi(70), delta(3), d(7);
  q.setZero();
  rmc::control::Estimate estimate, copy;
  estimate.phi_hat = Eigen::VectorXd::Ones(70);
  estimate.delta_hat = Eigen::VectorXd::Ones(3);
  estimate.d_hat = Eigen::VectorXd::Ones(7);
  copy = estimate;
  tr::Estimate message;
  auto buffer = std::make_unique<rmc::core::StepBuffer<tr::JointState>>();
  tr::JointState state = sampleState(0);
  const long before = threadHeapAllocations();
  for (int k = 0; k < 5000; ++k) {
    state.step = k;
    ASSERT_TRUE(tr::validate(state, 7));
    buffer->put(state);
    ASSERT_NE(buffer->find(k), nullptr);
    buffer->find(k)->q.copyTo(q);
    rmc::services::fillEstimate(estimate, message);
    rmc::services::copyEstimate(message, copy);
  }
  EXPECT_EQ(threadHeapAllocations() - before, 0);
}

void roundTrips(const std::string& backend, int domain, bool assert_write) {
  tr::ParticipantOptions options;
  options.backend = backend;
  options.domain_id = domain;
  options.loopback_only = true;
  options.name = "allocation-writer";
  auto writer_participant = tr::makeParticipant(options);
  options.name = "allocation-reader";
  auto reader_participant = tr::makeParticipant(options);
  tr::QosProfile qos = tr::qosFor(tr::TopicId::kJointState, tr::Mode::kRealTime);
  qos.deadline = tr::Nanoseconds(0);
  qos.liveliness_lease = tr::Nanoseconds(0);
  tr::Publisher<tr::TopicId::kJointState> publisher(*writer_participant, "allocbot", qos);
  tr::Subscriber<tr::TopicId::kJointState> subscriber(*reader_participant, "allocbot", qos);
  for (int i = 0; i < 500 && publisher.matched() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(publisher.matched(), 1);
  tr::JointState out;
  auto exchange = [&](int count, long& write_allocations, long& take_allocations, int& received) {
    for (int k = 0; k < count; ++k) {
      tr::JointState in = sampleState(k);
      long before = threadHeapAllocations();
      publisher.write(in);
      write_allocations += threadHeapAllocations() - before;
      subscriber.waitForData(std::chrono::milliseconds(50));
      before = threadHeapAllocations();
      while (subscriber.take(out)) ++received;
      take_allocations += threadHeapAllocations() - before;
    }
  };
  long warm_write = 0, warm_take = 0, write_allocations = 0, take_allocations = 0;
  int received = 0;
  exchange(200, warm_write, warm_take, received);
  received = 0;
  exchange(2000, write_allocations, take_allocations, received);
  std::printf("[ measured ] %s: %d of 2000 samples received; allocations on the calling thread: write %ld (%.2f per "
              "sample, vendor internals), take %ld\n",
              backend.c_str(), received, write_allocations, static_cast<double>(write_allocations) / 2000.0,
              take_allocations);
  EXPECT_GT(received, 1000);
  EXPECT_EQ(take_allocations, 0) << "take() allocated";
  if (assert_write) {
    EXPECT_EQ(write_allocations, 0) << "write() allocated";
  }
}

TEST(TransportAllocation, InProcessWriteAndTakeDoNotAllocate) { roundTrips("inprocess", 210, true); }
TEST(TransportAllocation, CycloneDdsTakeDoesNotAllocate) { roundTrips("cyclonedds", 211, false); }
TEST(TransportAllocation, FastDdsTakeDoesNotAllocate) { roundTrips("fastdds", 212, false); }

}  // namespace
