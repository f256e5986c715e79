#include "quadsmc/record/parts.hpp"

#include <cerrno>
#include <cstring>

#include "quadsmc/record/mcap.hpp"

namespace quadsmc::record {
namespace {

constexpr char kMagic[8] = {'Q', 'S', 'M', 'C', 'P', 'A', 'R', 'T'};
constexpr std::uint8_t kStream = 1;
constexpr std::uint8_t kMessage = 2;
constexpr std::uint8_t kEnd[4] = {3, 'E', 'N', 'D'};

template <class T>
void PutLe(T v, std::uint8_t* out) {
  for (std::size_t i = 0; i < sizeof(T); ++i) out[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
template <class T>
T GetLe(const std::uint8_t* in) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | (static_cast<T>(in[i]) << (8 * i)));
  return v;
}

}  // namespace

PartWriter::~PartWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void PartWriter::Open(const std::string& path, std::int32_t rank) {
  if (file_ != nullptr) throw Error("part " + path_ + " is already open");
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) throw Error(path + ": " + std::strerror(errno));
  path_ = path;
  buffer_.resize(64u << 10);  // one write(2) per 64 KiB: the critical path only copies
  std::setvbuf(file_, buffer_.data(), _IOFBF, buffer_.size());
  Put(kMagic, sizeof kMagic);
  std::uint8_t r[4];
  PutLe(static_cast<std::uint32_t>(rank), r);
  Put(r, sizeof r);
  // The header on disk at once: a process killed before its first flush leaves a part that
  // reads as an empty one of its rank, not as a file of another kind.
  if (std::fflush(file_) != 0) throw Error(path + ": " + std::strerror(errno));
}

std::uint16_t PartWriter::StreamOf(const char* topic) {
  if (topic == last_topic_) return last_id_;
  std::uint16_t id = 0;
  while (id < streams_.size() && streams_[id] != topic) ++id;
  if (id == streams_.size()) {
    const std::size_t n = std::strlen(topic);
    if (n > 0xFFFF || streams_.size() >= 0xFFFF) throw Error(path_ + ": too many or too long topics");
    streams_.emplace_back(topic);
    std::uint8_t head[5];
    head[0] = kStream;
    PutLe(id, head + 1);
    PutLe(static_cast<std::uint16_t>(n), head + 3);
    Put(head, sizeof head);
    Put(topic, n);
  }
  last_topic_ = topic;
  last_id_ = id;
  return id;
}

void PartWriter::Append(const char* topic, std::uint64_t log_time, const std::uint8_t* data,
                        std::size_t size) {
  if (file_ == nullptr) throw Error("part is not open");
  if (size > 0xFFFFFFFFu) throw Error(path_ + ": message too large");
  const std::uint16_t id = StreamOf(topic);
  std::uint8_t head[15];
  head[0] = kMessage;
  PutLe(id, head + 1);
  PutLe(log_time, head + 3);
  PutLe(static_cast<std::uint32_t>(size), head + 11);
  Put(head, sizeof head);
  Put(data, size);
}

void PartWriter::Put(const void* data, std::size_t size) {
  if (size > 0 && std::fwrite(data, 1, size, file_) != size) {
    throw Error(path_ + ": " + std::strerror(errno));
  }
}

void PartWriter::Close() {
  if (file_ == nullptr) return;
  Put(kEnd, sizeof kEnd);
  const bool ok = std::fflush(file_) == 0;
  const int err = errno;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) throw Error(path_ + ": " + std::strerror(err));
}

bool PartComplete(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return false;
  std::uint8_t tail[sizeof kEnd] = {};
  const bool ok = std::fseek(f, -static_cast<long>(sizeof kEnd), SEEK_END) == 0 &&
                  std::fread(tail, 1, sizeof tail, f) == sizeof tail &&
                  std::memcmp(tail, kEnd, sizeof kEnd) == 0;
  std::fclose(f);
  return ok;
}

bool ReadPart(const std::string& path, Part* out, std::string* error) {
  *out = Part{};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    *error = path + ": cannot open (" + std::strerror(errno) + ")";
    return false;
  }
  std::size_t got = 0;
  out->bytes.resize(1u << 20);
  while (true) {
    got += std::fread(out->bytes.data() + got, 1, out->bytes.size() - got, f);
    if (got < out->bytes.size()) break;
    out->bytes.resize(out->bytes.size() * 2);
  }
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  out->bytes.resize(got);
  if (failed) {
    *error = path + ": read error";
    return false;
  }
  const std::vector<std::uint8_t>& b = out->bytes;
  const std::size_t n = b.size();
  if (n < sizeof kMagic + 4 || std::memcmp(b.data(), kMagic, sizeof kMagic) != 0) {
    *error = path + ": not a quadsmc run part (no QSMCPART magic at byte 0)";
    return false;
  }
  out->rank = static_cast<std::int32_t>(GetLe<std::uint32_t>(b.data() + 8));
  std::size_t at = 12;
  while (at < n) {
    const std::uint8_t kind = b[at];
    if (kind == kStream) {
      if (at + 5 > n || at + 5 + GetLe<std::uint16_t>(&b[at + 3]) > n) break;  // torn
      const std::uint16_t id = GetLe<std::uint16_t>(&b[at + 1]);
      const std::uint16_t len = GetLe<std::uint16_t>(&b[at + 3]);
      if (id != out->streams.size()) {
        *error = path + ": stream " + std::to_string(id) + " declared out of order at byte " +
                 std::to_string(at);
        return false;
      }
      out->streams.emplace_back(reinterpret_cast<const char*>(&b[at + 5]), len);
      at += 5 + len;
    } else if (kind == kMessage) {
      if (at + 15 > n) break;
      const std::uint32_t size = GetLe<std::uint32_t>(&b[at + 11]);
      if (at + 15 + size > n) break;
      Part::Message m;
      m.stream = GetLe<std::uint16_t>(&b[at + 1]);
      m.log_time = GetLe<std::uint64_t>(&b[at + 3]);
      m.offset = at + 15;
      m.size = size;
      if (m.stream >= out->streams.size()) {
        *error = path + ": message of undeclared stream " + std::to_string(m.stream) + " at byte " +
                 std::to_string(at);
        return false;
      }
      out->messages.push_back(m);
      at += 15 + size;
    } else if (kind == kEnd[0]) {
      if (at + sizeof kEnd > n) break;
      if (std::memcmp(&b[at], kEnd, sizeof kEnd) != 0 || at + sizeof kEnd != n) {
        *error = path + ": a bad end mark at byte " + std::to_string(at);
        return false;
      }
      out->complete = true;
      at = n;
    } else {
      *error = path + ": unknown frame kind " + std::to_string(kind) + " at byte " + std::to_string(at);
      return false;
    }
  }
  out->torn = at < n;
  return true;
}

}  // namespace quadsmc::record
