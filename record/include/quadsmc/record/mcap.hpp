#pragma once
/// An MCAP writer and reader (https://mcap.dev/spec, major version 0), written for quadsmc from the
/// public specification. Standard library only in this header; zstd stays in the .cpp.
///
/// Writer: Schema and Channel records go straight into the data section when they are added,
/// messages into Chunks (zstd or uncompressed, CRC32 of the uncompressed records), each chunk
/// followed by one Message Index per channel it holds. Close() writes Data End (CRC32 of the
/// data section), the summary (Schemas, Channels, Statistics, Chunk Indexes, each group once),
/// the Summary Offsets and the Footer (summary CRC32).
///
/// Reader: reads a whole file, validates the structure, every CRC and the summary against what
/// the data section holds; any problem comes back as a message and the byte offset of the record
/// or field at fault. It never throws on bad input and allocates at most what the file holds
/// plus the (bounded) uncompressed size of one chunk.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace quadsmc::record {

/// Thrown by Writer on an I/O error or a misuse (unknown channel, closed writer).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Compression { kNone, kZstd };

/// "none" / "zstd"; false for anything else.
bool ParseCompression(const std::string& text, Compression* out);
const char* CompressionName(Compression c);  // the MCAP field value: "" or "zstd"

/// Running CRC-32 (IEEE 802.3, reflected, as MCAP, zlib and PNG use).
class Crc32 {
 public:
  void Update(const void* data, std::size_t size);
  [[nodiscard]] std::uint32_t Value() const { return ~state_; }

 private:
  std::uint32_t state_ = 0xFFFFFFFFu;
};
[[nodiscard]] std::uint32_t Crc32Of(const void* data, std::size_t size);

struct WriterOptions {
  Compression compression = Compression::kZstd;
  std::size_t chunk_size = 1u << 20;  // uncompressed bytes of records before a chunk is closed
  int zstd_level = 1;
  std::string profile;                // Header.profile ("" : none of the well-known ones)
  std::string library = "quadsmc-mcap";
};

class Writer {
 public:
  Writer() = default;
  ~Writer();  // closes (best effort, no throw) if still open
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Creates/truncates `path` and writes the magic and the Header. Throws Error.
  void Open(const std::string& path, const WriterOptions& options = {});
  [[nodiscard]] bool IsOpen() const { return file_ != nullptr; }

  /// Returns the new schema id (1, 2, ...).
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  /// Returns the new channel id (0, 1, ...). schema_id 0: no schema.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata = {});
  /// One message. Times in ns; `sequence` is the publisher's counter on that channel.
  void Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
             std::uint64_t publish_time, const void* data, std::size_t size);

  /// Flushes the last chunk, writes the summary and the footer, closes. Throws Error.
  void Close();

  [[nodiscard]] std::uint64_t MessageCount() const { return message_count_; }
  [[nodiscard]] std::uint64_t BytesWritten() const { return offset_ + out_.size(); }

 private:
  struct ChannelInfo {
    std::uint16_t schema_id = 0;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
    std::uint64_t count = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;  // (log_time, offset in chunk)
  };
  struct SchemaInfo {
    std::string name, encoding, data;
  };
  struct ChunkIndex {
    std::uint64_t start = 0, end = 0, offset = 0, length = 0, index_length = 0;
    std::uint64_t compressed = 0, uncompressed = 0;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
  };

  void FlushChunk();
  void Emit(const std::vector<std::uint8_t>& bytes);  // to the file, through the data CRC
  void Drain();                                      // out_ to the FILE
  void CheckOpen() const;

  std::FILE* file_ = nullptr;
  std::string path_;
  WriterOptions options_;
  std::vector<std::uint8_t> out_;    // pending file bytes
  std::uint64_t offset_ = 0;         // file bytes already drained
  bool in_data_ = true;
  Crc32 data_crc_;
  std::vector<std::uint8_t> chunk_;  // uncompressed records of the open chunk
  std::vector<std::uint8_t> packed_;
  std::vector<std::uint8_t> scratch_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::vector<std::uint16_t> chunk_channels_;  // channels with messages in the open chunk
  std::vector<SchemaInfo> schemas_;            // id = index + 1
  std::vector<ChannelInfo> channels_;          // id = index
  std::vector<ChunkIndex> chunk_indexes_;
  std::uint64_t message_count_ = 0, start_time_ = 0, end_time_ = 0;
  void* zstd_ = nullptr;  // ZSTD_CCtx*
};

// ---- reading ----

struct Schema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct Channel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};
struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct ReadResult {
  bool ok = false;
  std::string error;              // what is wrong ("" when ok)
  std::uint64_t error_offset = 0; // file offset of the record or field at fault
  std::string profile, library;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::map<std::uint16_t, std::uint64_t> counts;  // messages per channel, as read
  std::uint64_t messages = 0, chunks = 0, crcs_checked = 0;
  std::uint64_t start_time = 0, end_time = 0;     // log times, as read
  bool has_summary = false, has_statistics = false;
  Statistics statistics;
  std::vector<std::string> compressions;  // of the chunks, as found ("" none)
};

/// Called for each message in file order; the view's data lives until the call returns.
using MessageCallback = std::function<void(const Channel&, const MessageView&)>;

/// Bounds: a chunk may claim at most this many uncompressed bytes.
constexpr std::uint64_t kMaxChunkUncompressed = 256ull << 20;

ReadResult ReadBuffer(const std::uint8_t* data, std::size_t size,
                      const MessageCallback& on_message = {});
/// Reads the file at `path` (I/O errors come back as a result with error_offset 0).
ReadResult ReadFile(const std::string& path, const MessageCallback& on_message = {});

}  // namespace quadsmc::record
