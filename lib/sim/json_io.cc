// YAML to JSON (summary.json's config, the sweep's configuration hash) and the reader of a run's
// summary.json (sim/results.h): the parts of the results module that need no mission, so the
// sweep planner and the fuzz targets compile them alone.
#include <cstdlib>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/options_json.h"
#include "sim/results.h"

namespace cb::sim {

nlohmann::json YamlToJson(const YAML::Node& node) { return YamlTreeToJson(node); }

namespace {

enum class Want { kString, kNumber, kInteger, kBool, kNumberOrNull };

bool Has(const nlohmann::json& v, Want w) {
  switch (w) {
    case Want::kString:
      return v.is_string();
    case Want::kNumber:
      return v.is_number();
    case Want::kInteger:
      return v.is_number_integer();
    case Want::kBool:
      return v.is_boolean();
    case Want::kNumberOrNull:
      return v.is_number() || v.is_null();
  }
  return false;
}

const char* Name(Want w) {
  switch (w) {
    case Want::kString:
      return "a string";
    case Want::kNumber:
      return "a number";
    case Want::kInteger:
      return "an integer";
    case Want::kBool:
      return "true or false";
    case Want::kNumberOrNull:
      return "a number or null";
  }
  return "?";
}

}  // namespace

nlohmann::json ReadRunSummary(const std::filesystem::path& path) {
  const std::string file = path.string();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFile(path));
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, "", std::string("not valid JSON (a truncated or half-written summary?): ") + e.what());
  }
  if (!j.is_object()) throw InputError(file, "", "expected a JSON object (a run's summary)");
  struct Field {
    const char* key;
    Want want;
    bool required;
  };
  // Required: what names a run's result (a run writes every key; a hand-made summary may leave
  // the others out, and the readers take their defaults).
  static const Field kFields[] = {{"planner", Want::kString, true},
                                  {"status", Want::kString, true},
                                  {"status_reason", Want::kString, false},
                                  {"seed", Want::kInteger, false},
                                  {"duration_s", Want::kNumber, false},
                                  {"explored_volume_m3", Want::kNumber, false},
                                  {"distance_m", Want::kNumber, false},
                                  {"collisions", Want::kInteger, false},
                                  {"homed", Want::kBool, false},
                                  {"world", Want::kString, false},
                                  {"world_file", Want::kString, false},
                                  {"voxel_res_m", Want::kNumber, false},
                                  {"mission_duration_s", Want::kNumber, false},
                                  {"coverage", Want::kNumber, false},
                                  {"min_clearance_m", Want::kNumberOrNull, false},
                                  {"wall_time_s", Want::kNumber, false},
                                  {"real_time_factor", Want::kNumber, false}};
  for (const Field& f : kFields) {
    if (!j.contains(f.key)) {
      if (f.required)
        throw InputError(file, f.key,
                         "missing: this summary is incomplete (expected " + std::string(Name(f.want)) + ")");
      continue;
    }
    if (!Has(j[f.key], f.want))
      throw InputError(file, f.key, std::string("expected ") + Name(f.want) + " (got " + j[f.key].dump() + ")");
  }
  if (!j.contains("checkpoints") || !j["checkpoints"].is_array())
    throw InputError(file, "checkpoints", "expected a list of checkpoints (missing or not a list)");
  for (size_t i = 0; i < j["checkpoints"].size(); ++i) {
    const nlohmann::json& cp = j["checkpoints"][i];
    const std::string key = "checkpoints[" + std::to_string(i) + "]";
    if (!cp.is_object()) throw InputError(file, key, "expected {t_s, explored_volume_m3, distance_m}");
    for (const char* k : {"t_s", "explored_volume_m3", "distance_m"})
      if (!cp.contains(k) || !cp[k].is_number())
        throw InputError(
            file, key + "." + k,
            "expected a number" + (cp.contains(k) ? " (got " + cp[k].dump() + ")" : std::string(" (missing)")));
  }
  return j;
}

}  // namespace cb::sim
