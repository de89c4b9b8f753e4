// One writer per topic: a service follows the writer it first heard (the bridge's joint_state, the trajectory
// generator's setpoint, the estimator's estimate) and refuses samples of a second writer while the followed one
// is alive. A new writer is adopted only once the followed one has been silent for `takeover_ns` (the bridge
// or a peer restarted). Transport-free, injected clock, no allocation.
#pragma once

#include <cstdint>

namespace rmc::core {

class WriterFollower {
 public:
  explicit WriterFollower(std::int64_t takeover_ns = 50'000'000) : takeover_ns_(takeover_ns) {}

  enum class Decision : std::uint8_t { kFollowed, kAdopted, kSecondWriter };

  // A sample of `writer` arrived at `now_ns`.
  Decision offer(std::uint64_t writer, std::int64_t now_ns) {
    if (followed_ && writer == writer_) {
      last_ns_ = now_ns;
      return Decision::kFollowed;
    }
    if (!followed_ || now_ns - last_ns_ > takeover_ns_) {
      followed_ = true;
      writer_ = writer;
      last_ns_ = now_ns;
      ++adoptions_;
      return Decision::kAdopted;
    }
    ++second_writer_samples_;
    last_second_ns_ = now_ns;
    second_writer_ = writer;
    return Decision::kSecondWriter;
  }
  void reset() { followed_ = false; }
  void setTakeoverNs(std::int64_t ns) { takeover_ns_ = ns; }

  bool following() const { return followed_; }
  std::uint64_t writer() const { return writer_; }
  std::int64_t lastSampleNs() const { return last_ns_; }
  std::int64_t adoptions() const { return adoptions_; }
  std::int64_t secondWriterSamples() const { return second_writer_samples_; }
  std::uint64_t secondWriter() const { return second_writer_; }   // the last refused writer
  // The second writer a status detail names: the last refused one, changed at most once per `every_ns`, so that
  // several rogues taking turns do not change the status (and log a status line) per sample.
  std::uint64_t reportedSecondWriter(std::int64_t now_ns, std::int64_t every_ns = 1'000'000'000) {
    if (reported_ != second_writer_ && (reported_ns_ < 0 || now_ns - reported_ns_ >= every_ns)) {
      reported_ = second_writer_;
      reported_ns_ = now_ns;
    }
    return reported_;
  }
  // A second writer was heard within the last `window_ns`.
  bool secondWriterActive(std::int64_t now_ns, std::int64_t window_ns = 1'000'000'000) const {
    return second_writer_samples_ > 0 && now_ns - last_second_ns_ <= window_ns;
  }

 private:
  std::int64_t takeover_ns_;
  bool followed_ = false;
  std::uint64_t writer_ = 0, second_writer_ = 0, reported_ = 0;
  std::int64_t reported_ns_ = -1;
  std::int64_t last_ns_ = 0, last_second_ns_ = 0;
  std::int64_t adoptions_ = 0, second_writer_samples_ = 0;
};

}  // namespace rmc::core
