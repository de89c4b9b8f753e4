#include "rmc/mcap/mcap.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

namespace rmc::mcap {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
enum Op : std::uint8_t {
  kHeader = 0x01, kFooter = 0x02, kSchema = 0x03, kChannel = 0x04, kMessage = 0x05, kChunk = 0x06,
  kMessageIndex = 0x07, kChunkIndex = 0x08, kAttachment = 0x09, kAttachmentIndex = 0x0A, kStatistics = 0x0B,
  kMetadata = 0x0C, kMetadataIndex = 0x0D, kSummaryOffset = 0x0E, kDataEnd = 0x0F
};

const std::array<std::uint32_t, 256>& crcTable() {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

// Little-endian record builder.
struct Bytes {
  std::vector<std::uint8_t> b;
  void u8(std::uint8_t v) { b.push_back(v); }
  template <class T>
  void le(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) b.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
  }
  void str(const std::string& s) {
    le<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
  }
  void raw(const std::uint8_t* p, std::size_t n) { b.insert(b.end(), p, p + n); }
  void stringMap(const std::map<std::string, std::string>& m) {
    Bytes inner;
    for (const auto& [k, v] : m) {
      inner.str(k);
      inner.str(v);
    }
    le<std::uint32_t>(static_cast<std::uint32_t>(inner.b.size()));
    raw(inner.b.data(), inner.b.size());
  }
};

void record(Bytes& out, std::uint8_t op, const Bytes& content) {
  out.u8(op);
  out.le<std::uint64_t>(content.b.size());
  out.raw(content.b.data(), content.b.size());
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  const auto& t = crcTable();
  crc = ~crc;
  for (std::uint8_t byte : bytes) crc = t[(crc ^ byte) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

// ---- writer ---------------------------------------------------------------------------------------------
struct Writer::Impl {
  std::string path;
  std::ofstream file;
  std::uint64_t offset = 0;        // bytes written to the file
  std::uint32_t data_crc = 0;      // of everything written before DataEnd
  std::size_t chunk_size = 0;
  bool closed = false;

  std::vector<Bytes> schema_records, channel_records;   // for the summary
  std::vector<Bytes> chunk_indexes;
  std::map<std::uint16_t, std::uint64_t> channel_counts;
  std::vector<std::pair<std::string, std::map<std::string, std::string>>> metadata;
  std::uint16_t next_schema = 1, next_channel = 1;
  std::uint64_t start_time = std::numeric_limits<std::uint64_t>::max(), end_time = 0;
  std::uint64_t chunk_count = 0, message_count = 0;

  // The open chunk.
  Bytes chunk;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index;   // channel -> (time, offset)
  std::uint64_t chunk_start = std::numeric_limits<std::uint64_t>::max(), chunk_end = 0;
  std::map<std::uint16_t, std::uint32_t> sequence;

  void put(const std::vector<std::uint8_t>& bytes, bool data_section = true) {
    file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!file) throw McapError(path + ": write failed (disk full or not writable)");
    if (data_section) data_crc = crc32(bytes, data_crc);
    offset += bytes.size();
  }

  void flushChunk() {
    if (chunk.b.empty()) return;
    Bytes content;
    const bool has_messages = chunk_end != 0 || chunk_start != std::numeric_limits<std::uint64_t>::max();
    content.le<std::uint64_t>(has_messages ? chunk_start : 0);
    content.le<std::uint64_t>(has_messages ? chunk_end : 0);
    content.le<std::uint64_t>(chunk.b.size());
    content.le<std::uint32_t>(crc32(chunk.b));
    content.str("");   // no compression
    content.le<std::uint64_t>(chunk.b.size());
    content.raw(chunk.b.data(), chunk.b.size());
    Bytes chunk_record;
    record(chunk_record, kChunk, content);
    const std::uint64_t chunk_offset = offset;
    put(chunk_record.b);
    const std::uint64_t index_start = offset;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    Bytes indexes;
    for (const auto& [channel, entries] : chunk_index) {
      Bytes c;
      c.le<std::uint16_t>(channel);
      c.le<std::uint32_t>(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [time, at] : entries) {
        c.le<std::uint64_t>(time);
        c.le<std::uint64_t>(at);
      }
      index_offsets[channel] = index_start + indexes.b.size();
      record(indexes, kMessageIndex, c);
    }
    put(indexes.b);
    Bytes ci;
    ci.le<std::uint64_t>(has_messages ? chunk_start : 0);
    ci.le<std::uint64_t>(has_messages ? chunk_end : 0);
    ci.le<std::uint64_t>(chunk_offset);
    ci.le<std::uint64_t>(chunk_record.b.size());
    ci.le<std::uint32_t>(static_cast<std::uint32_t>(index_offsets.size() * 10));
    for (const auto& [channel, at] : index_offsets) {
      ci.le<std::uint16_t>(channel);
      ci.le<std::uint64_t>(at);
    }
    ci.le<std::uint64_t>(indexes.b.size());
    ci.str("");
    ci.le<std::uint64_t>(chunk.b.size());   // compressed size = uncompressed (no compression)
    ci.le<std::uint64_t>(chunk.b.size());
    chunk_indexes.push_back(ci);
    ++chunk_count;
    chunk.b.clear();
    chunk_index.clear();
    chunk_start = std::numeric_limits<std::uint64_t>::max();
    chunk_end = 0;
  }
};

Writer::Writer(const std::string& path, const std::string& profile, const std::string& library, std::size_t chunk_size)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->chunk_size = chunk_size;
  impl_->file.open(path, std::ios::binary | std::ios::trunc);
  if (!impl_->file) throw McapError(path + ": cannot create the file (does its directory exist and is it writable?)");
  Bytes start;
  start.raw(kMagic, 8);
  Bytes header;
  header.str(profile);
  header.str(library);
  record(start, kHeader, header);
  impl_->put(start.b);
}

Writer::~Writer() {
  try {
    close();
  } catch (...) {
  }
}

std::uint16_t Writer::addSchema(const std::string& name, const std::string& encoding, const std::string& data) {
  Impl& s = *impl_;
  const std::uint16_t id = s.next_schema++;
  Bytes c;
  c.le<std::uint16_t>(id);
  c.str(name);
  c.str(encoding);
  c.str(data);   // bytes with a uint32 length prefix, as a string
  Bytes r;
  record(r, kSchema, c);
  s.schema_records.push_back(r);
  s.chunk.raw(r.b.data(), r.b.size());
  return id;
}

std::uint16_t Writer::addChannel(std::uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  Impl& s = *impl_;
  const std::uint16_t id = s.next_channel++;
  Bytes c;
  c.le<std::uint16_t>(id);
  c.le<std::uint16_t>(schema_id);
  c.str(topic);
  c.str(message_encoding);
  c.stringMap(metadata);
  Bytes r;
  record(r, kChannel, c);
  s.channel_records.push_back(r);
  s.chunk.raw(r.b.data(), r.b.size());
  s.channel_counts[id] = 0;
  return id;
}

void Writer::addMetadata(const std::string& name, const std::map<std::string, std::string>& metadata) {
  impl_->metadata.emplace_back(name, metadata);
}

void Writer::write(std::uint16_t channel_id, std::uint64_t log_time, std::uint64_t publish_time,
                   const std::uint8_t* data, std::size_t size) {
  Impl& s = *impl_;
  if (s.closed) throw McapError(s.path + ": write after close");
  const std::uint64_t at = s.chunk.b.size();
  s.chunk.u8(kMessage);
  s.chunk.le<std::uint64_t>(2 + 4 + 8 + 8 + size);
  s.chunk.le<std::uint16_t>(channel_id);
  s.chunk.le<std::uint32_t>(s.sequence[channel_id]++);
  s.chunk.le<std::uint64_t>(log_time);
  s.chunk.le<std::uint64_t>(publish_time);
  s.chunk.raw(data, size);
  s.chunk_index[channel_id].emplace_back(log_time, at);
  s.chunk_start = std::min(s.chunk_start, log_time);
  s.chunk_end = std::max(s.chunk_end, log_time);
  s.start_time = std::min(s.start_time, log_time);
  s.end_time = std::max(s.end_time, log_time);
  ++s.channel_counts[channel_id];
  ++s.message_count;
  ++message_count_;
  if (s.chunk.b.size() >= s.chunk_size) s.flushChunk();
}

void Writer::close() {
  Impl& s = *impl_;
  if (s.closed) return;
  s.closed = true;
  s.flushChunk();
  for (const auto& [name, map] : s.metadata) {
    Bytes c;
    c.str(name);
    c.stringMap(map);
    Bytes r;
    record(r, kMetadata, c);
    s.put(r.b);
  }
  Bytes data_end_content;
  data_end_content.le<std::uint32_t>(s.data_crc);
  Bytes data_end;
  record(data_end, kDataEnd, data_end_content);
  s.put(data_end.b, false);

  // Summary: schemas, channels, statistics, chunk indexes; then the summary offsets of each group.
  const std::uint64_t summary_start = s.offset;
  Bytes summary;
  std::vector<std::array<std::uint64_t, 3>> groups;   // opcode, start, length
  auto group = [&](std::uint8_t op, const std::vector<Bytes>& records) {
    if (records.empty()) return;
    const std::uint64_t start = summary_start + summary.b.size();
    for (const Bytes& r : records) summary.raw(r.b.data(), r.b.size());
    groups.push_back({op, start, summary_start + summary.b.size() - start});
  };
  group(kSchema, s.schema_records);
  group(kChannel, s.channel_records);
  Bytes stats;
  stats.le<std::uint64_t>(s.message_count);
  stats.le<std::uint16_t>(static_cast<std::uint16_t>(s.schema_records.size()));
  stats.le<std::uint32_t>(static_cast<std::uint32_t>(s.channel_records.size()));
  stats.le<std::uint32_t>(0);   // attachments
  stats.le<std::uint32_t>(static_cast<std::uint32_t>(s.metadata.size()));
  stats.le<std::uint32_t>(static_cast<std::uint32_t>(s.chunk_count));
  stats.le<std::uint64_t>(s.message_count ? s.start_time : 0);
  stats.le<std::uint64_t>(s.message_count ? s.end_time : 0);
  stats.le<std::uint32_t>(static_cast<std::uint32_t>(s.channel_counts.size() * 10));
  for (const auto& [channel, count] : s.channel_counts) {
    stats.le<std::uint16_t>(channel);
    stats.le<std::uint64_t>(count);
  }
  Bytes stats_record;
  record(stats_record, kStatistics, stats);
  group(kStatistics, {stats_record});
  std::vector<Bytes> chunk_index_records;
  for (const Bytes& ci : s.chunk_indexes) {
    Bytes r;
    record(r, kChunkIndex, ci);
    chunk_index_records.push_back(r);
  }
  group(kChunkIndex, chunk_index_records);
  const std::uint64_t summary_offset_start = summary_start + summary.b.size();
  for (const auto& g : groups) {
    Bytes c;
    c.u8(static_cast<std::uint8_t>(g[0]));
    c.le<std::uint64_t>(g[1]);
    c.le<std::uint64_t>(g[2]);
    record(summary, kSummaryOffset, c);
  }
  // Footer: the summary CRC covers the summary through the footer's summary_offset_start field.
  Bytes footer_head;
  footer_head.u8(kFooter);
  footer_head.le<std::uint64_t>(8 + 8 + 4);
  footer_head.le<std::uint64_t>(summary_start);
  footer_head.le<std::uint64_t>(summary_offset_start);
  std::uint32_t summary_crc = crc32(summary.b);
  summary_crc = crc32(footer_head.b, summary_crc);
  s.put(summary.b, false);
  footer_head.le<std::uint32_t>(summary_crc);
  footer_head.raw(kMagic, 8);
  s.put(footer_head.b, false);
  s.file.flush();
  if (!s.file) throw McapError(s.path + ": write failed");
  s.file.close();
}

// ---- reader ---------------------------------------------------------------------------------------------
namespace {

class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> bytes, std::uint64_t base) : bytes_(bytes), base_(base) {}
  std::size_t left() const { return bytes_.size() - at_; }
  std::uint64_t offset() const { return base_ + at_; }
  [[noreturn]] void fail(const std::string& what) const {
    throw McapError("offset " + std::to_string(offset()) + ": " + what);
  }
  void need(std::size_t n, const char* what) const {
    if (left() < n) fail(std::string("truncated ") + what + ": needs " + std::to_string(n) + " bytes, " +
                         std::to_string(left()) + " left");
  }
  template <class T>
  T le(const char* what) {
    need(sizeof(T), what);
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<std::uint64_t>(bytes_[at_ + i]) << (8 * i);
    at_ += sizeof(T);
    return static_cast<T>(v);
  }
  std::span<const std::uint8_t> take(std::uint64_t n, const char* what) {
    if (n > left()) fail(std::string(what) + " of " + std::to_string(n) + " bytes exceeds the " +
                         std::to_string(left()) + " bytes left");
    auto s = bytes_.subspan(at_, static_cast<std::size_t>(n));
    at_ += static_cast<std::size_t>(n);
    return s;
  }
  std::string str(const char* what) {
    const auto n = le<std::uint32_t>(what);
    auto s = take(n, what);
    return std::string(s.begin(), s.end());
  }
  std::map<std::string, std::string> stringMap(const char* what) {
    const auto n = le<std::uint32_t>(what);
    Cursor inner(take(n, what), offset() - n);
    std::map<std::string, std::string> m;
    while (inner.left() > 0) {
      std::string k = inner.str(what);
      m[k] = inner.str(what);
    }
    return m;
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::uint64_t base_;
  std::size_t at_ = 0;
};

void readRecords(Cursor& c, Summary& summary, const std::function<void(const Message&, const Summary&)>& on_message,
                 bool in_chunk, bool& data_end_seen, bool& footer_seen, std::uint32_t* data_crc_expected,
                 std::uint64_t* data_end_offset) {
  while (c.left() > 0) {
    if (!in_chunk && c.left() == 8) return;   // the closing magic
    const std::uint64_t record_offset = c.offset();
    const auto op = c.le<std::uint8_t>("record opcode");
    const auto length = c.le<std::uint64_t>("record length");
    Cursor r(c.take(length, "record"), c.offset() - length);
    switch (op) {
      case kHeader:
        summary.profile = r.str("header profile");
        summary.library = r.str("header library");
        break;
      case kSchema: {
        Schema s;
        s.id = r.le<std::uint16_t>("schema id");
        s.name = r.str("schema name");
        s.encoding = r.str("schema encoding");
        const auto n = r.le<std::uint32_t>("schema data");
        auto d = r.take(n, "schema data");
        s.data.assign(d.begin(), d.end());
        if (s.id == 0) r.fail("schema id 0 is reserved");
        summary.schemas[s.id] = std::move(s);
        break;
      }
      case kChannel: {
        Channel ch;
        ch.id = r.le<std::uint16_t>("channel id");
        ch.schema_id = r.le<std::uint16_t>("channel schema id");
        ch.topic = r.str("channel topic");
        ch.message_encoding = r.str("channel message encoding");
        ch.metadata = r.stringMap("channel metadata");
        summary.channels[ch.id] = std::move(ch);
        break;
      }
      case kMessage: {
        Message m;
        m.channel_id = r.le<std::uint16_t>("message channel id");
        m.sequence = r.le<std::uint32_t>("message sequence");
        m.log_time = r.le<std::uint64_t>("message log time");
        m.publish_time = r.le<std::uint64_t>("message publish time");
        m.data = r.take(r.left(), "message data");
        if (!summary.channels.count(m.channel_id))
          r.fail("message on channel " + std::to_string(m.channel_id) + " before its channel record");
        if (summary.messages == 0 || m.log_time < summary.start_time) summary.start_time = m.log_time;
        summary.end_time = std::max(summary.end_time, m.log_time);
        ++summary.messages;
        ++summary.message_counts[m.channel_id];
        if (on_message) on_message(m, summary);
        break;
      }
      case kChunk: {
        if (in_chunk) r.fail("chunk inside a chunk");
        r.le<std::uint64_t>("chunk start time");
        r.le<std::uint64_t>("chunk end time");
        const auto uncompressed_size = r.le<std::uint64_t>("chunk uncompressed size");
        const auto crc = r.le<std::uint32_t>("chunk crc");
        const std::string compression = r.str("chunk compression");
        const auto n = r.le<std::uint64_t>("chunk records");
        const std::uint64_t records_offset = r.offset();
        auto records = r.take(n, "chunk records");
        if (!compression.empty())
          r.fail("chunk compressed with \"" + compression + "\": rmc reads uncompressed chunks only (write with "
                 "`mcap convert --compression none` first)");
        if (records.size() != uncompressed_size) r.fail("chunk size differs from its uncompressed size");
        if (crc != 0 && crc32(records) != crc) r.fail("chunk CRC mismatch: the file is corrupt");
        Cursor inner(records, records_offset);
        bool unused_a = false, unused_b = false;
        readRecords(inner, summary, on_message, true, unused_a, unused_b, nullptr, nullptr);
        ++summary.chunks;
        break;
      }
      case kDataEnd:
        if (in_chunk) r.fail("data end inside a chunk");
        if (data_crc_expected) *data_crc_expected = r.le<std::uint32_t>("data end crc");
        if (data_end_offset) *data_end_offset = record_offset;
        data_end_seen = true;
        summary.has_summary = false;
        break;
      case kFooter:
        if (in_chunk) r.fail("footer inside a chunk");
        footer_seen = true;
        break;
      case kStatistics:
        summary.has_statistics = true;
        summary.statistics_message_count = r.le<std::uint64_t>("statistics message count");
        break;
      case kMetadata: {
        std::string name = r.str("metadata name");
        summary.metadata.emplace_back(name, r.stringMap("metadata"));
        break;
      }
      case kMessageIndex: case kChunkIndex: case kAttachment: case kAttachmentIndex: case kMetadataIndex:
      case kSummaryOffset:
        break;   // indexes: this reader reads in order
      default:
        break;   // the spec says: skip unknown records
    }
    if (data_end_seen && !in_chunk && op != kDataEnd) summary.has_summary = true;
    if (footer_seen) return;
  }
}

}  // namespace

void read(std::span<const std::uint8_t> bytes, Summary& summary,
          const std::function<void(const Message&, const Summary&)>& on_message) {
  summary = Summary{};
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kMagic, 8) != 0)
    throw McapError("offset 0: not an MCAP file (the magic bytes 0x89 MCAP0 \\r\\n are missing)");
  Cursor c(bytes.subspan(8), 8);
  bool data_end = false, footer = false;
  std::uint32_t expected_crc = 0;
  std::uint64_t data_end_offset = 0;
  readRecords(c, summary, on_message, false, data_end, footer, &expected_crc, &data_end_offset);
  if (!footer) throw McapError("offset " + std::to_string(bytes.size()) + ": no footer: the file is truncated "
                               "(was the recording stopped with kill -9?)");
  if (bytes.size() < 8 || std::memcmp(bytes.data() + bytes.size() - 8, kMagic, 8) != 0)
    throw McapError("offset " + std::to_string(bytes.size() - 8) + ": the closing magic bytes are missing");
  if (data_end && expected_crc != 0 && crc32(bytes.first(static_cast<std::size_t>(data_end_offset))) != expected_crc)
    throw McapError("data section CRC mismatch: the file is corrupt");
}

std::vector<std::uint8_t> readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw McapError(path + ": cannot open the file");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return bytes;
}

}  // namespace rmc::mcap
