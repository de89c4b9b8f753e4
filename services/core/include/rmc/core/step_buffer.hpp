// Samples of one input topic indexed by control step, for "run step k when every input of step k is there".
// Fixed capacity (a ring indexed by step mod N): no allocation; a sample more than N steps old is overwritten.
#pragma once

#include <array>
#include <cstdint>

namespace rmc::core {

template <class Message, std::size_t N = 64>
class StepBuffer {
 public:
  void clear() {
    for (auto& s : present_) s = false;
    newest_step_ = -1;
    have_any_ = false;
  }
  void put(const Message& m) {
    const std::size_t slot = index(m.step);
    samples_[slot] = m;
    steps_[slot] = m.step;
    present_[slot] = true;
    if (!have_any_ || m.step > newest_step_) {
      newest_step_ = m.step;
      newest_slot_ = slot;
    }
    have_any_ = true;
  }
  const Message* find(std::int64_t step) const {
    const std::size_t slot = index(step);
    return present_[slot] && steps_[slot] == step ? &samples_[slot] : nullptr;
  }
  const Message* newest() const { return have_any_ && present_[newest_slot_] ? &samples_[newest_slot_] : nullptr; }
  std::int64_t newestStep() const { return have_any_ ? newest_step_ : -1; }

 private:
  static std::size_t index(std::int64_t step) { return static_cast<std::size_t>((step % N + N) % N); }
  std::array<Message, N> samples_{};
  std::array<std::int64_t, N> steps_{};
  std::array<bool, N> present_{};
  std::int64_t newest_step_ = -1;
  std::size_t newest_slot_ = 0;
  bool have_any_ = false;
};

}  // namespace rmc::core
