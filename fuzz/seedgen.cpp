// Writes the binary seed corpora of fuzz_codec, fuzz_cdr and fuzz_mcap (fuzz/corpus/{codec,cdr,
// mcap}/) from encoded samples: `fuzz_seedgen FUZZ_CORPUS_DIR`. The files are committed; rerun after a change
// of idl/quadsmc/msg.idl. cdr seeds are what a Cyclone writer puts in a DATA submessage: the
// encapsulation header plus dds_stream_write output (XCDR1 and XCDR2, little and big endian).
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/record/mcap.hpp"

namespace {

namespace dds = quadsmc::dds;
namespace msg = quadsmc::msg;

std::string g_dir;

void Put(const std::string& rel, const std::vector<unsigned char>& bytes) {
  const std::string path = g_dir + "/" + rel;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "seedgen: cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

template <class Wire>
void Seed(const std::string& name, int type, const dds_topic_descriptor_t& desc, const Wire& w) {
  std::vector<unsigned char> raw(1 + sizeof w);
  raw[0] = static_cast<unsigned char>(type);
  std::memcpy(raw.data() + 1, &w, sizeof w);
  Put("codec/" + name, raw);

  struct Variant {
    const char* suffix;
    std::uint32_t xcdrv;
    bool big_endian;
  };
  const Variant variants[] = {{"xcdr1-le", DDS_DATA_REPRESENTATION_XCDR1, false},
                              {"xcdr2-le", DDS_DATA_REPRESENTATION_XCDR2, false},
                              {"xcdr1-be", DDS_DATA_REPRESENTATION_XCDR1, true},
                              {"xcdr2-be", DDS_DATA_REPRESENTATION_XCDR2, true}};
  for (const Variant& v : variants) {
    std::vector<unsigned char> out{static_cast<unsigned char>(type), 0,
                                   static_cast<unsigned char>(
                                       (v.xcdrv == DDS_DATA_REPRESENTATION_XCDR2 ? 6 : 0) +
                                       (v.big_endian ? 0 : 1)),
                                   0, 0};
    if (v.big_endian) {
      dds_ostreamBE_t os;
      dds_ostreamBE_init(&os, 0, v.xcdrv);
      dds_stream_writeBE(&os, reinterpret_cast<const char*>(&w), desc.m_ops);
      out.insert(out.end(), os.x.m_buffer, os.x.m_buffer + os.x.m_index);
      dds_ostreamBE_fini(&os);
    } else {
      dds_ostream_t os;
      dds_ostream_init(&os, 0, v.xcdrv);
      dds_stream_write(&os, reinterpret_cast<const char*>(&w), desc.m_ops);
      out.insert(out.end(), os.m_buffer, os.m_buffer + os.m_index);
      dds_ostream_fini(&os);
    }
    Put("cdr/" + name + "-" + v.suffix, out);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s FUZZ_CORPUS_DIR (fuzz/corpus)\n", argv[0]);
    return 1;
  }
  g_dir = argv[1];
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  // The paper's initial state (configs/paper.yaml) and a step well into the run.
  quadsmc::PlantState p;
  p.tick = 0;
  p.x = 2.5;
  p.z = 6.0;
  p.vx = 1.5707963267948966;
  p.vy = -0.7071067811865476;
  p.theta = 0.2617993877991494;
  p.psi = -0.7853981633974483;
  Seed("plantstate-initial", 0, quadsmc_msg_PlantState_desc, msg::Encode(p, 1, 0.0));
  p.tick = 12345;
  p.x = 21.9;
  p.psi = -1e-7;
  p.psi_rate = -0.0;
  Seed("plantstate-step", 0, quadsmc_msg_PlantState_desc, msg::Encode(p, 1, 12.345));
  quadsmc_msg_PlantState bad = msg::Encode(p, 1, 12.345);
  bad.vz = nan;
  Seed("plantstate-nan", 0, quadsmc_msg_PlantState_desc, bad);

  quadsmc::Reference r;
  r.tick = 7;
  r.vx = 1.5707963267948966;
  Seed("reference-constant", 1, quadsmc_msg_Reference_desc, msg::Encode(r, 1, 0.007));
  quadsmc_msg_Reference rbad = msg::Encode(r, 1, 0.007);
  rbad.psi_accel = -inf;
  Seed("reference-inf", 1, quadsmc_msg_Reference_desc, rbad);

  quadsmc::DisturbanceSample d;
  d.tick = 3;
  d.start.tau_d1 = 0.0;
  d.mid.tau_d1 = 1.5707e-4;
  d.end.tau_d1 = 3.1415e-4;
  d.end.tau_d3 = 2.0e-5;
  Seed("disturbance-paper", 2, quadsmc_msg_Disturbance_desc, msg::Encode(d, 1, 0.003));

  quadsmc::Command c;
  c.tick = 42;
  c.yaw_rate = 3.9;
  c.forward_accel = -0.25;
  c.tau1 = 4.905;
  c.tau3 = 1e-4;
  Seed("command-step", 3, quadsmc_msg_Command_desc, msg::Encode(c, 1, 2, 0.042));
  quadsmc_msg_Command cbad = msg::Encode(c, 1, 2, 0.042);
  cbad.t = nan;
  Seed("command-nan-t", 3, quadsmc_msg_Command_desc, cbad);

  quadsmc::SlidingTelemetry s;
  s.tick = 2700;
  s.x0 = 1e-6;
  s.x1 = 0.01;
  s.s2 = -0.02;
  s.d2 = 1.0;
  s.phase = quadsmc::Phase::kTerminal;
  Seed("telemetry-terminal", 4, quadsmc_msg_Telemetry_desc, msg::Encode(s, c, 1, 0, 2.7));
  quadsmc_msg_Telemetry tbad = msg::Encode(s, c, 1, 0, 2.7);
  tbad.phase = 3;
  Seed("telemetry-bad-phase", 4, quadsmc_msg_Telemetry_desc, tbad);

  quadsmc_msg_Status st{};
  st.vehicle_id = 1;
  st.role = 0;
  st.pid = 4242;
  st.state = 2;
  st.tick = 30000;
  st.waiting_tick = -1;
  st.waiting_role = -1;
  st.verdict = -1;
  st.wall_rate_hz = 1000.2;
  st.variant = -1;
  st.uptime_s = 3.5;
  st.t = 30.0;
  msg::SetText(st.host, "ci-runner");
  msg::SetText(st.version, "0.1.0");
  msg::SetText(st.config_hash, "0123456789abcdef");
  msg::SetText(st.detail, "waiting for Command(30000) from quadsmc-controller");
  Seed("status-running", 5, quadsmc_msg_Status_desc, st);
  std::memset(st.detail, 'x', sizeof st.detail);  // no NUL: GetText must stop at the end
  Seed("status-unterminated", 5, quadsmc_msg_Status_desc, st);
  // mcap: two small recordings of Status samples (chunked, zstd and uncompressed, two chunks).
  for (const auto c : {quadsmc::record::Compression::kZstd, quadsmc::record::Compression::kNone}) {
    quadsmc::record::Writer w;
    quadsmc::record::WriterOptions o;
    o.compression = c;
    o.chunk_size = 600;
    const std::string path = g_dir + "/mcap/status-" +
                             (c == quadsmc::record::Compression::kZstd ? "zstd" : "none") + ".mcap";
    w.Open(path, o);
    const auto schema = w.AddSchema("quadsmc::msg::Status", "omgidl", "module quadsmc { };");
    const auto channel = w.AddChannel(schema, "quadsmc_Status", "cdr", {{"qos", "reliable"}});
    for (std::uint32_t k = 0; k < 4; ++k) {
      st.tick = k;
      w.Write(channel, k, 1000u * k, 1000u * k, &st, sizeof st);
    }
    w.Close();
  }
  std::printf("seedgen: wrote seeds into %s/{codec,cdr,mcap}\n", g_dir.c_str());
  return 0;
}
