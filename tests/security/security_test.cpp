// DDS Security over the wrapper with real Cyclone DDS (label security).
//
// The PKI comes from `quadsmc security init` (the ctest fixtures security.pki_a / security.pki_b
// create two independent directories, so B's identities come from a foreign CA); run by hand,
// the test creates them itself. Each participant lives in a loopback-only domain of its own,
// made one on the wire by ExternalDomainId (RTPS over UDP on lo, as between processes), with a
// Discovery Tag unique to the test.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../dds/test_support.hpp"
#include "quadsmc/security/security.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/security.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace quadsmc::dds {
namespace {
using namespace ::quadsmc::msg;  // the codecs of the wire types under test

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using test::UniqueTag;

constexpr std::int32_t kExternalDomain = 46;  // the shared wire domain of these tests
constexpr std::uint32_t kFirstDomain = 60;    // local domain ids, one per participant
constexpr auto kWait = std::chrono::seconds(60);  // a hang guard: every wait is for an event
constexpr std::int32_t kLegitVariant = 1;
constexpr std::int32_t kRogueVariant = 666;

std::string PkiA() { return std::string(QUADSMC_SECURITY_PKI) + "/a"; }
std::string PkiB() { return std::string(QUADSMC_SECURITY_PKI) + "/b"; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Creates the PKI when the fixtures did not (the test binary run by hand).
class PkiEnvironment : public testing::Environment {
 public:
  void SetUp() override {
    fs::create_directories(QUADSMC_SECURITY_PKI);
    for (const std::string& dir : {PkiA(), PkiB()}) {
      if (fs::exists(dir + "/quadsmc-security.txt")) continue;
      security::SecurityInitOptions o;
      o.dir = dir;
      o.force = true;
      security::InitSecurity(o, nullptr);
    }
  }
};
const testing::Environment* const kPki = testing::AddGlobalTestEnvironment(new PkiEnvironment);

/// The next local domain id (Cyclone allows one domain object per id per process).
std::uint32_t NextDomain() {
  static std::uint32_t next = kFirstDomain;
  return next++;
}

/// A participant in its own domain: secured as `identity` of `pki`, or plain when pki is empty.
std::unique_ptr<Participant> MakeParticipant(const std::string& tag, const std::string& pki,
                                             const std::string& identity) {
  LoopbackOptions o;
  o.external_domain_id = kExternalDomain;
  o.verbosity = "severe";  // the rejected handshakes of these tests log warnings by design
  if (!pki.empty()) o.security_xml = SecurityConfigXml(pki, identity);
  return std::make_unique<Participant>(NextDomain(), LoopbackConfigXml(tag, o));
}

Qos DataQos() { return Qos().Reliable().KeepAll(); }

quadsmc_msg_Command CommandSample(std::int64_t k, std::int32_t variant) {
  Command c;
  c.tick = k;
  c.yaw_rate = 0.5 * static_cast<double>(k);
  c.tau1 = 4.905;
  return Encode(c, 1, variant, 1e-3 * static_cast<double>(k));
}

/// One endpoint on a participant of its own.
template <class T>
struct Publisher {
  Publisher(const std::string& tag, const std::string& pki, const std::string& identity)
      : participant(MakeParticipant(tag, pki, identity)),
        topic(*participant, DataQos()),
        writer(*participant, topic, DataQos()) {}
  std::unique_ptr<Participant> participant;
  Topic<T> topic;
  Writer<T> writer;
};

template <class T>
struct Subscriber {
  Subscriber(const std::string& tag, const std::string& pki, const std::string& identity)
      : participant(MakeParticipant(tag, pki, identity)),
        topic(*participant, DataQos()),
        reader(*participant, topic, DataQos()) {}
  /// Takes what arrived into `got`.
  void Poll() {
    std::vector<T> batch;
    reader.Take(&batch, 64);
    got.insert(got.end(), batch.begin(), batch.end());
  }
  /// Polls until `count` samples arrived or `timeout` passes.
  bool WaitFor(std::size_t count, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    while (Clock::now() < end) {
      Poll();
      if (got.size() >= count) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    Poll();
    return got.size() >= count;
  }
  std::unique_ptr<Participant> participant;
  Topic<T> topic;
  Reader<T> reader;
  std::vector<T> got;
};

int RunCommand(const std::string& command, std::string* output) {
  const std::string full = command + " 2>&1";
  FILE* p = popen(full.c_str(), "r");
  if (p == nullptr) return -1;
  char buf[4096];
  std::size_t n = 0;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
  const int status = pclose(p);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Cli() { return std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc"; }

// ------------------------------------------------------------------------- security init

TEST(SecurityInit, WritesTheLayoutWithPrivateKeysAndSignedDocuments) {
  for (const char* id : kSecurityIdentities) {
    const SecurityFiles f = SecurityFilesFor(PkiA(), id);
    for (const std::string& p : {f.identity_ca, f.permissions_ca, f.governance, f.certificate,
                                 f.private_key, f.permissions}) {
      EXPECT_TRUE(fs::is_regular_file(p)) << p;
    }
    struct stat st {};
    ASSERT_EQ(stat(f.private_key.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u) << f.private_key;
    // Signed by the Permissions CA, checked like the access-control plugin does.
    std::string out;
    EXPECT_EQ(RunCommand("openssl smime -verify -in " + f.permissions + " -CAfile " +
                             f.permissions_ca + " -out /dev/null",
                         &out),
              0)
        << out;
    out.clear();
    EXPECT_EQ(RunCommand("openssl verify -CAfile " + f.identity_ca + " " + f.certificate, &out), 0)
        << out;
    // A certificate of B does not verify against A's Identity CA.
    out.clear();
    EXPECT_NE(RunCommand("openssl verify -CAfile " + f.identity_ca + " " +
                             SecurityFilesFor(PkiB(), id).certificate,
                         &out),
              0)
        << out;
  }
  struct stat st {};
  ASSERT_EQ(stat((PkiA() + "/ca").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  const std::string governance = ReadFile(PkiA() + "/governance.xml");
  EXPECT_NE(governance.find("<allow_unauthenticated_participants>false<"), std::string::npos);
  EXPECT_NE(governance.find("<enable_join_access_control>true<"), std::string::npos);
  for (const char* kind : {"discovery_protection_kind", "liveliness_protection_kind",
                           "metadata_protection_kind", "data_protection_kind"}) {
    EXPECT_NE(governance.find(std::string("<") + kind + ">ENCRYPT<"), std::string::npos) << kind;
  }
}

TEST(SecurityInit, GrantsAreLeastPrivilegeAndValidForTenYearsFromNow) {
  const std::regex validity("<not_before>([0-9]{4})-([0-9-]{5})T([0-9:]{8})</not_before>"
                            "<not_after>([0-9]{4})-([0-9-]{5})T([0-9:]{8})</not_after>");
  for (const security::SecurityGrant& g : security::SecurityGrants()) {
    const std::string xml = ReadFile(PkiA() + "/" + g.identity + "/permissions.xml");
    std::smatch m;
    ASSERT_TRUE(std::regex_search(xml, m, validity)) << xml;
    EXPECT_EQ(std::stoi(m[4]) - std::stoi(m[1]), 10) << g.identity;
    EXPECT_EQ(m[2], m[5]);
    EXPECT_EQ(m[3], m[6]);
    EXPECT_NE(xml.find("<subject_name>CN=" + g.identity + ",O=quadsmc</subject_name>"),
              std::string::npos)
        << xml;
    EXPECT_NE(xml.find("<default>DENY</default>"), std::string::npos);
    EXPECT_NE(xml.find("<partitions><partition>*</partition></partitions>"), std::string::npos);
    std::string publish;
    for (const std::string& t : g.publish) publish += "<topic>" + t + "</topic>";
    EXPECT_NE(xml.find("<publish><topics>" + publish + "</topics>"), std::string::npos) << xml;
  }
  // The policy itself: one publisher identity for each data topic.
  std::set<std::string> command_publishers;
  std::set<std::string> state_publishers;
  for (const security::SecurityGrant& g : security::SecurityGrants()) {
    for (const std::string& t : g.publish) {
      if (t == "quadsmc_Command") command_publishers.insert(g.identity);
      if (t == "quadsmc_PlantState") state_publishers.insert(g.identity);
    }
    EXPECT_NE(std::find(g.publish.begin(), g.publish.end(), "quadsmc_Status"), g.publish.end());
    EXPECT_NE(std::find(g.subscribe.begin(), g.subscribe.end(), "quadsmc_Status"),
              g.subscribe.end());
  }
  EXPECT_EQ(command_publishers, std::set<std::string>{"controller"});
  EXPECT_EQ(state_publishers, std::set<std::string>{"plant"});
}

TEST(SecurityInit, CliHelpAndErrorsHaveTheDocumentedExitCodes) {
  std::string out;
  EXPECT_EQ(RunCommand(Cli() + " security init --help", &out), 0) << out;
  EXPECT_NE(out.find("Exit codes"), std::string::npos) << out;

  const std::string scratch = testing::TempDir() + "/quadsmc-sec-" + std::to_string(getpid());
  fs::create_directories(scratch + "/full");
  std::ofstream(scratch + "/full/keep.txt") << "user data\n";
  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init " + scratch + "/full", &out), 2) << out;
  EXPECT_NE(out.find("not empty"), std::string::npos) << out;
  EXPECT_TRUE(fs::exists(scratch + "/full/keep.txt"));

  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init --openssl /nonexistent/openssl " + scratch + "/x",
                       &out),
            3)
      << out;
  EXPECT_NE(out.find("openssl not found"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(scratch + "/x"));

  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init " + scratch + "/no/such/parent/dir", &out), 3)
      << out;
  EXPECT_NE(out.find("does not exist"), std::string::npos) << out;

  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init", &out), 2) << out;

  // A full run: progress lines, then --force replaces it; the staging directory is gone.
  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init " + scratch + "/pki", &out), 0) << out;
  EXPECT_NE(out.find("security: [1/10] Identity CA"), std::string::npos) << out;
  EXPECT_NE(out.find("security: done"), std::string::npos) << out;
  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init " + scratch + "/pki", &out), 2) << out;
  out.clear();
  EXPECT_EQ(RunCommand(Cli() + " security init --force " + scratch + "/pki", &out), 0) << out;
  for (const auto& entry : fs::directory_iterator(scratch)) {
    EXPECT_EQ(entry.path().filename().string().find(".staging"), std::string::npos)
        << entry.path();
  }
  fs::remove_all(scratch);
}

TEST(SecurityConfig, NamesMissingFilesAndRejectsBadIdentities) {
  EXPECT_THROW((void)SecurityConfigXml(PkiA(), "../plant"), std::invalid_argument);
  try {
    (void)SecurityConfigXml(PkiA(), "nobody");
    FAIL() << "no identity 'nobody'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("nobody/cert.pem"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("quadsmc security init"), std::string::npos) << e.what();
  }
  const std::string xml = SecurityConfigXml(PkiA(), "plant");
  EXPECT_NE(xml.find("<IdentityCertificate>file:/"), std::string::npos) << xml;
  EXPECT_NE(xml.find("plant/permissions.p7s</Permissions>"), std::string::npos) << xml;
}

// --------------------------------------------------------------------------------- secure DDS

TEST(SecureDds, ControllerCommandsReachThePlant) {
  const std::string tag = UniqueTag("sec-legit");
  const auto t0 = Clock::now();
  Subscriber<quadsmc_msg_Command> plant(tag, PkiA(), "plant");
  Publisher<quadsmc_msg_Command> controller(tag, PkiA(), "controller");
  ASSERT_TRUE(controller.writer.WaitForReaders(1, kWait));
  ASSERT_TRUE(plant.reader.WaitForWriters(1, kWait));
  const double match_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  constexpr int kSamples = 50;
  for (int k = 0; k < kSamples; ++k) controller.writer.Write(CommandSample(k, kLegitVariant));
  ASSERT_TRUE(plant.WaitFor(kSamples, kWait)) << plant.got.size();
  for (int k = 0; k < kSamples; ++k) {
    EXPECT_EQ(plant.got[static_cast<std::size_t>(k)].tick, k);
    Command c;
    EXPECT_TRUE(Decode(plant.got[static_cast<std::size_t>(k)], &c));
  }
  RecordProperty("secure_match_ms", std::to_string(match_ms));
  std::printf("secure participants + endpoints matched after %.1f ms\n", match_ms);
}

TEST(SecureDds, ParticipantWithoutCredentialsReadsAndInjectsNothing) {
  const std::string tag = UniqueTag("sec-plain");
  Subscriber<quadsmc_msg_Command> plant(tag, PkiA(), "plant");
  Publisher<quadsmc_msg_Command> controller(tag, PkiA(), "controller");
  Subscriber<quadsmc_msg_Command> eavesdropper(tag, "", "");
  Publisher<quadsmc_msg_Command> injector(tag, "", "");
  ASSERT_TRUE(controller.writer.WaitForReaders(1, kWait));
  ASSERT_TRUE(plant.reader.WaitForWriters(1, kWait));
  ASSERT_TRUE(injector.writer.WaitForReaders(1, kWait));  // the eavesdropper (the control)
  ASSERT_TRUE(eavesdropper.reader.WaitForWriters(1, kWait));
  constexpr int kSamples = 40;
  for (int k = 0; k < kSamples; ++k) {
    controller.writer.Write(CommandSample(k, kLegitVariant));
    injector.writer.Write(CommandSample(k, kRogueVariant));
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  ASSERT_TRUE(plant.WaitFor(kSamples, kWait));
  ASSERT_TRUE(eavesdropper.WaitFor(kSamples, kWait));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // room for a leak to show
  plant.Poll();
  eavesdropper.Poll();
  EXPECT_EQ(plant.got.size(), static_cast<std::size_t>(kSamples));
  for (const auto& s : plant.got) EXPECT_EQ(s.variant, kLegitVariant) << "injected sample read";
  // The two plain participants do talk to each other (the control of the plain side): the
  // eavesdropper reads the injector's samples, and never one of the controller's.
  EXPECT_EQ(eavesdropper.got.size(), static_cast<std::size_t>(kSamples));
  for (const auto& s : eavesdropper.got) EXPECT_EQ(s.variant, kRogueVariant) << "secure sample leaked";
  EXPECT_EQ(eavesdropper.reader.MatchedCount(), 1u);  // the injector only
  EXPECT_EQ(injector.writer.MatchedCount(), 1u);      // the eavesdropper only
  EXPECT_EQ(controller.writer.MatchedCount(), 1u);    // the plant only
  EXPECT_EQ(plant.reader.MatchedCount(), 1u);         // the controller only
}

/// Creating topic T and a writer/reader on it as `identity`: the retcode of the first failing
/// call (0 when it worked).
template <class T>
ReturnCode TryEndpoint(const Participant& p, bool writer) {
  try {
    const Topic<T> topic(p, DataQos());
    if (writer) {
      const Writer<T> w(p, topic, DataQos());
    } else {
      const Reader<T> r(p, topic, DataQos());
    }
    return retcode::kOk;
  } catch (const Error& e) {
    return e.retcode();
  }
}

TEST(SecureDds, IdentitiesWithoutAGrantCannotCreateTheEndpoint) {
  // The guidance identity has no grant on Command at all: the topic is refused already.
  {
    const auto guidance = MakeParticipant(UniqueTag("sec-guidance"), PkiA(), "guidance");
    try {
      const Topic<quadsmc_msg_Command> topic(*guidance, DataQos());
      const Writer<quadsmc_msg_Command> writer(*guidance, topic, DataQos());
      FAIL() << "guidance created a Command writer";
    } catch (const Error& e) {
      EXPECT_EQ(e.retcode(), retcode::kNotAllowedBySecurity) << e.what();
    }
  }
  // The plant may read Command but not write it: the writer itself is refused.
  {
    const auto plant = MakeParticipant(UniqueTag("sec-plant"), PkiA(), "plant");
    const Topic<quadsmc_msg_Command> topic(*plant, DataQos());
    const Reader<quadsmc_msg_Command> reader(*plant, topic, DataQos());
    try {
      const Writer<quadsmc_msg_Command> writer(*plant, topic, DataQos());
      FAIL() << "plant created a Command writer";
    } catch (const Error& e) {
      EXPECT_EQ(e.retcode(), retcode::kNotAllowedBySecurity) << e.what();
      EXPECT_EQ(e.call(), "dds_create_writer");
    }
  }
}

TEST(SecureDds, EveryIdentityGetsExactlyItsGrant) {
  for (const security::SecurityGrant& g : security::SecurityGrants()) {
    const auto p = MakeParticipant(UniqueTag("sec-matrix-" + g.identity), PkiA(), g.identity);
    auto check = [&](const char* topic, ReturnCode as_writer, ReturnCode as_reader) {
      const bool may_publish =
          std::find(g.publish.begin(), g.publish.end(), topic) != g.publish.end();
      const bool may_subscribe =
          std::find(g.subscribe.begin(), g.subscribe.end(), topic) != g.subscribe.end();
      EXPECT_EQ(as_writer, may_publish ? retcode::kOk : retcode::kNotAllowedBySecurity)
          << g.identity << " writer on " << topic;
      EXPECT_EQ(as_reader, may_subscribe ? retcode::kOk : retcode::kNotAllowedBySecurity)
          << g.identity << " reader on " << topic;
    };
#define QUADSMC_CHECK_TOPIC(T) \
  check(TopicTraits<T>::kName, TryEndpoint<T>(*p, true), TryEndpoint<T>(*p, false));
    QUADSMC_CHECK_TOPIC(quadsmc_msg_PlantState)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_Reference)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_Disturbance)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_Command)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_Telemetry)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_Status)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_SwapRequest)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_SwapResult)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_ParamRequest)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_ParamChange)
    QUADSMC_CHECK_TOPIC(quadsmc_msg_ParamResult)
#undef QUADSMC_CHECK_TOPIC
  }
}

TEST(SecureDds, IdentitiesFromAnotherCaAreRejectedBothWays) {
  const std::string tag = UniqueTag("sec-foreign");
  Subscriber<quadsmc_msg_Command> plant_a(tag, PkiA(), "plant");
  Publisher<quadsmc_msg_Command> controller_a(tag, PkiA(), "controller");
  Subscriber<quadsmc_msg_Command> plant_b(tag, PkiB(), "plant");
  Publisher<quadsmc_msg_Command> controller_b(tag, PkiB(), "controller");
  // Each CA's pair matches within itself (the control), never across.
  ASSERT_TRUE(controller_a.writer.WaitForReaders(1, kWait));
  ASSERT_TRUE(controller_b.writer.WaitForReaders(1, kWait));
  constexpr int kSamples = 30;
  for (int k = 0; k < kSamples; ++k) {
    controller_a.writer.Write(CommandSample(k, kLegitVariant));
    controller_b.writer.Write(CommandSample(k, kRogueVariant));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(plant_a.WaitFor(kSamples, kWait));
  ASSERT_TRUE(plant_b.WaitFor(kSamples, kWait));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  plant_a.Poll();
  plant_b.Poll();
  EXPECT_EQ(plant_a.got.size(), static_cast<std::size_t>(kSamples));
  EXPECT_EQ(plant_b.got.size(), static_cast<std::size_t>(kSamples));
  for (const auto& s : plant_a.got) EXPECT_EQ(s.variant, kLegitVariant) << "B's sample read by A";
  for (const auto& s : plant_b.got) EXPECT_EQ(s.variant, kRogueVariant) << "A's sample read by B";
  EXPECT_EQ(controller_a.writer.MatchedCount(), 1u);
  EXPECT_EQ(controller_b.writer.MatchedCount(), 1u);
}

}  // namespace
}  // namespace quadsmc::dds
