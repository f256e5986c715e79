#pragma once
/// `quadsmc record --tag T [--topics A,B,...] --out FILE.mcap` (docs/recording.md): joins a running
/// (or about to start) simulation like the health tools do, takes every sample of the chosen
/// topics serialized, exactly as it came off the wire (dds_takecdr), and writes them to MCAP
/// (recorder.hpp: channels, schemas, CDR). The data readers are reliable KEEP_ALL (nothing is
/// lost at the lockstep rate; the writers' flow control includes the recorder) and marked as a
/// tool's, so the roles' start-up handshake never counts them as a role. Steps missing from a
/// stream (a recorder that joined late, a lost sample) are counted per stream and reported.
/// Stops on SIGINT/SIGTERM, or when the plant's Status says done or failed (then it drains
/// until the writers are gone). Prints a summary: messages and bytes per topic, duration, gaps.
/// Splitting (--split-size MB, --split-duration S): FILE.mcap becomes FILE_000.mcap,
/// FILE_001.mcap, ..., each a complete MCAP file; a part ends once it holds that many bytes or
/// that many seconds of log time, and the per-channel sequence numbers continue across parts.
/// Exit codes: 0 recorded without a gap, 1 recorded with gaps (counted in the summary), 2 bad
/// arguments, 3 DDS or I/O error, 5 no writer of the topics within --timeout.
#include <ostream>
#include <string>
#include <vector>

#include "quadsmc/health/health_model.hpp"

namespace quadsmc::recorder {

struct RecordArgs {
  quadsmc::health::CommonArgs common;  // --tag, --domain, --config/--host, --security, --timeout
  std::vector<std::string> topics; // empty: the data topics and Status
  std::string out;
  std::string compression{"zstd"};
  double split_mb{0};  // > 0: start a new part once the current one holds this many MB
  double split_s{0};   // > 0: start a new part after this many seconds of log time
  /// The recorder of `launch --record`: its readers are marked kRecorderUserData, which the
  /// roles (started with --recorders 1) wait for before their first sample.
  bool launch_recorder{false};
};

int Record(const RecordArgs& args, std::ostream& out, std::ostream& err);

}  // namespace quadsmc::recorder
