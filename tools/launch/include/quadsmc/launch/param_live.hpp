#pragma once
/// `quadsmc param set|get|list` on a running launch (docs/control-room.md, live parameters): a
/// ParamRequest to the plant, which validates a change by the rules of the scenario file, applies
/// it at one definite step (ParamChange to every controller) and answers with ParamResult.
#include <cstdint>
#include <string>
#include <vector>

namespace quadsmc::launch {

struct ParamLiveArgs {
  std::string action;        // set, get or list
  std::string arg;           // set: KEY=VALUE; get: KEY; list: ""
  std::int64_t at_step{-1};  // set: effective step (-1: as soon as possible); get/list: the
                             // values from this step on (-1: now)
  double timeout_s{5.0};     // to find the plant and for its first answer
  std::string tag;
  std::int32_t domain{0};
  std::int32_t vehicle{1};
  bool domain_given{false};
  std::string config;        // a multi-host run's config (hosts:), as `quadsmc swap --config`
  std::string host;
  std::vector<std::string> sets;
  std::string security;  // a secured local run: its security directory (the `tool` identity)
};

/// Exit codes: 0 done, 1 refused (the plant's reason on stderr), 2 bad arguments, 3 no plant or
/// no answer in time.
int ParamLive(const ParamLiveArgs& args);

}  // namespace quadsmc::launch
