#pragma once
// Shared by fuzz_codec and fuzz_cdr: the oracle for quadsmc::msg::Decode on one wire sample.
//
// For each wire struct (idl/quadsmc/msg.idl) the field lists below name every double, so the
// oracle can say independently of codec.cpp what Decode must do:
//   * accept exactly when every double is finite (and Telemetry.phase is 0..2);
//   * on accept: every value-type field equals the wire field bit for bit, and Encode of the
//     decoded value (with the sample's own vehicle_id/variant/t) gives back the same wire fields;
//   * on reject: *out is untouched, `reason` is "<Struct>.<field>: ..." and the verdict does not
//     depend on whether a reason was asked for.
// Status has no Decode (nodes read it field by field): its text fields go through GetText /
// SetText, which must stay within the field and round-trip.
// The receivers' validators (validate.hpp) must accept exactly when the vehicle matches, the
// tick is inside [min_tick, max_tick], the variant is a running one (Command, Telemetry), Decode
// accepts and (Command) every value is within its bound; on accept they return Decode's value.
// Any violation aborts (a finding).
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/validate.hpp"

namespace quadsmc::fuzz {

// X(wire_field, value_field) for the doubles copied one to one.
#define QUADSMC_FUZZ_PLANTSTATE(X)                                                            \
  X(x, x) X(y, y) X(z, z) X(vx, vx) X(vy, vy) X(vz, vz) X(theta, theta) X(theta_rate, theta_rate) \
  X(psi, psi) X(psi_rate, psi_rate)
#define QUADSMC_FUZZ_REFERENCE(X)                                                              \
  X(vx, vx) X(vy, vy) X(ax, ax) X(ay, ay) X(psi, psi) X(psi_rate, psi_rate)                    \
  X(psi_accel, psi_accel) X(theta, theta) X(theta_rate, theta_rate) X(theta_accel, theta_accel)
#define QUADSMC_FUZZ_COMMAND(X)                                                                \
  X(yaw_rate, yaw_rate) X(forward_accel, forward_accel) X(tau1, tau1) X(tau3, tau3) X(tau4, tau4)
#define QUADSMC_FUZZ_WRENCH(X) \
  X(tau_d1) X(tau_d2) X(tau_d3) X(tau_d4) X(fx) X(fy) X(fz)
#define QUADSMC_FUZZ_SURFACES(X)                                                               \
  X(x0) X(x1) X(x2) X(z1) X(s1) X(s2) X(s2dot) X(alpha1) X(u0) X(u1) X(u1_bar) X(u1_tilde) X(nu) \
  X(sigma_max) X(delta1_hat) X(delta2_hat) X(d2)

[[noreturn]] inline void Finding(const char* target, const std::string& what) {
  std::fprintf(stderr, "%s: FINDING: %s\n", target, what.c_str());
  std::fflush(stderr);
  std::abort();
}

inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class V>
bool Untouched(const V& v, unsigned char pattern) {
  const auto* p = reinterpret_cast<const unsigned char*>(&v);
  for (std::size_t i = 0; i < sizeof v; ++i) {
    if (p[i] != pattern) return false;
  }
  return true;
}

/// Runs both Decode forms and checks the verdict, the reason and the untouched output.
/// Returns the verdict; *out holds the decoded value when true.
template <class Wire, class V, class... Extra>
bool DecodeChecked(const char* target, const char* name, const Wire& in, bool expect_ok, V* out,
                   Extra*... extra) {
  constexpr unsigned char kPattern = 0xA5;
  V probe;
  std::memset(static_cast<void*>(&probe), kPattern, sizeof probe);
  const bool quiet = quadsmc::msg::Decode(in, &probe, extra...);
  std::string reason;
  std::memset(static_cast<void*>(out), kPattern, sizeof *out);
  const bool ok = quadsmc::msg::Decode(in, out, extra..., &reason);
  if (ok != quiet) Finding(target, std::string(name) + ": verdict depends on the reason pointer");
  if (ok != expect_ok) {
    Finding(target, std::string(name) + ": Decode " + (ok ? "accepted" : "rejected") +
                        " a sample the oracle " + (expect_ok ? "accepts" : "rejects") +
                        " (reason '" + reason + "')");
  }
  if (!ok) {
    if (!Untouched(*out, kPattern)) Finding(target, std::string(name) + ": rejected but *out written");
    if (reason.rfind(std::string(name) + ".", 0) != 0) {
      Finding(target, std::string(name) + ": reason does not name the field: '" + reason + "'");
    }
  }
  return ok;
}

inline void CheckPlantState(const char* target, const quadsmc_msg_PlantState& in) {
  bool finite = std::isfinite(in.t);
#define X(w, v) finite = finite && std::isfinite(in.w);
  QUADSMC_FUZZ_PLANTSTATE(X)
#undef X
  PlantState out;
  if (!DecodeChecked(target, "PlantState", in, finite, &out)) return;
  if (out.tick != in.tick) Finding(target, "PlantState.tick changed");
  const quadsmc_msg_PlantState back = quadsmc::msg::Encode(out, in.vehicle_id, in.t);
#define X(w, v)                                                                             \
  if (!SameBits(out.v, in.w) || !SameBits(back.w, in.w)) Finding(target, "PlantState." #w " not bit-exact");
  QUADSMC_FUZZ_PLANTSTATE(X)
#undef X
  if (back.tick != in.tick || back.vehicle_id != in.vehicle_id || !SameBits(back.t, in.t)) {
    Finding(target, "PlantState key/tick/t not preserved");
  }
}

inline void CheckReference(const char* target, const quadsmc_msg_Reference& in) {
  bool finite = std::isfinite(in.t);
#define X(w, v) finite = finite && std::isfinite(in.w);
  QUADSMC_FUZZ_REFERENCE(X)
#undef X
  Reference out;
  if (!DecodeChecked(target, "Reference", in, finite, &out)) return;
  const quadsmc_msg_Reference back = quadsmc::msg::Encode(out, in.vehicle_id, in.t);
#define X(w, v)                                                                            \
  if (!SameBits(out.v, in.w) || !SameBits(back.w, in.w)) Finding(target, "Reference." #w " not bit-exact");
  QUADSMC_FUZZ_REFERENCE(X)
#undef X
  if (out.tick != in.tick || back.tick != in.tick || back.vehicle_id != in.vehicle_id) {
    Finding(target, "Reference key/tick not preserved");
  }
}

inline void CheckCommand(const char* target, const quadsmc_msg_Command& in) {
  bool finite = std::isfinite(in.t);
#define X(w, v) finite = finite && std::isfinite(in.w);
  QUADSMC_FUZZ_COMMAND(X)
#undef X
  Command out;
  if (!DecodeChecked(target, "Command", in, finite, &out)) return;
  const quadsmc_msg_Command back = quadsmc::msg::Encode(out, in.vehicle_id, in.variant, in.t);
#define X(w, v)                                                                          \
  if (!SameBits(out.v, in.w) || !SameBits(back.w, in.w)) Finding(target, "Command." #w " not bit-exact");
  QUADSMC_FUZZ_COMMAND(X)
#undef X
  if (out.tick != in.tick || back.tick != in.tick || back.variant != in.variant) {
    Finding(target, "Command tick/variant not preserved");
  }
}

inline void CheckDisturbance(const char* target, const quadsmc_msg_Disturbance& in) {
  bool finite = std::isfinite(in.t);
#define X(f) finite = finite && std::isfinite(in.start.f) && std::isfinite(in.mid.f) && \
                      std::isfinite(in.end.f);
  QUADSMC_FUZZ_WRENCH(X)
#undef X
  DisturbanceSample out;
  if (!DecodeChecked(target, "Disturbance", in, finite, &out)) return;
  const quadsmc_msg_Disturbance back = quadsmc::msg::Encode(out, in.vehicle_id, in.t);
#define X(f)                                                                           \
  if (!SameBits(out.start.f, in.start.f) || !SameBits(out.mid.f, in.mid.f) ||        \
      !SameBits(out.end.f, in.end.f) || !SameBits(back.start.f, in.start.f) ||       \
      !SameBits(back.mid.f, in.mid.f) || !SameBits(back.end.f, in.end.f)) {          \
    Finding(target, "Disturbance." #f " not bit-exact");                              \
  }
  QUADSMC_FUZZ_WRENCH(X)
#undef X
  if (out.tick != in.tick || back.tick != in.tick) Finding(target, "Disturbance tick changed");
}

inline void CheckTelemetry(const char* target, const quadsmc_msg_Telemetry& in) {
  bool ok = std::isfinite(in.t);
#define X(f) ok = ok && std::isfinite(in.f);
  QUADSMC_FUZZ_SURFACES(X)
  X(yaw_rate) X(forward_accel) X(tau1) X(tau3) X(tau4)
#undef X
  ok = ok && in.phase >= 0 && in.phase <= 2;
  SlidingTelemetry surfaces;
  Command command;
  constexpr unsigned char kPattern = 0xA5;
  std::memset(static_cast<void*>(&command), kPattern, sizeof command);
  if (!DecodeChecked(target, "Telemetry", in, ok, &surfaces, &command)) {
    // DecodeChecked re-fills only its first output; command was filled once above and must
    // still hold the pattern after both rejected calls.
    if (!Untouched(command, kPattern)) Finding(target, "Telemetry: rejected but *command written");
    return;
  }
  const quadsmc_msg_Telemetry back =
      quadsmc::msg::Encode(surfaces, command, in.vehicle_id, in.variant, in.t);
#define X(f)                                                                                \
  if (!SameBits(surfaces.f, in.f) || !SameBits(back.f, in.f)) Finding(target, "Telemetry." #f " not bit-exact");
  QUADSMC_FUZZ_SURFACES(X)
#undef X
#define X(f)                                                                                \
  if (!SameBits(command.f, in.f) || !SameBits(back.f, in.f)) Finding(target, "Telemetry." #f " not bit-exact");
  X(yaw_rate) X(forward_accel) X(tau1) X(tau3) X(tau4)
#undef X
  if (surfaces.tick != in.tick || command.tick != in.tick || back.phase != in.phase ||
      static_cast<std::int32_t>(surfaces.phase) != in.phase) {
    Finding(target, "Telemetry tick/phase not preserved");
  }
}

template <std::size_t N>
void CheckText(const char* target, const char* name, const char (&field)[N]) {
  const std::string text = quadsmc::msg::GetText(field);
  if (text.size() > N || text.find('\0') != std::string::npos) {
    Finding(target, std::string("Status.") + name + ": GetText overran the field");
  }
  char copy[N];
  quadsmc::msg::SetText(copy, text);
  if (copy[N - 1] != '\0') Finding(target, std::string("Status.") + name + ": SetText left no NUL");
  const std::string again = quadsmc::msg::GetText(copy);
  // A field filled to the last byte loses that byte (SetText keeps a terminating NUL).
  if (again != text.substr(0, N - 1)) {
    Finding(target, std::string("Status.") + name + ": SetText/GetText do not round-trip");
  }
}

inline void CheckStatus(const char* target, const quadsmc_msg_Status& in) {
  CheckText(target, "host", in.host);
  CheckText(target, "version", in.version);
  CheckText(target, "config_hash", in.config_hash);
  CheckText(target, "detail", in.detail);
}

/// The receiver's expectation and running variants for a sample, chosen by `mode` (0..3): the
/// sample's own vehicle/tick/variant (only the values decide), a window around the tick (edges of
/// the int64 range included), another vehicle, or no running variant.
struct Context {
  quadsmc::msg::Expectation e;
  std::vector<std::int32_t> variants;
};

inline Context MakeContext(int mode, std::int32_t vehicle, std::int64_t tick, std::int32_t variant) {
  Context c;
  c.e.vehicle_id = vehicle;
  c.e.min_tick = tick;
  c.e.max_tick = tick;
  c.variants = {variant};
  switch (mode & 3) {
    case 1:
      c.e.min_tick = tick > INT64_MIN + 5 ? tick - 5 : INT64_MIN;
      c.e.max_tick = tick < INT64_MAX - 1 ? tick + 1 : INT64_MAX;
      c.variants = {static_cast<std::int32_t>(static_cast<std::uint32_t>(variant) - 1u), variant, 7};
      break;
    case 2:
      c.e.vehicle_id = vehicle ^ 1;
      break;
    case 3:
      c.variants.clear();
      c.e.min_tick = tick < INT64_MAX ? tick + 1 : tick;  // stale unless at the int64 edge
      c.e.max_tick = INT64_MAX;
      break;
    default:
      break;
  }
  return c;
}

inline bool InWindow(const Context& c, std::int32_t vehicle, std::int64_t tick) {
  return vehicle == c.e.vehicle_id && tick >= c.e.min_tick && tick <= c.e.max_tick;
}

inline bool Running(const Context& c, std::int32_t variant) {
  for (const std::int32_t v : c.variants) {
    if (v == variant) return true;
  }
  return false;
}

inline void Verdict(const char* target, const char* name, const std::string& reason, bool expect) {
  if (reason.empty() != expect) {
    Finding(target, std::string("Validate") + name + ": " + (reason.empty() ? "accepted" : "rejected") +
                        " a sample the oracle " + (expect ? "accepts" : "rejects") + " ('" +
                        reason + "')");
  }
  if (!reason.empty() && reason.rfind(std::string(name) + "(", 0) != 0) {
    Finding(target, std::string("Validate") + name + ": reason does not name the sample: '" +
                        reason + "'");
  }
}

// Value types made of 8-byte fields only (no padding).
template <class V>
bool SameValue(const V& a, const V& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

inline void CheckValidators(const char* target, int type, const void* sample, int mode) {
  namespace d = quadsmc::msg;
  switch (type) {
    case 0: {
      const auto& m = *static_cast<const quadsmc_msg_PlantState*>(sample);
      const Context c = MakeContext(mode, m.vehicle_id, m.tick, 0);
      PlantState want, got;
      const bool ok = d::Decode(m, &want);
      const std::string r = d::ValidatePlantState(m, c.e, &got);
      Verdict(target, "PlantState", r, ok && InWindow(c, m.vehicle_id, m.tick));
      if (r.empty() && !SameValue(want, got)) Finding(target, "ValidatePlantState: value differs");
      break;
    }
    case 1: {
      const auto& m = *static_cast<const quadsmc_msg_Reference*>(sample);
      const Context c = MakeContext(mode, m.vehicle_id, m.tick, 0);
      Reference want, got;
      const bool ok = d::Decode(m, &want);
      const std::string r = d::ValidateReference(m, c.e, &got);
      Verdict(target, "Reference", r, ok && InWindow(c, m.vehicle_id, m.tick));
      if (r.empty() && !SameValue(want, got)) Finding(target, "ValidateReference: value differs");
      break;
    }
    case 2: {
      const auto& m = *static_cast<const quadsmc_msg_Disturbance*>(sample);
      const Context c = MakeContext(mode, m.vehicle_id, m.tick, 0);
      DisturbanceSample want, got;
      const bool ok = d::Decode(m, &want);
      const std::string r = d::ValidateDisturbance(m, c.e, &got);
      Verdict(target, "Disturbance", r, ok && InWindow(c, m.vehicle_id, m.tick));
      if (r.empty() && !SameValue(want, got)) Finding(target, "ValidateDisturbance: value differs");
      break;
    }
    case 3: {
      const auto& m = *static_cast<const quadsmc_msg_Command*>(sample);
      const Context c = MakeContext(mode, m.vehicle_id, m.tick, m.variant);
      Command want, got;
      const bool ok = d::Decode(m, &want);
      const bool bounded = ok && std::fabs(want.forward_accel) <= d::kMaxForwardAccel &&
                           std::fabs(want.yaw_rate) <= d::kMaxYawRate &&
                           std::fabs(want.tau1) <= d::kMaxThrust &&
                           std::fabs(want.tau3) <= d::kMaxMoment &&
                           std::fabs(want.tau4) <= d::kMaxMoment;
      const std::string r = d::ValidateCommand(m, c.e, c.variants, &got);
      Verdict(target, "Command", r,
              bounded && InWindow(c, m.vehicle_id, m.tick) && Running(c, m.variant));
      if (r.empty() && !SameValue(want, got)) Finding(target, "ValidateCommand: value differs");
      break;
    }
    case 4: {
      const auto& m = *static_cast<const quadsmc_msg_Telemetry*>(sample);
      const Context c = MakeContext(mode, m.vehicle_id, m.tick, m.variant);
      SlidingTelemetry ws, gs;
      Command wc, gc;
      const bool ok = d::Decode(m, &ws, &wc);
      const std::string r = d::ValidateTelemetry(m, c.e, c.variants, &gs, &gc);
      Verdict(target, "Telemetry", r, ok && InWindow(c, m.vehicle_id, m.tick) && Running(c, m.variant));
      if (r.empty()) {
        bool same = ws.tick == gs.tick && ws.phase == gs.phase && SameValue(wc, gc);
#define X(f) same = same && SameBits(ws.f, gs.f);
        QUADSMC_FUZZ_SURFACES(X)
#undef X
        if (!same) Finding(target, "ValidateTelemetry: value differs");
      }
      break;
    }
    default:
      break;  // Status has no validator
  }
}

/// Number of wire types and the per-index dispatch (index order = msg.idl order).
inline constexpr int kWireTypes = 6;

inline void CheckSample(const char* target, int type, const void* sample) {
  switch (type) {
    case 0: CheckPlantState(target, *static_cast<const quadsmc_msg_PlantState*>(sample)); break;
    case 1: CheckReference(target, *static_cast<const quadsmc_msg_Reference*>(sample)); break;
    case 2: CheckDisturbance(target, *static_cast<const quadsmc_msg_Disturbance*>(sample)); break;
    case 3: CheckCommand(target, *static_cast<const quadsmc_msg_Command*>(sample)); break;
    case 4: CheckTelemetry(target, *static_cast<const quadsmc_msg_Telemetry*>(sample)); break;
    default: CheckStatus(target, *static_cast<const quadsmc_msg_Status*>(sample)); break;
  }
}

}  // namespace quadsmc::fuzz
