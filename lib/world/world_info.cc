#include "world/world_info.h"

#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/error.h"
#include "world/mesh_io.h"

namespace cb::world {

namespace {

struct PosHash {
  size_t operator()(const Vec3f& v) const {
    size_t h = 0;
    for (int a = 0; a < 3; ++a) {
      uint32_t bits;
      const float f = v[a] == 0.0f ? 0.0f : v[a];  // -0 and +0 are one position
      std::memcpy(&bits, &f, 4);
      h = h * 0x9E3779B97F4A7C15ull + bits;
    }
    return h;
  }
};
struct PosEq {
  bool operator()(const Vec3f& a, const Vec3f& b) const { return a == b; }
};

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

EdgeReport AnalyseEdges(const TriangleMesh& mesh) {
  // Join vertices by position.
  std::unordered_map<Vec3f, int, PosHash, PosEq> ids;
  std::vector<int> id(mesh.vertices.size());
  std::vector<Vec3f> pos;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    auto [it, added] = ids.emplace(mesh.vertices[i], static_cast<int>(pos.size()));
    if (added) pos.push_back(mesh.vertices[i]);
    id[i] = it->second;
  }
  EdgeReport r;
  std::map<std::pair<int, int>, int> uses;
  for (const auto& t : mesh.triangles) {
    const int a = id[t[0]], b = id[t[1]], c = id[t[2]];
    if (a == b || b == c || a == c) {
      ++r.degenerate_triangles;
      continue;
    }
    for (auto [u, v] : {std::pair{a, b}, std::pair{b, c}, std::pair{c, a}}) ++uses[std::minmax(u, v)];
  }
  r.edges = static_cast<int64_t>(uses.size());
  std::vector<int> parent(pos.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<std::pair<int, int>> open;
  for (const auto& [e, n] : uses) {
    if (n == 1) {
      open.push_back(e);
      parent[Find(parent, e.first)] = Find(parent, e.second);
    } else if (n > 2) {
      ++r.nonmanifold_edges;
    }
  }
  r.open_edges = static_cast<int64_t>(open.size());
  std::map<int, OpenEdgeGroup> groups;
  for (const auto& [u, v] : open) {
    OpenEdgeGroup& g = groups[Find(parent, u)];
    const Vec3 a = pos[u].cast<double>(), b = pos[v].cast<double>();
    if (g.edges == 0) g.sample = 0.5 * (a + b);
    ++g.edges;
    g.length_m += (b - a).norm();
    g.box.Extend(a);
    g.box.Extend(b);
  }
  for (auto& [root, g] : groups) r.groups.push_back(g);
  std::stable_sort(r.groups.begin(), r.groups.end(),
                   [](const OpenEdgeGroup& a, const OpenEdgeGroup& b) { return a.edges > b.edges; });
  return r;
}

UpAxisCheck CheckDaeUpAxis(const std::string& path) {
  UpAxisCheck c;
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  if (ext != ".dae") return c;
  c.is_dae = true;
  const std::string text = ReadFile(path);
  const size_t open = text.find("<up_axis>");
  if (open != std::string::npos) {
    const size_t end = text.find("</up_axis>", open);
    if (end != std::string::npos) {
      c.tag = text.substr(open + 9, end - open - 9);
      c.tag.erase(0, c.tag.find_first_not_of(" \t\r\n"));
      c.tag.erase(c.tag.find_last_not_of(" \t\r\n") + 1);
    }
  }
  const TriangleMesh m = LoadMesh(path);  // up_axis z: the raw coordinates
  c.extent = m.Bounds().Size();
  c.extent.minCoeff(&c.shortest_axis);
  const int tagged = c.tag == "X_UP" ? 0 : c.tag == "Y_UP" ? 1 : c.tag == "Z_UP" ? 2 : -1;
  // COLLADA's default is Y_UP when the tag is absent.
  c.disagrees = (tagged == -1 ? 1 : tagged) != c.shortest_axis;
  return c;
}

}  // namespace cb::world
