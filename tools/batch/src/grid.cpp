// The grid of a batch: sweeps, shards, cells and their overrides.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "quadsmc/batch/batch.hpp"

namespace quadsmc::batch {
namespace {

/// The shortest %g text that reads back as `v`.
std::string ShortestText(double v) {
  char buf[40];
  for (int p = 1; p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

bool ParseDouble(const std::string& s, double* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(*v);
}

bool ParseInt(const std::string& s, long* v) {
  if (s.empty()) return false;
  char* end = nullptr;
  *v = std::strtol(s.c_str(), &end, 10);
  return end == s.c_str() + s.size();
}

}  // namespace

Sweep ParseSweep(const std::string& spec) {
  auto bad = [&spec](const std::string& why) { return BatchError("--sweep " + spec + ": " + why); };
  Sweep s;
  s.spec = spec;
  const std::size_t eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) throw bad("expected key=lo:hi:n");
  s.key = spec.substr(0, eq);
  const std::string range = spec.substr(eq + 1);
  const std::size_t c1 = range.find(':');
  const std::size_t c2 = c1 == std::string::npos ? c1 : range.find(':', c1 + 1);
  if (c2 == std::string::npos || range.find(':', c2 + 1) != std::string::npos) {
    throw bad("expected key=lo:hi:n (got '" + range + "' after the key)");
  }
  long n = 0;
  if (!ParseDouble(range.substr(0, c1), &s.lo)) throw bad(s.key + ": lo is not a number");
  if (!ParseDouble(range.substr(c1 + 1, c2 - c1 - 1), &s.hi)) {
    throw bad(s.key + ": hi is not a number");
  }
  if (!ParseInt(range.substr(c2 + 1), &n)) throw bad(s.key + ": n is not an integer");
  if (s.lo > s.hi) throw bad(s.key + ": lo > hi");
  if (n < 1) throw bad(s.key + ": n must be >= 1");
  if (n > 1000000) throw bad(s.key + ": n must be <= 1000000");
  if (n > 1 && s.lo == s.hi) throw bad(s.key + ": lo = hi with n > 1 repeats one value");
  s.n = static_cast<int>(n);
  for (int i = 0; i < s.n; ++i) {
    const double v = s.n == 1 ? s.lo
                              : (i == s.n - 1 ? s.hi : s.lo + (s.hi - s.lo) * i / (s.n - 1));
    s.values.push_back(ShortestText(v));
  }
  return s;
}

Shard ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  long i = 0, n = 0;
  if (slash == std::string::npos || !ParseInt(text.substr(0, slash), &i) ||
      !ParseInt(text.substr(slash + 1), &n) || n < 1 || i < 1 || i > n || n > 1000000) {
    throw BatchError("--shard " + text + ": expected i/n with 1 <= i <= n");
  }
  return {static_cast<int>(i), static_cast<int>(n)};
}

void ShardRange(const Shard& s, std::size_t total, std::size_t* first, std::size_t* last) {
  const auto n = static_cast<std::size_t>(s.count);
  const auto i = static_cast<std::size_t>(s.index);
  *first = total * (i - 1) / n;
  *last = total * i / n;
}

std::size_t Grid::size() const {
  std::size_t n = seeds.size() * variants.size();
  for (const Sweep& s : sweeps) n *= s.values.size();
  return n;
}

Cell CellAt(const Grid& g, std::size_t index) {
  Cell c;
  c.index = index;
  std::size_t rest = index;
  c.seed = g.seeds[rest % g.seeds.size()];  // seeds vary fastest, then the last sweep, ...
  rest /= g.seeds.size();
  c.values.resize(g.sweeps.size());
  for (std::size_t j = g.sweeps.size(); j-- > 0;) {
    const std::vector<std::string>& vals = g.sweeps[j].values;
    c.values[j] = vals[rest % vals.size()];
    rest /= vals.size();
  }
  c.variant = g.variants[rest];
  return c;
}

std::vector<std::string> CellOverrides(const Grid& g, const Cell& c,
                                       const std::vector<std::string>& user_sets) {
  std::vector<std::string> o = user_sets;
  for (std::size_t j = 0; j < g.sweeps.size(); ++j) o.push_back(g.sweeps[j].key + "=" + c.values[j]);
  o.push_back("scenario.random_seed=" + std::to_string(c.seed));
  o.push_back("variants.initial=" + c.variant);
  return o;
}

}  // namespace quadsmc::batch
