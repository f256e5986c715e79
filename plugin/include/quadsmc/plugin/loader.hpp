#pragma once
/// The host side of controller plugins: finds a plugin library, opens it (dlopen), calls its
/// versioned entry point and checks the table (quadsmc/plugin/plugin.hpp). Used by the scenario
/// loader; not installed (a plugin needs only plugin.hpp).
///
/// Where `library` is looked for (docs/control-room.md, Controller plugins):
///  - a path with a '/' is taken relative to the scenario file's folder (or as is, if absolute);
///  - a bare name NAME (no '/') is tried as NAME, libNAME.so and NAME.so (the last two when NAME
///    has no ".so"; libNAME.so unless NAME starts with "lib") in each DIR of the environment
///    variable QUADSMC_PLUGIN_PATH (':'-separated), then by the system's dlopen search
///    (LD_LIBRARY_PATH, the ld.so cache, /lib, /usr/lib) in the same order.
#include <memory>
#include <string>

#include "quadsmc/controller/variants.hpp"

namespace quadsmc::plugin {

struct Opened {
  std::shared_ptr<const controller::PluginLibrary> library;  // null on failure
  std::string error;                                        // why not, in plain words
};

/// Opens `library` as the scenario `scenario_path` names it and checks its entry point.
[[nodiscard]] Opened OpenPlugin(const std::string& library, const std::string& scenario_path);

}  // namespace quadsmc::plugin
