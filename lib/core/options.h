// Options structs that are their own YAML schema (after Drake's "one struct is both the C++ options
// and the YAML schema"). An options struct lists its fields once, in a template member
//
//   template <class V> void Visit(V& v) {
//     v("max_range_m", max_range_m, "farthest return (m)", Check::Positive());
//   }
//
// and the visitors here use that list to read YAML (unknown keys, wrong types and out-of-range
// values are InputErrors naming the file and the dotted key), to write the resolved configuration
// back out, and to describe every option with its default for --help and dump-config.
//
// This is not a general serialisation library: it covers the field types options use (bool,
// integers, double, string, Eigen 3-vectors, std::vector of those or of options structs, nested
// options structs, and RawYaml: a value passed on unread).
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cmath>
#include <concepts>
#include <cstdint>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "core/error.h"

namespace cb {

/// What a field's value must satisfy: a numeric interval, a minimum list length, or a set of
/// allowed strings. Checks are stated once, next to the field, and enforced by the reader.
struct Check {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_open = false;
  bool max_open = false;
  std::vector<std::string> one_of;
  size_t min_size = 0;  // for lists
  /// A value accepted besides the interval, meaning "not set: use the preset's value" (NaN: none).
  double sentinel = std::numeric_limits<double>::quiet_NaN();

  /// This check, also accepting `value` as "not set" (for preset-filled options).
  Check OrUnset(double value = -1.0) const {
    Check c = *this;
    c.sentinel = value;
    return c;
  }

  static Check Any() { return {}; }
  static Check Positive() { return Interval(0.0, kInf, true, false); }
  static Check NonNegative() { return Interval(0.0, kInf, false, false); }
  static Check AtLeast(double lo) { return Interval(lo, kInf, false, false); }
  static Check Range(double lo, double hi) { return Interval(lo, hi, false, false); }
  /// (lo, hi]: for fractions that must not be zero, probabilities, etc.
  static Check OpenClosed(double lo, double hi) { return Interval(lo, hi, true, false); }
  static Check OneOf(std::vector<std::string> names) {
    Check c;
    c.one_of = std::move(names);
    return c;
  }
  static Check NonEmpty() {
    Check c;
    c.min_size = 1;
    return c;
  }
  static Check Interval(double lo, double hi, bool lo_open, bool hi_open) {
    Check c;
    c.min = lo;
    c.max = hi;
    c.min_open = lo_open;
    c.max_open = hi_open;
    return c;
  }
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  bool Accepts(double x) const {
    if (std::isnan(x)) return false;
    if (x == sentinel) return true;
    if (min_open ? !(x > min) : !(x >= min)) return false;
    if (max_open ? !(x < max) : !(x <= max)) return false;
    return true;
  }
  bool Accepts(const std::string& s) const {
    if (one_of.empty()) return true;
    for (const auto& n : one_of)
      if (n == s) return true;
    return false;
  }
  /// "a number > 0", "a number in [0, 1]", "one of vlp16, os1-64".
  std::string Describe() const;
};

/// The shortest decimal text that reads back as exactly x (std::to_chars); .inf, -.inf, .nan as
/// YAML spells them.
std::string FormatShortest(double x);

/// A free-form YAML value that cavebench passes on without knowing its keys (a planner plugin's own
/// options, which the plugin checks). Held as YAML text in flow style, so that it copies as a value
/// (copies of a YAML::Node share one node) and hashes by its content. The readers take any YAML
/// here; the code that uses the value checks its shape.
struct RawYaml {
  std::string text = "{}";
  YAML::Node Node() const { return YAML::Load(text); }
  bool operator==(const RawYaml&) const = default;
};

/// A do-nothing visitor; used to detect whether a type has Visit.
struct VisitProbe {
  template <class T>
  void operator()(const char*, T&, const char* = "", const Check& = {}) {}
};

template <class T>
concept Visitable = requires(T& t, VisitProbe& probe) {
  t.Visit(probe);
};

// ------------------------------------------------------------------------------------------------
// Reading

/// Reads a YAML mapping into an options struct, field by field. Missing keys keep their
/// in-class default; unknown keys, wrong types and failed Checks throw InputError.
class YamlReader {
 public:
  YamlReader(const YAML::Node& node, std::string file, std::string prefix = "")
      : node_(node), file_(std::move(file)), prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const char* key, T& value, const char* /*doc*/ = "", const Check& check = {}) {
    declared_.insert(key);
    if (!node_.IsMap()) return;
    const YAML::Node child = node_[key];
    if (!child.IsDefined()) return;
    // `key:` with nothing after it (or null, ~) is a value left out, not "use the default": an
    // empty `world:` would otherwise fly the default world.
    if (child.IsNull())
      throw InputError(file_, Join(key), "empty value; give a value or leave the key out for its default");
    Read(child, Join(key), value, check);
  }

  /// Throws on keys present in the YAML that the struct did not declare.
  void RejectUnknownKeys() const {
    if (!node_.IsDefined() || node_.IsNull()) return;
    if (!node_.IsMap()) throw InputError(file_, prefix_, "expected a mapping of keys to values");
    for (const auto& kv : node_) {
      const std::string k = kv.first.as<std::string>();
      if (!declared_.count(k)) {
        std::string known;
        for (const auto& d : declared_) known += (known.empty() ? "" : ", ") + d;
        throw InputError(file_, Join(k), "unknown key (known keys here: " + known + ")");
      }
    }
  }

  /// Reads a whole struct from a node (top-level entry point).
  template <Visitable T>
  static void ReadInto(const YAML::Node& node, const std::string& file, const std::string& prefix, T& out) {
    if (node.IsDefined() && !node.IsNull() && !node.IsMap())
      throw InputError(file, prefix, "expected a mapping of keys to values");
    YamlReader r(node, file, prefix);
    out.Visit(r);
    r.RejectUnknownKeys();
  }

 private:
  std::string Join(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }

  static std::string Show(const YAML::Node& n) {
    YAML::Emitter e;
    e << YAML::Flow << n;
    return e.c_str();
  }

  template <class T>
  T Scalar(const YAML::Node& n, const std::string& path, const char* what) const {
    if (!n.IsScalar()) throw InputError(file_, path, std::string("expected ") + what + " (got " + Show(n) + ")");
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      throw InputError(file_, path, std::string("expected ") + what + " (got '" + n.Scalar() + "')");
    }
  }

  // Every option is a finite quantity: .inf and .nan are refused whatever the field's Check (a
  // .inf duration flew a 0 s mission, .inf bounds reached Embree).
  void CheckFinite(double x, const std::string& path, const YAML::Node& n) const {
    if (!std::isfinite(x)) throw InputError(file_, path, "expected a finite number (got " + Show(n) + ")");
  }

  void CheckNumber(double x, const std::string& path, const Check& c, const YAML::Node& n) const {
    if (!c.Accepts(x)) throw InputError(file_, path, "expected " + c.Describe() + " (got " + Show(n) + ")");
  }

  void Read(const YAML::Node& n, const std::string& path, bool& v, const Check&) const {
    v = Scalar<bool>(n, path, "true or false");
  }
  void Read(const YAML::Node& n, const std::string& path, double& v, const Check& c) const {
    v = Scalar<double>(n, path, "a number");
    CheckFinite(v, path, n);
    CheckNumber(v, path, c, n);
  }
  template <std::integral I>
  requires(!std::same_as<I, bool>) void Read(const YAML::Node& n, const std::string& path, I& v, const Check& c) const {
    // Read through int64 so "1.5" is refused rather than truncated, and range-check before the cast.
    const auto wide = Scalar<long long>(n, path, "an integer");
    if (std::is_unsigned_v<I> && wide < 0)
      throw InputError(file_, path, "expected a non-negative integer (got " + Show(n) + ")");
    CheckNumber(static_cast<double>(wide), path, c, n);
    constexpr bool kFitsAll = sizeof(I) >= sizeof(long long);
    if (!kFitsAll && (wide > static_cast<long long>(std::numeric_limits<I>::max()) ||
                      (std::is_signed_v<I> && wide < static_cast<long long>(std::numeric_limits<I>::min()))))
      throw InputError(file_, path, "integer out of range (got " + Show(n) + ")");
    v = static_cast<I>(wide);
  }
  void Read(const YAML::Node& n, const std::string& path, std::string& v, const Check& c) const {
    v = Scalar<std::string>(n, path, "a string");
    if (!c.Accepts(v)) throw InputError(file_, path, "expected " + c.Describe() + " (got '" + v + "')");
  }
  void Read(const YAML::Node& n, const std::string& path, Eigen::Vector3d& v, const Check& c) const {
    if (!n.IsSequence() || n.size() != 3)
      throw InputError(file_, path, "expected a list of three numbers [x, y, z] (got " + Show(n) + ")");
    for (int i = 0; i < 3; ++i) {
      v[i] = Scalar<double>(n[i], path + "[" + std::to_string(i) + "]", "a number");
      CheckFinite(v[i], path + "[" + std::to_string(i) + "]", n[i]);
      CheckNumber(v[i], path, c, n);
    }
  }
  void Read(const YAML::Node& n, const std::string& path, RawYaml& v, const Check&) const {
    YAML::Emitter e;
    e << YAML::Flow << n;
    if (!e.good()) throw InputError(file_, path, "cannot pass this value on (" + e.GetLastError() + ")");
    v.text = e.c_str();
  }
  template <class T>
  void Read(const YAML::Node& n, const std::string& path, std::vector<T>& v, const Check& c) const {
    if (!n.IsSequence()) throw InputError(file_, path, "expected a list (got " + Show(n) + ")");
    if (n.size() < c.min_size)
      throw InputError(file_, path,
                       "expected a list of at least " + std::to_string(c.min_size) + " entries (got " +
                           std::to_string(n.size()) + ")");
    std::vector<T> out(n.size());
    for (size_t i = 0; i < n.size(); ++i) {
      const std::string p = path + "[" + std::to_string(i) + "]";
      if constexpr (Visitable<T>) {
        ReadInto(n[i], file_, p, out[i]);
      } else {
        Check element = c;
        element.min_size = 0;
        Read(n[i], p, out[i], element);
      }
    }
    v = std::move(out);
  }
  template <Visitable T>
  void Read(const YAML::Node& n, const std::string& path, T& v, const Check&) const {
    ReadInto(n, file_, path, v);
  }

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> declared_;
};

// ------------------------------------------------------------------------------------------------
// Writing

/// Writes an options struct to a YAML node (the resolved configuration).
class YamlWriter {
 public:
  template <class T>
  void operator()(const char* key, const T& value, const char* = "", const Check& = {}) {
    node_[key] = ToNode(value);
  }

  template <Visitable T>
  static YAML::Node Write(const T& value) {
    YamlWriter w;
    const_cast<T&>(value).Visit(w);
    return w.node_;
  }

 private:
  template <class T>
  static YAML::Node ToNode(const T& v) {
    if constexpr (Visitable<T>) {
      return Write(v);
    } else if constexpr (std::is_same_v<T, RawYaml>) {
      return v.Node();
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (int i = 0; i < 3; ++i) n.push_back(v[i]);
      n.SetStyle(YAML::EmitterStyle::Flow);
      return n;
    } else if constexpr (requires {
                           v.begin();
                           v.end();
                           typename T::value_type;
                         } &&
                         !std::is_same_v<T, std::string>) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (const auto& e : v) n.push_back(ToNode(e));
      if constexpr (!Visitable<typename T::value_type>) n.SetStyle(YAML::EmitterStyle::Flow);
      return n;
    } else {
      return YAML::Node(v);
    }
  }

  YAML::Node node_{YAML::NodeType::Map};
};

/// One documented option: dotted key, default value as YAML text, documentation, constraint.
struct OptionDoc {
  std::string key;
  std::string default_value;
  std::string doc;
  std::string constraint;
};

/// Lists every leaf option of a struct with its current value (use on a default-constructed struct
/// to list defaults).
class OptionLister {
 public:
  explicit OptionLister(std::string prefix = "") : prefix_(std::move(prefix)) {}

  template <class T>
  void operator()(const char* key, const T& value, const char* doc = "", const Check& check = {}) {
    const std::string path = prefix_.empty() ? key : prefix_ + "." + key;
    if constexpr (Visitable<T>) {
      OptionLister sub(path);
      const_cast<T&>(value).Visit(sub);
      docs_.insert(docs_.end(), sub.docs_.begin(), sub.docs_.end());
    } else {
      const Check& c = check;
      const bool trivial = c.one_of.empty() && std::isinf(c.min) && std::isinf(c.max) && c.min_size == 0;
      docs_.push_back({path, DefaultText(value), doc, trivial ? "" : c.Describe()});
    }
  }

  template <Visitable T>
  static std::vector<OptionDoc> List(const T& value, const std::string& prefix = "") {
    OptionLister l(prefix);
    const_cast<T&>(value).Visit(l);
    return l.docs_;
  }

 private:
  // Numbers in the shortest form that reads back as the same double (0.1, not the emitter's
  // 0.10000000000000001); everything else as flow YAML.
  template <class T>
  static std::string DefaultText(const T& value) {
    if constexpr (std::is_floating_point_v<T>) {
      return FormatShortest(static_cast<double>(value));
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      return "[" + FormatShortest(value[0]) + ", " + FormatShortest(value[1]) + ", " + FormatShortest(value[2]) + "]";
    } else if constexpr (requires { typename T::value_type; } && !std::is_same_v<T, std::string>) {
      if constexpr (std::is_floating_point_v<typename T::value_type>) {
        std::string out = "[";
        for (size_t i = 0; i < value.size(); ++i) out += (i ? ", " : "") + FormatShortest(value[i]);
        return out + "]";
      }
    }
    YAML::Node n = YamlWriter::Write(Wrap<T>{value});
    YAML::Emitter e;
    e << YAML::Flow << n["v"];
    return e.c_str();
  }

  template <class T>
  struct Wrap {
    T v;
    template <class V>
    void Visit(V& vis) {
      vis("v", v);
    }
  };
  std::string prefix_;
  std::vector<OptionDoc> docs_;
};

/// Formats option docs as an aligned, human-readable block (for --help epilogues).
std::string FormatOptionDocs(const std::vector<OptionDoc>& docs);

/// Keeps only the entries of `resolved` that differ from `defaults` (both written by YamlWriter);
/// returns a null node when nothing differs.
YAML::Node DiffNodes(const YAML::Node& resolved, const YAML::Node& defaults);

/// Emits a node as block YAML text.
std::string ToYamlString(const YAML::Node& node);

/// Limits of a YAML tree (CheckYamlTree) and of a YAML file (LoadYamlFile).
inline constexpr int kMaxYamlDepth = 64;
inline constexpr size_t kMaxYamlNodes = 2'000'000;
inline constexpr uintmax_t kMaxYamlFileBytes = 32ull * 1024 * 1024;

/// Refuses, as an InputError naming `file` and the dotted key: a recursive alias, nesting deeper
/// than kMaxYamlDepth, more than kMaxYamlNodes nodes once aliases are expanded, a list or mapping
/// used as a key, a key given twice in one mapping, a key or value that is not UTF-8. Every file
/// and --set value passes here before a reader walks it.
void CheckYamlTree(const YAML::Node& node, const std::string& file, const std::string& key = "");

/// Loads a YAML file and checks its tree (CheckYamlTree); a missing, unreadable or unparsable file,
/// a directory, a file over kMaxYamlFileBytes or a file of more than one YAML document is an
/// InputError naming it (and the line).
YAML::Node LoadYamlFile(const std::string& path);

/// Applies a command-line override "a.b.c=value" to a YAML tree: the value is parsed as YAML
/// (so numbers, booleans and [lists] keep their type). Intermediate maps are created as needed;
/// whether the key exists is checked later, when the tree is read into its options struct.
void ApplyOverride(YAML::Node& root, const std::string& assignment, const std::string& origin);

}  // namespace cb
