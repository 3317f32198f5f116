#include "core/options.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <iomanip>

namespace cb {

std::string FormatShortest(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[400];
  // Shortest round-trip digits; positional between 1e-4 and 1e16 (0.0001, not 1e-04), exponent
  // form outside (as Python's repr).
  const double a = std::abs(x);
  const bool fixed = a == 0.0 || (a >= 1e-4 && a < 1e16);
  const auto r = fixed ? std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed)
                       : std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific);
  return std::string(buf, r.ptr);
}

namespace {
// Constraint bounds read best short ("[0, 3.14159]"); they are documentation, not values read back.
std::string Num(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}
}  // namespace

std::string Check::Describe() const {
  if (!std::isnan(sentinel)) {
    Check plain = *this;
    plain.sentinel = std::numeric_limits<double>::quiet_NaN();
    return plain.Describe() + ", or " + Num(sentinel) + " for the preset's value";
  }
  if (!one_of.empty()) {
    std::string s = "one of ";
    for (size_t i = 0; i < one_of.size(); ++i) s += (i ? ", " : "") + one_of[i];
    return s;
  }
  if (min_size > 0) return "a list of at least " + std::to_string(min_size) + " entries";
  const bool lo = !std::isinf(min), hi = !std::isinf(max);
  if (lo && hi)
    return "a number in " + std::string(min_open ? "(" : "[") + Num(min) + ", " + Num(max) + (max_open ? ")" : "]");
  if (lo) return std::string("a number ") + (min_open ? "> " : ">= ") + Num(min);
  if (hi) return std::string("a number ") + (max_open ? "< " : "<= ") + Num(max);
  return "a value";
}

std::string FormatOptionDocs(const std::vector<OptionDoc>& docs) {
  size_t width = 0;
  for (const auto& d : docs) width = std::max(width, d.key.size() + d.default_value.size() + 3);
  std::ostringstream os;
  for (const auto& d : docs) {
    const std::string head = d.key + " = " + d.default_value;
    os << "  " << std::left << std::setw(static_cast<int>(width) + 2) << head << d.doc;
    if (!d.constraint.empty()) os << " [" << d.constraint << "]";
    os << "\n";
  }
  return os.str();
}

YAML::Node DiffNodes(const YAML::Node& resolved, const YAML::Node& defaults) {
  if (resolved.IsMap() && defaults.IsMap()) {
    YAML::Node out(YAML::NodeType::Map);
    bool any = false;
    for (const auto& kv : resolved) {
      const std::string k = kv.first.as<std::string>();
      YAML::Node sub = DiffNodes(kv.second, defaults[k]);
      if (!sub.IsNull()) {
        out[k] = sub;
        any = true;
      }
    }
    return any ? out : YAML::Node();
  }
  if (defaults.IsDefined() && ToYamlString(resolved) == ToYamlString(defaults)) return YAML::Node();
  return resolved;
}

std::string ToYamlString(const YAML::Node& node) {
  YAML::Emitter e;
  e.SetDoublePrecision(12);
  e << node;
  return e.c_str();
}

namespace {

std::string At(const YAML::Mark& m) {
  if (m.is_null()) return "";
  return " at line " + std::to_string(m.line + 1) + ", column " + std::to_string(m.column + 1);
}

// One walk over a loaded tree, before any reader sees it. yaml-cpp resolves an alias to the node
// of its anchor, so a tree is a graph: an alias inside its own anchor (`a: &a {b: *a}`) is a
// cycle, and nested aliases ("billion laughs") expand to exponentially many nodes, on which every
// later recursive walk (the readers, Clone, the emitter) overflows the stack or runs for minutes.
// The walk follows aliases as the readers do, so it bounds exactly what they will see: the
// nesting depth, the ancestors (a node that is its own ancestor is a cycle), and the number of
// nodes visited. It also refuses what the readers would silently take the wrong way: a list or
// mapping used as a key (it names nothing) and a key given twice in one mapping (lookups take the
// first, block copies the last).
class TreeChecker {
 public:
  TreeChecker(const std::string& file) : file_(file) {}

  void Walk(const YAML::Node& node, const std::string& key, int depth) {
    if (++visited_ > kMaxYamlNodes)
      throw InputError(file_, key,
                       "the document expands to more than " + std::to_string(kMaxYamlNodes) +
                           " nodes (aliases nested inside aliases?); expected a plain scenario");
    if (!node.IsMap() && !node.IsSequence()) return;
    if (depth >= kMaxYamlDepth)
      throw InputError(file_, key, "nested deeper than " + std::to_string(kMaxYamlDepth) + " levels" + At(node.Mark()));
    for (const YAML::Node& a : ancestors_)
      if (a.is(node))
        throw InputError(file_, key,
                         "an alias refers to a mapping or list that contains it" + At(node.Mark()) +
                             " (a recursive alias); expected a tree");
    ancestors_.push_back(node);
    if (node.IsMap()) {
      std::set<std::string> seen;
      for (const auto& kv : node) {
        if (!kv.first.IsScalar())
          throw InputError(file_, key,
                           "a list or mapping used as a key" + At(kv.first.Mark()) + "; expected a key name");
        const std::string& name = kv.first.Scalar();
        const std::string sub = key.empty() ? name : key + "." + name;
        if (!seen.insert(name).second)
          throw InputError(file_, sub,
                           "key given twice in the same mapping" + At(kv.first.Mark()) + "; expected each key once");
        Walk(kv.second, sub, depth + 1);
      }
    } else {
      for (size_t i = 0; i < node.size(); ++i) Walk(node[i], key + "[" + std::to_string(i) + "]", depth + 1);
    }
    ancestors_.pop_back();
  }

 private:
  const std::string& file_;
  size_t visited_ = 0;
  std::vector<YAML::Node> ancestors_;
};

}  // namespace

void CheckYamlTree(const YAML::Node& node, const std::string& file, const std::string& key) {
  TreeChecker(file).Walk(node, key, 0);
}

YAML::Node LoadYamlFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) throw InputError(path, "", "cannot open file: " + ec.message());
  if (fs::is_directory(st)) throw InputError(path, "", "is a directory; expected a YAML file");
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open file (missing or unreadable)");
  if (fs::is_regular_file(st)) {
    const auto size = fs::file_size(path, ec);
    if (!ec && size > kMaxYamlFileBytes)
      throw InputError(path, "",
                       "file of " + std::to_string(size / (1024 * 1024)) +
                           " MB; scenario and world files are read "
                           "whole into memory and limited to " +
                           std::to_string(kMaxYamlFileBytes / (1024 * 1024)) +
                           " MB (a sweep of that many cells is better split)");
  }
  try {
    std::vector<YAML::Node> docs = YAML::LoadAll(in);
    if (docs.size() > 1)
      throw InputError(path, "",
                       "holds " + std::to_string(docs.size()) + " YAML documents (a second one starts with '---'" +
                           At(docs[1].Mark()) + "); expected one");
    YAML::Node root = docs.empty() ? YAML::Node() : docs[0];
    CheckYamlTree(root, path, "");
    return root;
  } catch (const YAML::ParserException& e) {
    throw InputError(path, "",
                     "malformed YAML at line " + std::to_string(e.mark.line + 1) + ", column " +
                         std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& origin) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(origin, assignment, "expected an override of the form key.path=value");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  YAML::Node value;
  try {
    value = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(origin, key, "value is not valid YAML: " + e.msg);
  }
  if (value.IsNull())
    throw InputError(origin, key, "empty value in '" + assignment + "'; expected key.path=value with a value");
  CheckYamlTree(value, origin, key);
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const auto dot = key.find('.', start);
    parts.push_back(key.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  for (const auto& p : parts)
    if (p.empty()) throw InputError(origin, key, "empty component in dotted key");
  // yaml-cpp nodes are handles: walk down with copies that alias the same storage.
  std::vector<YAML::Node> chain{root};
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node cur = chain.back();
    if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap())
      throw InputError(origin, key, "'" + parts[i] + "' is not a mapping, cannot set a key inside it");
    YAML::Node next = cur[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = cur[parts[i]];
    }
    chain.push_back(next);
  }
  YAML::Node last = chain.back();
  if (last.IsDefined() && !last.IsNull() && !last.IsMap()) throw InputError(origin, key, "parent is not a mapping");
  last[parts.back()] = value;
}

}  // namespace cb
