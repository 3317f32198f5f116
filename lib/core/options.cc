#include "core/options.h"

#include <fstream>
#include <iomanip>

namespace cb {

namespace {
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
    return "a number in " + std::string(min_open ? "(" : "[") + Num(min) + ", " + Num(max) +
           (max_open ? ")" : "]");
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

// The readers look keys up by name: a key that is itself a list or a mapping ("{[a, b]: 1}") names
// nothing and made yaml-cpp throw a bad-conversion exception past the InputError boundary (found by
// tests/fuzz/fuzz_world). Refused here, where every file and --set value comes in.
void RejectNonScalarKeys(const YAML::Node& node, const std::string& file, const std::string& key) {
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (!kv.first.IsScalar())
        throw InputError(file, key,
                         "a list or mapping used as a key at line " + std::to_string(kv.first.Mark().line + 1) +
                             ", column " + std::to_string(kv.first.Mark().column + 1) + "; expected a key name");
      RejectNonScalarKeys(kv.second, file, key.empty() ? kv.first.Scalar() : key + "." + kv.first.Scalar());
    }
  } else if (node.IsSequence()) {
    for (size_t i = 0; i < node.size(); ++i) RejectNonScalarKeys(node[i], file, key + "[" + std::to_string(i) + "]");
  }
}

}  // namespace

YAML::Node LoadYamlFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path, "", "cannot open file (missing or unreadable)");
  try {
    YAML::Node root = YAML::Load(in);
    RejectNonScalarKeys(root, path, "");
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
  RejectNonScalarKeys(value, origin, key);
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
  if (last.IsDefined() && !last.IsNull() && !last.IsMap())
    throw InputError(origin, key, "parent is not a mapping");
  last[parts.back()] = value;
}

}  // namespace cb
