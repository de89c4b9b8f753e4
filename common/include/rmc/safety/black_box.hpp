// The black box: the last seconds of state, command and supervisor state in a preallocated ring, written as
// CSV on every protective stop and fault (as libfranka's ControlException log carries the robot states before
// an error). The control loop records one sample per cycle and triggers dumps; nothing on that path
// allocates, locks or touches a file. A trigger fixes the file name at once (so the safety event can name
// it); the dump covers the `pre_s` before the trigger and the stop itself, up to `post_s` after it, and is
// completed when the supervisor leaves STOPPING (or post_s has passed, or complete() is called). The completed
// ring is handed to the writer by swapping it with a second preallocated buffer (O(1)) and written by
// writePending() on another thread (startWriter() runs one), so the loop never waits for the disk. After a
// hand-over the ring starts empty: a stop less than pre_s after the previous dump has the rows since then
// (the earlier ones are in the previous file).
//
// File: <directory>/<prefix>_<step of the trigger>_<REASON>.csv, one row per cycle, oldest first:
//   t, step, safety_state, safety_reason, q.i, qd.i, q_d.i, command.i, tau.i, tau_measured.i, tau_ext.i
// (q_d and command are nan in cycles without them; numbers at full round-trip precision).
#pragma once

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace rmc::safety {

struct BlackBoxConfig {
  std::string directory;            // empty: the black box records nothing and trigger() returns false
  std::string prefix = "blackbox";  // file name prefix, e.g. "blackbox_panda_<session>"
  double period_s = 1e-3;           // control period (sizes the ring)
  double pre_s = 2.0;               // kept before a trigger [s]
  double post_s = 1.0;              // at most this long after it [s]
};

// One cycle, as the supervisor saw it (pointers may be null: nan in the file).
struct BlackBoxSample {
  double t = 0.0;
  std::int64_t step = 0;
  std::uint8_t state = 0;    // supervisor state after the cycle
  std::uint16_t reason = 0;  // SafetySupervisor::stopReason() after the cycle
  const Eigen::VectorXd* q = nullptr;
  const Eigen::VectorXd* qd = nullptr;
  const Eigen::VectorXd* q_d = nullptr;
  const Eigen::VectorXd* command = nullptr;
  const Eigen::VectorXd* tau = nullptr;           // output to the driver
  const Eigen::VectorXd* tau_measured = nullptr;  // applied over the previous period
  const Eigen::VectorXd* tau_ext = nullptr;       // momentum observer
};

class BlackBox {
 public:
  // Throws std::invalid_argument for dof < 1, a period, pre_s or post_s <= 0, or a directory that does not
  // exist and cannot be created (the message names it).
  BlackBox(int dof, BlackBoxConfig config);
  ~BlackBox();  // stops the writer thread; a dump still pending is written first
  BlackBox(const BlackBox&) = delete;
  BlackBox& operator=(const BlackBox&) = delete;

  bool enabled() const { return !config_.directory.empty(); }
  int capacity() const { return capacity_; }

  // Hot path (the control thread). Never allocates.
  void record(const BlackBoxSample& sample);
  // A protective stop or fault at `step`: starts a dump (or joins the one in progress) and writes its file
  // name into `path` (NUL-terminated, truncated to `size`). False when disabled.
  bool trigger(std::int64_t step, std::uint16_t reason, char* path, std::size_t size);
  // Ends the dump in progress now (e.g. the loop is stopping): it is handed to the writer.
  void complete();

  // Off the hot path: writes a completed dump, if there is one. Returns true when a file was written; on an
  // I/O error returns false with the message in `error` (naming the file).
  bool writePending(std::string* error = nullptr);
  // A thread that writes every completed dump (errors are counted and kept in lastError()).
  void startWriter();
  void stopWriter();

  std::int64_t dumpsWritten() const { return dumps_written_.load(); }
  std::int64_t dumpsFailed() const { return dumps_failed_.load(); }
  // Dumps whose trigger found the previous one still being written (their rows are in the next file).
  std::int64_t dumpsDelayed() const { return dumps_delayed_.load(); }
  // The cycles in the ring now (tests).
  int recorded() const { return buffers_[ring_index_].count; }
  std::string lastFile() const;
  std::string lastError() const;

 private:
  struct Buffer {
    std::vector<double> t;
    std::vector<std::int64_t> step;
    std::vector<std::uint8_t> state;
    std::vector<std::uint16_t> reason;
    Eigen::MatrixXd q, qd, q_d, command, tau, tau_measured, tau_ext;  // dof x capacity
    int head = 0, count = 0;  // oldest sample at (head - count) mod capacity
    std::array<char, 512> path{};
  };
  void allocate(Buffer& b) const;
  void handOver();  // the ring becomes the snapshot (O(1) swap), if the writer is idle
  static void copyColumn(Eigen::MatrixXd& m, int column, const Eigen::VectorXd* v);

  BlackBoxConfig config_;
  int dof_ = 0, capacity_ = 0, post_steps_ = 0;
  // Two buffers: the ring the loop records into, and the snapshot the writer writes. A hand-over swaps them
  // (the new ring starts empty: rows of a stop within pre_s of the previous dump are in that dump's file).
  Buffer buffers_[2];
  int ring_index_ = 0;
  std::atomic<int> snapshot_index_{1};
  // Dump in progress (control thread only).
  bool dumping_ = false, completing_ = false;
  std::int64_t trigger_step_ = 0;
  int recorded_since_trigger_ = 0;
  std::array<char, 512> pending_path_{};
  // Hand-over: 0 = snapshot free, 3 = being handed over, 1 = holds a dump to write, 2 = being written.
  std::atomic<int> snapshot_state_{0};
  std::atomic<bool> writer_running_{false};
  std::thread writer_;
  std::atomic<std::int64_t> dumps_written_{0}, dumps_failed_{0}, dumps_delayed_{0};
  mutable std::mutex text_mutex_;  // last_file_, last_error_ (never taken on the hot path)
  std::string last_file_, last_error_;
};

}  // namespace rmc::safety
