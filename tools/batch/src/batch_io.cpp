#include "batch_io.hpp"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

namespace quadsmc::batch {
namespace {

std::string Number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

/// A CSV field: quoted (with "" for ") when it holds a comma, a quote or a newline.
std::string Field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"') q += '"';
    q += c == '\n' ? ' ' : c;
  }
  return q + "\"";
}

}  // namespace

std::string ResultsHeader(const Grid& g) {
  std::string h = "cell";
  for (const Sweep& s : g.sweeps) h += "," + Field(s.key);
  h += ",seed,variant";
  const monitor::Metrics none;
  for (const auto& [name, v] : sim::SummaryMetrics(none)) h += "," + name;
  for (const auto& [name, v] : sim::PathMetrics(none)) h += "," + name;
  return h + ",all_finite,pass,failures,first_failure";
}

ResultRow RowOf(const Cell& c, const sim::RunResult& r, bool ran, const std::string& error) {
  std::string t = std::to_string(c.index);
  for (const std::string& v : c.values) t += "," + Field(v);
  t += "," + std::to_string(c.seed) + "," + c.variant;
  const monitor::Metrics& m = r.monitor.m;
  for (const auto& [name, v] : sim::SummaryMetrics(m)) t += "," + (ran ? Number(v) : "");
  for (const auto& [name, v] : sim::PathMetrics(m)) t += "," + (ran ? Number(v) : "");
  if (!ran) return {c.index, t + ",,error,," + Field("error: " + error)};
  t += m.all_finite ? ",1" : ",0";
  t += r.verdict.pass ? ",1," : ",0,";
  t += std::to_string(r.verdict.failures.size()) + ",";
  t += r.verdict.failures.empty() ? "" : Field(r.verdict.failures.front());
  return {c.index, t};
}

void WriteResults(const std::string& path, const Grid& g, const std::vector<ResultRow>& rows) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << ResultsHeader(g) << '\n';
  for (const ResultRow& r : rows) f << r.text << '\n';
  f.flush();
  if (!f) throw std::runtime_error("write failed: " + path);
}

std::string CellDir(const std::string& out, std::size_t cell) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06zu", cell);
  return out + "/cells/" + buf;
}

void WriteBatchJson(const std::string& path, const BatchInfo& info) {
  nlohmann::ordered_json j;
  j["config"] = info.config;
  j["config_hash"] = info.config_hash;
  j["sets"] = info.sets;
  nlohmann::ordered_json sweeps = nlohmann::ordered_json::array();
  for (const Sweep& s : info.grid.sweeps) {
    sweeps.push_back({{"spec", s.spec}, {"key", s.key}, {"lo", s.lo}, {"hi", s.hi}, {"n", s.n},
                      {"values", s.values}});
  }
  j["grid"] = {{"sweeps", sweeps},
               {"seeds", info.grid.seeds},
               {"variants", info.grid.variants},
               {"cells", info.grid.size()},
               {"order", "variants, then the sweeps in order, then seeds (fastest)"}};
  j["shard"] = {{"index", info.shard.index}, {"count", info.shard.count},
                {"first_cell", info.first}, {"end_cell", info.last}};
  if (!info.merged.empty()) j["merged"] = info.merged;
  j["runs"] = info.last - info.first;
  j["passed"] = info.passed;
  j["failed"] = info.failed;
  j["errors"] = info.errors;
  double mean = 0, max = 0;
  for (const double w : info.cell_wall_s) {
    mean += w;
    max = std::max(max, w);
  }
  if (!info.cell_wall_s.empty()) mean /= static_cast<double>(info.cell_wall_s.size());
  j["timings"] = {{"jobs", info.jobs},
                  {"load_s", info.load_s},
                  {"run_s", info.run_s},
                  {"total_s", info.total_s},
                  {"cell_mean_s", mean},
                  {"cell_max_s", max},
                  {"runs_per_s", info.run_s > 0 ? static_cast<double>(info.last - info.first) /
                                                      info.run_s
                                                : 0.0}};
  std::ofstream f(path, std::ios::trunc);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << j.dump(2) << '\n';
  if (!f) throw std::runtime_error("write failed: " + path);
}

BatchInfo ReadBatchJson(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw BatchError(path + ": cannot read (not a batch output directory?)");
  BatchInfo b;
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    b.config = j.at("config").get<std::string>();
    b.config_hash = j.at("config_hash").get<std::string>();
    b.sets = j.at("sets").get<std::vector<std::string>>();
    for (const auto& s : j.at("grid").at("sweeps")) {
      Sweep w;
      w.spec = s.at("spec").get<std::string>();
      w.key = s.at("key").get<std::string>();
      w.lo = s.at("lo").get<double>();
      w.hi = s.at("hi").get<double>();
      w.n = s.at("n").get<int>();
      w.values = s.at("values").get<std::vector<std::string>>();
      b.grid.sweeps.push_back(w);
    }
    b.grid.seeds = j.at("grid").at("seeds").get<std::vector<std::uint64_t>>();
    b.grid.variants = j.at("grid").at("variants").get<std::vector<std::string>>();
    b.shard.index = j.at("shard").at("index").get<int>();
    b.shard.count = j.at("shard").at("count").get<int>();
    b.first = j.at("shard").at("first_cell").get<std::size_t>();
    b.last = j.at("shard").at("end_cell").get<std::size_t>();
    b.jobs = j.at("timings").at("jobs").get<int>();
    b.passed = j.at("passed").get<std::size_t>();
    b.failed = j.at("failed").get<std::size_t>();
    b.errors = j.at("errors").get<std::size_t>();
    b.load_s = j.at("timings").at("load_s").get<double>();
    b.run_s = j.at("timings").at("run_s").get<double>();
    b.total_s = j.at("timings").at("total_s").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw BatchError(path + ": not a batch.json of quadsmc batch: " + e.what());
  }
  return b;
}

}  // namespace quadsmc::batch
