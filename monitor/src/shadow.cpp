#include "quadsmc/monitor/shadow.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <utility>

namespace quadsmc::monitor {
namespace {
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

double MaxSeen(const std::vector<double>& ring) {
  double m = 0;
  for (double v : ring) {
    if (!std::isnan(v)) m = std::max(m, v);
  }
  return m;
}
}  // namespace

ShadowTracker::ShadowTracker(std::vector<std::int32_t> variants, Tick window)
    : window_(std::max<Tick>(1, window)) {
  entries_.resize(variants.size());
  rings_.resize(variants.size());
  for (std::size_t i = 0; i < variants.size(); ++i) {
    entries_[i].variant = variants[i];
    rings_[i].du1.assign(static_cast<std::size_t>(window_), kNan);
    rings_[i].dyaw.assign(static_cast<std::size_t>(window_), kNan);
  }
}

void ShadowTracker::Begin(Tick k, std::int32_t applied_variant, const Command& applied) {
  tick_ = k;
  applied_ = applied;
  for (ShadowEntry& e : entries_) {
    e.applied = e.variant == applied_variant;
    e.seen = e.applied;
    e.du1 = e.applied ? 0.0 : kNan;
    e.dyaw = e.applied ? 0.0 : kNan;
  }
}

void ShadowTracker::Offer(std::int32_t variant, const Command& offered) {
  for (ShadowEntry& e : entries_) {
    if (e.variant != variant || e.applied) continue;
    e.seen = true;
    e.du1 = std::abs(offered.forward_accel - applied_.forward_accel);
    e.dyaw = std::abs(offered.yaw_rate - applied_.yaw_rate);
  }
}

void ShadowTracker::End() {
  const auto slot = static_cast<std::size_t>(tick_ % window_);
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    ShadowEntry& e = entries_[i];
    Ring& r = rings_[i];
    const double old_du1 = r.du1[slot];
    const double old_dyaw = r.dyaw[slot];
    r.du1[slot] = e.du1;
    r.dyaw[slot] = e.dyaw;
    // The running maxima: a new value can only raise them; a leaving one that was the maximum
    // forces a rescan of the window (rare: the maximum is usually not the oldest value).
    if (!std::isnan(old_du1) && old_du1 >= e.du1_max) {
      e.du1_max = MaxSeen(r.du1);
    } else if (!std::isnan(e.du1)) {
      e.du1_max = std::max(e.du1_max, e.du1);
    }
    if (!std::isnan(old_dyaw) && old_dyaw >= e.dyaw_max) {
      e.dyaw_max = MaxSeen(r.dyaw);
    } else if (!std::isnan(e.dyaw)) {
      e.dyaw_max = std::max(e.dyaw_max, e.dyaw);
    }
  }
}

ShadowWriter::ShadowWriter(const std::string& path, const std::vector<std::string>& names)
    : path_(path) {
  f_ = std::fopen(path.c_str(), "w");
  if (f_ == nullptr) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  std::string h = "step,t";
  for (const std::string& n : names) {
    for (const char* c : {"_du1", "_dyaw", "_du1_max", "_dyaw_max", "_applied"}) h += "," + n + c;
  }
  h += "\n";
  if (std::fputs(h.c_str(), f_) < 0) throw std::runtime_error("write failed: " + path_);
}

ShadowWriter::~ShadowWriter() {
  if (f_ != nullptr) std::fclose(f_);
}

void ShadowWriter::Write(double t, const ShadowTracker& tracker) {
  char buf[1024];
  char* const end = buf + sizeof buf - 8;
  char* q = std::to_chars(buf, end, static_cast<long long>(tracker.tick())).ptr;
  *q++ = ',';
  q = std::to_chars(q, end, t).ptr;
  for (const ShadowEntry& e : tracker.entries()) {
    if (end - q < 5 * 26) break;  // more hot variants than fit a row: never with five laws
    for (double v : {e.du1, e.dyaw, e.du1_max, e.dyaw_max}) {
      *q++ = ',';
      if (std::isnan(v)) {
        for (const char* n = "nan"; *n != '\0'; ++n) *q++ = *n;
      } else {
        q = std::to_chars(q, end, v).ptr;
      }
    }
    *q++ = ',';
    *q++ = e.applied ? '1' : '0';
  }
  *q++ = '\n';
  const auto n = static_cast<std::size_t>(q - buf);
  if (std::fwrite(buf, 1, n, f_) != n) throw std::runtime_error("write failed: " + path_);
}

void ShadowWriter::Flush() {
  if (f_ != nullptr && std::fflush(f_) != 0) throw std::runtime_error("write failed: " + path_);
}

}  // namespace quadsmc::monitor
