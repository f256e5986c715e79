// dds::ToCdr (what run.mcap and the recorder store) against what Cyclone really sends: samples
// written by a Cyclone writer and taken serialized (dds_takecdr) by a reader of another domain
// over loopback UDP are byte for byte the payloads ToCdr gives; FromCdr reads them back.
#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/idl_text.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/waitset.hpp"
#include "test_support.hpp"

namespace quadsmc::dds {
namespace {

using test::kTestDomain;
using test::kTimeout;
using test::TestXml;
using test::UniqueTag;
using namespace ::quadsmc::msg;  // the codecs of the wire types under test

// Every byte of the struct from a seeded generator (any bit pattern is a valid sample to the
// serializer: NaNs, unterminated char arrays, and the alignment padding, which Cyclone's writer
// copies as it is for types whose memory layout is their CDR layout), then the key set.
template <class Wire>
Wire Pattern(std::uint32_t seed) {
  Wire w;
  auto* p = reinterpret_cast<unsigned char*>(&w);
  std::uint32_t x = seed * 2654435761u + 1;
  for (std::size_t i = 0; i < sizeof w; ++i) {
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    p[i] = static_cast<unsigned char>(x);
  }
  w.vehicle_id = 1;
  return w;
}

template <class Wire>
void ExpectWireBytesEqualToCdr(int samples) {
  const std::string tag = UniqueTag(TopicTraits<Wire>::kName);
  const auto external = static_cast<std::int32_t>(kTestDomain);
  const Participant a(kTestDomain + 1, TestXml(tag, external));
  const Participant b(kTestDomain + 2, TestXml(tag, external));
  const Qos qos = Qos().Reliable().KeepAll();
  const Topic<Wire> ta(a);
  const Topic<Wire> tb(b);
  Writer<Wire> writer(a, ta, qos);
  Reader<Wire> reader(b, tb, qos);
  ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
  ASSERT_TRUE(reader.WaitForWriters(1, kTimeout));

  std::vector<Wire> sent;
  for (int i = 0; i < samples; ++i) {
    sent.push_back(Pattern<Wire>(static_cast<std::uint32_t>(i) + 7));
    writer.Write(sent.back());
  }
  SerializedBatch got;
  got.clear();
  WaitSet ws;
  ws.AttachReadCondition(reader);
  std::vector<Handle> fired;
  const auto deadline = std::chrono::steady_clock::now() + 2 * kTimeout;
  while (got.size() < sent.size() && std::chrono::steady_clock::now() < deadline) {
    if (ws.Wait(kTimeout, &fired) == 0) break;
    reader.TakeSerialized(&got, 64);
  }
  ASSERT_EQ(got.size(), sent.size());
  std::vector<std::uint8_t> mine;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    ToCdr(sent[i], &mine);
    const std::vector<std::uint8_t> wire(got.bytes.begin() + static_cast<long>(got.offsets[i]),
                                         got.bytes.begin() + static_cast<long>(got.offsets[i + 1]));
    ASSERT_EQ(wire, mine) << TopicTraits<Wire>::kName << " sample " << i;
    // XCDR1 little endian, as PlotJuggler's and Foxglove's CDR readers expect.
    EXPECT_EQ(wire[0], 0x00);
    EXPECT_EQ(wire[1], 0x01);
    // FromCdr gives the sample's fields back (its alignment padding, which Cyclone copies to
    // the wire as it is in memory, comes back zero): the same payload size, the same key and
    // tick, and a second round trip is the identity on the decoded struct.
    Wire back;
    ASSERT_TRUE(FromCdr(wire.data(), wire.size(), &back));
    EXPECT_EQ(back.vehicle_id, sent[i].vehicle_id);
    std::vector<std::uint8_t> again;
    ToCdr(back, &again);
    EXPECT_EQ(again.size(), wire.size());
    Wire back2;
    ASSERT_TRUE(FromCdr(again.data(), again.size(), &back2));
    EXPECT_EQ(std::memcmp(&back, &back2, sizeof back), 0);
  }
}

TEST(Cdr, PlantStatePayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_PlantState>(50); }
TEST(Cdr, ReferencePayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_Reference>(50); }
TEST(Cdr, DisturbancePayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_Disturbance>(50); }
TEST(Cdr, CommandPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_Command>(50); }
TEST(Cdr, TelemetryPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_Telemetry>(50); }
TEST(Cdr, StatusPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_Status>(20); }
TEST(Cdr, SwapResultPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_SwapResult>(20); }
TEST(Cdr, ParamRequestPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_ParamRequest>(20); }
TEST(Cdr, ParamChangePayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_ParamChange>(20); }
TEST(Cdr, ParamResultPayloadsAreTheWireBytes) { ExpectWireBytesEqualToCdr<quadsmc_msg_ParamResult>(20); }

TEST(Cdr, FromCdrRejectsWhatIsNotAnXcdr1Payload) {
  quadsmc_msg_Command c = Pattern<quadsmc_msg_Command>(3);
  std::vector<std::uint8_t> bytes;
  ToCdr(c, &bytes);
  quadsmc_msg_Command out;
  EXPECT_TRUE(FromCdr(bytes.data(), bytes.size(), &out));
  EXPECT_FALSE(FromCdr(bytes.data(), 3, &out));                 // no header
  EXPECT_FALSE(FromCdr(bytes.data(), bytes.size() - 8, &out));  // body cut short
  std::vector<std::uint8_t> xcdr2 = bytes;
  xcdr2[1] = 0x07;  // CDR2_LE
  EXPECT_FALSE(FromCdr(xcdr2.data(), xcdr2.size(), &out));
}

TEST(Cdr, IdlTextIsTheWireContractFile) {
  std::ifstream in(std::string(QUADSMC_SOURCE_DIR) + "/idl/quadsmc/msg.idl", std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(file.empty());
  EXPECT_EQ(IdlText(), file);
  EXPECT_EQ(IdlTypeName<quadsmc_msg_Telemetry>(), "quadsmc::msg::Telemetry");
}

}  // namespace
}  // namespace quadsmc::dds
