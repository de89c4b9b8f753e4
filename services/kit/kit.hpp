// The service kit: what every rmc service process shares around its core. It owns the participant, the status
// topic and the status board, guards the core with one mutex, runs the core from the DDS data callbacks (the
// sample is handled on the vendor's receive thread the moment it arrives: no thread wake-up, no polling between
// a sample's arrival and its use), runs housekeeping on the main thread, and shuts down with the EXITED handshake.
//
//   main -> serviceMain(role, ...) -> configure (setup, real-time set-up, participant)
//        -> the service's constructor (subscriptions with callbacks, publishers)
//        -> activate (WAITING -> RUNNING) -> run (callbacks + housekeeping ticks) -> deactivate -> EXITED
//
// Threading: callbacks of the vendors' threads and the main thread's housekeeping take `mutex()`; a callback
// only takes samples of its own reader (never another reader's) so no lock order exists between readers.
#pragma once

#include <spdlog/spdlog.h>

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "../common/service.hpp"
#include "rate_limited_log.hpp"
#include "rmc/core/input_check.hpp"

namespace rmc::services {

class ServiceKit {
 public:
  explicit ServiceKit(const ServiceSetup& setup);
  ~ServiceKit();

  const ServiceSetup& setup() const { return setup_; }
  tr::Participant& participant() { return *participant_; }
  StatusReporter& status() { return *status_; }
  StatusBoard& board() { return *board_; }
  std::timed_mutex& mutex() { return mutex_; }
  bool lockstep() const { return setup_.mode == tr::Mode::kLockstep; }

  // A subscriber whose data callback runs `on_data` under mutex() on the vendor's thread. `on_data` takes the
  // samples itself (subscriber.take in a loop).
  //
  // Fast DDS 2.9 calls a data callback with the reader's own mutex held, and take() from another thread needs that
  // mutex: a thread holding mutex() while it takes from a reader (the start-up pass of the services' run()) and a
  // callback waiting for mutex() deadlocked each other (seen: the controller hung at start, no command ever, on a
  // busy machine). So a callback waits for mutex() at most 100 ms (far beyond any holder's normal hold: a callback
  // behaves as with a plain lock, e.g. while the bridge's loop is in a write that blocks after a peer's kill -9);
  // then it leaves the samples in the reader, marks its handler, and drainMissed() (every housekeeping tick, and
  // the bridge's loop) runs the handler once the holder is done.
  template <tr::TopicId kTopic>
  std::unique_ptr<tr::Subscriber<kTopic>> subscribe(const tr::QosProfile& qos, std::function<void()> on_data) {
    auto holder = std::make_shared<Handler>();
    holder->run = std::move(on_data);
    handlers_.push_back(holder);
    auto callback = [this, holder](const tr::Event& e) {
      if (e.kind != tr::EventKind::kDataAvailable || !ready_.load(std::memory_order_acquire)) return;
      std::unique_lock lock(mutex_, std::defer_lock);
      if (!lock.try_lock_for(std::chrono::milliseconds(100))) {
        holder->missed.store(true, std::memory_order_release);
        missed_.store(true, std::memory_order_release);
        return;
      }
      (*holder).run();
    };
    return std::make_unique<tr::Subscriber<kTopic>>(*participant_, setup_.robot, qos, callback);
  }
  // Runs the handlers whose callback gave up waiting for mutex() (see subscribe); takes mutex() itself. Cheap when
  // nothing was missed (one atomic load).
  void drainMissed();
  // Callbacks run only after this (the service's members are constructed); before, samples wait in the readers.
  void enableCallbacks() { ready_.store(true, std::memory_order_release); }

  // Counts an input and reports a refused one (status counter, last_error, a rate-limited warning).
  void countInput(const rmc::core::InputResult& result, std::int64_t now_ns);

  // Publishes the core's status when its version changed (state + detail), and the periodic status.
  void syncStatus(std::uint8_t state, const tr::Text& detail, std::uint64_t version);

  // Lockstep start-up: waits (publishing status) until `ready()` or a stop request; false when stopped.
  bool waitUntil(const std::function<bool()>& ready, const char* what);

  // Main loop: calls `housekeeping(now_ns)` every `tick` (outside the mutex; take it inside if the core is
  // touched) until it returns false or a stop is requested.
  void run(std::chrono::milliseconds tick, const std::function<bool(std::int64_t now_ns)>& housekeeping);

  // EXITED, flushed to the readers (bounded).
  int shutdown(int code, const std::string& detail = "exited");

 private:
  const ServiceSetup& setup_;
  std::unique_ptr<tr::Participant> participant_;
  std::unique_ptr<StatusReporter> status_;
  std::unique_ptr<StatusBoard> board_;
  struct Handler {
    std::function<void()> run;
    std::atomic<bool> missed{false};
  };
  std::timed_mutex mutex_;
  std::atomic<bool> ready_{false};
  std::vector<std::shared_ptr<Handler>> handlers_;
  std::atomic<bool> missed_{false};
  RateLimitedLog rejected_log_, second_writer_log_;
  std::uint64_t status_version_ = ~0ull;
};

// The whole `main` of a service: parses the common flags plus `add_options`, builds the setup (every error at
// once, exit 1), applies the real-time set-up, creates the logger, runs `run(setup)` and arms the teardown
// watchdog. `validate_section` checks the service's own config section.
int serviceMain(int argc, char** argv, std::uint8_t role, const char* title,
                const std::function<void(CLI::App&)>& add_options,
                const std::function<int(const ServiceSetup&, const CommonOptions&)>& run, const SectionValidator& validate_section = {});

}  // namespace rmc::services
