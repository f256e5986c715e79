#pragma once
/// `quadsmc play FILE.mcap [--rate R] [--topics A,B] [--start S] [--loop] [--tag T]`
/// (docs/recording.md): publishes a recording's samples back into DDS, in a fresh isolated
/// loopback domain (a new tag, printed, unless --tag), with the nodes' QoS, paced by the recorded
/// log times divided by the rate (R = 2: twice as fast; 0: as fast as possible), from S seconds
/// after the first message. The health tools (`--tag T`) see the topics as in a live run.
/// Stops at the end (or, with --loop, on Ctrl-C). Exit codes: 0 done, 2 bad input (arguments, an
/// invalid recording, a topic it lacks), 3 DDS error, 130 interrupted.
#include <ostream>
#include <string>
#include <vector>

namespace quadsmc::recorder {

struct PlayArgs {
  std::string file;
  double rate{1.0};
  std::vector<std::string> topics;  // empty: every recorded topic
  double start_s{0};
  bool loop{false};
  std::string tag;                  // empty: a fresh one
  double wait_readers_s{0};         // wait this long for a reader before the first sample
};

int Play(const PlayArgs& args, std::ostream& out, std::ostream& err);

}  // namespace quadsmc::recorder
