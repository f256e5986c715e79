// MCAP writer: see quadsmc/record/mcap.hpp for the layout it writes.
#include <zstd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <string>

#include "bytes.hpp"
#include "quadsmc/record/mcap.hpp"

namespace quadsmc::record {

namespace {

constexpr std::size_t kDrainAt = 1u << 20;

ZSTD_CCtx* Ctx(void* p) { return static_cast<ZSTD_CCtx*>(p); }

}  // namespace

bool ParseCompression(const std::string& text, Compression* out) {
  if (text == "none") {
    *out = Compression::kNone;
  } else if (text == "zstd") {
    *out = Compression::kZstd;
  } else {
    return false;
  }
  return true;
}

const char* CompressionName(Compression c) { return c == Compression::kZstd ? "zstd" : ""; }

Writer::~Writer() {
  if (file_ != nullptr) {
    try {
      Close();
    } catch (const Error&) {
      // destructor: best effort only; Close() reports to callers that call it
    }
  }
  if (file_ != nullptr) std::fclose(file_);
  ZSTD_freeCCtx(Ctx(zstd_));
}

void Writer::CheckOpen() const {
  if (file_ == nullptr) throw Error("mcap writer: not open");
}

void Writer::Open(const std::string& path, const WriterOptions& options) {
  if (file_ != nullptr) throw Error("mcap writer: already open (" + path_ + ")");
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw Error(path + ": cannot create: " + std::strerror(errno));
  path_ = path;
  options_ = options;
  if (options_.compression == Compression::kZstd && zstd_ == nullptr) zstd_ = ZSTD_createCCtx();
  out_.reserve(kDrainAt + (64u << 10));
  chunk_.reserve(options_.chunk_size + (64u << 10));
  std::vector<std::uint8_t> rec;
  Append(&rec, kMagic, sizeof kMagic);
  const std::size_t at = BeginRecord(&rec, kOpHeader);
  PutString(&rec, options_.profile);
  PutString(&rec, options_.library);
  EndRecord(&rec, at);
  Emit(rec);
}

void Writer::Emit(const std::vector<std::uint8_t>& bytes) {
  if (in_data_) data_crc_.Update(bytes.data(), bytes.size());
  out_.insert(out_.end(), bytes.begin(), bytes.end());
  if (out_.size() >= kDrainAt) Drain();
}

void Writer::Drain() {
  if (out_.empty()) return;
  if (std::fwrite(out_.data(), 1, out_.size(), file_) != out_.size()) {
    throw Error(path_ + ": write failed: " + std::strerror(errno));
  }
  offset_ += out_.size();
  out_.clear();
}

std::uint16_t Writer::AddSchema(const std::string& name, const std::string& encoding,
                                const std::string& data) {
  CheckOpen();
  if (schemas_.size() >= 0xFFFEu) throw Error("mcap writer: too many schemas");
  schemas_.push_back({name, encoding, data});
  const auto id = static_cast<std::uint16_t>(schemas_.size());
  std::vector<std::uint8_t> rec;
  PutSchema(&rec, id, name, encoding, data);
  Emit(rec);
  return id;
}

std::uint16_t Writer::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                 const std::string& message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  CheckOpen();
  if (schema_id > schemas_.size()) throw Error("mcap writer: unknown schema id " +
                                               std::to_string(schema_id));
  if (channels_.size() >= 0xFFFFu) throw Error("mcap writer: too many channels");
  const auto id = static_cast<std::uint16_t>(channels_.size());
  ChannelInfo info;
  info.schema_id = schema_id;
  info.topic = topic;
  info.encoding = message_encoding;
  info.metadata = metadata;
  channels_.push_back(std::move(info));
  std::vector<std::uint8_t> rec;
  PutChannel(&rec, id, schema_id, topic, message_encoding, metadata);
  Emit(rec);
  return id;
}

void Writer::Write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                   std::uint64_t publish_time, const void* data, std::size_t size) {
  CheckOpen();
  if (channel_id >= channels_.size()) {
    throw Error("mcap writer: unknown channel id " + std::to_string(channel_id));
  }
  ChannelInfo& ch = channels_[channel_id];
  if (ch.index.empty()) chunk_channels_.push_back(channel_id);
  ch.index.emplace_back(log_time, static_cast<std::uint64_t>(chunk_.size()));
  ++ch.count;
  // <0x05><len u64><channel u16><sequence u32><log_time u64><publish_time u64><data>
  std::uint8_t head[kMessageHeader];
  head[0] = kOpMessage;
  StoreLE(head + 1, static_cast<std::uint64_t>(kMessageHeader - 9 + size));
  StoreLE(head + 9, channel_id);
  StoreLE(head + 11, sequence);
  StoreLE(head + 15, log_time);
  StoreLE(head + 23, publish_time);
  Append(&chunk_, head, sizeof head);
  Append(&chunk_, data, size);
  if (message_count_ == 0 || log_time < start_time_) start_time_ = log_time;
  if (message_count_ == 0 || log_time > end_time_) end_time_ = log_time;
  const bool first_in_chunk = chunk_.size() == sizeof head + size;
  if (first_in_chunk || log_time < chunk_start_) chunk_start_ = log_time;
  if (first_in_chunk || log_time > chunk_end_) chunk_end_ = log_time;
  ++message_count_;
  if (chunk_.size() >= options_.chunk_size) FlushChunk();
}

void Writer::FlushChunk() {
  if (chunk_.empty()) return;
  const std::uint32_t crc = Crc32Of(chunk_.data(), chunk_.size());
  const std::uint8_t* records = chunk_.data();
  std::size_t records_size = chunk_.size();
  if (options_.compression == Compression::kZstd) {
    packed_.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n = ZSTD_compressCCtx(Ctx(zstd_), packed_.data(), packed_.size(),
                                            chunk_.data(), chunk_.size(), options_.zstd_level);
    if (ZSTD_isError(n)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(n));
    records = packed_.data();
    records_size = n;
  }
  ChunkIndex ci;
  ci.start = chunk_start_;
  ci.end = chunk_end_;
  ci.offset = BytesWritten();
  ci.compressed = records_size;
  ci.uncompressed = chunk_.size();
  scratch_.clear();
  const std::size_t at = BeginRecord(&scratch_, kOpChunk);
  PutU64(&scratch_, chunk_start_);
  PutU64(&scratch_, chunk_end_);
  PutU64(&scratch_, chunk_.size());
  PutU32(&scratch_, crc);
  PutString(&scratch_, CompressionName(options_.compression));
  PutU64(&scratch_, records_size);
  // The records themselves go out without a copy into scratch_.
  StoreLE(scratch_.data() + at + 1,
          static_cast<std::uint64_t>(scratch_.size() - at - 9 + records_size));
  data_crc_.Update(scratch_.data(), scratch_.size());
  out_.insert(out_.end(), scratch_.begin(), scratch_.end());
  data_crc_.Update(records, records_size);
  out_.insert(out_.end(), records, records + records_size);
  ci.length = scratch_.size() + records_size;

  const std::uint64_t index_start = BytesWritten();
  std::sort(chunk_channels_.begin(), chunk_channels_.end());
  scratch_.clear();
  for (const std::uint16_t id : chunk_channels_) {
    ChannelInfo& ch = channels_[id];
    ci.index_offsets.emplace_back(id, index_start + scratch_.size());
    const std::size_t rec = BeginRecord(&scratch_, kOpMessageIndex);
    PutU16(&scratch_, id);
    PutU32(&scratch_, static_cast<std::uint32_t>(ch.index.size() * 16));
    for (const auto& [time, off] : ch.index) {
      PutU64(&scratch_, time);
      PutU64(&scratch_, off);
    }
    EndRecord(&scratch_, rec);
    ch.index.clear();
  }
  ci.index_length = scratch_.size();
  Emit(scratch_);
  chunk_indexes_.push_back(std::move(ci));
  chunk_channels_.clear();
  chunk_.clear();
}

void Writer::Close() {
  CheckOpen();
  FlushChunk();
  std::vector<std::uint8_t> rec;
  std::size_t at = BeginRecord(&rec, kOpDataEnd);
  PutU32(&rec, data_crc_.Value());
  EndRecord(&rec, at);
  Emit(rec);
  in_data_ = false;

  // Summary: each group of one opcode, with its Summary Offset.
  const std::uint64_t summary_start = BytesWritten();
  Crc32 summary_crc;
  std::vector<std::array<std::uint64_t, 3>> groups;  // opcode, start, length
  auto group = [&](std::uint8_t opcode, const std::vector<std::uint8_t>& bytes) {
    if (bytes.empty()) return;
    groups.push_back({opcode, BytesWritten(), bytes.size()});
    summary_crc.Update(bytes.data(), bytes.size());
    Emit(bytes);
  };
  rec.clear();
  for (std::size_t i = 0; i < schemas_.size(); ++i) {
    PutSchema(&rec, static_cast<std::uint16_t>(i + 1), schemas_[i].name, schemas_[i].encoding,
              schemas_[i].data);
  }
  group(kOpSchema, rec);
  rec.clear();
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const ChannelInfo& ch = channels_[i];
    PutChannel(&rec, static_cast<std::uint16_t>(i), ch.schema_id, ch.topic, ch.encoding,
               ch.metadata);
  }
  group(kOpChannel, rec);
  rec.clear();
  at = BeginRecord(&rec, kOpStatistics);
  PutU64(&rec, message_count_);
  PutU16(&rec, static_cast<std::uint16_t>(schemas_.size()));
  PutU32(&rec, static_cast<std::uint32_t>(channels_.size()));
  PutU32(&rec, 0);  // attachments
  PutU32(&rec, 0);  // metadata
  PutU32(&rec, static_cast<std::uint32_t>(chunk_indexes_.size()));
  PutU64(&rec, start_time_);
  PutU64(&rec, end_time_);
  PutU32(&rec, static_cast<std::uint32_t>(channels_.size() * 10));
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    PutU16(&rec, static_cast<std::uint16_t>(i));
    PutU64(&rec, channels_[i].count);
  }
  EndRecord(&rec, at);
  group(kOpStatistics, rec);
  rec.clear();
  for (const ChunkIndex& ci : chunk_indexes_) {
    const std::size_t r = BeginRecord(&rec, kOpChunkIndex);
    PutU64(&rec, ci.start);
    PutU64(&rec, ci.end);
    PutU64(&rec, ci.offset);
    PutU64(&rec, ci.length);
    PutU32(&rec, static_cast<std::uint32_t>(ci.index_offsets.size() * 10));
    for (const auto& [id, off] : ci.index_offsets) {
      PutU16(&rec, id);
      PutU64(&rec, off);
    }
    PutU64(&rec, ci.index_length);
    PutString(&rec, CompressionName(options_.compression));
    PutU64(&rec, ci.compressed);
    PutU64(&rec, ci.uncompressed);
    EndRecord(&rec, r);
  }
  group(kOpChunkIndex, rec);

  const std::uint64_t offsets_start = BytesWritten();
  rec.clear();
  for (const auto& g : groups) {
    const std::size_t r = BeginRecord(&rec, kOpSummaryOffset);
    rec.push_back(static_cast<std::uint8_t>(g[0]));
    PutU64(&rec, g[1]);
    PutU64(&rec, g[2]);
    EndRecord(&rec, r);
  }
  summary_crc.Update(rec.data(), rec.size());
  Emit(rec);

  rec.clear();
  at = BeginRecord(&rec, kOpFooter);
  PutU64(&rec, summary_start);
  PutU64(&rec, offsets_start);
  StoreLE(rec.data() + at + 1, std::uint64_t{8 + 8 + 4});  // the CRC covers the length too
  summary_crc.Update(rec.data(), rec.size());
  PutU32(&rec, summary_crc.Value());
  Append(&rec, kMagic, sizeof kMagic);
  Emit(rec);
  Drain();
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) throw Error(path_ + ": close failed: " + std::strerror(errno));
}

}  // namespace quadsmc::record
