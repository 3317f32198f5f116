#include "world/world.h"

#include <filesystem>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace cb::world {

namespace fs = std::filesystem;

namespace {

WorldFile ReadWorldFile(const std::string& world_yaml_path, YAML::Node* root_out) {
  const YAML::Node root = LoadYamlFile(world_yaml_path);
  if (!root.IsMap()) throw InputError(world_yaml_path, "", "expected a mapping with keys name, meshes, start, bounds");
  WorldFile wf;
  YamlReader::ReadInto(root, world_yaml_path, "", wf);
  if (!root["meshes"].IsDefined() || wf.meshes.empty())
    throw InputError(world_yaml_path, "meshes", "expected a list of at least one mesh instance");
  *root_out = root;
  return wf;
}

std::string BoxText(const Aabb& b) {
  return "[" + FormatShortest(b.min.x()) + ", " + FormatShortest(b.min.y()) + ", " + FormatShortest(b.min.z()) +
         "] - [" + FormatShortest(b.max.x()) + ", " + FormatShortest(b.max.y()) + ", " + FormatShortest(b.max.z()) +
         "]";
}

// Bounds every later stage can use: finite, with volume, within kMaxWorldCoordinateM, the start
// inside. `key` names where they came from (bounds, or meshes when derived).
void CheckBounds(const Aabb& b, const Pose& start, const std::string& file, const std::string& key) {
  if (!b.min.allFinite() || !b.max.allFinite())
    throw InputError(file, key, "expected finite bounds (got " + BoxText(b) + ")");
  if ((b.max.array() <= b.min.array()).any())
    throw InputError(file, key,
                     key == "meshes" ? "the meshes are flat: their bounding box has no volume"
                                     : "expected max > min on every axis (got " + BoxText(b) + ")");
  if (b.min.cwiseAbs().maxCoeff() > kMaxWorldCoordinateM || b.max.cwiseAbs().maxCoeff() > kMaxWorldCoordinateM)
    throw InputError(file, key,
                     "bounds " + BoxText(b) + " reach beyond +-" + FormatShortest(kMaxWorldCoordinateM) +
                         " m; expected a cave's extent (metres, centred near the origin)");
  if (!b.Contains(start.position()))
    throw InputError(file, "start", "the start position is outside the bounds " + BoxText(b));
}

}  // namespace

Aabb ReadWorldBounds(const std::string& world_yaml_path) {
  YAML::Node root;
  const WorldFile wf = ReadWorldFile(world_yaml_path, &root);
  if (!root["bounds"].IsDefined()) return LoadWorld(world_yaml_path).bounds;
  if (!root["bounds"]["min"].IsDefined() || !root["bounds"]["max"].IsDefined())
    throw InputError(world_yaml_path, "bounds", "expected both min and max");
  CheckBounds(wf.bounds, wf.start, world_yaml_path, "bounds");
  return wf.bounds;
}

World LoadWorld(const std::string& world_yaml_path) {
  YAML::Node root;
  const WorldFile wf = ReadWorldFile(world_yaml_path, &root);

  World w;
  w.file = world_yaml_path;
  w.name = wf.name.empty() ? fs::path(world_yaml_path).stem().string() : wf.name;
  w.start = wf.start;
  w.min_gap_m = wf.min_gap_m;
  const fs::path dir = fs::path(world_yaml_path).parent_path();
  for (size_t i = 0; i < wf.meshes.size(); ++i) {
    const MeshInstance& inst = wf.meshes[i];
    const std::string key = "meshes[" + std::to_string(i) + "]";
    if (inst.file.empty()) throw InputError(world_yaml_path, key + ".file", "expected a mesh file name");
    const fs::path p = fs::path(inst.file).is_absolute() ? fs::path(inst.file) : dir / inst.file;
    TriangleMesh m;
    try {
      m = LoadMesh(p.string(), inst.load);
    } catch (const InputError& e) {
      // Name both: the world file and key that referenced the mesh, and the mesh's own message.
      throw InputError(world_yaml_path, key + ".file", e.what());
    }
    w.mesh.Append(m, inst.pose.ToIsometry());
  }

  if (root["bounds"].IsDefined()) {
    if (!root["bounds"]["min"].IsDefined() || !root["bounds"]["max"].IsDefined())
      throw InputError(world_yaml_path, "bounds", "expected both min and max");
    w.bounds = wf.bounds;
    CheckBounds(w.bounds, w.start, world_yaml_path, "bounds");
  } else {
    w.bounds = w.mesh.Bounds();
    CheckBounds(w.bounds, w.start, world_yaml_path, "meshes");
  }
  return w;
}

void SaveWorldFile(const WorldFile& world, const std::string& path, const std::string& header) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << world.name;
  out << YAML::Key << "meshes" << YAML::Value << YAML::BeginSeq;
  for (const auto& m : world.meshes) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "file" << YAML::Value << m.file;
    out << YAML::Key << "scale" << YAML::Value << m.load.scale;
    out << YAML::Key << "up_axis" << YAML::Value << m.load.up_axis;
    out << YAML::Key << "pose" << YAML::Value << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "x" << YAML::Value << m.pose.x << YAML::Key << "y" << YAML::Value << m.pose.y << YAML::Key
        << "z" << YAML::Value << m.pose.z << YAML::Key << "roll" << YAML::Value << m.pose.roll << YAML::Key << "pitch"
        << YAML::Value << m.pose.pitch << YAML::Key << "yaw" << YAML::Value << m.pose.yaw;
    out << YAML::EndMap << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::Key << "start" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "x" << YAML::Value << world.start.x << YAML::Key << "y" << YAML::Value << world.start.y
      << YAML::Key << "z" << YAML::Value << world.start.z << YAML::Key << "yaw" << YAML::Value << world.start.yaw;
  out << YAML::EndMap;
  out << YAML::Key << "bounds" << YAML::Value << YAML::Flow << YAML::BeginMap;
  out << YAML::Key << "min" << YAML::Value << YAML::Flow << YAML::BeginSeq << world.bounds.min.x()
      << world.bounds.min.y() << world.bounds.min.z() << YAML::EndSeq;
  out << YAML::Key << "max" << YAML::Value << YAML::Flow << YAML::BeginSeq << world.bounds.max.x()
      << world.bounds.max.y() << world.bounds.max.z() << YAML::EndSeq;
  out << YAML::EndMap;
  out << YAML::EndMap;
  std::string comment;
  if (!header.empty()) {
    std::istringstream lines(header);
    for (std::string line; std::getline(lines, line);) comment += line.empty() ? "#\n" : "# " + line + "\n";
  }
  WriteFileAtomic(path, comment + std::string(out.c_str()) + "\n");
}

}  // namespace cb::world
