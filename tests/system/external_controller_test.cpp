// An external controller variant (docs/external-controller.md): the plain-C example
// (examples/external_c, built by the external_c_build fixture as an out-of-tree user builds it)
// joins a running launch, is swapped in and out live, bumplessly, and the run passes; samples of
// a process that did not announce the variant they carry are rejected (pinned sources).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/process.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/topics.hpp"

namespace {

using quadsmc::testing::KillOnExit;
using quadsmc::testing::Shell;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;
using quadsmc::testing::WaitForText;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";
const std::string kExternal = QUADSMC_EXTERNAL_C;
constexpr int kCpd = 200;  // variants.external = [c-pd]: 200 + index 0

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_external_" + std::to_string(::getpid()) + "_" + name;
}

/// The domain a launch in domain isolation printed ("launch: DDS domain N"), -1 until then.
int DomainOf(const std::string& log) {
  const std::regex re("launch: DDS domain ([0-9]+) \\(dds.isolation: domain");
  std::smatch m;
  const std::string text = Slurp(log);
  return std::regex_search(text, m, re) ? std::stoi(m[1]) : -1;
}

/// Waits (hang guard only) for the launch's domain line.
int WaitDomain(const std::string& log) {
  if (!WaitForText(log, "launch: DDS domain ", 60)) return -1;
  return DomainOf(log);
}

/// telemetry.csv: step -> variant (and how often each step was logged).
struct Rows {
  std::map<long long, int> variant;
  std::map<long long, int> count;
  std::size_t lines{0};
};
Rows ReadRows(const std::string& path) {
  Rows r;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header: step,...,variant,swap
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) header.push_back(f);
  }
  std::size_t col = header.size();
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "variant") col = i;
  }
  while (std::getline(in, line)) {
    ++r.lines;
    std::stringstream ss(line);
    std::string f;
    std::vector<std::string> fields;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    if (fields.empty() || col >= fields.size()) continue;
    const long long step = std::stoll(fields[0]);
    ++r.count[step];
    r.variant[step] = std::stoi(fields[col]);
  }
  return r;
}

long long EffectiveStep(const std::string& swap_out) {
  const std::regex re("effective at step ([0-9]+)");
  std::smatch m;
  return std::regex_search(swap_out, m, re) ? std::stoll(m[1]) : -1;
}

TEST(ExternalController, JoinsALaunchIsSwappedInAndOutBumplesslyAndTheRunPasses) {
  const std::string out = Tmp("swap");
  const std::string d = " --domain ";
  pid_t launch = StartLogged({kBin, "launch", kPaper, "--out", out, "--no-mcap", "--set", "variants.external=[c-pd]",
                              "--set", "dds.isolation=domain"},
                             out + ".log");
  KillOnExit guard_launch{launch};
  const int domain = WaitDomain(out + ".log");
  ASSERT_GE(domain, 1) << Slurp(out + ".log");
  // Before its process runs, the launcher refuses to start it and names why.
  const auto early = Shell(kBin + " start c-pd" + d + std::to_string(domain));
  EXPECT_NE(early.code, 0) << early.out;
  EXPECT_NE(early.out.find("external variant"), std::string::npos) << early.out;

  // Joins a run already stepping (the plant does not wait for it: it is not in the lineup).
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  pid_t ext = StartLogged({kExternal, "--domain", std::to_string(domain), "--variant-id", std::to_string(kCpd)},
                          out + ".ext.log");
  KillOnExit guard_ext{ext};
  ASSERT_TRUE(WaitForText(out + ".ext.log", "joined the run at step", 60)) << Slurp(out + ".ext.log")
                                                                           << Slurp(out + ".log");
  // The step it joined at (its first PlantState).
  std::smatch joined;
  const std::string ext_text = Slurp(out + ".ext.log");
  ASSERT_TRUE(std::regex_search(ext_text, joined, std::regex("joined the run at step ([0-9]+)"))) << ext_text;
  const long long j = std::stoll(joined[1]);
  EXPECT_GT(j, 0) << ext_text;
  // A swap request is refused while the plant has no recent command of the variant: wait until
  // `quadsmc status` shows it answering (it names it: the plant's command line has the
  // scenario), 500 steps after its join and past step 6000 (the paper law's reaching transient,
  // x0 from -pi/4, which c-pd's own structure does not reproduce), then swap as soon as possible.
  const std::string status_cmd = "(" + kBin + " status --json" + d + std::to_string(domain) + " 2>/dev/null)";
  const long long wanted = std::max(j + 500, 6000LL);
  std::string name;
  long long answered = -1;
  for (int i = 0; i < 300 && answered < wanted; ++i) {
    const auto st = Shell(status_cmd);
    const nlohmann::json doc = nlohmann::json::parse(st.out, nullptr, false);
    if (doc.is_object() && doc.contains("processes")) {
      for (const nlohmann::json& p : doc["processes"]) {
        if (p.value("role", "") == "controller" && p.value("variant", -1) == kCpd) {
          answered = p.value("tick", -1LL);
          if (p["variant_name"].is_string()) name = p["variant_name"].get<std::string>();
        }
      }
    }
    if (answered < wanted) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_GE(answered, wanted) << "quadsmc status never showed c-pd answering" << Slurp(out + ".log");
  EXPECT_EQ(name, "c-pd");
  // The launcher did not start it: it says so, and the swap goes to the running process.
  const auto in = Shell(kBin + " swap c-pd" + d + std::to_string(domain));
  ASSERT_EQ(in.code, 0) << in.out << Slurp(out + ".log");
  const long long s1 = EffectiveStep(in.out);
  ASSERT_GE(s1, wanted) << in.out;
  ASSERT_LT(s1, 24000) << "swapped in too late for 5 s of c-pd before the end: " << in.out;
  EXPECT_NE(Slurp(out + ".log").find("not started by this launcher"), std::string::npos) << Slurp(out + ".log");
  const long long s2 = s1 + 5000;  // 5 s of the external law
  const auto back = Shell(kBin + " swap amsmc-ssosm --at-step " + std::to_string(s2) + d + std::to_string(domain));
  ASSERT_EQ(back.code, 0) << back.out << Slurp(out + ".log");
  EXPECT_EQ(EffectiveStep(back.out), s2) << back.out;

  ASSERT_EQ(WaitExit(&launch, 170), 0) << Slurp(out + ".log");
  // It leaves by itself once the plant is done.
  EXPECT_EQ(WaitExit(&ext, 60), 0) << Slurp(out + ".ext.log");
  const std::string ext_log = Slurp(out + ".ext.log");
  EXPECT_NE(ext_log.find("active from step " + std::to_string(s1)), std::string::npos) << ext_log;
  EXPECT_NE(ext_log.find("the plant is done"), std::string::npos) << ext_log;

  std::ifstream sf(out + "/summary.json");
  const nlohmann::json summary = nlohmann::json::parse(sf);
  EXPECT_TRUE(summary["verdict"]["pass"].get<bool>()) << summary["verdict"].dump();
  const nlohmann::json& swaps = summary["swaps"];
  ASSERT_EQ(swaps.size(), 2u) << swaps.dump();
  EXPECT_EQ(swaps[0]["step"].get<long long>(), s1);
  EXPECT_EQ(swaps[0]["from_id"].get<int>(), 0);
  EXPECT_EQ(swaps[0]["to_id"].get<int>(), kCpd);
  EXPECT_EQ(swaps[0]["to"].get<std::string>(), "c-pd");
  // The example aligns its first applied command to the last applied one (PlantState.applied_*):
  // no step in u1 at all (its unaligned offer would differ by what the paper law compensates).
  EXPECT_LT(swaps[0]["du1_at_swap"].get<double>(), 1e-9) << swaps[0].dump();
  EXPECT_EQ(swaps[1]["step"].get<long long>(), s2);
  EXPECT_EQ(swaps[1]["from"].get<std::string>(), "c-pd");
  EXPECT_EQ(swaps[1]["to_id"].get<int>(), 0);
  for (const nlohmann::json& w : swaps) {  // bumpless: |du1| at the swap <= 10x the 100 before
    ASSERT_FALSE(w["du1_ratio"].is_null()) << w.dump();
    EXPECT_LE(w["du1_ratio"].get<double>(), 10.0) << w.dump();
  }
  // Every step logged once; the external's rows exactly between the swaps.
  const Rows rows = ReadRows(out + "/telemetry.csv");
  EXPECT_EQ(rows.lines, 30001u);
  ASSERT_EQ(rows.count.size(), 30001u);
  EXPECT_EQ(rows.count.begin()->first, 0);
  EXPECT_EQ(rows.count.rbegin()->first, 30000);
  long long twice = 0;
  long long wrong = 0;
  for (const auto& [step, n] : rows.count) twice += n != 1 ? 1 : 0;
  for (const auto& [step, v] : rows.variant) {
    const bool external = step >= s1 && step < s2;
    wrong += (v == kCpd) != external ? 1 : 0;
  }
  EXPECT_EQ(twice, 0);
  EXPECT_EQ(wrong, 0) << "rows whose variant is not 200 exactly in [" << s1 << ", " << s2 << ")";
}

/// A participant of the run's domain writing Commands with `variant`; it announces `announce`
/// (a controller Status of that variant) or nothing (announce < 0). The first one in this
/// process configures the domain (`first`), the others join it.
class Impostor {
 public:
  Impostor(int domain, int variant, int announce, bool first)
      : participant_(static_cast<std::uint32_t>(domain), first ? quadsmc::dds::LoopbackConfigXml("") : std::string()),
        states_topic_(participant_),
        commands_topic_(participant_),
        status_topic_(participant_),
        states_(participant_, states_topic_, quadsmc::dds::Qos().BestEffort().KeepLast(8)),
        commands_(participant_, commands_topic_, quadsmc::dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll()),
        status_(participant_, status_topic_, quadsmc::dds::Qos().Reliable().TransientLocal(1).KeepLast(1)),
        variant_(variant) {
    if (announce >= 0) {
      quadsmc_msg_Status s{};
      s.vehicle_id = 1;
      s.role = 3;
      s.pid = static_cast<std::int32_t>(::getpid()) + variant;  // its own key
      s.state = 2;
      s.tick = -1;
      s.variant = announce;
      status_.Write(s);
    }
    thread_ = std::thread([this] { Loop(); });
  }
  ~Impostor() {
    stop_ = true;
    thread_.join();
  }
  [[nodiscard]] long long written() const { return written_; }

 private:
  void Loop() {
    std::vector<quadsmc_msg_PlantState> buf;
    while (!stop_) {
      if (states_.Take(&buf, 8) == 0) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
        continue;
      }
      for (const quadsmc_msg_PlantState& p : buf) {
        quadsmc_msg_Command c{};
        c.vehicle_id = p.vehicle_id;
        c.tick = p.tick;
        c.t = p.t;
        c.variant = variant_;
        c.yaw_rate = 0.8;
        c.forward_accel = 4.0;
        c.tau1 = 20.0;
        c.tau3 = 0.5;
        try {
          commands_.Write(c);
          ++written_;
        } catch (const std::exception&) {
          return;
        }
      }
    }
  }
  quadsmc::dds::Participant participant_;
  quadsmc::dds::Topic<quadsmc_msg_PlantState> states_topic_;
  quadsmc::dds::Topic<quadsmc_msg_Command> commands_topic_;
  quadsmc::dds::Topic<quadsmc_msg_Status> status_topic_;
  quadsmc::dds::Reader<quadsmc_msg_PlantState> states_;
  quadsmc::dds::Writer<quadsmc_msg_Command> commands_;
  quadsmc::dds::Writer<quadsmc_msg_Status> status_;
  int variant_;
  std::atomic<bool> stop_{false};
  std::atomic<long long> written_{0};
  std::thread thread_;
};

TEST(ExternalController, CommandsOfAnUnannouncedOrMisannouncedExternalAreRejectedAndCounted) {
  const std::string ref = Tmp("pins_sim");
  pid_t sim = StartLogged({kBin, "sim", kPaper, "--out", ref, "--no-figures", "--no-mcap"}, ref + ".log");
  ASSERT_EQ(WaitExit(&sim, 170), 0) << Slurp(ref + ".log");
  const std::string out = Tmp("pins");
  pid_t launch = StartLogged({kBin, "launch", kPaper, "--out", out, "--no-mcap", "--set", "variants.external=[c-pd]",
                              "--set", "dds.isolation=domain"},
                             out + ".log");
  KillOnExit guard{launch};
  const int domain = WaitDomain(out + ".log");
  ASSERT_GE(domain, 1) << Slurp(out + ".log");
  ASSERT_TRUE(WaitForText(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  long long unannounced = 0;
  long long misannounced = 0;
  {
    // c-pd's commands from a process that announced nothing; and the active variant's (0)
    // from a process that announced c-pd.
    Impostor a(domain, kCpd, -1, true);
    Impostor b(domain, 0, kCpd, false);
    const int rc = WaitExit(&launch, 170);
    unannounced = a.written();
    misannounced = b.written();
    EXPECT_EQ(rc, 0) << Slurp(out + ".log");
  }
  const std::string log = Slurp(out + ".log");
  EXPECT_GT(unannounced, 100) << log;
  EXPECT_GT(misannounced, 100) << log;
  // Neither changed the run: the telemetry is the in-process run's.
  EXPECT_TRUE(Slurp(out + "/telemetry.csv") == Slurp(ref + "/telemetry.csv"))
      << "telemetry.csv differs from quadsmc sim's: an impostor's Command was applied";
  EXPECT_NE(log.find("its participant announced no role"), std::string::npos) << log;
  EXPECT_NE(log.find("its participant announced controller c-pd"), std::string::npos) << log;
  EXPECT_NE(log.find("not controller amsmc-ssosm"), std::string::npos) << log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex("quadsmc-plant: ([0-9]+) samples rejected from unpinned writers")))
      << log;
  EXPECT_GT(std::stoll(m[1]), 0) << log;
  EXPECT_LE(std::stoll(m[1]), unannounced + misannounced) << log;
}

}  // namespace
