#include "mapping/map_options.h"

#include <sstream>

#include "core/error.h"

namespace cb::mapping {

namespace {

// Applies each field's Check, as YamlReader does, to values set in code.
struct CheckVisitor {
  std::string file, prefix;
  void operator()(const char* key, double& v, const char* = "", const Check& c = {}) const {
    if (!c.Accepts(v)) {
      std::ostringstream got;
      got << v;
      throw InputError(file, prefix + "." + key, "expected " + c.Describe() + " (got " + got.str() + ")");
    }
  }
  void operator()(const char* key, int& v, const char* = "", const Check& c = {}) const {
    if (!c.Accepts(static_cast<double>(v)))
      throw InputError(file, prefix + "." + key, "expected " + c.Describe() + " (got " + std::to_string(v) + ")");
  }
  template <class T>
  void operator()(const char*, T&, const char* = "", const Check& = {}) const {}
};

}  // namespace

void MapOptions::Validate(const std::string& file, const std::string& prefix) const {
  MapOptions copy = *this;
  CheckVisitor check{file, prefix};
  copy.Visit(check);
  auto fail = [&](const std::string& key, const std::string& message) {
    throw InputError(file, prefix + "." + key, message);
  };
  if (clamp_min >= clamp_max) fail("clamp_min", "must be below clamp_max");
  if (crop_min_range_m >= crop_max_range_m) fail("crop_min_range_m", "must be below crop_max_range_m");
  if (crop_min_range_m >= insert_range_m) fail("crop_min_range_m", "must be below insert_range_m");
  // OctoMap keys are 16 bits: the map spans 2^16 voxels per axis, centred on the origin.
  if (insert_range_m > 0.45 * 65536.0 * resolution_m)
    fail("insert_range_m", "exceeds the extent of an OctoMap tree at this resolution");
}

}  // namespace cb::mapping
