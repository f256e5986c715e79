#include "quadsmc/plugin/loader.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <vector>

namespace quadsmc::plugin {
namespace {

std::string DirOf(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash == 0 ? 1 : slash);
}

std::vector<std::string> Candidates(const std::string& library, const std::string& scenario_path) {
  if (library.find('/') != std::string::npos) {
    return {library[0] == '/' ? library : DirOf(scenario_path) + "/" + library};
  }
  std::vector<std::string> names{library};
  if (library.find(".so") == std::string::npos) {
    if (library.rfind("lib", 0) != 0) names.push_back("lib" + library + ".so");
    names.push_back(library + ".so");
  }
  std::vector<std::string> out;
  if (const char* env = std::getenv("QUADSMC_PLUGIN_PATH"); env != nullptr) {
    std::string dirs = env;
    std::size_t start = 0;
    while (start <= dirs.size()) {
      const std::size_t colon = dirs.find(':', start);
      const std::string dir = dirs.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
      if (!dir.empty()) {
        for (const std::string& n : names) out.push_back(dir + "/" + n);
      }
      if (colon == std::string::npos) break;
      start = colon + 1;
    }
  }
  for (const std::string& n : names) out.push_back(n);  // the system's search
  return out;
}

}  // namespace

Opened OpenPlugin(const std::string& library, const std::string& scenario_path) {
  Opened r;
  if (library.empty()) {
    r.error = "library is empty";
    return r;
  }
  std::string tried;
  std::string last_error;
  void* handle = nullptr;
  std::string path;
  for (const std::string& c : Candidates(library, scenario_path)) {
    ::dlerror();
    handle = ::dlopen(c.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle != nullptr) {
      path = c;
      break;
    }
    const char* e = ::dlerror();
    last_error = e != nullptr ? e : "unknown dlopen error";
    tried += (tried.empty() ? "" : ", ") + c;
  }
  if (handle == nullptr) {
    r.error = "cannot open the library '" + library + "' (tried " + tried + "): " + last_error;
    return r;
  }
  std::shared_ptr<void> owner(handle, [](void* h) { ::dlclose(h); });
  ::dlerror();
  void* sym = ::dlsym(handle, QUADSMC_PLUGIN_ENTRY_SYMBOL);
  if (sym == nullptr) {
    r.error = path + " has no entry point " QUADSMC_PLUGIN_ENTRY_SYMBOL
              " (extern \"C\"; see quadsmc/plugin/plugin.hpp)";
    return r;
  }
  const auto entry = reinterpret_cast<quadsmc_plugin_entry_fn>(sym);
  const quadsmc_plugin_v1* api = nullptr;
  try {
    api = entry(QUADSMC_PLUGIN_ABI_VERSION);
  } catch (...) {
    r.error = path + ": " QUADSMC_PLUGIN_ENTRY_SYMBOL " threw an exception";
    return r;
  }
  const std::string host_v = std::to_string(QUADSMC_PLUGIN_ABI_VERSION);
  if (api == nullptr) {
    r.error = path + ": " QUADSMC_PLUGIN_ENTRY_SYMBOL " returned no table for ABI version " + host_v +
              " (built for another version of quadsmc/plugin/plugin.hpp?)";
    return r;
  }
  if (api->abi_version != QUADSMC_PLUGIN_ABI_VERSION || api->struct_size < sizeof(quadsmc_plugin_v1)) {
    r.error = path + ": incompatible plugin: ABI version " + std::to_string(api->abi_version) +
              ", table of " + std::to_string(api->struct_size) + " bytes; this quadsmc needs version " +
              host_v + ", " + std::to_string(sizeof(quadsmc_plugin_v1)) + " bytes";
    return r;
  }
  if (api->create == nullptr || api->destroy == nullptr || api->init == nullptr ||
      api->step == nullptr) {
    r.error = path + ": incomplete plugin table (create, destroy, init and step are required)";
    return r;
  }
  if (api->state_bytes > QUADSMC_PLUGIN_MAX_STATE_BYTES) {
    r.error = path + ": state of " + std::to_string(api->state_bytes) + " bytes (at most " +
              std::to_string(QUADSMC_PLUGIN_MAX_STATE_BYTES) + ")";
    return r;
  }
  auto lib = std::make_shared<controller::PluginLibrary>();
  lib->api = api;
  lib->handle = std::move(owner);
  lib->path = path;
  r.library = std::move(lib);
  return r;
}

}  // namespace quadsmc::plugin
