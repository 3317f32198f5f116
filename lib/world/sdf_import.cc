#include "world/sdf_import.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "world/mesh_io.h"

namespace cb::world {

namespace fs = std::filesystem;
using tinyxml2::XMLElement;

namespace {

// A parsed XML document (one per file: the world and each included model.sdf) and its directory,
// against which relative URIs resolve.
struct Doc {
  std::string file;
  fs::path dir;
  tinyxml2::XMLDocument xml;
};

std::string Attr(const XMLElement* e, const char* name) {
  const char* a = e->Attribute(name);
  return a ? a : "";
}

// "<model name='x'> (line 12)": how an error names an element.
std::string Where(const XMLElement* e) {
  std::string s = "<" + std::string(e->Name());
  const std::string name = Attr(e, "name");
  if (!name.empty()) s += " name='" + name + "'";
  return s + "> (line " + std::to_string(e->GetLineNum()) + ")";
}

std::string Text(const XMLElement* e) {
  const char* t = e->GetText();
  return t ? t : "";
}

std::vector<double> Numbers(const Doc& doc, const XMLElement* e, size_t count) {
  std::istringstream in(Text(e));
  std::vector<double> v;
  std::string tok;
  while (in >> tok) {
    size_t used = 0;
    double x = 0.0;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != tok.size() || !std::isfinite(x))
      throw InputError(doc.file, Where(e), "expected " + std::to_string(count) + " numbers (got '" + Text(e) + "')");
    v.push_back(x);
  }
  if (v.size() != count)
    throw InputError(doc.file, Where(e), "expected " + std::to_string(count) + " numbers (got '" + Text(e) + "')");
  return v;
}

// The element's <pose> relative to its parent (identity when absent).
Iso3 PoseOf(const Doc& doc, const XMLElement* parent) {
  const XMLElement* p = parent->FirstChildElement("pose");
  if (!p) return Iso3::Identity();
  for (const char* attr : {"frame", "relative_to"}) {
    const std::string f = Attr(p, attr);
    if (!f.empty())
      throw InputError(doc.file, Where(p),
                       std::string("a pose ") + attr + " '" + f +
                           "' is not supported: only poses relative to the parent element are");
  }
  const std::string rot = Attr(p, "rotation_format");
  if (!rot.empty() && rot != "euler_rpy")
    throw InputError(doc.file, Where(p), "only rotation_format euler_rpy is supported (got " + rot + ")");
  if (Attr(p, "degrees") == "true" || Attr(p, "degrees") == "1")
    throw InputError(doc.file, Where(p), "poses in degrees are not supported");
  const std::vector<double> v = Numbers(doc, p, 6);
  Pose pose;
  pose.x = v[0];
  pose.y = v[1];
  pose.z = v[2];
  pose.roll = v[3];
  pose.pitch = v[4];
  pose.yaw = v[5];
  return pose.ToIsometry();
}

std::unique_ptr<Doc> LoadDoc(const std::string& path) {
  auto doc = std::make_unique<Doc>();
  doc->file = path;
  doc->dir = fs::path(path).parent_path();
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const InputError&) {
    throw InputError(path, "", "cannot read the SDF file");
  }
  if (doc->xml.Parse(text.data(), text.size()) != tinyxml2::XML_SUCCESS)
    throw InputError(path, "",
                     "malformed XML at line " + std::to_string(doc->xml.ErrorLineNum()) + ": " + doc->xml.ErrorStr());
  const XMLElement* root = doc->xml.RootElement();
  if (!root || std::string(root->Name()) != "sdf")
    throw InputError(path, root ? Where(root) : "", "expected an <sdf> root element");
  return doc;
}

class Importer {
 public:
  Importer(const SdfImportOptions& options, SdfWorld* out) : options_(options), out_(out) {}

  void World(const Doc& doc, const XMLElement* world) {
    out_->name = Attr(world, "name");
    // <state> poses first: they replace the models' own poses wherever the models are declared.
    for (const XMLElement* st = world->FirstChildElement("state"); st; st = st->NextSiblingElement("state"))
      for (const XMLElement* m = st->FirstChildElement("model"); m; m = m->NextSiblingElement("model"))
        StatePoses(doc, m, "");
    for (const XMLElement* e = world->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "model") {
        Model(doc, e, Iso3::Identity(), "", nullptr, nullptr);
      } else if (tag == "include") {
        Include(doc, e, Iso3::Identity(), "");
      } else if (tag == "light") {
        Skip("light '" + Attr(e, "name") + "'");
      } else if (tag == "actor") {
        Skip("actor '" + Attr(e, "name") + "' (animated, not static geometry)");
      } else if (tag == "plugin") {
        Skip("world plugin '" + Attr(e, "name") + "' (" + Attr(e, "filename") + ")");
      } else if (tag == "population" || tag == "road") {
        Skip("<" + tag + "> '" + Attr(e, "name") + "' (not supported)");
      }
    }
  }

 private:
  void Skip(const std::string& what) { out_->skipped.push_back(what); }

  void StatePoses(const Doc& doc, const XMLElement* m, const std::string& scope) {
    const std::string name = scope + Attr(m, "name");
    if (m->FirstChildElement("pose")) state_[name] = PoseOf(doc, m);
    for (const XMLElement* c = m->FirstChildElement("model"); c; c = c->NextSiblingElement("model"))
      StatePoses(doc, c, name + "::");
  }

  // Resolves a model URI (model://NAME or a path) to the model's directory; empty when not found.
  fs::path ModelDir(const Doc& doc, const std::string& uri, std::string* model_name) {
    const std::string prefix = "model://";
    if (uri.rfind(prefix, 0) == 0) {
      *model_name = uri.substr(prefix.size());
      for (const auto& dir : options_.model_paths) {
        const fs::path p = fs::path(dir) / *model_name;
        if (fs::is_directory(p)) return p;
      }
      return {};
    }
    std::string path = uri;
    if (path.rfind("file://", 0) == 0) path = path.substr(7);
    fs::path p = fs::path(path).is_absolute() ? fs::path(path) : doc.dir / path;
    *model_name = p.filename().string();
    return fs::is_directory(p) ? p : fs::path();
  }

  // The SDF file of a model directory: the one model.config names, else model.sdf.
  std::string ModelSdf(const fs::path& dir) {
    const fs::path config = dir / "model.config";
    if (fs::is_regular_file(config)) {
      tinyxml2::XMLDocument xml;
      if (xml.LoadFile(config.string().c_str()) == tinyxml2::XML_SUCCESS && xml.RootElement())
        if (const XMLElement* s = xml.RootElement()->FirstChildElement("sdf"))
          if (!Text(s).empty() && fs::is_regular_file(dir / Text(s))) return (dir / Text(s)).string();
    }
    return (dir / "model.sdf").string();
  }

  void Include(const Doc& doc, const XMLElement* inc, const Iso3& T_parent, const std::string& scope) {
    const XMLElement* uri_el = inc->FirstChildElement("uri");
    if (!uri_el || Text(uri_el).empty()) throw InputError(doc.file, Where(inc), "expected a <uri>");
    const std::string uri = Text(uri_el);
    std::string model_name;
    const fs::path dir = ModelDir(doc, uri, &model_name);
    const XMLElement* name_el = inc->FirstChildElement("name");
    const std::string shown = name_el ? Text(name_el) : model_name;
    if (dir.empty()) {
      Missing(doc, inc, shown, "model '" + model_name + "' (" + uri + ") is not in the model paths" + PathList());
      return;
    }
    const std::string sdf = ModelSdf(dir);
    if (!fs::is_regular_file(sdf)) {
      Missing(doc, inc, shown, "model directory " + dir.string() + " has no " + fs::path(sdf).filename().string());
      return;
    }
    docs_.push_back(LoadDoc(sdf));
    const Doc& mdoc = *docs_.back();
    const XMLElement* root = mdoc.xml.RootElement();
    const XMLElement* m = root->FirstChildElement("model");
    if (!m) {
      if (const XMLElement* a = root->FirstChildElement("actor")) {
        Skip("actor '" + shown + "' (" + uri + ", " + Attr(a, "name") + ")");
        return;
      }
      if (root->FirstChildElement("light")) {
        Skip("light '" + shown + "' (" + uri + ")");
        return;
      }
      throw InputError(mdoc.file, Where(root), "expected a <model> element (included from " + doc.file + ")");
    }
    const std::string name = name_el ? Text(name_el) : "";
    const bool has_pose = inc->FirstChildElement("pose") != nullptr;
    const Iso3 pose = has_pose ? PoseOf(doc, inc) : Iso3::Identity();
    Model(mdoc, m, T_parent, scope, name_el ? &name : nullptr, has_pose ? &pose : nullptr);
  }

  std::string PathList() const {
    std::string s = " (model paths:";
    for (const auto& p : options_.model_paths) s += " " + p;
    if (options_.model_paths.empty()) s += " none given; use --model-path";
    return s + ")";
  }

  void Missing(const Doc& doc, const XMLElement* e, const std::string& model, const std::string& why) {
    if (!options_.skip_missing)
      throw InputError(doc.file, Where(e), "missing model '" + model + "': " + why + "; --skip-missing skips it");
    Skip("model '" + model + "': missing (" + why + ")");
  }

  // A model: its pose (the include's when given, the <state>'s when there is one), its links and
  // its nested models and includes.
  void Model(const Doc& doc, const XMLElement* m, const Iso3& T_parent, const std::string& scope,
             const std::string* name_override, const Iso3* pose_override) {
    const std::string own = name_override ? *name_override : Attr(m, "name");
    const std::string name = scope + own;
    Iso3 T = T_parent * (pose_override ? *pose_override : PoseOf(doc, m));
    if (auto it = state_.find(name); it != state_.end()) T = it->second;
    for (const XMLElement* e = m->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "link") {
        Link(doc, e, T, name);
      } else if (tag == "model") {
        Model(doc, e, T, name + "::", nullptr, nullptr);
      } else if (tag == "include") {
        Include(doc, e, T, name + "::");
      } else if (tag == "plugin") {
        Skip("model '" + name + "': plugin '" + Attr(e, "name") + "' (" + Attr(e, "filename") + ")");
      }
    }
  }

  void Link(const Doc& doc, const XMLElement* link, const Iso3& T_model, const std::string& model) {
    const Iso3 T = T_model * PoseOf(doc, link);
    const std::string name = Attr(link, "name");
    const char* kind = link->FirstChildElement("collision") ? "collision" : "visual";
    for (const XMLElement* c = link->FirstChildElement(kind); c; c = c->NextSiblingElement(kind))
      Geometry(doc, c, T * PoseOf(doc, c), model, name, std::string(kind) + " '" + Attr(c, "name") + "'");
    for (const XMLElement* e = link->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "light") Skip("model '" + model + "' link '" + name + "': light '" + Attr(e, "name") + "'");
      if (tag == "plugin") Skip("model '" + model + "' link '" + name + "': plugin '" + Attr(e, "name") + "'");
    }
  }

  void Geometry(const Doc& doc, const XMLElement* c, const Iso3& T, const std::string& model, const std::string& link,
                const std::string& element) {
    const XMLElement* g = c->FirstChildElement("geometry");
    if (!g) return;
    const XMLElement* shape = g->FirstChildElement();
    if (!shape) return;
    const std::string tag = shape->Name();
    const std::string where = "model '" + model + "' link '" + link + "' " + element;
    SdfGeometry out;
    out.model = model;
    out.link = link;
    out.element = element;
    out.T_world_geometry = T;
    if (tag == "mesh") {
      const XMLElement* u = shape->FirstChildElement("uri");
      if (!u || Text(u).empty()) throw InputError(doc.file, Where(shape), "expected a <uri>");
      out.mesh_uri = Text(u);
      if (const XMLElement* s = shape->FirstChildElement("scale")) {
        const std::vector<double> v = Numbers(doc, s, 3);
        out.scale = Vec3(v[0], v[1], v[2]);
        if ((out.scale.array() == 0.0).any())
          throw InputError(doc.file, Where(s), "expected a non-zero scale on every axis");
      }
      if (shape->FirstChildElement("submesh"))
        Skip(where + ": <submesh> ignored, the whole mesh " + out.mesh_uri + " is used");
      std::string missing_model;
      out.mesh_file = MeshFile(doc, out.mesh_uri, &missing_model);
      if (out.mesh_file.empty()) {
        Missing(doc, u, model,
                "mesh " + out.mesh_uri + ": model '" + missing_model + "' is not in the model paths" + PathList());
        return;
      }
      if (!fs::is_regular_file(out.mesh_file)) {
        Missing(doc, u, model, "mesh " + out.mesh_uri + " resolves to " + out.mesh_file + ", which does not exist");
        return;
      }
      out.kind = SdfGeometry::Kind::kMesh;
    } else if (tag == "box") {
      const XMLElement* s = shape->FirstChildElement("size");
      if (!s) throw InputError(doc.file, Where(shape), "expected a <size>");
      const std::vector<double> v = Numbers(doc, s, 3);
      out.size = Vec3(v[0], v[1], v[2]);
      out.kind = SdfGeometry::Kind::kBox;
    } else if (tag == "cylinder" || tag == "sphere") {
      const XMLElement* r = shape->FirstChildElement("radius");
      if (!r) throw InputError(doc.file, Where(shape), "expected a <radius>");
      const double radius = Numbers(doc, r, 1)[0];
      double length = radius;
      if (tag == "cylinder") {
        const XMLElement* l = shape->FirstChildElement("length");
        if (!l) throw InputError(doc.file, Where(shape), "expected a <length>");
        length = Numbers(doc, l, 1)[0];
      }
      out.size = Vec3(radius, radius, length);
      out.kind = tag == "cylinder" ? SdfGeometry::Kind::kCylinder : SdfGeometry::Kind::kSphere;
    } else if (tag == "plane") {
      if (!options_.ground_planes) {
        Skip(where + ": plane geometry (a ground plane; --ground-plane meshes it)");
        return;
      }
      if (const XMLElement* nrm = shape->FirstChildElement("normal")) {
        const std::vector<double> v = Numbers(doc, nrm, 3);
        out.normal = Vec3(v[0], v[1], v[2]);
        if (!(out.normal.norm() > 0.0)) throw InputError(doc.file, Where(nrm), "expected a non-zero normal");
        out.normal.normalize();
      }
      out.kind = SdfGeometry::Kind::kPlane;
      out_->geometries.push_back(out);
      return;
    } else if (tag == "empty") {
      return;
    } else {
      Skip(where + ": <" + tag + "> geometry is not supported");
      return;
    }
    if ((out.size.array() < 0.0).any() || (out.kind != SdfGeometry::Kind::kMesh && (out.size.array() == 0.0).any()))
      throw InputError(doc.file, Where(shape), "expected positive dimensions");
    out_->geometries.push_back(out);
  }

  // A mesh URI's file: model://NAME/rest through the model paths (empty and *model = NAME when no
  // path has NAME), file:// and absolute paths as they are, anything else relative to the SDF file.
  std::string MeshFile(const Doc& doc, const std::string& uri, std::string* model) {
    const std::string prefix = "model://";
    if (uri.rfind(prefix, 0) == 0) {
      const std::string rest = uri.substr(prefix.size());
      const size_t slash = rest.find('/');
      *model = rest.substr(0, slash);
      for (const auto& dir : options_.model_paths)
        if (fs::is_directory(fs::path(dir) / *model)) return (fs::path(dir) / rest).lexically_normal().string();
      return "";
    }
    std::string path = uri;
    if (path.rfind("file://", 0) == 0) path = path.substr(7);
    return (fs::path(path).is_absolute() ? fs::path(path) : doc.dir / path).lexically_normal().string();
  }

  const SdfImportOptions& options_;
  SdfWorld* out_;
  std::map<std::string, Iso3> state_;
  std::vector<std::unique_ptr<Doc>> docs_;  // included files stay alive while their elements are read
};

Pose ToPose(const Iso3& T) {
  const Mat3 R = T.linear();
  Pose p;
  p.x = T.translation().x();
  p.y = T.translation().y();
  p.z = T.translation().z();
  const double s = std::clamp(-R(2, 0), -1.0, 1.0);
  p.pitch = std::asin(s);
  if (std::abs(s) < 1.0 - 1e-12) {
    p.roll = std::atan2(R(2, 1), R(2, 2));
    p.yaw = std::atan2(R(1, 0), R(0, 0));
  } else {  // gimbal lock: roll and yaw turn about the same axis; put it all in yaw
    p.roll = 0.0;
    p.yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return p;
}

}  // namespace

SdfWorld ParseSdfWorld(const std::string& sdf_path, const SdfImportOptions& options) {
  const std::unique_ptr<Doc> doc = LoadDoc(sdf_path);
  const XMLElement* world = doc->xml.RootElement()->FirstChildElement("world");
  if (!world) throw InputError(sdf_path, Where(doc->xml.RootElement()), "expected a <world> element");
  if (world->NextSiblingElement("world"))
    throw InputError(sdf_path, Where(world->NextSiblingElement("world")), "expected one <world> only");
  SdfWorld out;
  out.file = sdf_path;
  Importer(options, &out).World(*doc, world);
  return out;
}

TriangleMesh PrimitiveMesh(const SdfGeometry& g, double plane_side_m, const Vec3& plane_centre) {
  TriangleMesh m;
  const auto tri = [&](int a, int b, int c) { m.triangles.emplace_back(a, b, c); };
  switch (g.kind) {
    case SdfGeometry::Kind::kBox: {
      const Vec3 h = 0.5 * g.size;
      for (int i = 0; i < 8; ++i)
        m.vertices.emplace_back(
            Vec3((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z()).cast<float>());
      // Faces wound counter-clockwise seen from outside.
      tri(0, 2, 1), tri(1, 2, 3), tri(4, 5, 6), tri(5, 7, 6), tri(0, 1, 4), tri(1, 5, 4), tri(2, 6, 3), tri(3, 6, 7),
          tri(0, 4, 2), tri(2, 4, 6), tri(1, 3, 5), tri(3, 7, 5);
      break;
    }
    case SdfGeometry::Kind::kCylinder: {
      const int n = 64;
      const double r = g.size.x(), hz = 0.5 * g.size.z();
      for (int i = 0; i < n; ++i) {
        const double a = 2.0 * kPi * i / n;
        m.vertices.emplace_back(Vec3(r * std::cos(a), r * std::sin(a), -hz).cast<float>());
        m.vertices.emplace_back(Vec3(r * std::cos(a), r * std::sin(a), hz).cast<float>());
      }
      const int bottom = 2 * n, top = 2 * n + 1;
      m.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(-hz));
      m.vertices.emplace_back(0.0f, 0.0f, static_cast<float>(hz));
      for (int i = 0; i < n; ++i) {
        const int j = (i + 1) % n;
        tri(2 * i, 2 * j, 2 * j + 1), tri(2 * i, 2 * j + 1, 2 * i + 1);
        tri(bottom, 2 * j, 2 * i), tri(top, 2 * i + 1, 2 * j + 1);
      }
      break;
    }
    case SdfGeometry::Kind::kSphere: {
      // Icosahedron subdivided three times, vertices pushed onto the sphere.
      const double t = (1.0 + std::sqrt(5.0)) / 2.0;
      std::vector<Vec3> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
      std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
      for (auto& p : v) p.normalize();
      for (int level = 0; level < 3; ++level) {
        std::map<std::pair<int, int>, int> mid;
        const auto midpoint = [&](int a, int b) {
          const auto key = std::minmax(a, b);
          auto it = mid.find(key);
          if (it != mid.end()) return it->second;
          v.push_back((v[a] + v[b]).normalized());
          return mid[key] = static_cast<int>(v.size()) - 1;
        };
        std::vector<Eigen::Vector3i> next;
        for (const auto& tr : f) {
          const int a = midpoint(tr[0], tr[1]), b = midpoint(tr[1], tr[2]), c = midpoint(tr[2], tr[0]);
          next.emplace_back(tr[0], a, c), next.emplace_back(tr[1], b, a), next.emplace_back(tr[2], c, b),
              next.emplace_back(a, b, c);
        }
        f.swap(next);
      }
      for (const auto& p : v) m.vertices.push_back((g.size.x() * p).cast<float>());
      m.triangles = f;
      break;
    }
    case SdfGeometry::Kind::kPlane: {
      const Vec3 n = g.normal.normalized();
      const Vec3 u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
      const Vec3 v = n.cross(u);
      const Vec3 c = plane_centre - n.dot(plane_centre) * n;
      const double h = 0.5 * plane_side_m;
      for (const auto& [a, b] : {std::pair{-1, -1}, std::pair{1, -1}, std::pair{1, 1}, std::pair{-1, 1}})
        m.vertices.push_back((c + a * h * u + b * h * v).cast<float>());
      tri(0, 1, 2), tri(0, 2, 3);  // counter-clockwise seen from the normal's side
      break;
    }
    case SdfGeometry::Kind::kMesh:
      break;
  }
  return m;
}

SdfWriteReport WriteImportedWorld(const SdfWorld& world, const std::string& out_yaml, const Pose* start,
                                  const std::string& header) {
  if (world.geometries.empty())
    throw InputError(world.file, "", "the world has no geometry to import (everything was skipped)");
  const fs::path out = fs::path(out_yaml);
  const std::string stem = out.stem().string();
  if (stem.empty()) throw InputError(out_yaml, "--out", "expected a file name such as worlds/NAME.yaml");
  const fs::path dir = out.parent_path();
  const fs::path folder = dir / stem;

  // Plan every file and load every mesh before writing anything.
  struct Planned {
    std::string rel;        // relative to the world file's directory
    std::string copy_from;  // a file copied as it is
    TriangleMesh ply;       // or a mesh written as PLY
  };
  std::vector<Planned> planned;
  std::map<std::string, std::string> copied;  // source file -> relative path
  std::set<std::string> used;
  const auto unique_rel = [&](const std::string& sub, const std::string& file) {
    fs::path rel = fs::path(stem) / sub / file;
    for (int i = 2; used.count(rel.generic_string()); ++i)
      rel = fs::path(stem) / sub /
            (fs::path(file).stem().string() + "_" + std::to_string(i) + fs::path(file).extension().string());
    used.insert(rel.generic_string());
    return rel.generic_string();
  };
  const auto safe = [](std::string s) {
    for (char& c : s)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
    return s;
  };

  SdfWriteReport report;
  WorldFile& wf = report.world;
  wf.name = stem;
  TriangleMesh composed;
  std::map<std::string, TriangleMesh> loaded;
  for (const SdfGeometry& g : world.geometries) {
    if (g.kind == SdfGeometry::Kind::kPlane) continue;  // after the bounds of everything else
    MeshInstance inst;
    Iso3 T = g.T_world_geometry;
    TriangleMesh mesh;
    if (g.kind == SdfGeometry::Kind::kMesh) {
      auto it = loaded.find(g.mesh_file);
      if (it == loaded.end()) {
        try {
          it = loaded.emplace(g.mesh_file, LoadMesh(g.mesh_file)).first;
        } catch (const InputError& e) {
          throw InputError(world.file, "model '" + g.model + "' " + g.element + " mesh " + g.mesh_uri, e.what());
        }
      }
      const bool uniform = g.scale.x() > 0 && g.scale.x() == g.scale.y() && g.scale.y() == g.scale.z();
      const std::string sub = safe(g.model.substr(0, g.model.find("::")));
      if (uniform) {
        auto c = copied.find(g.mesh_file);
        if (c == copied.end()) {
          // Meshes of one model are shared by its instances: one copy under the first model's name,
          // or under the model directory's name for model:// URIs.
          std::string folder_name = sub;
          if (g.mesh_uri.rfind("model://", 0) == 0)
            folder_name = safe(g.mesh_uri.substr(8, g.mesh_uri.find('/', 8) - 8));
          Planned p;
          p.rel = unique_rel(folder_name, fs::path(g.mesh_file).filename().string());
          p.copy_from = g.mesh_file;
          planned.push_back(p);
          c = copied.emplace(g.mesh_file, p.rel).first;
        }
        inst.file = c->second;
        inst.load.scale = g.scale.x();
        mesh = it->second;
        for (auto& v : mesh.vertices) v *= static_cast<float>(g.scale.x());
      } else {
        // Non-uniform or mirroring scale: baked into a PLY of this instance.
        mesh = it->second;
        for (auto& v : mesh.vertices) v = v.cwiseProduct(g.scale.cast<float>());
        if (g.scale.prod() < 0)
          for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
        Planned p;
        p.rel = unique_rel(sub, safe(fs::path(g.mesh_file).stem().string()) + "_scaled.ply");
        p.ply = mesh;
        planned.push_back(p);
        inst.file = p.rel;
      }
    } else {
      mesh = PrimitiveMesh(g);
      const char* kind = g.kind == SdfGeometry::Kind::kBox        ? "box"
                         : g.kind == SdfGeometry::Kind::kCylinder ? "cylinder"
                                                                  : "sphere";
      Planned p;
      p.rel = unique_rel("primitives", safe(g.model + "_" + g.link) + "_" + kind + ".ply");
      p.ply = mesh;
      planned.push_back(p);
      inst.file = p.rel;
    }
    inst.pose = ToPose(T);
    // The pose written is what the world file applies: compose from it, so that the bounds match.
    composed.Append(mesh, inst.pose.ToIsometry());
    wf.meshes.push_back(inst);
  }
  // Planes: squares over the other geometry's box (its diagonal plus 2 m), in the plane's frame.
  const Aabb others = composed.Bounds();
  for (const SdfGeometry& g : world.geometries) {
    if (g.kind != SdfGeometry::Kind::kPlane) continue;
    if (others.IsEmpty())
      throw InputError(world.file, "model '" + g.model + "' " + g.element,
                       "a plane alone has no extent: nothing else to size it by");
    const Vec3 centre_world = 0.5 * (others.min + others.max);
    const TriangleMesh plane =
        PrimitiveMesh(g, others.Size().norm() + 2.0, g.T_world_geometry.inverse() * centre_world);
    Planned p;
    p.rel = unique_rel("primitives", safe(g.model + "_" + g.link) + "_plane.ply");
    p.ply = plane;
    planned.push_back(p);
    MeshInstance inst;
    inst.file = p.rel;
    inst.pose = ToPose(g.T_world_geometry);
    composed.Append(plane, inst.pose.ToIsometry());
    wf.meshes.push_back(inst);
  }
  // The bounds are the box of everything but the planes (which reach beyond it on purpose).
  wf.bounds = others;
  if (others.IsEmpty() || (wf.bounds.max.array() <= wf.bounds.min.array()).any())
    throw InputError(world.file, "", "the imported geometry is flat: its bounding box has no volume");
  if (start) {
    wf.start = *start;
  } else {
    const Vec3 c = 0.5 * (wf.bounds.min + wf.bounds.max);
    wf.start.x = c.x();
    wf.start.y = c.y();
    wf.start.z = c.z();
  }

  fs::create_directories(folder);
  for (const Planned& p : planned) {
    const fs::path dst = dir / p.rel;
    fs::create_directories(dst.parent_path());
    if (!p.copy_from.empty()) {
      WriteFileAtomic(dst, ReadFile(p.copy_from));
      // An OBJ's material library of the same stem travels with it (assimp reads it when there).
      if (fs::path(p.copy_from).extension() == ".obj" || fs::path(p.copy_from).extension() == ".OBJ") {
        const fs::path mtl = fs::path(p.copy_from).replace_extension(".mtl");
        if (fs::is_regular_file(mtl)) {
          WriteFileAtomic(dst.parent_path() / mtl.filename(), ReadFile(mtl));
          report.files.push_back((fs::path(p.rel).parent_path() / mtl.filename()).generic_string());
        }
      }
    } else {
      SaveMeshPly(p.ply, dst.string());
    }
    report.files.push_back(p.rel);
  }
  SaveWorldFile(wf, out_yaml, header);
  return report;
}

}  // namespace cb::world
