#pragma once
/// The strict YAML reader every config block goes through: a `Document` is one file plus its
/// `--set key.path=value` overrides; any block is read from it by name into a struct that names
/// its fields with `template <class A> void Visit(A& a)` (quadsmc/config.hpp). Strict: unknown
/// keys, missing keys, wrong types and out-of-range values are all reported together, each as
///   FILE:LINE:COL: key.path: message
/// (or "--set key=value: key.path: message" for a command-line override). No yaml-cpp here: the
/// YAML nodes stay inside the library (yaml_reader.cpp), so a block's header needs only this one.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "quadsmc/config.hpp"

namespace quadsmc::config {

class MapReader;
class ParsedFile;

/// True for a struct with `template <class A> void Visit(A&)`.
template <class T, class = void>
struct IsVisitable : std::false_type {};
template <class T>
struct IsVisitable<T, std::void_t<decltype(std::declval<T&>().Visit(std::declval<MapReader&>()))>>
    : std::true_type {};

/// Reads one YAML mapping strictly: every visited key must exist, every existing key must be
/// visited (checked when the mapping is done). Handed to a block's Visit.
class MapReader {
 public:
  struct Cursor;  // the YAML node, its key path and the shared problem list (yaml_reader.cpp)
  explicit MapReader(Cursor* cursor) : cursor_(cursor) {}

  void operator()(const char* key, bool& v);
  void operator()(const char* key, std::int32_t& v);
  void operator()(const char* key, std::int64_t& v);
  void operator()(const char* key, std::uint64_t& v);
  void operator()(const char* key, double& v);
  void operator()(const char* key, std::string& v);
  void operator()(const char* key, std::vector<double>& v);
  void operator()(const char* key, std::vector<std::string>& v);
  /// A mapping of any keys (FlatParams): each flattened row located for later checks.
  void operator()(const char* key, FlatParams& v);
  template <std::size_t N>
  void operator()(const char* key, std::array<double, N>& v) {
    Fixed(key, v.data(), N);
  }
  template <class T, std::enable_if_t<IsVisitable<T>::value, int> = 0>
  void operator()(const char* key, T& v) {
    Map(key, [&v](MapReader& r) { v.Visit(r); });
  }
  template <class T, std::enable_if_t<IsVisitable<T>::value, int> = 0>
  void operator()(const char* key, std::vector<T>& v) {
    List(key, [&v](std::size_t n) { v.assign(n, T{}); },
         [&v](std::size_t i, MapReader& r) { v[i].Visit(r); });
  }
  template <class E, std::size_t N>
  void Enum(const char* key, E& v, const EnumName<E> (&table)[N]) {
    std::array<const char*, N> names{};
    for (std::size_t i = 0; i < N; ++i) names[i] = table[i].name;
    const int i = EnumIndex(key, names.data(), N);
    if (i >= 0) v = table[static_cast<std::size_t>(i)].value;
  }

 private:
  void Fixed(const char* key, double* v, std::size_t n);
  void Map(const char* key, const std::function<void(MapReader&)>& visit);
  void List(const char* key, const std::function<void(std::size_t)>& resize,
            const std::function<void(std::size_t, MapReader&)>& visit);
  int EnumIndex(const char* key, const char* const* names, std::size_t n);

  Cursor* cursor_;
};

/// One scenario file with its overrides applied, read block by block.
class Document {
 public:
  /// Reads `path` and applies the overrides. Throws ConfigError for an unreadable file or a YAML
  /// syntax error (FILE:LINE:COL); bad overrides are collected like every other problem.
  static Document Load(const std::string& path, const std::vector<std::string>& overrides = {});
  /// The same as Load(parsed.path(), overrides) (the same blocks, the same problems with the same
  /// FILE:LINE:COL, the same effective YAML), without reading or parsing the file again.
  static Document Load(const ParsedFile& parsed, const std::vector<std::string>& overrides = {});
  Document(Document&&) noexcept;
  Document& operator=(Document&&) noexcept;
  ~Document();

  /// Decodes the top-level block `name` into `out` (its struct's Visit); problems are collected.
  template <class T>
  void Read(const char* name, T& out) {
    if (!readable()) return;  // overrides failed or the file is not a mapping: already reported
    MapReader root(root_cursor());
    root(name, out);
  }
  /// Reports every top-level key no Read asked for as "unknown key" (the whole-file check;
  /// a process that reads only its own blocks does not call it).
  void RejectUnreadBlocks();
  /// Adds validation problems whose paths start at the root ("plant.mass"), each located at the
  /// key it names (or the nearest parent that has a location).
  void Check(const std::vector<FieldError>& errors);
  /// True while no problem has been found.
  [[nodiscard]] bool ok() const;
  /// Throws ConfigError listing every problem found so far, one per line; no-op when ok().
  void ThrowIfErrors() const;

  [[nodiscard]] const std::string& path() const;
  /// The document after overrides, as YAML text, and its FNV-1a 64 hash (16 hex digits).
  [[nodiscard]] std::string EffectiveYaml() const;
  [[nodiscard]] static std::string HashOf(const std::string& text);

 private:
  struct Impl;
  explicit Document(std::unique_ptr<Impl> impl);
  [[nodiscard]] bool readable() const;
  MapReader::Cursor* root_cursor();
  std::unique_ptr<Impl> impl_;
};

/// One scenario file read and parsed once, for many Documents with different overrides (a batch:
/// one parse, thousands of override sets). Each Document::Load(parsed, overrides) borrows a parsed
/// tree from a pool (a new parse of the text read once if every tree is in use), applies the
/// overrides in place and restores the tree when the Document is destroyed; an override that
/// would create or reshape a node (a new key, a key inside a scalar, a bad value) is applied to a
/// fresh parse instead, exactly as Document::Load(path) would. Safe to share between threads.
class ParsedFile {
 public:
  /// Reads and parses `path`. Throws the ConfigError Document::Load(path) throws for an
  /// unreadable file or a YAML syntax error.
  static ParsedFile Parse(const std::string& path);
  ParsedFile(ParsedFile&&) noexcept;
  ParsedFile& operator=(ParsedFile&&) noexcept;
  ~ParsedFile();
  [[nodiscard]] const std::string& path() const;

  struct Pool;  // yaml_reader.cpp

 private:
  friend class Document;
  explicit ParsedFile(std::shared_ptr<Pool> pool);
  std::shared_ptr<Pool> pool_;
};

}  // namespace quadsmc::config
