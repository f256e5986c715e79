// MCAP reader and validator: see quadsmc/record/mcap.hpp.
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

#include "bytes.hpp"
#include "quadsmc/record/mcap.hpp"

namespace quadsmc::record {

namespace {

struct Bad {
  std::uint64_t offset;
  std::string what;
};

// A bounds-checked view of [begin, end) of a buffer whose byte 0 is at file offset `base`.
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n, std::uint64_t base, const char* what)
      : p_(p), n_(n), base_(base), what_(what) {}
  [[nodiscard]] std::size_t Left() const { return n_ - at_; }
  [[nodiscard]] std::uint64_t Offset() const { return base_ + at_; }
  [[nodiscard]] const std::uint8_t* Here() const { return p_ + at_; }
  void Need(std::size_t k, const char* field) const {
    if (Left() < k) {
      throw Bad{Offset(), std::string(what_) + ": truncated in " + field + " (needs " +
                              std::to_string(k) + " bytes, " + std::to_string(Left()) + " left)"};
    }
  }
  template <typename T>
  T Get(const char* field) {
    Need(sizeof(T), field);
    const T v = LoadLE<T>(p_ + at_);
    at_ += sizeof(T);
    return v;
  }
  std::string String(const char* field) {
    const std::uint32_t len = Get<std::uint32_t>(field);
    Need(len, field);
    std::string s(reinterpret_cast<const char*>(p_ + at_), len);
    at_ += len;
    return s;
  }
  Cursor Sub(std::uint64_t len, const char* field, const char* what) {
    if (len > Left()) {
      throw Bad{Offset(), std::string(what_) + ": " + field + " of " + std::to_string(len) +
                              " bytes runs past its record (" + std::to_string(Left()) + " left)"};
    }
    Cursor c(p_ + at_, static_cast<std::size_t>(len), Offset(), what);
    at_ += static_cast<std::size_t>(len);
    return c;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
  std::uint64_t base_;
  const char* what_;
};

std::string Hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

const char* OpName(std::uint8_t op) {
  switch (op) {
    case 0x01: return "Header";
    case 0x02: return "Footer";
    case 0x03: return "Schema";
    case 0x04: return "Channel";
    case 0x05: return "Message";
    case 0x06: return "Chunk";
    case 0x07: return "Message Index";
    case 0x08: return "Chunk Index";
    case 0x09: return "Attachment";
    case 0x0A: return "Attachment Index";
    case 0x0B: return "Statistics";
    case 0x0C: return "Metadata";
    case 0x0D: return "Metadata Index";
    case 0x0E: return "Summary Offset";
    case 0x0F: return "Data End";
    default: return "record";
  }
}

struct Record {
  std::uint8_t op;
  std::uint64_t offset;  // of the opcode
  Cursor body;
};

// One record at the cursor: opcode, length, body.
Record Next(Cursor* c) {
  const std::uint64_t at = c->Offset();
  const auto op = c->Get<std::uint8_t>("opcode");
  if (op == 0) throw Bad{at, "invalid opcode 0x00"};
  const auto len = c->Get<std::uint64_t>("record length");
  if (len > c->Left()) {
    throw Bad{at, std::string(OpName(op)) + " record of " + std::to_string(len) +
                      " bytes runs past the end (" + std::to_string(c->Left()) + " left)"};
  }
  return {op, at, c->Sub(len, "record", OpName(op))};
}

struct ChunkSeen {
  std::uint64_t length;
  std::uint64_t start, end, uncompressed, compressed;
  std::string compression;
};

class Parser {
 public:
  Parser(const std::uint8_t* data, std::size_t size, const MessageCallback& cb, ReadResult* r)
      : data_(data), size_(size), cb_(cb), r_(*r) {}

  void Run() {
    constexpr std::size_t kMagicSize = sizeof kMagic;
    if (size_ < kMagicSize || std::memcmp(data_, kMagic, kMagicSize) != 0) {
      throw Bad{0, "not an MCAP file (no leading magic \\x89MCAP0\\r\\n)"};
    }
    Cursor file(data_, size_, 0, "file");
    file.Sub(kMagicSize, "magic", "magic");
    Record header = Next(&file);
    if (header.op != kOpHeader) throw Bad{header.offset, "first record is not a Header"};
    r_.profile = header.body.String("Header.profile");
    r_.library = header.body.String("Header.library");

    // Data section up to Data End.
    for (;;) {
      if (file.Left() == 0) throw Bad{file.Offset(), "truncated: the data section has no Data End record"};
      Record rec = Next(&file);
      if (rec.op == kOpDataEnd) {
        const auto crc = rec.body.Get<std::uint32_t>("Data End.data_section_crc");
        if (crc != 0) {
          const std::uint32_t actual = Crc32Of(data_, static_cast<std::size_t>(rec.offset));
          if (actual != crc) {
            throw Bad{rec.offset, "data section CRC mismatch: recorded " + Hex32(crc) +
                                      ", computed " + Hex32(actual)};
          }
          ++r_.crcs_checked;
        }
        break;
      }
      if (rec.op == kOpFooter) throw Bad{rec.offset, "Footer before the Data End record"};
      DataRecord(rec, /*in_chunk=*/false);
    }
    // Summary section, summary offsets, footer.
    const std::uint64_t data_end = file.Offset();
    for (;;) {
      if (file.Left() == 0) throw Bad{file.Offset(), "truncated: no Footer record"};
      Record rec = Next(&file);
      if (rec.op == kOpFooter) {
        Footer(rec, data_end);
        break;
      }
      SummaryRecord(rec);
    }
    if (file.Left() != kMagicSize || std::memcmp(file.Here(), kMagic, kMagicSize) != 0) {
      throw Bad{file.Offset(), file.Left() < kMagicSize ? "truncated: no trailing magic"
                                                        : "no trailing magic after the Footer"};
    }
    CrossCheck();
  }

 private:
  void DataRecord(Record& rec, bool in_chunk) {
    switch (rec.op) {
      case kOpSchema: {
        Schema s;
        s.id = rec.body.Get<std::uint16_t>("Schema.id");
        if (s.id == 0) throw Bad{rec.offset, "Schema with id 0"};
        s.name = rec.body.String("Schema.name");
        s.encoding = rec.body.String("Schema.encoding");
        s.data = rec.body.String("Schema.data");
        Keep(rec.offset, &r_.schemas, s.id, std::move(s), "Schema");
        break;
      }
      case kOpChannel: {
        Channel c = ParseChannel(rec);
        if (c.schema_id != 0 && r_.schemas.count(c.schema_id) == 0) {
          throw Bad{rec.offset, "Channel " + std::to_string(c.id) + " refers to schema " +
                                    std::to_string(c.schema_id) + ", which was not defined before"};
        }
        Keep(rec.offset, &r_.channels, c.id, std::move(c), "Channel");
        break;
      }
      case kOpMessage: Message(rec); break;
      case kOpChunk:
        if (in_chunk) throw Bad{rec.offset, "Chunk inside a Chunk"};
        Chunk(rec);
        break;
      default: break;  // Message Index, Attachment, Metadata, unknown: nothing to check here
    }
  }

  static Channel ParseChannel(Record& rec) {
    Channel c;
    c.id = rec.body.Get<std::uint16_t>("Channel.id");
    c.schema_id = rec.body.Get<std::uint16_t>("Channel.schema_id");
    c.topic = rec.body.String("Channel.topic");
    c.message_encoding = rec.body.String("Channel.message_encoding");
    Cursor map = rec.body.Sub(rec.body.Get<std::uint32_t>("Channel.metadata"), "Channel.metadata",
                              "Channel.metadata");
    while (map.Left() > 0) {
      std::string k = map.String("metadata key");
      c.metadata[k] = map.String("metadata value");
    }
    return c;
  }

  template <typename T>
  static void Keep(std::uint64_t at, std::map<std::uint16_t, T>* into, std::uint16_t id, T v,
                   const char* what) {
    auto it = into->find(id);
    if (it == into->end()) {
      into->emplace(id, std::move(v));
    } else if (!Same(it->second, v)) {
      throw Bad{at, std::string(what) + " " + std::to_string(id) + " redefined differently"};
    }
  }
  static bool Same(const Schema& a, const Schema& b) {
    return a.name == b.name && a.encoding == b.encoding && a.data == b.data;
  }
  static bool Same(const Channel& a, const Channel& b) {
    return a.schema_id == b.schema_id && a.topic == b.topic &&
           a.message_encoding == b.message_encoding && a.metadata == b.metadata;
  }

  void Message(Record& rec) {
    MessageView m;
    m.channel_id = rec.body.Get<std::uint16_t>("Message.channel_id");
    m.sequence = rec.body.Get<std::uint32_t>("Message.sequence");
    m.log_time = rec.body.Get<std::uint64_t>("Message.log_time");
    m.publish_time = rec.body.Get<std::uint64_t>("Message.publish_time");
    m.data = rec.body.Here();
    m.size = rec.body.Left();
    auto ch = r_.channels.find(m.channel_id);
    if (ch == r_.channels.end()) {
      throw Bad{rec.offset, "Message on channel " + std::to_string(m.channel_id) +
                                ", which was not defined before"};
    }
    if (r_.messages == 0 || m.log_time < r_.start_time) r_.start_time = m.log_time;
    if (r_.messages == 0 || m.log_time > r_.end_time) r_.end_time = m.log_time;
    ++r_.messages;
    ++r_.counts[m.channel_id];
    if (cb_) cb_(ch->second, m);
  }

  void Chunk(Record& rec) {
    ChunkSeen seen;
    seen.length = rec.body.Left() + 9;
    seen.start = rec.body.Get<std::uint64_t>("Chunk.message_start_time");
    seen.end = rec.body.Get<std::uint64_t>("Chunk.message_end_time");
    seen.uncompressed = rec.body.Get<std::uint64_t>("Chunk.uncompressed_size");
    const auto crc = rec.body.Get<std::uint32_t>("Chunk.uncompressed_crc");
    seen.compression = rec.body.String("Chunk.compression");
    const auto records_len = rec.body.Get<std::uint64_t>("Chunk.records length");
    const std::uint64_t records_at = rec.body.Offset();
    Cursor packed = rec.body.Sub(records_len, "Chunk.records", "Chunk.records");
    seen.compressed = records_len;
    if (seen.uncompressed > kMaxChunkUncompressed) {
      throw Bad{rec.offset, "Chunk claims " + std::to_string(seen.uncompressed) +
                                " uncompressed bytes (more than this reader's limit of " +
                                std::to_string(kMaxChunkUncompressed) + ")"};
    }
    const std::uint8_t* records = packed.Here();
    if (seen.compression == "zstd") {
      unpacked_.resize(static_cast<std::size_t>(seen.uncompressed));
      const std::size_t n = ZSTD_decompress(unpacked_.data(), unpacked_.size(), packed.Here(),
                                            packed.Left());
      if (ZSTD_isError(n)) {
        throw Bad{records_at, std::string("Chunk: zstd: ") + ZSTD_getErrorName(n)};
      }
      if (n != seen.uncompressed) {
        throw Bad{records_at, "Chunk: decompressed " + std::to_string(n) + " bytes, header says " +
                                  std::to_string(seen.uncompressed)};
      }
      records = unpacked_.data();
    } else if (seen.compression.empty()) {
      if (records_len != seen.uncompressed) {
        throw Bad{records_at, "uncompressed Chunk: records are " + std::to_string(records_len) +
                                  " bytes, uncompressed_size says " +
                                  std::to_string(seen.uncompressed)};
      }
    } else {
      throw Bad{rec.offset, "Chunk compression '" + seen.compression +
                                "' is not supported by this reader (zstd or none)"};
    }
    if (crc != 0) {
      const std::uint32_t actual = Crc32Of(records, static_cast<std::size_t>(seen.uncompressed));
      if (actual != crc) {
        throw Bad{rec.offset, "Chunk CRC mismatch: recorded " + Hex32(crc) + ", computed " +
                                  Hex32(actual)};
      }
      ++r_.crcs_checked;
    }
    // The inner records are reported at the chunk's offset (they are not in the file as such).
    Cursor inner(records, static_cast<std::size_t>(seen.uncompressed), 0, "Chunk records");
    while (inner.Left() > 0) {
      try {
        Record in = Next(&inner);
        DataRecord(in, /*in_chunk=*/true);
      } catch (const Bad& bad) {
        throw Bad{rec.offset, "in the Chunk, at uncompressed offset " + std::to_string(bad.offset) +
                                  ": " + bad.what};
      }
    }
    ++r_.chunks;
    r_.compressions.push_back(seen.compression);
    chunks_.emplace(rec.offset, std::move(seen));
  }

  void SummaryRecord(Record& rec) {
    switch (rec.op) {
      case kOpSchema:
      case kOpChannel: {
        // Must repeat a data-section definition exactly (the indexed readers use these).
        const std::size_t schemas = r_.schemas.size(), channels = r_.channels.size();
        DataRecord(rec, false);
        if (r_.schemas.size() != schemas || r_.channels.size() != channels) {
          throw Bad{rec.offset, std::string("summary ") + OpName(rec.op) +
                                    " that the data section does not define"};
        }
        break;
      }
      case kOpStatistics: {
        if (r_.has_statistics) throw Bad{rec.offset, "more than one Statistics record"};
        Statistics& s = r_.statistics;
        s.message_count = rec.body.Get<std::uint64_t>("Statistics.message_count");
        s.schema_count = rec.body.Get<std::uint16_t>("Statistics.schema_count");
        s.channel_count = rec.body.Get<std::uint32_t>("Statistics.channel_count");
        s.attachment_count = rec.body.Get<std::uint32_t>("Statistics.attachment_count");
        s.metadata_count = rec.body.Get<std::uint32_t>("Statistics.metadata_count");
        s.chunk_count = rec.body.Get<std::uint32_t>("Statistics.chunk_count");
        s.message_start_time = rec.body.Get<std::uint64_t>("Statistics.message_start_time");
        s.message_end_time = rec.body.Get<std::uint64_t>("Statistics.message_end_time");
        Cursor map = rec.body.Sub(rec.body.Get<std::uint32_t>("Statistics.channel_message_counts"),
                                  "Statistics.channel_message_counts", "channel_message_counts");
        while (map.Left() > 0) {
          const auto id = map.Get<std::uint16_t>("channel id");
          s.channel_message_counts[id] = map.Get<std::uint64_t>("count");
        }
        r_.has_statistics = true;
        stats_at_ = rec.offset;
        break;
      }
      case kOpChunkIndex: {
        const auto start = rec.body.Get<std::uint64_t>("Chunk Index.message_start_time");
        const auto end = rec.body.Get<std::uint64_t>("Chunk Index.message_end_time");
        const auto offset = rec.body.Get<std::uint64_t>("Chunk Index.chunk_start_offset");
        const auto length = rec.body.Get<std::uint64_t>("Chunk Index.chunk_length");
        rec.body.Sub(rec.body.Get<std::uint32_t>("Chunk Index.message_index_offsets"),
                     "Chunk Index.message_index_offsets", "message_index_offsets");
        rec.body.Get<std::uint64_t>("Chunk Index.message_index_length");
        const std::string compression = rec.body.String("Chunk Index.compression");
        const auto compressed = rec.body.Get<std::uint64_t>("Chunk Index.compressed_size");
        const auto uncompressed = rec.body.Get<std::uint64_t>("Chunk Index.uncompressed_size");
        auto it = chunks_.find(offset);
        if (it == chunks_.end()) {
          throw Bad{rec.offset, "Chunk Index points to offset " + std::to_string(offset) +
                                    ", where there is no Chunk"};
        }
        const ChunkSeen& c = it->second;
        if (c.length != length || c.start != start || c.end != end ||
            c.compression != compression || c.compressed != compressed ||
            c.uncompressed != uncompressed) {
          throw Bad{rec.offset, "Chunk Index disagrees with the Chunk at offset " +
                                    std::to_string(offset)};
        }
        ++chunk_indexes_;
        break;
      }
      default: break;
    }
    r_.has_summary = true;
  }

  void Footer(Record& rec, std::uint64_t data_end) {
    const auto summary_start = rec.body.Get<std::uint64_t>("Footer.summary_start");
    const auto offsets_start = rec.body.Get<std::uint64_t>("Footer.summary_offset_start");
    const std::uint64_t crc_end = rec.body.Offset();
    const auto crc = rec.body.Get<std::uint32_t>("Footer.summary_crc");
    if (summary_start != 0 && (summary_start != data_end || summary_start > rec.offset)) {
      throw Bad{rec.offset, "Footer.summary_start " + std::to_string(summary_start) +
                                " is not where the summary starts (" + std::to_string(data_end) + ")"};
    }
    if (offsets_start != 0 && (offsets_start < data_end || offsets_start > rec.offset)) {
      throw Bad{rec.offset, "Footer.summary_offset_start " + std::to_string(offsets_start) +
                                " is outside the summary"};
    }
    if (crc != 0 && summary_start != 0) {
      const std::uint32_t actual = Crc32Of(data_ + summary_start,
                                           static_cast<std::size_t>(crc_end - summary_start));
      if (actual != crc) {
        throw Bad{rec.offset, "summary CRC mismatch: recorded " + Hex32(crc) + ", computed " +
                                  Hex32(actual)};
      }
      ++r_.crcs_checked;
    }
  }

  void CrossCheck() {
    if (chunk_indexes_ != 0 && chunk_indexes_ != chunks_.size()) {
      throw Bad{size_, std::to_string(chunks_.size()) + " chunks but " +
                           std::to_string(chunk_indexes_) + " Chunk Index records"};
    }
    if (!r_.has_statistics) return;
    const Statistics& s = r_.statistics;
    auto bad = [&](const std::string& what) { throw Bad{stats_at_, "Statistics: " + what}; };
    if (s.message_count != r_.messages) {
      bad("message_count " + std::to_string(s.message_count) + ", the file holds " +
          std::to_string(r_.messages));
    }
    if (s.chunk_count != r_.chunks) {
      bad("chunk_count " + std::to_string(s.chunk_count) + ", the file holds " +
          std::to_string(r_.chunks));
    }
    if (s.channel_count != r_.channels.size() || s.schema_count != r_.schemas.size()) {
      bad("schema/channel counts disagree with the file");
    }
    if (r_.messages > 0 && (s.message_start_time != r_.start_time || s.message_end_time != r_.end_time)) {
      bad("message time range disagrees with the messages");
    }
    for (const auto& [id, n] : s.channel_message_counts) {
      const auto it = r_.counts.find(id);
      const std::uint64_t actual = it == r_.counts.end() ? 0 : it->second;
      if (actual != n) {
        bad("channel " + std::to_string(id) + " count " + std::to_string(n) + ", the file holds " +
            std::to_string(actual));
      }
    }
  }

  const std::uint8_t* data_;
  std::size_t size_;
  const MessageCallback& cb_;
  ReadResult& r_;
  std::vector<std::uint8_t> unpacked_;
  std::map<std::uint64_t, ChunkSeen> chunks_;  // by file offset
  std::size_t chunk_indexes_ = 0;
  std::uint64_t stats_at_ = 0;
};

}  // namespace

ReadResult ReadBuffer(const std::uint8_t* data, std::size_t size, const MessageCallback& on_message) {
  ReadResult r;
  try {
    Parser(data, size, on_message, &r).Run();
    r.ok = true;
  } catch (const Bad& bad) {
    r.ok = false;
    r.error = bad.what;
    r.error_offset = bad.offset;
  }
  return r;
}

ReadResult ReadFile(const std::string& path, const MessageCallback& on_message) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ReadResult r;
    r.error = path + ": cannot open: " + std::strerror(errno);
    return r;
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    ReadResult r;
    r.error = path + ": read failed";
    return r;
  }
  return ReadBuffer(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), on_message);
}

}  // namespace quadsmc::record
