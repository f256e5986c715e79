#include "quadsmc/runtime/pins.hpp"

#include <chrono>
#include <cstdio>
#include <thread>

#include "quadsmc/config/sim_config.hpp"

namespace quadsmc::runtime {
namespace {

std::string Announced(const config::Scenario& sc, Role role, std::int32_t variant) {
  if (role != kController || variant < 0) return RoleName(role);
  return "controller " + config::VariantNameOfId(variant, sc);
}

/// "participant P (pid N, host H, process X)", from DCPSParticipant when it says.
std::string DescribeParticipant(const dds::Participant& self, const dds::Guid& participant) {
  std::string out = "participant " + participant.ToString();
  dds::Discovery d(self);  // rare (a new foreign writer): the built-in readers are created here
  d.Poll();
  const auto it = d.participants().find(participant);
  if (it == d.participants().end()) return out;
  const dds::ParticipantInfo& p = it->second;
  std::string extra;
  if (p.pid >= 0) extra += "pid " + std::to_string(p.pid);
  if (!p.host.empty()) extra += (extra.empty() ? "" : ", ") + std::string("host ") + p.host;
  if (!p.process.empty()) extra += (extra.empty() ? "" : ", ") + std::string("process ") + p.process;
  return extra.empty() ? out : out + " (" + extra + ")";
}

}  // namespace

bool SourcePins::Accept(const dds::ReaderBase& reader, dds::InstanceHandle publication, Role role,
                        std::int32_t variant, const char* topic) {
  auto w = writers_.find(publication);
  if (w == writers_.end()) {
    const std::optional<dds::EndpointInfo> e = dds::MatchedWriter(reader, publication);
    if (!e) {  // unmatched since: it left; its identity is lost with it
      ++rejected_;
      return false;
    }
    w = writers_.emplace(publication, WriterOf{e->guid, e->participant, false}).first;
  }
  const quadsmc_msg_Status* s = bus_.StatusOfParticipant(w->second.participant);
  if (s == nullptr) {  // its Status may be on its way: take what arrived, then judge
    bus_.Peers();
    s = bus_.StatusOfParticipant(w->second.participant);
  }
  if (s == nullptr && !w->second.waited) {
    // The first sample of a writer whose participant announced nothing yet (a process that has
    // just joined: its Status and its data take separate paths): wait up to kAnnounceWaitS for
    // its Status, once per writer.
    w->second.waited = true;
    const Stopwatch sw;
    while (s == nullptr && sw.seconds() < kAnnounceWaitS) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      bus_.Peers();
      s = bus_.StatusOfParticipant(w->second.participant);
    }
  }
  const bool ok = s != nullptr && s->role == role && (variant < 0 || s->variant == variant);
  if (ok) return true;
  std::string why;
  if (s == nullptr) {
    why = "its participant announced no role";
  } else {
    why = "its participant announced " + Announced(bus_.sc, static_cast<Role>(s->role), s->variant) +
          " (pid " + std::to_string(s->pid) + "), not " + Announced(bus_.sc, role, variant);
  }
  Reject(w->second.writer, w->second.participant, topic, why);
  return false;
}

void SourcePins::Reject(const dds::Guid& writer, const dds::Guid& participant, const char* topic,
                        const std::string& why) {
  ++rejected_;
  auto it = foreign_.find(writer);
  if (it == foreign_.end()) {
    Foreign f;
    f.name = "writer " + writer.ToString() + " of " + DescribeParticipant(bus_.participant, participant);
    f.topic = topic;
    it = foreign_.emplace(writer, std::move(f)).first;
    std::fprintf(stderr, "%s: rejecting every %s sample from %s: %s (pinned sources, docs/faults.md)\n",
                 who_.c_str(), topic, it->second.name.c_str(), why.c_str());
  }
  ++it->second.count;
  // The Status note names the writers (the first ones; the count covers them all).
  std::string note = "rejected " + std::to_string(rejected_) + " sample(s) from " +
                     std::to_string(foreign_.size()) + " unpinned writer(s):";
  for (const auto& [g, f] : foreign_) note += " " + f.topic + " " + g.ToString() + " x" + std::to_string(f.count) + ";";
  bus_.set_note(note);
}

}  // namespace quadsmc::runtime
