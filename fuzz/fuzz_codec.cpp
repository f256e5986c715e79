// Fuzz target: the sample decoders/validators of common/dds (quadsmc::msg::Decode for every wire
// struct, GetText/SetText for Status) fed with raw in-memory structs.
//
// Input layout: byte 0 selects the wire type (mod 6, msg.idl order: PlantState, Reference,
// Disturbance, Command, Telemetry, Status) and, in (byte 0 / 6) mod 4, the receiver context of
// the validators (wire_check.hpp MakeContext); the remaining bytes overwrite the struct from its
// start (shorter inputs leave the rest zero, longer ones are cut). So every bit pattern of every
// field is reachable: NaN payloads, infinities, negative zero, out-of-range enums, text without
// NUL. The oracle is in wire_check.hpp.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "wire_check.hpp"

namespace {

template <class Wire>
void Run(int type, int mode, const std::uint8_t* data, std::size_t size) {
  Wire sample;
  std::memset(static_cast<void*>(&sample), 0, sizeof sample);
  std::memcpy(static_cast<void*>(&sample), data, size < sizeof sample ? size : sizeof sample);
  quadsmc::fuzz::CheckSample("fuzz_codec", type, &sample);
  quadsmc::fuzz::CheckValidators("fuzz_codec", type, &sample, mode);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int type = data[0] % quadsmc::fuzz::kWireTypes;
  const int mode = data[0] / quadsmc::fuzz::kWireTypes;
  ++data;
  --size;
  switch (type) {
    case 0: Run<quadsmc_msg_PlantState>(type, mode, data, size); break;
    case 1: Run<quadsmc_msg_Reference>(type, mode, data, size); break;
    case 2: Run<quadsmc_msg_Disturbance>(type, mode, data, size); break;
    case 3: Run<quadsmc_msg_Command>(type, mode, data, size); break;
    case 4: Run<quadsmc_msg_Telemetry>(type, mode, data, size); break;
    default: Run<quadsmc_msg_Status>(type, mode, data, size); break;
  }
  return 0;
}
