#include "quadsmc/msg/validate.hpp"

#include <algorithm>
#include <cmath>

#include "quadsmc/config.hpp"

namespace quadsmc::msg {
namespace {

std::string Frame(const char* type, Tick tick) {
  return std::string(type) + "(" + std::to_string(tick) + ")";
}

std::string Common(const char* type, std::int32_t vehicle, Tick tick, const Expectation& e) {
  if (vehicle != e.vehicle_id) {
    return Frame(type, tick) + ".vehicle_id: " + std::to_string(vehicle) + " is not vehicle " +
           std::to_string(e.vehicle_id);
  }
  if (tick < e.min_tick || tick > e.max_tick) {
    return Frame(type, tick) + ".tick: outside the expected steps [" + std::to_string(e.min_tick) +
           ", " + std::to_string(e.max_tick) + "]";
  }
  return {};
}

std::string Range(const char* type, Tick tick, const char* field, double v, double limit) {
  if (std::fabs(v) <= limit) return {};
  return Frame(type, tick) + "." + field + ": |" + Num(v) + "| exceeds " + Num(limit);
}

std::string Sender(const char* type, Tick tick, std::int32_t variant,
                   const std::vector<std::int32_t>& variants) {
  if (std::find(variants.begin(), variants.end(), variant) != variants.end()) return {};
  return Frame(type, tick) + ".variant: " + std::to_string(variant) +
         " is not one of the running controllers";
}

}  // namespace

std::string ValidateCommand(const quadsmc_msg_Command& m, const Expectation& e,
                            const std::vector<std::int32_t>& variants, Command* out) {
  std::string r = Common("Command", m.vehicle_id, m.tick, e);
  if (r.empty()) r = Sender("Command", m.tick, m.variant, variants);
  std::string why;
  Command c;
  if (r.empty() && !Decode(m, &c, &why)) r = Frame("Command", m.tick) + ": " + why;
  if (r.empty()) r = Range("Command", m.tick, "forward_accel", c.forward_accel, kMaxForwardAccel);
  if (r.empty()) r = Range("Command", m.tick, "yaw_rate", c.yaw_rate, kMaxYawRate);
  if (r.empty()) r = Range("Command", m.tick, "tau1", c.tau1, kMaxThrust);
  if (r.empty()) r = Range("Command", m.tick, "tau3", c.tau3, kMaxMoment);
  if (r.empty()) r = Range("Command", m.tick, "tau4", c.tau4, kMaxMoment);
  if (r.empty()) *out = c;
  return r;
}

std::string ValidateDisturbance(const quadsmc_msg_Disturbance& m, const Expectation& e,
                                DisturbanceSample* out) {
  std::string r = Common("Disturbance", m.vehicle_id, m.tick, e);
  std::string why;
  DisturbanceSample d;
  if (r.empty() && !Decode(m, &d, &why)) r = Frame("Disturbance", m.tick) + ": " + why;
  if (r.empty()) *out = d;
  return r;
}

std::string ValidatePlantState(const quadsmc_msg_PlantState& m, const Expectation& e,
                               PlantState* out) {
  std::string r = Common("PlantState", m.vehicle_id, m.tick, e);
  std::string why;
  PlantState p;
  if (r.empty() && !Decode(m, &p, &why)) r = Frame("PlantState", m.tick) + ": " + why;
  if (r.empty()) *out = p;
  return r;
}

std::string ValidateReference(const quadsmc_msg_Reference& m, const Expectation& e,
                              Reference* out) {
  std::string r = Common("Reference", m.vehicle_id, m.tick, e);
  std::string why;
  Reference ref;
  if (r.empty() && !Decode(m, &ref, &why)) r = Frame("Reference", m.tick) + ": " + why;
  if (r.empty()) *out = ref;
  return r;
}

std::string ValidateTelemetry(const quadsmc_msg_Telemetry& m, const Expectation& e,
                              const std::vector<std::int32_t>& variants,
                              SlidingTelemetry* surfaces, Command* command) {
  std::string r = Common("Telemetry", m.vehicle_id, m.tick, e);
  if (r.empty()) r = Sender("Telemetry", m.tick, m.variant, variants);
  std::string why;
  SlidingTelemetry s;
  Command c;
  if (r.empty() && !Decode(m, &s, &c, &why)) r = Frame("Telemetry", m.tick) + ": " + why;
  if (r.empty()) {
    *surfaces = s;
    *command = c;
  }
  return r;
}

}  // namespace quadsmc::msg
