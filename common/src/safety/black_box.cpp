#include "rmc/safety/black_box.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "rmc/safety/safety_supervisor.hpp"
#include "rmc/transport/messages.hpp"

namespace rmc::safety {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

void appendNumber(std::string& line, double value) {
  if (std::isnan(value)) {
    line += "nan";
    return;
  }
  char buffer[32];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

}  // namespace

BlackBox::BlackBox(int dof, BlackBoxConfig config) : config_(std::move(config)), dof_(dof) {
  if (dof_ < 1) throw std::invalid_argument("black box: the robot has no joint");
  for (const auto& [value, name] : {std::pair{config_.period_s, "period_s"},
                                    std::pair{config_.pre_s, "pre_s"}, std::pair{config_.post_s, "post_s"}}) {
    if (!(std::isfinite(value) && value > 0.0)) {
      throw std::invalid_argument(std::string("black box ") + name + ": expected a finite number > 0, got " +
                                  std::to_string(value));
    }
  }
  if (!enabled()) return;
  std::error_code ec;
  std::filesystem::create_directories(config_.directory, ec);
  if (!std::filesystem::is_directory(config_.directory)) {
    throw std::invalid_argument("black box directory \"" + config_.directory +
                                "\": not a directory and cannot be created" +
                                (ec ? " (" + ec.message() + ")" : std::string()));
  }
  // Whole cycles (1e-9: 0.1 s / 1 ms is 100 cycles, not 101 by rounding).
  post_steps_ = static_cast<int>(std::ceil(config_.post_s / config_.period_s - 1e-9));
  capacity_ = static_cast<int>(std::ceil(config_.pre_s / config_.period_s - 1e-9)) + post_steps_ + 1;
  allocate(buffers_[0]);
  allocate(buffers_[1]);
}

BlackBox::~BlackBox() {
  stopWriter();
  writePending();
  if (dumping_) complete();
  writePending();
}

void BlackBox::allocate(Buffer& b) const {
  const auto c = static_cast<std::size_t>(capacity_);
  b.t.assign(c, 0.0);
  b.step.assign(c, 0);
  b.state.assign(c, 0);
  b.reason.assign(c, 0);
  for (Eigen::MatrixXd* m : {&b.q, &b.qd, &b.q_d, &b.command, &b.tau, &b.tau_measured, &b.tau_ext}) {
    *m = Eigen::MatrixXd::Constant(dof_, capacity_, kNan);
  }
}

void BlackBox::copyColumn(Eigen::MatrixXd& m, int column, const Eigen::VectorXd* v) {
  if (v && v->size() == m.rows()) {
    m.col(column) = *v;
  } else {
    m.col(column).setConstant(kNan);
  }
}

void BlackBox::record(const BlackBoxSample& s) {
  if (!enabled()) return;
  Buffer& b = buffers_[ring_index_];
  const int c = b.head;
  const auto i = static_cast<std::size_t>(c);
  b.t[i] = s.t;
  b.step[i] = s.step;
  b.state[i] = s.state;
  b.reason[i] = s.reason;
  copyColumn(b.q, c, s.q);
  copyColumn(b.qd, c, s.qd);
  copyColumn(b.q_d, c, s.q_d);
  copyColumn(b.command, c, s.command);
  copyColumn(b.tau, c, s.tau);
  copyColumn(b.tau_measured, c, s.tau_measured);
  copyColumn(b.tau_ext, c, s.tau_ext);
  b.head = (b.head + 1) % capacity_;
  if (b.count < capacity_) ++b.count;
  if (!dumping_) return;
  if (s.step > trigger_step_) ++recorded_since_trigger_;
  // The dump ends when the stop is over (not STOPPING any more, at least one cycle after the trigger) or
  // post_s after the trigger.
  if (!completing_ && recorded_since_trigger_ > 0 &&
      (s.state != rmc::transport::supervisor::kStopping || recorded_since_trigger_ >= post_steps_)) {
    completing_ = true;
  }
  if (completing_) handOver();
}

bool BlackBox::trigger(std::int64_t step, std::uint16_t reason, char* path, std::size_t size) {
  if (!enabled()) return false;
  if (!dumping_ || completing_) {
    if (dumping_ && completing_) {
      // The previous dump is complete but not yet handed over (the writer is busy): its rows stay in the ring
      // and go into this dump, under the new name.
      dumps_delayed_.fetch_add(1);
    }
    dumping_ = true;
    completing_ = false;
    trigger_step_ = step;
    recorded_since_trigger_ = 0;
    std::snprintf(pending_path_.data(), pending_path_.size(), "%s/%s_%lld_%s.csv", config_.directory.c_str(),
                  config_.prefix.c_str(), static_cast<long long>(step), reasonName(reason));
  }
  if (path && size) std::snprintf(path, size, "%s", pending_path_.data());
  return true;
}

void BlackBox::complete() {
  if (!dumping_) return;
  completing_ = true;
  handOver();
}

void BlackBox::handOver() {
  int expected = 0;
  if (!snapshot_state_.compare_exchange_strong(expected, 3, std::memory_order_acquire))
    return;  // busy: retry
  Buffer& full = buffers_[ring_index_];
  full.path = pending_path_;
  snapshot_index_.store(ring_index_, std::memory_order_relaxed);
  ring_index_ = 1 - ring_index_;
  buffers_[ring_index_].head = 0;
  buffers_[ring_index_].count = 0;
  dumping_ = false;
  completing_ = false;
  snapshot_state_.store(1, std::memory_order_release);
}

bool BlackBox::writePending(std::string* error) {
  int expected = 1;
  if (!snapshot_state_.compare_exchange_strong(expected, 2, std::memory_order_acquire)) return false;
  const Buffer& s = buffers_[snapshot_index_.load(std::memory_order_relaxed)];
  const std::string path = s.path.data();
  bool ok = true;
  std::string why;
  {
    std::ofstream out(path);
    if (!out) {
      ok = false;
      why = "black box: cannot open \"" + path + "\" for writing";
    } else {
      std::string line = "t,step,safety_state,safety_reason";
      for (const char* name : {"q", "qd", "q_d", "command", "tau", "tau_measured", "tau_ext"}) {
        for (int i = 0; i < dof_; ++i) {
          line += ',';
          line += name;
          line += '.';
          line += std::to_string(i);
        }
      }
      out << line << '\n';
      for (int j = 0; j < s.count; ++j) {
        const int c = ((s.head - s.count + j) % capacity_ + capacity_) % capacity_;
        const auto k = static_cast<std::size_t>(c);
        line.clear();
        appendNumber(line, s.t[k]);
        line += ',';
        line += std::to_string(s.step[k]);
        line += ',';
        line += stateName(s.state[k]);
        line += ',';
        line += reasonName(s.reason[k]);
        for (const Eigen::MatrixXd* m :
             {&s.q, &s.qd, &s.q_d, &s.command, &s.tau, &s.tau_measured, &s.tau_ext}) {
          for (int i = 0; i < dof_; ++i) {
            line += ',';
            appendNumber(line, (*m)(i, c));
          }
        }
        out << line << '\n';
      }
      out.flush();
      if (!out) {
        ok = false;
        why = "black box: error writing \"" + path + "\"";
      }
    }
  }
  {
    const std::lock_guard<std::mutex> lock(text_mutex_);
    if (ok) {
      last_file_ = path;
    } else {
      last_error_ = why;
    }
  }
  (ok ? dumps_written_ : dumps_failed_).fetch_add(1);
  if (!ok && error) *error = why;
  snapshot_state_.store(0, std::memory_order_release);
  return ok;
}

void BlackBox::startWriter() {
  if (!enabled() || writer_running_.exchange(true)) return;
  writer_ = std::thread([this] {
    while (writer_running_.load()) {
      if (!writePending()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
}

void BlackBox::stopWriter() {
  if (!writer_running_.exchange(false)) return;
  if (writer_.joinable()) writer_.join();
}

std::string BlackBox::lastFile() const {
  const std::lock_guard<std::mutex> lock(text_mutex_);
  return last_file_;
}

std::string BlackBox::lastError() const {
  const std::lock_guard<std::mutex> lock(text_mutex_);
  return last_error_;
}

}  // namespace rmc::safety
