#include "quadsmc/runtime/param_follower.hpp"

#include <chrono>
#include <stdexcept>
#include <thread>

#include "quadsmc/msg/codec.hpp"

namespace quadsmc::runtime {

ParamFollower::ParamFollower(Bus* bus, SourcePins* pins, std::vector<std::string> sets)
    : bus_(*bus),
      pins_(*pins),
      sets_(std::move(sets)),
      parsed_(std::make_unique<config::ParsedFile>(config::ParsedFile::Parse(bus->sc.source))),
      reader_(std::make_unique<dds::Reader<quadsmc_msg_ParamChange>>(bus->participant, bus->param_change_topic(),
                                                                     Bus::ParamChangeQos())),
      timeline_(bus->sc.param_changes) {
  bus_.Watch(*reader_);
  meta_.reserve(16);
}

ParamFollower::~ParamFollower() = default;

void ParamFollower::Poll() {
  std::vector<config::LiveParam> next = live_;
  while (dds::TakeWithMeta(*reader_, &buf_, &meta_, 16) > 0) {
    for (std::size_t i = 0; i < buf_.size(); ++i) {
      const quadsmc_msg_ParamChange& c = buf_[i];
      if (!meta_[i].valid || c.vehicle_id != bus_.vehicle ||
          !pins_.Accept(*reader_, meta_[i].publication, kPlant, -1, "ParamChange") ||
          c.epoch != static_cast<std::int32_t>(next.size()) + 1) {
        continue;
      }
      next.push_back({c.step, msg::GetText(c.key), msg::GetText(c.value)});
    }
  }
  if (next.size() == live_.size()) return;
  std::vector<config::ParamAt> merged;
  const std::string bad = config::MergeLiveParams(*parsed_, sets_, bus_.sc, next, &merged);
  if (!bad.empty()) throw std::runtime_error("a ParamChange the plant accepted does not load: " + bad);
  for (std::size_t i = live_.size(); i < next.size(); ++i) {
    const config::LiveParam& l = next[i];
    // Every block this process follows has already computed up to asked_: a change due by then
    // would be applied late (the plant refuses such steps: config::EarliestStepOf).
    const auto b = static_cast<std::size_t>(config::BlockOfKey(l.key));
    if (l.step <= asked_[b]) {
      throw std::runtime_error("ParamChange " + l.key + "=" + l.value + " for step " + std::to_string(l.step) +
                               " came after step " + std::to_string(asked_[b]) + " was computed");
    }
    std::fprintf(stderr, "quadsmc-%s: param set %s=%s from step %lld\n", RoleName(bus_.role()), l.key.c_str(),
                 l.value.c_str(), static_cast<long long>(l.step));
  }
  live_ = std::move(next);
  timeline_ = std::move(merged);
  // Re-seek: every change due by the last step asked for was returned (or superseded) then.
  for (std::size_t b = 0; b < next_.size(); ++b) {
    next_[b] = 0;
    while (next_[b] < timeline_.size() && timeline_[next_[b]].step <= asked_[b]) ++next_[b];
  }
}

std::vector<std::pair<Tick, std::string>> ParamFollower::LiveEvents() const {
  std::vector<std::pair<Tick, std::string>> out;
  for (const config::LiveParam& l : live_) out.emplace_back(l.step, "set " + l.key + "=" + l.value);
  return out;
}

std::int32_t ParamFollower::EpochAt(Tick k) const { return config::ParamEpochAt(timeline_, k); }

namespace {
template <class Done>
void PollUntil(ParamFollower* f, Done done, double timeout_s, const std::string& what) {
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    f->Poll();
    if (done()) return;
    if (dds::ShutdownRequested()) throw std::runtime_error("interrupted while waiting for " + what);
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
      throw std::runtime_error("no " + what + " from the plant within " + std::to_string(timeout_s) + " s");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}
}  // namespace

void ParamFollower::WaitForEpoch(Tick k, std::int32_t epoch, double timeout_s) {
  if (EpochAt(k) >= epoch) return;
  PollUntil(this, [&] { return EpochAt(k) >= epoch; }, timeout_s,
            "ParamChange due by step " + std::to_string(k) + " (epoch " + std::to_string(epoch) + ")");
}

void ParamFollower::WaitForCount(std::int32_t count, double timeout_s) {
  if (merged() >= count) return;
  PollUntil(this, [&] { return merged() >= count; }, timeout_s, "ParamChange " + std::to_string(count));
}

const config::ParamAt* ParamFollower::Due(Tick k, config::ParamBlock block) {
  const auto b = static_cast<std::size_t>(block);
  asked_[b] = std::max(asked_[b], k);
  return config::ParamDueAt(timeline_, k, &next_[b], block);
}

}  // namespace quadsmc::runtime
