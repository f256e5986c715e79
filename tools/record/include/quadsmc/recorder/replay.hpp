#pragma once
/// `quadsmc replay FILE.mcap --variant V CONFIG [--set k=v]... [--csv OUT.csv]`
/// (docs/recording.md): a deterministic, open-loop lockstep replay. The recording's PlantState(k)
/// (with the command applied at k-1) and Reference(k) drive controller variant V step by step,
/// exactly as its controller process steps (VariantController::StepHot, offering its take-over
/// command while another variant is applied), and its Command(k) is compared with the recorded
/// one: V's own Command(k) when the recording holds V, else the applied variant's. Prints a table
/// of differences per command field (max |diff| and its step, RMS, steps that differ, the first);
/// `--csv` writes recorded and replayed commands per step, `--plot PNG` draws them
/// (tools/record/scripts/replay_plot.py).
/// Exit codes: 0 replayed (whatever the differences), 2 bad input (arguments, config, a file
/// that is not a valid recording or lacks PlantState/Reference), 3 the plot failed.
#include <ostream>
#include <string>
#include <vector>

namespace quadsmc::recorder {

struct ReplayArgs {
  std::string file;
  std::string config;
  std::vector<std::string> sets;
  std::string variant;
  std::string csv;   // "": no CSV
  std::string plot;  // "": no figure; else a PNG of the CSV (python3-matplotlib; needs csv)
};

int Replay(const ReplayArgs& args, std::ostream& out, std::ostream& err);

}  // namespace quadsmc::recorder
