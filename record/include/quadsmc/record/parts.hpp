#pragma once
/// A role's part of a run recording (docs/recording.md, "run.mcap of a launch"): each role process
/// of a launch appends what it writes on the data topics, as serialized, to a part file of its
/// own; the launcher merges the parts into run.mcap once the roles are done. The file is a plain
/// append-only stream, cheap enough for the lockstep critical path (a copy into a buffered FILE,
/// no compression, no index): the magic "QSMCPART", the part's rank (int32: its place among the
/// messages of one step), then frames:
///   u8 kind; kind 1 (a stream): u16 id, u16 length, the topic name;
///            kind 2 (a message): u16 stream, u64 log_time [ns], u32 size, the payload;
///            kind 3 (the end): "END", written by Close: the role has written its last sample.
/// Little endian. A process that dies mid-frame leaves a torn last frame: the reader keeps every
/// whole frame before it and says so.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace quadsmc::record {

class PartWriter {
 public:
  PartWriter() = default;
  ~PartWriter();  // closes (flushes) if open
  PartWriter(const PartWriter&) = delete;
  PartWriter& operator=(const PartWriter&) = delete;
  /// Creates/truncates `path`; throws record::Error (mcap.hpp) when it cannot.
  void Open(const std::string& path, std::int32_t rank);
  /// One message on `topic` (the stream is declared on its first message).
  void Append(const char* topic, std::uint64_t log_time, const std::uint8_t* data, std::size_t size);
  /// Writes the end mark, flushes and closes; throws record::Error on an I/O error.
  void Close();
  [[nodiscard]] bool IsOpen() const { return file_ != nullptr; }

 private:
  std::uint16_t StreamOf(const char* topic);
  void Put(const void* data, std::size_t size);
  std::FILE* file_ = nullptr;
  std::string path_;
  std::vector<std::string> streams_;  // id = index
  const char* last_topic_ = nullptr;  // the common case: the same topic as the last message
  std::uint16_t last_id_ = 0;
  std::vector<char> buffer_;
};

/// A part as read back: the messages in the order they were appended.
struct Part {
  std::int32_t rank = 0;
  std::vector<std::string> streams;  // topic names, by stream id
  struct Message {
    std::uint16_t stream = 0;
    std::uint64_t log_time = 0;
    std::size_t offset = 0, size = 0;  // the payload within `bytes`
  };
  std::vector<Message> messages;
  std::vector<std::uint8_t> bytes;  // the whole file
  bool torn = false;                // the file ends inside a frame (its writer died)
  bool complete = false;            // it ends with the end mark (its writer closed it)
};

/// Whether the part at `path` ends with the end mark (cheap: reads its last bytes only).
bool PartComplete(const std::string& path);

/// Reads a part; false with *error ("FILE: what at byte N") when it is not one (a torn last
/// frame is not an error: Part::torn).
bool ReadPart(const std::string& path, Part* out, std::string* error);

}  // namespace quadsmc::record
