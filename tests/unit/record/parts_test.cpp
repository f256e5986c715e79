// A role's part of a run recording (record/parts.hpp): what is appended reads back in order,
// a torn last frame (the writer died) keeps every whole frame before it, and a file that is
// not a part is refused with the byte at fault.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "quadsmc/record/parts.hpp"

namespace quadsmc::record {
namespace {

namespace fs = std::filesystem;

fs::path TempPath(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("quadsmc_parts_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::vector<std::uint8_t> Payload(int i) {
  std::vector<std::uint8_t> p(static_cast<std::size_t>(1 + i % 97));
  for (std::size_t j = 0; j < p.size(); ++j) p[j] = static_cast<std::uint8_t>(i * 31 + static_cast<int>(j));
  return p;
}

void WriteSample(const fs::path& path, int n) {
  PartWriter w;
  w.Open(path.string(), 7);
  const std::string tel = "quadsmc_Telemetry";  // a second buffer with the same text: same stream
  for (int i = 0; i < n; ++i) {
    const std::vector<std::uint8_t> p = Payload(i);
    w.Append(i % 3 == 2 ? tel.c_str() : "quadsmc_Command", 1000000ull * static_cast<std::uint64_t>(i / 2),
             p.data(), p.size());
  }
  w.Close();
}

TEST(Parts, RoundTripKeepsOrderStreamsTimesAndPayloads) {
  const fs::path path = TempPath("round.part");
  WriteSample(path, 500);
  Part part;
  std::string error;
  ASSERT_TRUE(ReadPart(path.string(), &part, &error)) << error;
  EXPECT_EQ(part.rank, 7);
  EXPECT_FALSE(part.torn);
  EXPECT_TRUE(part.complete);
  EXPECT_TRUE(PartComplete(path.string()));
  ASSERT_EQ(part.streams, (std::vector<std::string>{"quadsmc_Command", "quadsmc_Telemetry"}));
  ASSERT_EQ(part.messages.size(), 500u);
  for (int i = 0; i < 500; ++i) {
    const Part::Message& m = part.messages[static_cast<std::size_t>(i)];
    EXPECT_EQ(m.stream, i % 3 == 2 ? 1 : 0) << i;
    EXPECT_EQ(m.log_time, 1000000ull * static_cast<std::uint64_t>(i / 2)) << i;
    const std::vector<std::uint8_t> p = Payload(i);
    ASSERT_EQ(m.size, p.size()) << i;
    EXPECT_TRUE(std::equal(p.begin(), p.end(), part.bytes.begin() + static_cast<std::ptrdiff_t>(m.offset))) << i;
  }
}

TEST(Parts, ATornLastFrameKeepsTheWholeFramesBeforeIt) {
  const fs::path path = TempPath("torn.part");
  WriteSample(path, 40);
  const auto full = fs::file_size(path);
  Part whole;
  std::string error;
  ASSERT_TRUE(ReadPart(path.string(), &whole, &error)) << error;
  const std::uintmax_t last_start = whole.messages.back().offset - 15;  // the last frame's header
  struct Cut {
    std::uintmax_t size;
    std::size_t messages;
    bool torn;
  };
  // Inside the last message's header, at the end of it (no payload), inside the end mark, and
  // just before the end mark (whole frames, but the writer never closed it).
  for (const Cut& c : {Cut{last_start + 1, 39, true}, Cut{last_start + 15, 39, true},
                       Cut{full - 1, 40, true}, Cut{full - 4, 40, false}}) {
    fs::resize_file(path, c.size);
    Part part;
    ASSERT_TRUE(ReadPart(path.string(), &part, &error)) << error;
    EXPECT_EQ(part.torn, c.torn) << c.size;
    EXPECT_FALSE(part.complete) << c.size;
    EXPECT_FALSE(PartComplete(path.string())) << c.size;
    EXPECT_EQ(part.messages.size(), c.messages) << c.size;
    WriteSample(path, 40);
  }
}

TEST(Parts, NotAPartOrAnUnknownFrameIsRefusedWithTheByte) {
  const fs::path path = TempPath("bad.part");
  std::ofstream(path, std::ios::binary) << "MCAP0\r\n not a part";
  Part part;
  std::string error;
  EXPECT_FALSE(ReadPart(path.string(), &part, &error));
  EXPECT_NE(error.find("no QSMCPART magic at byte 0"), std::string::npos) << error;
  WriteSample(path, 3);
  {
    std::ofstream append(path, std::ios::binary | std::ios::app);
    append << '\x02';  // a frame after the end mark
  }
  EXPECT_FALSE(ReadPart(path.string(), &part, &error));
  EXPECT_NE(error.find("a bad end mark at byte " + std::to_string(fs::file_size(path) - 5)),
            std::string::npos)
      << error;
  fs::resize_file(path, fs::file_size(path) - 5);  // without the end mark and the extra byte
  {
    std::ofstream append(path, std::ios::binary | std::ios::app);
    append << '\x09';
  }
  EXPECT_FALSE(ReadPart(path.string(), &part, &error));
  EXPECT_NE(error.find("unknown frame kind 9 at byte " + std::to_string(fs::file_size(path) - 1)),
            std::string::npos)
      << error;
  EXPECT_FALSE(ReadPart(TempPath("missing.part").string(), &part, &error));
  EXPECT_NE(error.find("cannot open"), std::string::npos) << error;
}

}  // namespace
}  // namespace quadsmc::record
