// Test-only controller plugins for the refusal tests (tests/integration/plugin_test.cpp).
// Built three ways (QP_KIND): a faulty law whose params choose how it fails, a library whose
// entry point serves another ABI version, and one without the entry point. Written against the
// raw C table (no QUADSMC_PLUGIN_EXPORT), so an exception here crosses the C boundary and it is
// the host that must catch it.
#include <quadsmc/plugin/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#if QP_KIND == 0  // the faulty law
namespace {

struct Faulty {
  std::string fail = "none";  // none | create | init | step | nan | code
  long at_step = 0;
};
struct State {
  double u1;
};

void* Create(const quadsmc_plugin_param* p, size_t n, const quadsmc_plugin_context*,
             quadsmc_plugin_report_fn report, void* sink) {
  auto* f = new Faulty;
  for (size_t i = 0; i < n; ++i) {
    const std::string k = p[i].key;
    if (k == "fail") {
      f->fail = p[i].value;
    } else if (k == "at_step") {
      f->at_step = std::strtol(p[i].value, nullptr, 10);
    } else if (k == "gain") {
      const double g = std::strtod(p[i].value, nullptr);
      if (!(g > 0)) report(sink, "gain", "must be > 0");
    } else {
      report(sink, p[i].key, "unknown key");
    }
  }
  if (f->fail == "create") {
    delete f;
    throw std::runtime_error("faulty plugin: create() fails on purpose");
  }
  return f;
}
void Destroy(void* i) { delete static_cast<Faulty*>(i); }
int Init(const void* i, void*, const quadsmc_plugin_input*, char*, size_t) {
  if (static_cast<const Faulty*>(i)->fail == "init") {
    throw std::runtime_error("faulty plugin: init() fails on purpose");
  }
  return 0;
}
int Step(const void* i, void* s, const quadsmc_plugin_input* in, quadsmc_plugin_output* out,
         char* err, size_t n) {
  const Faulty* f = static_cast<const Faulty*>(i);
  // A hover-like law that keeps the vehicle flying until it fails.
  out->u0 = -2.0 * in->chained.x0;
  out->u1 = std::max(-2.0, std::min(2.0, -25.0 * in->chained.x2));
  static_cast<State*>(s)->u1 = out->u1;
  if (in->tick >= f->at_step) {
    if (f->fail == "step") throw std::runtime_error("faulty plugin: step() fails on purpose");
    if (f->fail == "nan") out->u1 = std::numeric_limits<double>::quiet_NaN();
    if (f->fail == "code") {
      std::strncpy(err, "faulty plugin: sensor out of range", n - 1);
      err[n - 1] = '\0';
      return 7;
    }
  }
  return 0;
}

const quadsmc_plugin_v1 kTable = {QUADSMC_PLUGIN_ABI_VERSION, sizeof(quadsmc_plugin_v1),
                                  "faulty test law", sizeof(State), 0u, &Create, &Destroy,
                                  &Init, &Step, nullptr};
}  // namespace

extern "C" QUADSMC_PLUGIN_API const quadsmc_plugin_v1* quadsmc_plugin_entry(uint32_t host_abi_version) {
  return host_abi_version == QUADSMC_PLUGIN_ABI_VERSION ? &kTable : nullptr;
}

#elif QP_KIND == 1  // built for "another" ABI version: the table says 99
namespace {
const quadsmc_plugin_v1 kTable = {99u, sizeof(quadsmc_plugin_v1), "from the future", 0u, 0u,
                                  nullptr, nullptr, nullptr, nullptr, nullptr};
}
extern "C" QUADSMC_PLUGIN_API const quadsmc_plugin_v1* quadsmc_plugin_entry(uint32_t) { return &kTable; }

#else  // no entry point at all
extern "C" int not_a_quadsmc_plugin(void) { return 42; }
#endif
