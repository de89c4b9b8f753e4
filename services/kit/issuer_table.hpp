// Each issuer's parameter request is handled once (a reliable request may be delivered again, e.g. to a reader
// that matched late): the last request id per issuer, in a table of fixed capacity. When it is full the issuer
// heard least recently is forgotten (a participant inventing a new issuer name per request cannot grow the
// service's memory; the forgotten issuer's next request is taken as new, and a repeat of its last request
// would then be handled again). Transport-free, no allocation after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "rmc/transport/messages.hpp"

namespace rmc::services {

template <std::size_t kCapacity = 256>
class IssuerTable {
 public:
  // True when `request_id` is new for `issuer` (then remembered); false for a repeat or an older id.
  bool fresh(const rmc::transport::Name& issuer, std::uint32_t request_id) {
    ++clock_;
    Entry* slot = nullptr;
    for (std::size_t i = 0; i < size_; ++i)
      if (entries_[i].issuer == issuer) {
        slot = &entries_[i];
        break;
      }
    if (slot) {
      slot->used = clock_;
      if (request_id <= slot->last_id) return false;
      slot->last_id = request_id;
      return true;
    }
    if (size_ < kCapacity) {
      slot = &entries_[size_++];
    } else {   // full: forget the least recently heard issuer
      slot = &entries_[0];
      for (std::size_t i = 1; i < size_; ++i)
        if (entries_[i].used < slot->used) slot = &entries_[i];
      ++evicted_;
    }
    slot->issuer = issuer;
    slot->last_id = request_id;
    slot->used = clock_;
    return true;
  }
  std::size_t size() const { return size_; }
  static constexpr std::size_t capacity() { return kCapacity; }
  std::uint64_t evicted() const { return evicted_; }

 private:
  struct Entry {
    rmc::transport::Name issuer;
    std::uint32_t last_id = 0;
    std::uint64_t used = 0;
  };
  std::array<Entry, kCapacity> entries_{};
  std::size_t size_ = 0;
  std::uint64_t clock_ = 0, evicted_ = 0;
};

}  // namespace rmc::services
