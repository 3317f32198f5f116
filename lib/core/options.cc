#include "core/options.h"

#include <yaml-cpp/eventhandler.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>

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

// Whether `s` is well-formed UTF-8 (RFC 3629: no overlong forms, no surrogates, nothing above
// U+10FFFF). YAML is Unicode text, and what a reader takes from it ends up in summary.json and the
// configuration's hash, which are JSON and must be UTF-8.
bool IsUtf8(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const auto* end = p + s.size();
  while (p < end) {
    const unsigned c = *p;
    int n;
    unsigned lo = 0x80, hi = 0xBF;  // the bounds of the second byte
    if (c < 0x80) {
      ++p;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      n = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      n = 2;
      if (c == 0xE0) lo = 0xA0;  // overlong
      if (c == 0xED) hi = 0x9F;  // surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      n = 3;
      if (c == 0xF0) lo = 0x90;  // overlong
      if (c == 0xF4) hi = 0x8F;  // above U+10FFFF
    } else {
      return false;
    }
    if (end - p <= n) return false;
    if (p[1] < lo || p[1] > hi) return false;
    for (int k = 2; k <= n; ++k)
      if ((p[k] & 0xC0) != 0x80) return false;
    p += n + 1;
  }
  return true;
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
    if (node.IsScalar() && !IsUtf8(node.Scalar()))
      throw InputError(file_, key, "a value that is not UTF-8 text" + At(node.Mark()) + "; expected UTF-8");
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
        if (!IsUtf8(name))
          throw InputError(file_, key, "a key that is not UTF-8 text" + At(kv.first.Mark()) + "; expected UTF-8");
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

// Where each document of a YAML text starts, from the parser's events alone (no tree is built,
// no alias expanded). yaml-cpp 0.7's LoadAll loops for ever, allocating, on a text whose next
// token starts no node (a top-level ',': jbeder/yaml-cpp#1040): the parser reports an empty
// document there without consuming the token, again and again. A document that starts where the
// one before it started is that loop; the walk stops and says so.
struct DocumentStarts {
  std::vector<YAML::Mark> marks;
  bool stuck = false;
};

DocumentStarts FindDocumentStarts(const std::string& text) {
  struct Events final : YAML::EventHandler {
    std::vector<YAML::Mark>* marks;
    explicit Events(std::vector<YAML::Mark>* m) : marks(m) {}
    void OnDocumentStart(const YAML::Mark& mark) override { marks->push_back(mark); }
    void OnDocumentEnd() override {}
    void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
    void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
    void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
    void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnSequenceEnd() override {}
    void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
    void OnMapEnd() override {}
  };
  DocumentStarts out;
  std::istringstream in(text);
  YAML::Parser parser(in);
  Events events(&out.marks);
  while (parser.HandleNextDocument(events)) {
    const size_t n = out.marks.size();
    if (n >= 2 && out.marks[n - 1].pos == out.marks[n - 2].pos) {
      out.marks.pop_back();
      out.stuck = true;
      break;
    }
  }
  return out;
}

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
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    const DocumentStarts starts = FindDocumentStarts(text);
    if (starts.stuck)
      throw InputError(path, "",
                       "malformed YAML" + At(starts.marks.back()) +
                           ": a token no YAML node can start with (a stray ',' outside a flow list?)");
    if (starts.marks.size() > 1)
      throw InputError(path, "",
                       "holds " + std::to_string(starts.marks.size()) +
                           " YAML documents (a second one starts with '---'" + At(starts.marks[1]) + "); expected one");
    YAML::Node root = starts.marks.empty() ? YAML::Node() : YAML::Load(text);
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
