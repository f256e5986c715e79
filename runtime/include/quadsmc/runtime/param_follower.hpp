#pragma once
/// The live parameter changes of a run as a role other than a controller follows them:
/// guidance, disturbance and the monitor (docs/control-room.md, live parameters). The plant
/// accepts a change and announces it with ParamChange (reliable, transient-local, every one
/// kept); each follower merges it into the scenario's parameter timeline by the same rules as
/// the plant (config::MergeLiveParams over the file parsed once at the start), so every process
/// runs step k with the same blocks. Knowing when a change is due:
/// - a feeder (publishes ahead of the plant) holds its next samples while it has merged fewer
///   changes than the plant's Status says it has sent (Status.param_changes);
/// - a role that answers PlantState(k) waits while it knows fewer changes due by k than
///   PlantState(k).param_epoch says.
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/runtime/node.hpp"
#include "quadsmc/runtime/pins.hpp"

namespace quadsmc::runtime {

class ParamFollower {
 public:
  /// `sets`: the process's --set overrides (a change reloads the file with them).
  ParamFollower(Bus* bus, SourcePins* pins, std::vector<std::string> sets);
  ~ParamFollower();
  ParamFollower(const ParamFollower&) = delete;
  ParamFollower& operator=(const ParamFollower&) = delete;

  /// Takes the ParamChanges that arrived (only the plant's, in epoch order) and merges them.
  /// Throws std::runtime_error when one the plant accepted does not load here (a different
  /// file: the config hash check makes that unlikely) or arrives after its step was done.
  void Poll();
  /// The live changes merged so far (epochs 1..n).
  [[nodiscard]] std::int32_t merged() const { return static_cast<std::int32_t>(live_.size()); }
  /// The live changes as the plant announced them: step, "set KEY=VALUE" (summary.json).
  [[nodiscard]] std::vector<std::pair<Tick, std::string>> LiveEvents() const;
  /// How many changes of the timeline take effect at or before k.
  [[nodiscard]] std::int32_t EpochAt(Tick k) const;
  /// Polls until EpochAt(k) >= epoch (a role answering PlantState(k)) or merged() >= count
  /// (a feeder), throwing after `timeout_s` or at a shutdown request.
  void WaitForEpoch(Tick k, std::int32_t epoch, double timeout_s);
  void WaitForCount(std::int32_t count, double timeout_s);
  /// The change of `block` that takes effect at step k (the last of that block due by k that
  /// this call has not returned yet), or null: the caller applies it from step k on. k must
  /// not decrease between calls for one block; a merge in between keeps what was returned.
  const config::ParamAt* Due(Tick k, config::ParamBlock block);

 private:
  Bus& bus_;
  SourcePins& pins_;
  std::vector<std::string> sets_;
  std::unique_ptr<config::ParsedFile> parsed_;
  std::unique_ptr<dds::Reader<quadsmc_msg_ParamChange>> reader_;
  std::vector<config::ParamAt> timeline_;
  std::vector<config::LiveParam> live_;
  std::array<std::size_t, 3> next_{};   // per block: the next of timeline_ to look at
  std::array<Tick, 3> asked_{-1, -1, -1};  // per block: the last k asked for
  std::vector<quadsmc_msg_ParamChange> buf_;
  std::vector<dds::SampleMeta> meta_;
};

}  // namespace quadsmc::runtime
