// The MCAP writer and reader (record/): round trips, the indexes and statistics, and that every
// corruption or truncation of a file is reported with an offset instead of being read.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <tuple>
#include <vector>

#include "quadsmc/record/mcap.hpp"

namespace quadsmc::record {
namespace {

namespace fs = std::filesystem;

std::vector<std::uint8_t> Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("quadsmc_mcap_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

struct Sent {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  std::vector<std::uint8_t> data;
};

// Three channels, messages of 1..300 bytes whose content depends on (channel, sequence).
std::vector<Sent> Traffic(int n) {
  std::vector<Sent> out;
  for (int i = 0; i < n; ++i) {
    Sent s;
    s.channel = static_cast<std::uint16_t>(i % 3);
    s.sequence = static_cast<std::uint32_t>(i / 3);
    s.log_time = 1000000ull * static_cast<std::uint64_t>(i);
    s.publish_time = s.log_time - 17;
    s.data.resize(1 + static_cast<std::size_t>((i * 37) % 300));
    for (std::size_t b = 0; b < s.data.size(); ++b) {
      s.data[b] = static_cast<std::uint8_t>(b * 7 + s.sequence * 13 + s.channel);
    }
    out.push_back(std::move(s));
  }
  return out;
}

void WriteFile(const fs::path& path, const std::vector<Sent>& msgs, Compression c,
               std::size_t chunk_size) {
  Writer w;
  WriterOptions o;
  o.compression = c;
  o.chunk_size = chunk_size;
  w.Open(path.string(), o);
  const std::uint16_t schema = w.AddSchema("test::A", "omgidl", "module test { struct A { long x; }; };");
  EXPECT_EQ(schema, 1);
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_EQ(w.AddChannel(ch == 2 ? 0 : schema, "topic" + std::to_string(ch), "cdr",
                           {{"k", "v" + std::to_string(ch)}}),
              ch);
  }
  for (const Sent& s : msgs) {
    w.Write(s.channel, s.sequence, s.log_time, s.publish_time, s.data.data(), s.data.size());
  }
  EXPECT_EQ(w.MessageCount(), msgs.size());
  w.Close();
}

class RoundTrip : public ::testing::TestWithParam<std::tuple<Compression, std::size_t>> {};

TEST_P(RoundTrip, EveryMessageComesBackInOrderWithItsFieldsAndTheSummaryAgrees) {
  const auto [compression, chunk_size] = GetParam();
  const std::vector<Sent> sent = Traffic(2000);
  const fs::path path = TempPath("roundtrip.mcap");
  WriteFile(path, sent, compression, chunk_size);

  std::size_t i = 0;
  bool same = true;
  const ReadResult r = ReadFile(path.string(), [&](const Channel& ch, const MessageView& m) {
    ASSERT_LT(i, sent.size());
    const Sent& s = sent[i++];
    same = same && ch.id == s.channel && m.channel_id == s.channel && m.sequence == s.sequence &&
           m.log_time == s.log_time && m.publish_time == s.publish_time &&
           std::vector<std::uint8_t>(m.data, m.data + m.size) == s.data;
  });
  ASSERT_TRUE(r.ok) << r.error << " at offset " << r.error_offset;
  EXPECT_EQ(i, sent.size());
  EXPECT_TRUE(same);
  EXPECT_EQ(r.messages, sent.size());
  ASSERT_TRUE(r.has_statistics);
  EXPECT_EQ(r.statistics.message_count, sent.size());
  EXPECT_EQ(r.statistics.chunk_count, r.chunks);
  EXPECT_EQ(r.statistics.channel_message_counts.at(0), 667u);
  EXPECT_EQ(r.statistics.channel_message_counts.at(2), 666u);
  EXPECT_EQ(r.statistics.message_start_time, sent.front().log_time);
  EXPECT_EQ(r.statistics.message_end_time, sent.back().log_time);
  // Every chunk's CRC, the data section's and the summary's were checked.
  EXPECT_EQ(r.crcs_checked, r.chunks + 2);
  if (chunk_size < 10000) EXPECT_GT(r.chunks, 10u);
  for (const std::string& c : r.compressions) EXPECT_EQ(c, CompressionName(compression));
  ASSERT_EQ(r.channels.size(), 3u);
  EXPECT_EQ(r.channels.at(1).topic, "topic1");
  EXPECT_EQ(r.channels.at(1).metadata.at("k"), "v1");
  EXPECT_EQ(r.channels.at(2).schema_id, 0);
  EXPECT_EQ(r.schemas.at(1).encoding, "omgidl");
}

INSTANTIATE_TEST_SUITE_P(Mcap, RoundTrip,
                         ::testing::Combine(::testing::Values(Compression::kNone, Compression::kZstd),
                                            ::testing::Values(std::size_t{4096}, std::size_t{1} << 20)));

TEST(Mcap, Crc32MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value of "123456789" (the catalogue's test vector).
  EXPECT_EQ(Crc32Of("123456789", 9), 0xCBF43926u);
  Crc32 split;
  split.Update("1234", 4);
  split.Update("56789", 5);
  EXPECT_EQ(split.Value(), 0xCBF43926u);
}

TEST(Mcap, AFileWithoutMessagesIsValid) {
  const fs::path path = TempPath("empty.mcap");
  {
    Writer w;
    w.Open(path.string());
    w.Close();
  }
  const ReadResult r = ReadFile(path.string());
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.messages, 0u);
  EXPECT_EQ(r.chunks, 0u);
}

// Every single-byte change of a small file is caught (by a CRC, the structure or the summary
// cross-checks) and reported with an offset inside the file; the reader never accepts it.
TEST(Mcap, EveryFlippedByteIsReportedWithAnOffset) {
  for (const Compression c : {Compression::kNone, Compression::kZstd}) {
    const fs::path path = TempPath("flip.mcap");
    WriteFile(path, Traffic(30), c, 1024);
    const std::vector<std::uint8_t> good = Slurp(path);
    ASSERT_TRUE(ReadBuffer(good.data(), good.size()).ok);
    for (std::size_t at = 0; at < good.size(); ++at) {
      std::vector<std::uint8_t> bad = good;
      bad[at] ^= 0x41;
      const ReadResult r = ReadBuffer(bad.data(), bad.size());
      ASSERT_FALSE(r.ok) << "flipped byte " << at << " of " << good.size() << " was not noticed";
      EXPECT_LE(r.error_offset, bad.size());
      EXPECT_FALSE(r.error.empty());
    }
  }
}

TEST(Mcap, EveryTruncationIsReportedWithAnOffset) {
  const fs::path path = TempPath("cut.mcap");
  WriteFile(path, Traffic(60), Compression::kZstd, 2048);
  const std::vector<std::uint8_t> good = Slurp(path);
  for (std::size_t n = 0; n < good.size(); ++n) {
    const std::vector<std::uint8_t> cut(good.begin(), good.begin() + static_cast<long>(n));
    const ReadResult r = ReadBuffer(cut.data(), cut.size());
    ASSERT_FALSE(r.ok) << "cut at " << n;
    EXPECT_LE(r.error_offset, n);
  }
}

TEST(Mcap, AFlippedChunkByteNamesTheChunkCrcAndItsOffset) {
  const fs::path path = TempPath("chunk.mcap");
  WriteFile(path, Traffic(30), Compression::kNone, 1u << 20);
  std::vector<std::uint8_t> bytes = Slurp(path);
  // The first chunk record: after the magic, the Header, one Schema and three Channels.
  std::size_t at = 8;
  while (bytes[at] != 0x06) {
    std::uint64_t len = 0;
    for (int b = 0; b < 8; ++b) len |= static_cast<std::uint64_t>(bytes[at + 1 + b]) << (8 * b);
    at += 9 + len;
  }
  bytes[at + 200] ^= 1;
  const ReadResult r = ReadBuffer(bytes.data(), bytes.size());
  ASSERT_FALSE(r.ok);
  EXPECT_NE(r.error.find("Chunk CRC mismatch"), std::string::npos) << r.error;
  EXPECT_EQ(r.error_offset, at);
}

TEST(Mcap, WriterErrorsNameTheProblem) {
  Writer w;
  EXPECT_THROW(w.Open("/nonexistent-dir/x.mcap"), Error);
  const fs::path path = TempPath("misuse.mcap");
  w.Open(path.string());
  EXPECT_THROW(w.Write(3, 0, 0, 0, "x", 1), Error);
  EXPECT_THROW(w.AddChannel(7, "t", "cdr"), Error);
  w.Close();
  EXPECT_THROW(w.Close(), Error);
}

TEST(Mcap, CompressionNames) {
  Compression c{};
  EXPECT_TRUE(ParseCompression("zstd", &c));
  EXPECT_EQ(c, Compression::kZstd);
  EXPECT_TRUE(ParseCompression("none", &c));
  EXPECT_EQ(c, Compression::kNone);
  EXPECT_FALSE(ParseCompression("lz4", &c));
}

}  // namespace
}  // namespace quadsmc::record
