#include "quadsmc/recorder/replay.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/record/mcap.hpp"

namespace quadsmc::recorder {

namespace {

struct FieldDiff {
  const char* name;
  double Command::*field;
  double max_abs = 0, sum_sq = 0;
  Tick max_step = -1, first_step = -1;
  long long differing = 0;
};

}  // namespace

int Replay(const ReplayArgs& a, std::ostream& out, std::ostream& err) {
  const config::Scenario sc = config::LoadScenario(a.config, a.sets);  // ConfigError: exit 2
  const std::optional<controller::VariantKind> kind = sc.KindOf(a.variant);  // plugins too
  if (!kind) {
    err << "quadsmc replay: --variant " << a.variant << ": not one of " << sc.VariantNames()
        << '\n';
    return 2;
  }
  const std::int32_t me = controller::VariantId(*kind);

  std::map<Tick, quadsmc_msg_PlantState> states;
  std::map<Tick, Reference> refs;
  std::map<std::pair<Tick, std::int32_t>, Command> commands;
  std::string bad;
  std::string recorded_hash;
  const record::ReadResult r = record::ReadFile(a.file, [&](const record::Channel& ch,
                                                            const record::MessageView& m) {
    if (!bad.empty()) return;
    if (ch.topic == dds::TopicTraits<quadsmc_msg_PlantState>::kName) {
      quadsmc_msg_PlantState s;
      if (!dds::FromCdr(m.data, m.size, &s)) bad = "a PlantState is not a valid sample";
      else states[s.tick] = s;
      const auto hash = ch.metadata.find("quadsmc.config_hash");
      if (hash != ch.metadata.end()) recorded_hash = hash->second;
    } else if (ch.topic == dds::TopicTraits<quadsmc_msg_Reference>::kName) {
      quadsmc_msg_Reference w;
      Reference v;
      if (!dds::FromCdr(m.data, m.size, &w) || !msg::Decode(w, &v, &bad)) {
        if (bad.empty()) bad = "a Reference is not a valid sample";
      } else {
        refs[v.tick] = v;
      }
    } else if (ch.topic == dds::TopicTraits<quadsmc_msg_Command>::kName) {
      quadsmc_msg_Command w;
      Command v;
      if (!dds::FromCdr(m.data, m.size, &w) || !msg::Decode(w, &v, &bad)) {
        if (bad.empty()) bad = "a Command is not a valid sample";
      } else {
        commands[{w.tick, w.variant}] = v;
      }
    }
  });
  if (!r.ok) {
    err << "quadsmc replay: " << a.file << ": invalid MCAP at byte " << r.error_offset << ": "
        << r.error << '\n';
    return 2;
  }
  if (!bad.empty()) {
    err << "quadsmc replay: " << a.file << ": " << bad << '\n';
    return 2;
  }
  if (states.empty() || refs.empty()) {
    err << "quadsmc replay: " << a.file << " holds no PlantState or no Reference to replay\n";
    return 2;
  }
  if (!recorded_hash.empty() && recorded_hash != sc.config_hash) {
    err << "quadsmc replay: note: the recording was made with config hash " << recorded_hash
        << ", this config (with its --set) hashes to " << sc.config_hash << '\n';
  }
  bool own = false;
  for (const auto& [key, c] : commands) own = own || key.second == me;

  const controller::VariantController law(*kind, sc.controller, sc.variants.params, sc.vehicle());
  controller::HotState hot;
  std::vector<FieldDiff> diffs = {{"yaw_rate", &Command::yaw_rate},
                                  {"forward_accel", &Command::forward_accel},
                                  {"tau1", &Command::tau1},
                                  {"tau3", &Command::tau3},
                                  {"tau4", &Command::tau4}};
  if (!a.plot.empty() && a.csv.empty()) {
    err << "quadsmc replay: --plot needs --csv FILE (the figure is drawn from it)\n";
    return 2;
  }
  std::ofstream csv;
  if (!a.csv.empty()) {
    csv.open(a.csv);
    if (!csv) {
      err << "quadsmc replay: cannot write " << a.csv << '\n';
      return 2;
    }
    csv << "step,t,compared_variant";
    for (const FieldDiff& d : diffs) csv << ',' << d.name << "_recorded," << d.name << "_replayed";
    csv << '\n';
  }
  long long steps = 0, skipped = 0;
  char num[64];
  for (const auto& [k, msg] : states) {
    const auto ref = refs.find(k);
    PlantState ps;
    std::string why;
    if (ref == refs.end() || !msg::Decode(msg, &ps, &why)) {
      ++skipped;  // a step the recording lacks the input of: the variant cannot be stepped on it
      continue;
    }
    const double t = sc.TimeOf(k);
    const controller::AmsmcOutput o = law.StepHot({ps, ref->second, t}, msg::AppliedOf(msg), true,
                                                  sc.dt(), &hot);
    const std::int32_t against = own ? me : msg.active_variant;
    const auto rec = commands.find({k, against});
    if (rec == commands.end()) {
      ++skipped;
      continue;
    }
    ++steps;
    if (csv) csv << k << ',' << t << ',' << against;
    for (FieldDiff& d : diffs) {
      const double x = rec->second.*d.field, y = o.command.*d.field;
      const double e = std::fabs(y - x);
      if (y != x) {
        ++d.differing;
        if (d.first_step < 0) d.first_step = k;
      }
      if (e > d.max_abs || (std::isnan(e) && !std::isnan(d.max_abs))) {
        d.max_abs = e;
        d.max_step = k;
      }
      d.sum_sq += e * e;
      if (csv) {
        std::snprintf(num, sizeof num, ",%.17g,%.17g", x, y);
        csv << num;
      }
    }
    if (csv) csv << '\n';
  }
  out << "replay: " << a.variant << " on " << steps << " steps of " << a.file << ", compared with "
      << (own ? "its own recorded Command" : "the applied variant's recorded Command") << "; "
      << skipped << " step(s) without the inputs or the command\n";
  char line[200];
  std::snprintf(line, sizeof line, "%-14s %14s %10s %14s %12s %12s\n", "field", "max |diff|",
                "at step", "rms", "steps differ", "first");
  out << line;
  bool zero = true;
  for (const FieldDiff& d : diffs) {
    const double rms = steps > 0 ? std::sqrt(d.sum_sq / static_cast<double>(steps)) : 0.0;
    std::snprintf(line, sizeof line, "%-14s %14.6g %10lld %14.6g %12lld %12lld\n", d.name, d.max_abs,
                  static_cast<long long>(d.max_step), rms, d.differing,
                  static_cast<long long>(d.first_step));
    out << line;
    zero = zero && d.differing == 0;
  }
  out << (zero ? "replay: zero difference (bit for bit)\n" : "replay: the commands differ\n");
  if (!a.csv.empty()) out << "replay: per-step commands in " << a.csv << '\n';
  if (!a.plot.empty()) {
    csv.close();
    const std::string cmd = "/usr/bin/python3 '" + std::string(QUADSMC_REPLAY_PLOT_SCRIPT) + "' '" +
                            a.csv + "' '" + a.plot + "' 'replay of " + a.variant + "' >/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      err << "quadsmc replay: the plot failed: " << cmd << '\n';
      return 3;
    }
    out << "replay: figure " << a.plot << '\n';
  }
  return 0;
}

}  // namespace quadsmc::recorder
