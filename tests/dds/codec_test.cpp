// Codecs: bit-exact round trips and rejection of non-finite values (no DDS calls).
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/status.hpp"

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace quadsmc::msg {
namespace {

using ::quadsmc::dds::test::Bits;

// Values whose bits a lossy path would change: signed zero, subnormals, extremes, inexact
// fractions, neighbours of 1.
const std::vector<double> kTricky = {-0.0,
                                     0.0,
                                     std::numeric_limits<double>::denorm_min(),
                                     -DBL_MIN,
                                     DBL_MAX,
                                     -DBL_MAX,
                                     0.1,
                                     1.0 / 3.0,
                                     std::nextafter(1.0, 2.0),
                                     std::nextafter(1.0, 0.0),
                                     -123456.789e-200,
                                     6.02214076e23,
                                     -2.5e-310,
                                     3.141592653589793};
double Tricky(std::size_t i) { return kTricky[i % kTricky.size()]; }

const std::vector<double> kNonFinite = {
    std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::quiet_NaN(),
    std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};

template <class Value, class Msg>
struct Field {
  const char* name;
  double Value::*value;
  double Msg::*msg;
};

// ---------------------------------------------------------------------------------- PlantState

const std::vector<Field<PlantState, quadsmc_msg_PlantState>> kPlantFields = {
    {"x", &PlantState::x, &quadsmc_msg_PlantState::x},
    {"y", &PlantState::y, &quadsmc_msg_PlantState::y},
    {"z", &PlantState::z, &quadsmc_msg_PlantState::z},
    {"vx", &PlantState::vx, &quadsmc_msg_PlantState::vx},
    {"vy", &PlantState::vy, &quadsmc_msg_PlantState::vy},
    {"vz", &PlantState::vz, &quadsmc_msg_PlantState::vz},
    {"theta", &PlantState::theta, &quadsmc_msg_PlantState::theta},
    {"theta_rate", &PlantState::theta_rate, &quadsmc_msg_PlantState::theta_rate},
    {"psi", &PlantState::psi, &quadsmc_msg_PlantState::psi},
    {"psi_rate", &PlantState::psi_rate, &quadsmc_msg_PlantState::psi_rate}};

TEST(CodecTest, PlantStateRoundTripsBitExact) {
  for (std::size_t shift = 0; shift < kTricky.size(); ++shift) {
    // GIVEN a state whose every double is a tricky value
    PlantState in;
    in.tick = std::numeric_limits<Tick>::max() - static_cast<Tick>(shift);
    for (std::size_t i = 0; i < kPlantFields.size(); ++i) {
      in.*kPlantFields[i].value = Tricky(i + shift);
    }
    // WHEN it is encoded and decoded
    const quadsmc_msg_PlantState msg = Encode(in, 7, Tricky(shift + 3));
    PlantState out;
    std::string reason;
    ASSERT_TRUE(Decode(msg, &out, &reason)) << reason;
    // THEN key, time and every bit survive
    EXPECT_EQ(msg.vehicle_id, 7);
    EXPECT_EQ(msg.tick, in.tick);
    EXPECT_EQ(Bits(msg.t), Bits(Tricky(shift + 3)));
    EXPECT_EQ(out.tick, in.tick);
    for (const auto& f : kPlantFields) {
      EXPECT_EQ(Bits(msg.*f.msg), Bits(in.*f.value)) << f.name;
      EXPECT_EQ(Bits(out.*f.value), Bits(in.*f.value)) << f.name;
    }
  }
}

TEST(CodecTest, PlantStateRejectsEveryNonFiniteField) {
  PlantState sentinel;
  sentinel.tick = 42;
  sentinel.x = 1.5;
  const quadsmc_msg_PlantState good = Encode(PlantState{}, 1, 0.25);
  for (const double bad : kNonFinite) {
    for (const auto& f : kPlantFields) {
      quadsmc_msg_PlantState msg = good;
      msg.*f.msg = bad;
      PlantState out = sentinel;
      std::string reason;
      EXPECT_FALSE(Decode(msg, &out, &reason)) << f.name;
      EXPECT_EQ(reason.rfind(std::string("PlantState.") + f.name + ": not finite", 0), 0u)
          << reason;
      EXPECT_EQ(out.tick, 42) << "output must stay untouched";
      EXPECT_EQ(out.x, 1.5);
    }
    quadsmc_msg_PlantState msg = good;
    msg.t = bad;
    PlantState out;
    std::string reason;
    EXPECT_FALSE(Decode(msg, &out, &reason));
    EXPECT_NE(reason.find("PlantState.t: not finite"), std::string::npos) << reason;
  }
}

TEST(CodecTest, ReasonNamesTheKindOfNonFinite) {
  quadsmc_msg_PlantState msg = Encode(PlantState{}, 1, 0.0);
  PlantState out;
  std::string reason;
  msg.vx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(Decode(msg, &out, &reason));
  EXPECT_EQ(reason, "PlantState.vx: not finite (nan)");
  msg.vx = -std::numeric_limits<double>::infinity();
  EXPECT_FALSE(Decode(msg, &out, &reason));
  EXPECT_EQ(reason, "PlantState.vx: not finite (-inf)");
  EXPECT_FALSE(Decode(msg, &out));  // reason is optional
}

// ----------------------------------------------------------------------------------- Reference

const std::vector<Field<Reference, quadsmc_msg_Reference>> kReferenceFields = {
    {"vx", &Reference::vx, &quadsmc_msg_Reference::vx},
    {"vy", &Reference::vy, &quadsmc_msg_Reference::vy},
    {"ax", &Reference::ax, &quadsmc_msg_Reference::ax},
    {"ay", &Reference::ay, &quadsmc_msg_Reference::ay},
    {"psi", &Reference::psi, &quadsmc_msg_Reference::psi},
    {"psi_rate", &Reference::psi_rate, &quadsmc_msg_Reference::psi_rate},
    {"psi_accel", &Reference::psi_accel, &quadsmc_msg_Reference::psi_accel},
    {"theta", &Reference::theta, &quadsmc_msg_Reference::theta},
    {"theta_rate", &Reference::theta_rate, &quadsmc_msg_Reference::theta_rate},
    {"theta_accel", &Reference::theta_accel, &quadsmc_msg_Reference::theta_accel}};

TEST(CodecTest, ReferenceRoundTripsBitExactAndRejectsNonFinite) {
  Reference in;
  in.tick = -5;
  for (std::size_t i = 0; i < kReferenceFields.size(); ++i) {
    in.*kReferenceFields[i].value = Tricky(i + 1);
  }
  const quadsmc_msg_Reference msg = Encode(in, -3, 1e-9);
  Reference out;
  std::string reason;
  ASSERT_TRUE(Decode(msg, &out, &reason)) << reason;
  EXPECT_EQ(msg.vehicle_id, -3);
  EXPECT_EQ(out.tick, -5);
  EXPECT_EQ(Bits(msg.t), Bits(1e-9));
  for (const auto& f : kReferenceFields) {
    EXPECT_EQ(Bits(out.*f.value), Bits(in.*f.value)) << f.name;
    quadsmc_msg_Reference bad = msg;
    bad.*f.msg = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(Decode(bad, &out, &reason)) << f.name;
    EXPECT_EQ(reason, std::string("Reference.") + f.name + ": not finite (nan)");
  }
}

// --------------------------------------------------------------------------------- Disturbance

const std::vector<std::pair<const char*, double Wrench::*>> kWrenchFields = {
    {"tau_d1", &Wrench::tau_d1}, {"tau_d2", &Wrench::tau_d2}, {"tau_d3", &Wrench::tau_d3},
    {"tau_d4", &Wrench::tau_d4}, {"fx", &Wrench::fx},         {"fy", &Wrench::fy},
    {"fz", &Wrench::fz}};
const std::vector<std::pair<const char*, double quadsmc_msg_Wrench::*>> kMsgWrenchFields = {
    {"tau_d1", &quadsmc_msg_Wrench::tau_d1}, {"tau_d2", &quadsmc_msg_Wrench::tau_d2},
    {"tau_d3", &quadsmc_msg_Wrench::tau_d3}, {"tau_d4", &quadsmc_msg_Wrench::tau_d4},
    {"fx", &quadsmc_msg_Wrench::fx},         {"fy", &quadsmc_msg_Wrench::fy},
    {"fz", &quadsmc_msg_Wrench::fz}};
struct WrenchSlot {
  const char* name;
  Wrench DisturbanceSample::*value;
  quadsmc_msg_Wrench quadsmc_msg_Disturbance::*msg;
};
const std::vector<WrenchSlot> kWrenchSlots = {
    {"start", &DisturbanceSample::start, &quadsmc_msg_Disturbance::start},
    {"mid", &DisturbanceSample::mid, &quadsmc_msg_Disturbance::mid},
    {"end", &DisturbanceSample::end, &quadsmc_msg_Disturbance::end}};

TEST(CodecTest, DisturbanceRoundTripsBitExactAndRejectsNonFinite) {
  DisturbanceSample in;
  in.tick = 123456789012345;
  std::size_t k = 0;
  for (const auto& slot : kWrenchSlots) {
    for (const auto& f : kWrenchFields) {
      in.*slot.value.*f.second = Tricky(k++);
    }
  }
  const quadsmc_msg_Disturbance msg = Encode(in, 2, 0.5);
  DisturbanceSample out;
  std::string reason;
  ASSERT_TRUE(Decode(msg, &out, &reason)) << reason;
  EXPECT_EQ(msg.vehicle_id, 2);
  EXPECT_EQ(out.tick, in.tick);
  for (const auto& slot : kWrenchSlots) {
    for (std::size_t i = 0; i < kWrenchFields.size(); ++i) {
      const double sent = in.*slot.value.*kWrenchFields[i].second;
      EXPECT_EQ(Bits(msg.*slot.msg.*kMsgWrenchFields[i].second), Bits(sent));
      EXPECT_EQ(Bits(out.*slot.value.*kWrenchFields[i].second), Bits(sent))
          << slot.name << "." << kWrenchFields[i].first;
      quadsmc_msg_Disturbance bad = msg;
      bad.*slot.msg.*kMsgWrenchFields[i].second = std::numeric_limits<double>::infinity();
      EXPECT_FALSE(Decode(bad, &out, &reason));
      EXPECT_EQ(reason, std::string("Disturbance.") + slot.name + "." + kWrenchFields[i].first +
                            ": not finite (+inf)");
    }
  }
}

// ------------------------------------------------------------------------------------- Command

const std::vector<Field<Command, quadsmc_msg_Command>> kCommandFields = {
    {"yaw_rate", &Command::yaw_rate, &quadsmc_msg_Command::yaw_rate},
    {"forward_accel", &Command::forward_accel, &quadsmc_msg_Command::forward_accel},
    {"tau1", &Command::tau1, &quadsmc_msg_Command::tau1},
    {"tau3", &Command::tau3, &quadsmc_msg_Command::tau3},
    {"tau4", &Command::tau4, &quadsmc_msg_Command::tau4}};

TEST(CodecTest, CommandRoundTripsBitExactAndRejectsNonFinite) {
  Command in;
  in.tick = 99;
  for (std::size_t i = 0; i < kCommandFields.size(); ++i) {
    in.*kCommandFields[i].value = Tricky(i + 5);
  }
  const quadsmc_msg_Command msg = Encode(in, 4, 3, 0.099);
  EXPECT_EQ(msg.vehicle_id, 4);
  EXPECT_EQ(msg.variant, 3);
  EXPECT_EQ(msg.tick, 99);
  Command out;
  std::string reason;
  ASSERT_TRUE(Decode(msg, &out, &reason)) << reason;
  EXPECT_EQ(out.tick, 99);
  for (const auto& f : kCommandFields) {
    EXPECT_EQ(Bits(out.*f.value), Bits(in.*f.value)) << f.name;
    quadsmc_msg_Command bad = msg;
    bad.*f.msg = -std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(Decode(bad, &out, &reason)) << f.name;
    EXPECT_EQ(reason, std::string("Command.") + f.name + ": not finite (nan)");
  }
}

// ----------------------------------------------------------------------------------- Telemetry

const std::vector<Field<SlidingTelemetry, quadsmc_msg_Telemetry>> kSurfaceFields = {
    {"x0", &SlidingTelemetry::x0, &quadsmc_msg_Telemetry::x0},
    {"x1", &SlidingTelemetry::x1, &quadsmc_msg_Telemetry::x1},
    {"x2", &SlidingTelemetry::x2, &quadsmc_msg_Telemetry::x2},
    {"z1", &SlidingTelemetry::z1, &quadsmc_msg_Telemetry::z1},
    {"s1", &SlidingTelemetry::s1, &quadsmc_msg_Telemetry::s1},
    {"s2", &SlidingTelemetry::s2, &quadsmc_msg_Telemetry::s2},
    {"s2dot", &SlidingTelemetry::s2dot, &quadsmc_msg_Telemetry::s2dot},
    {"alpha1", &SlidingTelemetry::alpha1, &quadsmc_msg_Telemetry::alpha1},
    {"u0", &SlidingTelemetry::u0, &quadsmc_msg_Telemetry::u0},
    {"u1", &SlidingTelemetry::u1, &quadsmc_msg_Telemetry::u1},
    {"u1_bar", &SlidingTelemetry::u1_bar, &quadsmc_msg_Telemetry::u1_bar},
    {"u1_tilde", &SlidingTelemetry::u1_tilde, &quadsmc_msg_Telemetry::u1_tilde},
    {"nu", &SlidingTelemetry::nu, &quadsmc_msg_Telemetry::nu},
    {"sigma_max", &SlidingTelemetry::sigma_max, &quadsmc_msg_Telemetry::sigma_max},
    {"delta1_hat", &SlidingTelemetry::delta1_hat, &quadsmc_msg_Telemetry::delta1_hat},
    {"delta2_hat", &SlidingTelemetry::delta2_hat, &quadsmc_msg_Telemetry::delta2_hat},
    {"d2", &SlidingTelemetry::d2, &quadsmc_msg_Telemetry::d2}};
const std::vector<Field<Command, quadsmc_msg_Telemetry>> kTelemetryCommandFields = {
    {"yaw_rate", &Command::yaw_rate, &quadsmc_msg_Telemetry::yaw_rate},
    {"forward_accel", &Command::forward_accel, &quadsmc_msg_Telemetry::forward_accel},
    {"tau1", &Command::tau1, &quadsmc_msg_Telemetry::tau1},
    {"tau3", &Command::tau3, &quadsmc_msg_Telemetry::tau3},
    {"tau4", &Command::tau4, &quadsmc_msg_Telemetry::tau4}};

TEST(CodecTest, TelemetryRoundTripsBitExactForEveryPhase) {
  for (const Phase phase : {Phase::kPreliminary, Phase::kNormal, Phase::kTerminal}) {
    SlidingTelemetry surfaces;
    surfaces.tick = 1000;
    surfaces.phase = phase;
    for (std::size_t i = 0; i < kSurfaceFields.size(); ++i) {
      surfaces.*kSurfaceFields[i].value = Tricky(i + 2);
    }
    Command command;
    command.tick = 1000;
    for (std::size_t i = 0; i < kTelemetryCommandFields.size(); ++i) {
      command.*kTelemetryCommandFields[i].value = Tricky(i + 9);
    }
    const quadsmc_msg_Telemetry msg = Encode(surfaces, command, 1, 2, 1.0);
    EXPECT_EQ(msg.variant, 2);
    EXPECT_EQ(msg.phase, static_cast<std::int32_t>(phase));
    SlidingTelemetry s_out;
    Command c_out;
    std::string reason;
    ASSERT_TRUE(Decode(msg, &s_out, &c_out, &reason)) << reason;
    EXPECT_EQ(s_out.phase, phase);
    EXPECT_EQ(s_out.tick, 1000);
    EXPECT_EQ(c_out.tick, 1000);
    for (const auto& f : kSurfaceFields) {
      EXPECT_EQ(Bits(s_out.*f.value), Bits(surfaces.*f.value)) << f.name;
    }
    for (const auto& f : kTelemetryCommandFields) {
      EXPECT_EQ(Bits(c_out.*f.value), Bits(command.*f.value)) << f.name;
    }
  }
}

TEST(CodecTest, TelemetryRejectsNonFiniteAndBadPhase) {
  const quadsmc_msg_Telemetry good = Encode(SlidingTelemetry{}, Command{}, 1, 0, 0.0);
  SlidingTelemetry s;
  Command c;
  std::string reason;
  ASSERT_TRUE(Decode(good, &s, &c, &reason)) << reason;
  for (const auto& f : kSurfaceFields) {
    quadsmc_msg_Telemetry bad = good;
    bad.*f.msg = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(Decode(bad, &s, &c, &reason)) << f.name;
    EXPECT_EQ(reason, std::string("Telemetry.") + f.name + ": not finite (nan)");
  }
  for (const auto& f : kTelemetryCommandFields) {
    quadsmc_msg_Telemetry bad = good;
    bad.*f.msg = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(Decode(bad, &s, &c, &reason)) << f.name;
    EXPECT_EQ(reason, std::string("Telemetry.") + f.name + ": not finite (+inf)");
  }
  for (const std::int32_t phase : {-1, 3, 1000}) {
    quadsmc_msg_Telemetry bad = good;
    bad.phase = phase;
    EXPECT_FALSE(Decode(bad, &s, &c, &reason)) << phase;
    EXPECT_EQ(reason, "Telemetry.phase: out of range 0..2 (got " + std::to_string(phase) + ")");
  }
}

// ------------------------------------------------------------------------------ Status text

TEST(CodecTest, SetTextTruncatesAndTerminates) {
  quadsmc_msg_Status status{};
  std::memset(status.version, 'x', sizeof status.version);
  SetText(status.version, "0.1.0");
  EXPECT_EQ(GetText(status.version), "0.1.0");
  EXPECT_EQ(status.version[sizeof status.version - 1], '\0');
  const std::string long_text(500, 'a');
  SetText(status.detail, long_text);
  EXPECT_EQ(GetText(status.detail), std::string(sizeof status.detail - 1, 'a'));
  SetText(status.host, "");
  EXPECT_EQ(GetText(status.host), "");
}

TEST(CodecTest, StatusViewCopiesEveryFieldAndStopsTextsAtTheirField) {
  quadsmc_msg_Status in{};
  in.vehicle_id = 3;
  in.role = 4;
  in.pid = 4242;
  in.state = 2;
  in.tick = 12345;
  in.waiting_tick = 12346;
  in.waiting_role = 3;
  in.verdict = 1;
  in.misses = 7;
  in.rejected = 8;
  in.wall_rate_hz = 999.5;
  in.variant = 2;
  in.active = 1;
  in.uptime_s = 1.25;
  in.t = 12.345;
  in.incompatible_qos = 9;
  in.lost_samples = 10;
  in.deadline_misses = 11;
  in.waiting_s = 0.5;
  SetText(in.host, "node-a");
  SetText(in.config_hash, "0123456789abcdef");
  std::memset(in.version, 'v', sizeof in.version);  // a foreign writer without a NUL
  std::memset(in.detail, 'd', sizeof in.detail);
  const Status v = ViewOf(in);
  EXPECT_EQ(v.vehicle_id, 3);
  EXPECT_EQ(v.role, 4);
  EXPECT_EQ(v.pid, 4242);
  EXPECT_EQ(v.state, 2);
  EXPECT_EQ(v.tick, 12345);
  EXPECT_EQ(v.waiting_tick, 12346);
  EXPECT_EQ(v.waiting_role, 3);
  EXPECT_EQ(v.verdict, 1);
  EXPECT_EQ(v.misses, 7);
  EXPECT_EQ(v.rejected, 8);
  EXPECT_EQ(v.wall_rate_hz, 999.5);
  EXPECT_EQ(v.variant, 2);
  EXPECT_EQ(v.active, 1);
  EXPECT_EQ(v.uptime_s, 1.25);
  EXPECT_EQ(v.t, 12.345);
  EXPECT_EQ(v.incompatible_qos, 9);
  EXPECT_EQ(v.lost_samples, 10);
  EXPECT_EQ(v.deadline_misses, 11);
  EXPECT_EQ(v.waiting_s, 0.5);
  EXPECT_EQ(v.host, "node-a");
  EXPECT_EQ(v.config_hash, "0123456789abcdef");
  EXPECT_EQ(v.version, std::string(sizeof in.version, 'v'));
  EXPECT_EQ(v.detail, std::string(sizeof in.detail, 'd'));
}

}  // namespace
}  // namespace quadsmc::msg
