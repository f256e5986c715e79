#include "quadsmc/recorder/inspect.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/health/health_model.hpp"
#include "quadsmc/record/mcap.hpp"

namespace quadsmc::recorder {

namespace {

namespace health = quadsmc::health;

std::string Seconds(std::uint64_t ns) {
  char b[48];
  std::snprintf(b, sizeof b, "%" PRIu64 ".%09" PRIu64, ns / 1000000000u, ns % 1000000000u);
  return b;
}

template <class Wire>
bool DecodeInto(const record::MessageView& m, std::vector<unsigned char>* sample) {
  sample->assign(sizeof(Wire), 0);
  return dds::FromCdr(m.data, m.size, reinterpret_cast<Wire*>(sample->data()));
}

bool Decode(health::TopicId id, const record::MessageView& m, std::vector<unsigned char>* sample) {
  switch (id) {
    case health::TopicId::kPlantState: return DecodeInto<quadsmc_msg_PlantState>(m, sample);
    case health::TopicId::kReference: return DecodeInto<quadsmc_msg_Reference>(m, sample);
    case health::TopicId::kDisturbance: return DecodeInto<quadsmc_msg_Disturbance>(m, sample);
    case health::TopicId::kCommand: return DecodeInto<quadsmc_msg_Command>(m, sample);
    case health::TopicId::kTelemetry: return DecodeInto<quadsmc_msg_Telemetry>(m, sample);
    case health::TopicId::kStatus: return DecodeInto<quadsmc_msg_Status>(m, sample);
  }
  return false;
}

int Corrupt(const InspectArgs& a, const record::ReadResult& r, std::ostream& err) {
  if (r.error_offset == 0 && r.error.rfind(a.file, 0) == 0) {
    err << "quadsmc inspect: " << r.error << '\n';  // I/O
  } else {
    err << "quadsmc inspect: " << a.file << ": invalid MCAP at byte " << r.error_offset << ": "
        << r.error << '\n';
  }
  return 2;
}

int Csv(const InspectArgs& a, std::ostream& out, std::ostream& err) {
  const std::optional<health::TopicId> id = health::ParseTopic(a.csv_topic);
  if (!id) {
    err << "quadsmc inspect: --csv " << a.csv_topic
        << ": not a topic (PlantState, Reference, Disturbance, Command, Telemetry, Status)\n";
    return 2;
  }
  // Validate the whole file first: no CSV of a file that is not whole.
  const record::ReadResult check = record::ReadFile(a.file);
  if (!check.ok) return Corrupt(a, check, err);
  const std::string topic = health::TopicName(*id);
  bool present = false;
  for (const auto& [cid, ch] : check.channels) present = present || ch.topic == topic;
  if (!present) {
    err << "quadsmc inspect: " << a.file << " has no channel " << topic << '\n';
    return 2;
  }
  const std::vector<health::Field>& fields = health::FieldsOf(*id);
  out << "log_time_ns,publish_time_ns,sequence";
  for (const health::Field& f : fields) out << ',' << f.name;
  out << '\n';
  std::vector<unsigned char> sample;
  std::string line;
  std::uint64_t undecodable = 0, first_bad = 0;
  record::ReadFile(a.file, [&](const record::Channel& ch, const record::MessageView& m) {
    if (ch.topic != topic) return;
    if (!Decode(*id, m, &sample)) {
      if (undecodable++ == 0) first_bad = m.sequence;
      return;
    }
    line = std::to_string(m.log_time) + ',' + std::to_string(m.publish_time) + ',' +
           std::to_string(m.sequence);
    for (const health::Field& f : fields) {
      line += ',';
      line += health::FormatField(sample.data(), f);
    }
    line += '\n';
    out << line;
  });
  if (undecodable > 0) {
    err << "quadsmc inspect: " << undecodable << " message(s) of " << topic
        << " are not valid XCDR1 samples of its type (first: sequence " << first_bad << ")\n";
    return 2;
  }
  return 0;
}

}  // namespace

int Inspect(const InspectArgs& a, std::ostream& out, std::ostream& err) {
  if (!a.csv_topic.empty()) return Csv(a, out, err);
  std::map<std::uint16_t, std::uint64_t> bytes;
  std::map<std::uint16_t, std::pair<std::uint64_t, std::uint64_t>> range;
  const record::ReadResult r = record::ReadFile(a.file, [&](const record::Channel& ch,
                                                            const record::MessageView& m) {
    bytes[ch.id] += m.size;
    auto it = range.find(ch.id);
    if (it == range.end()) {
      range[ch.id] = {m.log_time, m.log_time};
    } else {
      it->second.first = std::min(it->second.first, m.log_time);
      it->second.second = std::max(it->second.second, m.log_time);
    }
  });
  if (!r.ok) return Corrupt(a, r, err);
  std::map<std::string, int> compressions;
  for (const std::string& c : r.compressions) ++compressions[c.empty() ? "none" : c];
  out << a.file << ": valid MCAP (library \"" << r.library << "\"), " << r.crcs_checked
      << " CRCs checked, all match\n";
  out << "chunks: " << r.chunks;
  for (const auto& [c, n] : compressions) out << ", " << n << ' ' << c;
  out << "; summary: " << (r.has_statistics ? "statistics, " : "") << "chunk indexes"
      << (r.has_summary ? "" : " (none)") << '\n';
  const double span_s = static_cast<double>(r.end_time - r.start_time) * 1e-9;
  out << "time: " << Seconds(r.start_time) << " .. " << Seconds(r.end_time) << " s (log time, "
      << span_s << " s)\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %-28s %10s %12s %10s %s\n", "topic", "type", "messages",
                "rate [Hz]", "bytes", "time range [s]");
  out << line;
  for (const auto& [id, ch] : r.channels) {
    const auto n = r.counts.count(id) != 0 ? r.counts.at(id) : 0;
    const auto sch = r.schemas.find(ch.schema_id);
    const std::string type = sch == r.schemas.end() ? "-" : sch->second.name;
    double rate = 0;
    std::string span = "-";
    if (n > 0) {
      const auto [t0, t1] = range.at(id);
      if (t1 > t0) rate = static_cast<double>(n - 1) / (static_cast<double>(t1 - t0) * 1e-9);
      span = Seconds(t0) + " .. " + Seconds(t1);
    }
    std::snprintf(line, sizeof line, "%-22s %-28s %10" PRIu64 " %12.3f %10" PRIu64 " %s\n",
                  ch.topic.c_str(), type.c_str(), static_cast<std::uint64_t>(n), rate,
                  bytes.count(id) != 0 ? bytes.at(id) : 0, span.c_str());
    out << line;
  }
  out << "total: " << r.messages << " messages on " << r.channels.size() << " channels\n";
  return 0;
}

}  // namespace quadsmc::recorder
