// MCAP (https://mcap.dev/spec, format version 0): a writer and a reader of the subset rmc uses. The writer
// produces indexed, chunked files (uncompressed chunks, message indexes, chunk indexes, statistics, summary
// offsets, CRCs of the data section, summary and every chunk), which Foxglove, `ros2 bag` (MCAP storage) and the
// `mcap` tools open; tests/mcap checks a recording with @mcap/core, the reference TypeScript reader.
//
// The reader reads any file of the spec's records in order (chunks uncompressed or not at all; compressed chunks
// are refused with the reason), checks every length against the file and every CRC that is present, and never
// reads past its buffer (tests/mcap fuzzes it).
#pragma once

#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace rmc::mcap {

class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding;
  std::vector<std::uint8_t> data;
};
struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;   // ns
  std::span<const std::uint8_t> data;             // valid during the callback only
};

class Writer {
 public:
  // Creates (truncates) `path`; throws McapError naming it if it cannot be written.
  Writer(const std::string& path, const std::string& profile, const std::string& library,
         std::size_t chunk_size = 1 << 20);
  ~Writer();   // close()s; errors are swallowed there: call close() to see them
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  std::uint16_t addSchema(const std::string& name, const std::string& encoding, const std::string& data);
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata);
  void addMetadata(const std::string& name, const std::map<std::string, std::string>& metadata);
  void write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time, const std::uint8_t* data,
             std::size_t size);
  // Writes the last chunk, the summary and the footer; throws McapError on a write error.
  void close();
  std::uint64_t messageCount() const { return message_count_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint64_t message_count_ = 0;
};

struct Summary {
  std::string profile, library;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::map<std::uint16_t, std::uint64_t> message_counts;   // per channel, counted while reading
  std::uint64_t messages = 0, chunks = 0;
  std::uint64_t start_time = 0, end_time = 0;
  bool has_summary = false, has_statistics = false;
  std::uint64_t statistics_message_count = 0;              // from the Statistics record, if any
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
};

// Reads `bytes` (a whole file) in order and calls `on_message` for every message (chunk contents included),
// with the schemas and channels seen so far in `summary`. Throws McapError naming the offset and what was
// wrong.
void read(std::span<const std::uint8_t> bytes, Summary& summary,
          const std::function<void(const Message&, const Summary&)>& on_message = {});
// Reads a file into memory and calls read(); the error names the file.
std::vector<std::uint8_t> readFileBytes(const std::string& path);

}  // namespace rmc::mcap
