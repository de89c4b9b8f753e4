// Test-only access to the Fast DDS backend: puts samples on the wire that the backend itself never writes
// (sequences longer than their IDL bound), to check that readers reject them. No vendor header here: tests
// include this file by relative path and link rmc::transport_all.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "rmc/transport/transport.hpp"

namespace rmc::transport::fastdds_testing {

// A JointState writer of the generated type, without the backend's bound checks. `participant` must be a
// "fastdds" participant (std::invalid_argument otherwise).
class UncheckedJointStateWriter {
 public:
  UncheckedJointStateWriter(Participant& participant, const std::string& topic_name, const QosProfile& qos);
  ~UncheckedJointStateWriter();
  UncheckedJointStateWriter(const UncheckedJointStateWriter&) = delete;
  UncheckedJointStateWriter& operator=(const UncheckedJointStateWriter&) = delete;

  // Writes `message` with its `q` sequence replaced by `q_length` elements (0.5, 1.5, ...), any length.
  bool writeWithQLength(const JointState& message, std::size_t q_length);
  WriterStatus status() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rmc::transport::fastdds_testing
