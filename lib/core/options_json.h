// The canonical JSON of an options struct, written straight from its Visit list: the same value
// as converting the struct's YAML (YamlWriter::Write) to JSON scalar by scalar (ScalarToJson), at a
// small fraction of the cost. The YAML tree costs a heap node and a merge of node sets per field
// (yaml-cpp), which made the configuration hash of a sweep's cells its planning's bottleneck.
// nlohmann::json keeps object keys sorted, so the dump is canonical (the sweep's configuration
// hash, sim/sweep.h).
//
// Equality with the YAML route is by construction: every scalar is spelled as yaml-cpp's
// convert<T>::encode spells it (numbers with max_digits10 significant digits, .inf/.nan, true /
// false) and read back by the same ScalarToJson; whatever is not a plain scalar, vector or
// options struct (RawYaml) goes through the YAML route itself. A test compares the two on every
// bundled scenario and planner.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdio>
#include <string>
#include <type_traits>

#include "core/options.h"

namespace cb {

/// A YAML scalar as JSON: bool, integer, number or string, in that order of preference (YAML 1.2
/// core schema spellings).
nlohmann::json ScalarToJson(const std::string& s);

/// Converts a YAML tree to JSON; scalars as ScalarToJson.
nlohmann::json YamlTreeToJson(const YAML::Node& node);

class JsonWriter {
  // One value as a one-field options struct, for the YAML route.
  template <class T>
  struct Wrap {
    const T* v;
    template <class V>
    void Visit(V& vis) {
      vis("v", *const_cast<T*>(v));
    }
  };

 public:
  template <class T>
  void operator()(const char* key, const T& value, const char* = "", const Check& = {}) {
    json_[key] = ToJson(value);
  }

  template <Visitable T>
  static nlohmann::json Write(const T& value) {
    JsonWriter w;
    const_cast<T&>(value).Visit(w);
    return std::move(w.json_);
  }

 private:
  // yaml-cpp's spelling of a number: the stream's default float format at max_digits10.
  template <class T>
  static std::string NumberText(T v) {
    char buf[64];
    if constexpr (std::is_floating_point_v<T>) {
      if (std::isnan(v)) return ".nan";
      if (std::isinf(v)) return std::signbit(v) ? "-.inf" : ".inf";
      std::snprintf(buf, sizeof buf, "%.*g", std::numeric_limits<T>::max_digits10, static_cast<double>(v));
    } else if constexpr (std::is_signed_v<T>) {
      std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(v));
    } else {
      std::snprintf(buf, sizeof buf, "%llu", static_cast<unsigned long long>(v));
    }
    return buf;
  }

  template <class T>
  static nlohmann::json ToJson(const T& v) {
    if constexpr (Visitable<T>) {
      return Write(v);
    } else if constexpr (std::is_same_v<T, bool>) {
      return v;
    } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, char> && !std::is_same_v<T, signed char> &&
                         !std::is_same_v<T, unsigned char>) {
      return ScalarToJson(NumberText(v));
    } else if constexpr (std::is_same_v<T, std::string>) {
      return ScalarToJson(v);
    } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
      nlohmann::json a = nlohmann::json::array();
      for (int i = 0; i < 3; ++i) a.push_back(ToJson(v[i]));
      return a;
    } else if constexpr (requires {
                           v.begin();
                           v.end();
                           typename T::value_type;
                         }) {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& e : v) a.push_back(ToJson(e));
      return a;
    } else {
      // Anything else (RawYaml) the way the YAML route writes it.
      return YamlTreeToJson(YamlWriter::Write(Wrap<T>{&v})["v"]);
    }
  }

  nlohmann::json json_ = nlohmann::json::object();
};

}  // namespace cb
