// YAML to JSON (summary.json's config, the sweep's configuration hash): the part of the results
// module that needs no mission, so the sweep planner and the fuzz targets compile it alone.
#include <cstdlib>

#include "core/options_json.h"
#include "sim/results.h"

namespace cb::sim {

nlohmann::json YamlToJson(const YAML::Node& node) { return YamlTreeToJson(node); }

}  // namespace cb::sim
