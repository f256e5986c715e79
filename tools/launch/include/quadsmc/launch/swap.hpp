#pragma once
/// `quadsmc swap VARIANT`: a swap transaction against a running launch.
#include <cstdint>
#include <string>
#include <vector>

namespace quadsmc::launch {

struct SwapArgs {
  std::string variant;
  std::int64_t at_step{-1};  // -1: as soon as possible
  double timeout_s{5.0};
  std::string tag;           // the launch's discovery tag (empty: CYCLONEDDS_URI)
  std::int32_t domain{0};
  std::int32_t vehicle{1};
  bool domain_given{false};  // --domain on the command line (else a --config's dds.domain)
  /// A multi-host run: its config (with hosts:) and this machine's host ("" = by address); the
  /// tool joins with the generated DDS config (launch --print-dds-config HOST), --tag is the
  /// run's tag (default quadsmc).
  std::string config;
  std::string host;
  std::vector<std::string> sets;
  /// swap, start: skip the wait for the new standby's offer to be within the bumpless bound of
  /// the applied command (start: also skip waiting for it to be in sync at all).
  bool force{false};
  /// start, swap: a multi-host run's host whose agent starts the variant (`--on HOST`; "": the
  /// host of the lineup's first controller).
  std::string place;
  /// A secured local run (security.dir in its config): the security directory; the tool joins
  /// as its `tool` identity (with --tag or --domain).
  std::string security;
};

/// The Cyclone DDS XML a tool joins a local run with: the loopback domain of `tag` (the launch's
/// tag; "" with domain isolation), as the `tool` identity of `security` when it is given (a
/// secured run). Returns "" and sets *error when `security` is given without a local run to join
/// (`tool` names the command in the message).
std::string ToolJoinXml(const std::string& tool, const std::string& tag, bool local, const std::string& security,
                        std::string* error);

/// `quadsmc swap VARIANT`: when VARIANT is not running and a launcher runs the run, it is started
/// first (as `quadsmc start`), then swapped to once in sync.
/// Exit codes: 0 done, 1 refused (the reason is printed), 2 bad arguments (a bad --config or
/// --host is named), 3 no answer in time.
int Swap(const SwapArgs& args);

/// `quadsmc start VARIANT`: the launcher starts a controller process of VARIANT, which joins as
/// a hot standby (re-sync by replay); waits until its offer is in sync with the applied command
/// (docs/control-room.md). `quadsmc stop VARIANT`: the launcher stops a standby (never the
/// active variant, never the last controller). Exit codes as Swap; 3 also when no launcher
/// answers (a run whose roles were started by hand has none).
int Start(const SwapArgs& args);
int Stop(const SwapArgs& args);

}  // namespace quadsmc::launch
