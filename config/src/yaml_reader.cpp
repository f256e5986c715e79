#include "quadsmc/config/yaml_reader.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

namespace quadsmc::config {
namespace {

/// Where each key path came from, and the problems found so far.
struct Context {
  std::string file;
  std::map<std::string, std::string> overrides;  // path -> "--set path=value"
  std::map<std::string, std::string> where;      // path -> "file:line:col" or "--set ..."
  std::vector<std::string> errors;

  std::string Origin(const std::string& path, const YAML::Mark& mark) const {
    for (const auto& [p, text] : overrides) {
      if (path == p || path.rfind(p + ".", 0) == 0) return text;
    }
    if (mark.is_null()) return file;
    return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  }
  void Error(const std::string& path, const YAML::Mark& mark, const std::string& msg) {
    errors.push_back(Origin(path, mark) + ": " + path + ": " + msg);
  }
  /// Location of a validated value: its own entry, else the nearest recorded parent.
  std::string Locate(std::string path) const {
    while (true) {
      auto it = where.find(path);
      if (it != where.end()) return it->second;
      const std::size_t dot = path.rfind('.');
      if (dot == std::string::npos) return file;
      path.resize(dot);
    }
  }
};

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

template <class T>
const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  if constexpr (std::is_integral_v<T>) return "an integer";
  return "a string";
}

/// A scalar value: a string, or a number / bool that must parse (and be finite).
template <class T>
void DecodeScalar(const YAML::Node& n, const std::string& path, T& v, Context* ctx) {
  if constexpr (std::is_same_v<T, std::string>) {
    if (!n.IsScalar()) {
      ctx->Error(path, n.Mark(), "expected a string");
      return;
    }
    v = n.Scalar();
  } else {
    T out{};
    bool ok = n.IsScalar() && YAML::convert<T>::decode(n, out);
    if constexpr (std::is_floating_point_v<T>) ok = ok && std::isfinite(out);
    if (!ok) {
      const std::string got = n.IsScalar() ? "'" + n.Scalar() + "'" : "a collection";
      ctx->Error(path, n.Mark(), std::string("expected ") + TypeName<T>() + " (got " + got + ")");
      return;
    }
    v = out;
  }
}

template <class T>
void DecodeScalarList(const YAML::Node& n, const std::string& path, std::vector<T>& v,
                      Context* ctx) {
  if (!n.IsSequence()) {
    ctx->Error(path, n.Mark(), "expected a list (use [] for none)");
    return;
  }
  v.assign(n.size(), T{});
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = path + "." + std::to_string(i);
    ctx->where[p] = ctx->Origin(p, n[i].Mark());
    DecodeScalar(n[i], p, v[i], ctx);
  }
}

std::string Fnv1a64(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

/// One error line as printed: control characters (from a key, a value or a --set text) are shown
/// as \xNN so they cannot corrupt the terminal or split the line.
std::string Printable(const std::string& line) {
  std::string out;
  out.reserve(line.size());
  for (const char ch : line) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}

void ApplyOverride(YAML::Node* root, const std::string& text, Context* ctx) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    ctx->errors.push_back("--set " + text + ": expected key.path=value");
    return;
  }
  const std::string path = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    ctx->errors.push_back("--set " + text + ": " + path + ": cannot parse value: " + e.msg);
    return;
  }
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  // An element of a list by its index, nullopt-like (undefined node) with an error if none.
  auto element = [&](const YAML::Node& seq, const std::string& part, YAML::Node* out) {
    char* end = nullptr;
    const long idx = std::strtol(part.c_str(), &end, 10);
    if (*end != '\0' || idx < 0 || static_cast<std::size_t>(idx) >= seq.size()) {
      ctx->errors.push_back("--set " + text + ": " + path + ": no element '" + part + "'");
      return false;
    }
    out->reset(seq[static_cast<std::size_t>(idx)]);
    return true;
  };
  YAML::Node cur;
  cur.reset(*root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next;
    if (cur.IsSequence()) {
      if (!element(cur, parts[i], &next)) return;
    } else if (cur.IsMap() || !cur.IsDefined() || cur.IsNull()) {
      next.reset(cur[parts[i]]);
    } else {
      ctx->errors.push_back("--set " + text + ": " + path + ": '" + parts[i] +
                            "' is not a mapping (cannot set a key inside a scalar)");
      return;
    }
    cur.reset(next);
  }
  if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap() && !cur.IsSequence()) {
    ctx->errors.push_back("--set " + text + ": " + path + ": the parent of '" + parts.back() +
                          "' is a scalar, not a mapping");
    return;
  }
  if (cur.IsSequence()) {
    YAML::Node target;
    if (!element(cur, parts.back(), &target)) return;
    cur[static_cast<std::size_t>(std::strtol(parts.back().c_str(), nullptr, 10))] = parsed;
  } else {
    cur[parts.back()] = parsed;
  }
  ctx->overrides[path] = "--set " + text;
}

/// The path of "key.path=value" split at its dots, as ApplyOverride splits it.
std::vector<std::string> PathParts(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  return parts;
}

/// A list index as ApplyOverride's `element` accepts it, or -1.
long IndexIn(const YAML::Node& seq, const std::string& part) {
  char* end = nullptr;
  const long idx = std::strtol(part.c_str(), &end, 10);
  if (*end != '\0' || idx < 0 || static_cast<std::size_t>(idx) >= seq.size()) return -1;
  return idx;
}

/// A parsed tree that overrides are applied to in place and then undone (ParsedFile's pool).
struct Tree {
  YAML::Node root;
  YAML::Node stash{YAML::NodeType::Map};  // the replaced values, until undone
  struct Undo {
    YAML::Node parent;
    std::string key;  // the map key, or the list index
    std::string stashed;
  };
  std::vector<Undo> undo;
  std::size_t next_stash{0};
  std::size_t uses{0};

  /// Applies `text` as ApplyOverride would when that replaces a node that already exists (every
  /// key and index of the path is there, every parent is a mapping or a list) and the value
  /// parses: then the replaced node is kept in `stash` and true is returned. Otherwise nothing is
  /// changed and false is returned (the caller then applies everything to a fresh parse).
  bool ApplyInPlace(const std::string& text, Context* ctx) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0) return false;
    const std::string path = text.substr(0, eq);
    YAML::Node parsed;
    try {
      parsed = YAML::Load(text.substr(eq + 1));
    } catch (const YAML::Exception&) {
      return false;
    }
    const std::vector<std::string> parts = PathParts(path);
    if (parts.empty()) return false;
    YAML::Node cur;
    cur.reset(root);
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const YAML::Node& ccur = cur;
      YAML::Node next;
      if (ccur.IsSequence()) {
        const long idx = IndexIn(ccur, parts[i]);
        if (idx < 0) return false;
        next.reset(ccur[static_cast<std::size_t>(idx)]);
      } else if (ccur.IsMap()) {
        next.reset(ccur[parts[i]]);
        if (!next.IsDefined()) return false;  // a new key: the fresh parse creates it
      } else {
        return false;
      }
      if (i + 1 == parts.size()) break;
      cur.reset(next);
    }
    // cur: the existing parent of the existing node parts.back(); keep that node's value.
    const std::string stashed = std::to_string(next_stash++);
    const std::string& last = parts.back();
    if (cur.IsSequence()) {
      const auto idx = static_cast<std::size_t>(std::strtol(last.c_str(), nullptr, 10));
      stash[stashed] = cur[idx];
      cur[idx] = parsed;
    } else {
      stash[stashed] = cur[last];
      cur[last] = parsed;
    }
    undo.push_back({cur, last, stashed});
    ctx->overrides[path] = "--set " + text;
    return true;
  }

  /// Restores the tree as parsed (the overrides undone, last first).
  void UndoAll() {
    for (auto it = undo.rbegin(); it != undo.rend(); ++it) {
      if (it->parent.IsSequence()) {
        it->parent[static_cast<std::size_t>(std::strtol(it->key.c_str(), nullptr, 10))] =
            stash[it->stashed];
      } else {
        it->parent[it->key] = stash[it->stashed];
      }
      stash.remove(it->stashed);
    }
    undo.clear();
  }
};

/// Parses a file's text; the errors as Document::Load reports them.
YAML::Node ParseText(const std::string& path, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(Printable(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                                std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg) +
                      "\n");
  }
}

}  // namespace

struct MapReader::Cursor {
  YAML::Node node;
  std::string path;
  Context* ctx;
  std::set<std::string> seen;

  /// The child `key`, recorded as visited; undefined (with an error) when missing or empty.
  YAML::Node Child(const char* key) {
    seen.insert(key);
    const std::string p = Join(path, key);
    const YAML::Node& cnode = node;
    YAML::Node child = cnode[key];
    if (!child || child.IsNull()) {
      ctx->Error(p, node.Mark(), child ? "value is empty" : "missing key");
      return YAML::Node(YAML::NodeType::Undefined);
    }
    ctx->where[p] = ctx->Origin(p, child.Mark());
    return child;
  }
  /// Every key of the mapping that was not visited is an error.
  void Finish() {
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (seen.count(key) == 0) ctx->Error(Join(path, key), it->first.Mark(), "unknown key");
    }
  }
  /// Visits the mapping `n` at `p` strictly; yaml-cpp exceptions become problems.
  void Visit(const YAML::Node& n, const std::string& p,
             const std::function<void(MapReader&)>& visit) {
    if (!n.IsMap()) {
      ctx->Error(p, n.Mark(), "expected a mapping");
      return;
    }
    Cursor sub{n, p, ctx, {}};
    try {
      MapReader r(&sub);
      visit(r);
      sub.Finish();
    } catch (const YAML::Exception& e) {  // found by fuzz_scenario: never let yaml-cpp escape
      ctx->errors.push_back(ctx->file + ": " + p + ": " + e.msg);
    }
  }
};

#define QUADSMC_SCALAR_READ(T)                                            \
  void MapReader::operator()(const char* key, T& v) {                     \
    const YAML::Node child = cursor_->Child(key);                         \
    if (child) DecodeScalar(child, Join(cursor_->path, key), v, cursor_->ctx); \
  }
QUADSMC_SCALAR_READ(bool)
QUADSMC_SCALAR_READ(std::int32_t)
QUADSMC_SCALAR_READ(std::int64_t)
QUADSMC_SCALAR_READ(std::uint64_t)
QUADSMC_SCALAR_READ(double)
QUADSMC_SCALAR_READ(std::string)
#undef QUADSMC_SCALAR_READ

void MapReader::operator()(const char* key, std::vector<double>& v) {
  const YAML::Node child = cursor_->Child(key);
  if (child) DecodeScalarList(child, Join(cursor_->path, key), v, cursor_->ctx);
}

void MapReader::operator()(const char* key, std::vector<std::string>& v) {
  const YAML::Node child = cursor_->Child(key);
  if (child) DecodeScalarList(child, Join(cursor_->path, key), v, cursor_->ctx);
}

namespace {
void FlattenInto(const YAML::Node& n, const std::string& rel, const std::string& path,
                 FlatParams* out, Context* ctx) {
  if (n.IsMap()) {
    for (auto it = n.begin(); it != n.end(); ++it) {
      const std::string k = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
      const std::string r = rel.empty() ? k : rel + "." + k;
      const std::string p = path + "." + k;
      ctx->where[p] = ctx->Origin(p, it->second.Mark());
      FlattenInto(it->second, r, p, out, ctx);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string r = rel + "." + std::to_string(i);
      const std::string p = path + "." + std::to_string(i);
      ctx->where[p] = ctx->Origin(p, n[i].Mark());
      FlattenInto(n[i], r, p, out, ctx);
    }
  } else if (n.IsScalar()) {
    out->entries.emplace_back(rel, n.Scalar());
  } else {  // null: an empty value
    out->entries.emplace_back(rel, "");
  }
}
}  // namespace

void MapReader::operator()(const char* key, FlatParams& v) {
  const YAML::Node child = cursor_->Child(key);
  if (!child) return;
  const std::string path = Join(cursor_->path, key);
  if (!child.IsMap()) {
    cursor_->ctx->Error(path, child.Mark(), "expected a mapping (use {} for none)");
    return;
  }
  v.entries.clear();
  try {
    FlattenInto(child, "", path, &v, cursor_->ctx);
  } catch (const YAML::Exception& e) {  // never let yaml-cpp escape
    cursor_->ctx->errors.push_back(cursor_->ctx->file + ": " + path + ": " + e.msg);
  }
}

void MapReader::Fixed(const char* key, double* v, std::size_t n) {
  const YAML::Node child = cursor_->Child(key);
  if (!child) return;
  const std::string path = Join(cursor_->path, key);
  if (!child.IsSequence() || child.size() != n) {
    cursor_->ctx->Error(path, child.Mark(), "expected a list of " + std::to_string(n) + " values");
    return;
  }
  for (std::size_t i = 0; i < n; ++i) {
    DecodeScalar(child[i], path + "." + std::to_string(i), v[i], cursor_->ctx);
  }
}

void MapReader::Map(const char* key, const std::function<void(MapReader&)>& visit) {
  const YAML::Node child = cursor_->Child(key);
  if (child) cursor_->Visit(child, Join(cursor_->path, key), visit);
}

void MapReader::List(const char* key, const std::function<void(std::size_t)>& resize,
                     const std::function<void(std::size_t, MapReader&)>& visit) {
  const YAML::Node child = cursor_->Child(key);
  if (!child) return;
  Context* ctx = cursor_->ctx;
  const std::string path = Join(cursor_->path, key);
  if (!child.IsSequence()) {
    ctx->Error(path, child.Mark(), "expected a list (use [] for none)");
    return;
  }
  resize(child.size());
  for (std::size_t i = 0; i < child.size(); ++i) {
    const std::string p = path + "." + std::to_string(i);
    ctx->where[p] = ctx->Origin(p, child[i].Mark());
    cursor_->Visit(child[i], p, [&](MapReader& r) { visit(i, r); });
  }
}

int MapReader::EnumIndex(const char* key, const char* const* names, std::size_t n) {
  const YAML::Node child = cursor_->Child(key);
  if (!child) return -1;
  std::string text;
  std::string list;
  if (child.IsScalar()) text = child.Scalar();
  for (std::size_t i = 0; i < n; ++i) {
    if (text == names[i]) return static_cast<int>(i);
    list += (i ? ", " : "") + std::string(names[i]);
  }
  cursor_->ctx->Error(Join(cursor_->path, key), child.Mark(),
                      "must be one of " + list + " (got '" + text + "')");
  return -1;
}

struct ParsedFile::Pool {
  std::string path;
  std::string text;  // the file as read once: every tree is a parse of it
  std::mutex mutex;
  std::vector<std::unique_ptr<Tree>> free;
  /// A tree is parsed again after this many uses (each leaves the override values' nodes in
  /// its yaml-cpp memory: bounded, not grown for ever).
  static constexpr std::size_t kMaxUses = 256;

  std::unique_ptr<Tree> Take() {
    {
      const std::lock_guard<std::mutex> lock(mutex);
      if (!free.empty()) {
        std::unique_ptr<Tree> t = std::move(free.back());
        free.pop_back();
        return t;
      }
    }
    auto t = std::make_unique<Tree>();
    t->root = ParseText(path, text);
    return t;
  }
  void Give(std::unique_ptr<Tree> t) {
    t->UndoAll();
    if (++t->uses >= kMaxUses) return;
    const std::lock_guard<std::mutex> lock(mutex);
    free.push_back(std::move(t));
  }
};

struct Document::Impl {
  Context ctx;
  YAML::Node root;
  MapReader::Cursor cursor{YAML::Node(), "", &ctx, {}};
  bool root_ok{false};  // the document is a mapping: blocks can be read
  // A tree borrowed from a ParsedFile (Load(parsed, ...)): given back, restored, when done.
  std::shared_ptr<ParsedFile::Pool> pool;
  std::unique_ptr<Tree> tree;

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    cursor.node.reset();
    root.reset();
    if (pool && tree) pool->Give(std::move(tree));
  }

  /// Applies the overrides to `root` (collecting their problems) and checks it is a mapping.
  void Apply(const std::vector<std::string>& overrides) {
    try {
      for (const std::string& o : overrides) ApplyOverride(&root, o, &ctx);
    } catch (const YAML::Exception& e) {  // found by fuzz_scenario: never let yaml-cpp escape
      ctx.errors.push_back("--set: " + e.msg);
    }
    Finish();
  }
  void Finish() {
    if (ctx.errors.empty()) {
      if (root.IsMap()) {
        root_ok = true;
        cursor.node.reset(root);
      } else {
        ctx.Error("", root.Mark(), "expected a mapping");
      }
    }
  }
};

Document::Document(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Document::Document(Document&&) noexcept = default;
Document& Document::operator=(Document&&) noexcept = default;
Document::~Document() = default;

Document Document::Load(const std::string& path, const std::vector<std::string>& overrides) {
  auto impl = std::make_unique<Impl>();
  Context& ctx = impl->ctx;
  ctx.file = path;
  try {
    std::ifstream in(path);
    if (!in) throw ConfigError(Printable(path + ": cannot open file") + "\n");
    impl->root = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    throw ConfigError(Printable(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                                std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg) +
                      "\n");
  }
  impl->Apply(overrides);
  return Document(std::move(impl));
}

Document Document::Load(const ParsedFile& parsed, const std::vector<std::string>& overrides) {
  auto impl = std::make_unique<Impl>();
  impl->ctx.file = parsed.path();
  impl->pool = parsed.pool_;
  impl->tree = impl->pool->Take();
  bool in_place = true;
  try {
    for (const std::string& o : overrides) {
      if (!impl->tree->ApplyInPlace(o, &impl->ctx)) {
        in_place = false;
        break;
      }
    }
  } catch (const YAML::Exception&) {
    in_place = false;
  }
  if (in_place) {
    impl->root.reset(impl->tree->root);
    impl->Finish();
    return Document(std::move(impl));
  }
  // An override that creates or reshapes a node, or fails: as Load(path), on a fresh parse.
  const std::shared_ptr<ParsedFile::Pool> pool = std::move(impl->pool);
  impl->ctx.overrides.clear();
  pool->Give(std::move(impl->tree));
  impl->root = ParseText(pool->path, pool->text);
  impl->Apply(overrides);
  return Document(std::move(impl));
}

ParsedFile::ParsedFile(std::shared_ptr<Pool> pool) : pool_(std::move(pool)) {}
ParsedFile::ParsedFile(ParsedFile&&) noexcept = default;
ParsedFile& ParsedFile::operator=(ParsedFile&&) noexcept = default;
ParsedFile::~ParsedFile() = default;

ParsedFile ParsedFile::Parse(const std::string& path) {
  auto pool = std::make_shared<Pool>();
  pool->path = path;
  {
    std::ifstream in(path);
    if (!in) throw ConfigError(Printable(path + ": cannot open file") + "\n");
    pool->text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto tree = std::make_unique<Tree>();
  tree->root = ParseText(path, pool->text);  // a syntax error: thrown here, as Load(path) does
  pool->free.push_back(std::move(tree));
  return ParsedFile(std::move(pool));
}

const std::string& ParsedFile::path() const { return pool_->path; }

bool Document::readable() const { return impl_->root_ok; }

MapReader::Cursor* Document::root_cursor() { return &impl_->cursor; }

void Document::RejectUnreadBlocks() {
  if (!impl_->root_ok) return;
  try {
    impl_->cursor.Finish();
  } catch (const YAML::Exception& e) {
    impl_->ctx.errors.push_back(impl_->ctx.file + ": " + e.msg);
  }
}

void Document::Check(const std::vector<FieldError>& errors) {
  for (const FieldError& fe : errors) {
    impl_->ctx.errors.push_back(impl_->ctx.Locate(fe.path) + ": " + fe.path + ": " + fe.message);
  }
}

bool Document::ok() const { return impl_->ctx.errors.empty(); }

void Document::ThrowIfErrors() const {
  if (ok()) return;
  std::string all;
  for (const std::string& e : impl_->ctx.errors) all += Printable(e) + "\n";
  throw ConfigError(all);
}

const std::string& Document::path() const { return impl_->ctx.file; }

std::string Document::EffectiveYaml() const {
  YAML::Emitter em;
  em << impl_->root;
  return em.c_str();
}

std::string Document::HashOf(const std::string& text) { return Fnv1a64(text); }

}  // namespace quadsmc::config
