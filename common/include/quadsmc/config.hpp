#pragma once
/// Config vocabulary shared by every component's `Params` (no YAML here).
///
/// Each `Params` struct names its fields through `template <class A> void Visit(A& a)`:
///   a("k0", k0);                      // scalar, nested struct, std::vector<Struct>, std::array
///   a.Enum("model", model, kTable);   // enum spelled as a string in YAML
/// and checks ranges in `std::vector<FieldError> Validate() const`, with paths relative to itself.
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace quadsmc {

/// One problem with one configuration value. `path` is the dotted key path ("pitch.pole_s").
struct FieldError {
  std::string path;
  std::string message;
};

/// Thrown by loaders and constructors; `what()` lists every problem, one per line.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& all_lines) : std::runtime_error(all_lines) {}
};

/// Table entry for enums spelled as strings in YAML.
template <class E>
struct EnumName {
  const char* name;
  E value;
};

/// A free-form mapping read as it is (a plugin's `params:` block, docs/control-room.md): its
/// scalars flattened to "key" = "text" rows in file order, a nested key as "a.b", a list element
/// as "a.0". The reader checks only that it is a mapping; its owner validates the rows.
struct FlatParams {
  std::vector<std::pair<std::string, std::string>> entries;
};

/// Appends `prefix.` to every error's path (for nested params).
inline void AppendPrefixed(std::vector<FieldError>* out, const std::string& prefix,
                           const std::vector<FieldError>& in) {
  for (const FieldError& e : in) out->push_back({prefix + "." + e.path, e.message});
}

/// Formats a double the way error messages show it.
inline std::string Num(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

/// Adds "path: must be <what> (got v)" to `out` unless `ok`.
inline void Require(std::vector<FieldError>* out, bool ok, const std::string& path,
                    const std::string& what, double got) {
  if (!ok) out->push_back({path, "must be " + what + " (got " + Num(got) + ")"});
}

/// Throws ConfigError when `errors` is not empty (used by constructors of validated objects).
inline void ThrowIfAny(const std::vector<FieldError>& errors, const std::string& context) {
  if (errors.empty()) return;
  std::string all;
  for (const FieldError& e : errors) all += context + "." + e.path + ": " + e.message + "\n";
  throw ConfigError(all);
}

}  // namespace quadsmc
