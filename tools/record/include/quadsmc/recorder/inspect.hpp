#pragma once
/// `quadsmc inspect FILE.mcap [--csv TOPIC]` (docs/recording.md): what a recording holds (topics,
/// types, counts, time range, rates, chunks) after a full validation (structure, every CRC, the
/// summary against the data); or one topic's messages as CSV, decoded with the wire contract.
/// Exit codes: 0 ok, 2 bad input (unreadable, corrupt or truncated file: the byte offset is
/// named; unknown topic).
#include <ostream>
#include <string>

namespace quadsmc::recorder {

struct InspectArgs {
  std::string file;
  std::string csv_topic;  // "": the summary
};

int Inspect(const InspectArgs& args, std::ostream& out, std::ostream& err);

}  // namespace quadsmc::recorder
