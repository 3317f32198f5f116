#include "world/cave_generator.h"

#include <openvdb/openvdb.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <utility>

#include "core/error.h"
#include "core/rng.h"
#include "world/embree_scene.h"
#include "world/level_set_mesh.h"
#include "world/mesh_io.h"

namespace cb::world {

CaveGeneratorOptions CavePreset(const std::string& name, uint64_t seed) {
  CaveGeneratorOptions o;
  o.seed = seed;
  if (name == "small") {
    o.size_m = Vec3(40, 30, 12);
    o.nodes_per_level = 7;
    o.min_node_spacing_m = 9.0;
    o.loop_edges = 1;
    o.voids = 1;
    o.void_radius_min_m = 4.5;
    o.void_radius_max_m = 5.5;
    o.narrow_openings = 1;
    o.steep_ramps = 1;
    o.steep_rise_m = 2.5;
    o.voxel_size_m = 0.25;
  } else if (name == "paper") {
    o.size_m = Vec3(150, 100, 30);
    o.nodes_per_level = 30;
    o.min_node_spacing_m = 15.0;
    o.node_z_jitter_m = 7.0;
    o.loop_edges = 3;
    o.tunnel_radius_min_m = 1.5;
    o.tunnel_radius_max_m = 3.0;
    o.voids = 3;
    o.void_radius_min_m = 8.0;
    o.void_radius_max_m = 12.0;
    o.narrow_openings = 3;
    o.steep_ramps = 3;
    o.steep_rise_m = 5.0;
    o.wiggle_m = 3.0;
    o.wall_roughness_m = 0.4;
    o.roughness_wavelength_m = 2.0;
    o.voxel_size_m = 0.4;
  } else if (name == "multilevel") {
    o.size_m = Vec3(80, 60, 36);
    o.levels = 3;
    o.nodes_per_level = 8;
    o.min_node_spacing_m = 12.0;
    o.node_z_jitter_m = 1.0;
    o.loop_edges = 2;
    o.shafts_per_level_pair = 2;
    o.tunnel_radius_min_m = 1.4;
    o.tunnel_radius_max_m = 2.4;
    o.voids = 2;
    o.void_radius_min_m = 5.0;
    o.void_radius_max_m = 7.0;
    o.narrow_openings = 2;
    o.steep_ramps = 2;
    o.steep_rise_m = 2.5;
    o.wiggle_m = 2.0;
    o.voxel_size_m = 0.3;
  } else if (name == "paper-large") {
    // Galleries 5-7 m wide and 3.4-4.2 m tall: with the wall noise, floor and roof lie within
    // about 2.5 m of a mid-height flight, where the VLP-16's +-15 deg beams reach them inside the
    // 10 m insertion range. Chambers are as flat; the narrow openings are slots 1.96 m wide (1.6 m
    // after the noise) as tall as their gallery, and lie on loops, so a planner that cannot pass
    // one still reaches the cave beyond. Level changes come from the nodes' height spread (sloping tunnels) and the
    // ramps; there are no vertical shafts, whose height no horizontal scan maps.
    o.size_m = Vec3(230, 170, 30);
    o.nodes_per_level = 95;
    o.min_node_spacing_m = 16.0;
    o.node_z_jitter_m = 3.5;
    o.loop_edges = 6;
    o.tunnel_radius_min_m = 2.5;
    o.tunnel_radius_max_m = 3.5;
    o.tunnel_height_min_m = 3.4;
    o.tunnel_height_max_m = 4.2;
    o.voids = 4;
    o.void_radius_min_m = 8.0;
    o.void_radius_max_m = 11.0;
    o.void_height_max_m = 4.2;
    o.narrow_openings = 4;
    o.narrow_radius_m = 0.98;
    o.narrow_on_loops_only = true;
    o.narrow_clear_m = 6.0;
    o.narrow_taper_m = 6.0;
    o.steep_ramps = 4;
    o.steep_slope_deg = 30.0;
    o.steep_rise_m = 4.0;
    o.wiggle_m = 3.0;
    o.wall_roughness_m = 0.3;
    o.roughness_wavelength_m = 2.0;
    o.voxel_size_m = 0.4;
    o.adaptivity = 0.3;
  } else {
    throw InputError("", "preset",
                     "unknown cave preset '" + name + "' (expected small, paper, multilevel or paper-large)");
  }
  return o;
}

std::vector<std::string> CavePresetNames() { return {"small", "paper", "multilevel", "paper-large"}; }

namespace {

struct Node {
  Vec3 p;
  int level = 0;
  double radius_m = 2.0;
  double half_height_m = 0.0;  // > 0: the tunnels' floor and roof at this distance below and above the axis
  bool chamber = false;
  Vec3 chamber_r = Vec3::Zero();
};

struct Edge {
  int a = 0, b = 0;
  bool shaft = false, narrow = false, steep = false;
  bool loop = false;  // added to the spanning tree, closing a loop
};

// A primitive of the free space: a tube segment with linearly varying radius (a "round cone",
// distance approximated by projecting on the axis) or an ellipsoid.
struct Prim {
  bool ellipsoid = false;
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  // capsule ends, or ellipsoid centre in a
  double ra = 0, rb = 0;
  double ha = 0, hb = 0;                      // > 0: half heights of the floor and roof cap at a and b
  Vec3 radii = Vec3::Zero();                  // ellipsoid semi-axes
  double rough_r = 0;                         // local size, sets the noise amplitude
  int edge = -1;                              // the graph edge of a tube segment (-1: a chamber)
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  // box of influence

  double Distance(const Vec3& p) const {
    if (ellipsoid) {
      // Inigo Quilez's ellipsoid bound: k0 (k0 - 1) / k1.
      const Vec3 q = (p - a).cwiseQuotient(radii);
      const double k0 = q.norm();
      const double k1 = (p - a).cwiseQuotient(radii.cwiseProduct(radii)).norm();
      if (k1 < 1e-12) return -radii.minCoeff();
      return k0 * (k0 - 1.0) / k1;
    }
    const Vec3 ba = b - a, pa = p - a;
    const double L2 = ba.squaredNorm();
    const double h = L2 > 0 ? std::clamp(pa.dot(ba) / L2, 0.0, 1.0) : 0.0;
    const Vec3 off = pa - h * ba;
    const double r = ra + h * (rb - ra);
    if (ha <= 0) return off.norm() - r;
    // A capped tube: where its radius is below the half height (a constriction), the vertical
    // offset is scaled by s = 2 r / hh - 1 (clamped to [0, 1]): round where r >= hh, an ellipse
    // as tall as the tube below, a slot with vertical walls and the tube's flat floor and roof
    // where r <= hh / 2. So a constriction narrows the passage's width and keeps its height, and
    // nowhere in it do floor and roof close in towards the walls. Then
    // the floor and roof: a point straight above or below the axis lies in the tube while its
    // height over the axis is below the half height. Off the axis by t vertically on a segment of
    // horizontal cosine c, the offset from the axis has z = t c^2, hence the slab |z| < hh c^2.
    // Both are bounds of the distance, exact where the round part or the slab is the nearest
    // surface of a level tube.
    const double hh = ha + h * (hb - ha);
    const double c2 = L2 > 0 ? ba.head<2>().squaredNorm() / L2 : 1.0;
    const double s = std::clamp(2.0 * r / hh - 1.0, 0.0, 1.0);
    const double round = Vec3(off.x(), off.y(), s * off.z()).norm() - r;
    return std::max(round, std::abs(off.z()) - hh * c2);
  }
};

double Smooth(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * t * (t * (t * 6 - 15) + 10);
}

// Fractal value noise in [-1, 1]: lattice values from a counter-based RNG, quintic interpolation.
class FractalNoise {
 public:
  FractalNoise(uint64_t seed, double wavelength_m) : rng_(seed), inv_wavelength_(1.0 / wavelength_m) {}

  double operator()(const Vec3& p) const {
    // Two scales: a coarse one (3x the wavelength) for lumps, three octaves for the fine roughness.
    double v = 0.35 * Octave(p * (inv_wavelength_ / 3.0), 7);
    double amp = 0.65 / 1.75, total = 0.0;
    for (int o = 0; o < 3; ++o) {
      total += amp * Octave(p * (inv_wavelength_ * (1 << o)), o);
      amp *= 0.5;
    }
    return v + total;
  }

 private:
  double Lattice(int64_t x, int64_t y, int64_t z, int octave) const {
    return 2.0 * rng_.Uniform(static_cast<uint64_t>(x), static_cast<uint64_t>(y),
                              static_cast<uint64_t>(z) ^ (static_cast<uint64_t>(octave) << 56)) -
           1.0;
  }
  double Octave(const Vec3& q, int octave) const {
    const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
    const auto x0 = static_cast<int64_t>(fx), y0 = static_cast<int64_t>(fy), z0 = static_cast<int64_t>(fz);
    const double tx = Smooth(q.x() - fx), ty = Smooth(q.y() - fy), tz = Smooth(q.z() - fz);
    double c[2][2][2];
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) c[i][j][k] = Lattice(x0 + i, y0 + j, z0 + k, octave);
    auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double x00 = lerp(c[0][0][0], c[1][0][0], tx), x10 = lerp(c[0][1][0], c[1][1][0], tx);
    const double x01 = lerp(c[0][0][1], c[1][0][1], tx), x11 = lerp(c[0][1][1], c[1][1][1], tx);
    return lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz);
  }

  CounterRng rng_;
  double inv_wavelength_;
};

void Require(bool ok, const char* key, const std::string& what) {
  if (!ok) throw InputError("", key, what);
}

// The tunnel graph under construction: nodes, edges, which nodes lie on which level, the
// vertical shafts, each node's degree (valid after Recount()) and the start node.
struct CaveGraph {
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  std::vector<std::vector<int>> level_nodes;
  std::vector<std::pair<int, int>> shaft_pairs;  // (node below, node above)
  std::vector<int> degree;
  int start_node = -1;

  void Recount() {
    degree.assign(nodes.size(), 0);
    for (const auto& e : edges) ++degree[e.a], ++degree[e.b];
  }
  bool Connected(int a, int b) const {
    for (const auto& e : edges)
      if ((e.a == a && e.b == b) || (e.a == b && e.b == a)) return true;
    return false;
  }
  bool IsShaftEnd(int i) const {
    for (const auto& sp : shaft_pairs)
      if (sp.first == i || sp.second == i) return true;
    return false;
  }
};

// The box the cave fills, the wall noise amplitude and the distance tube axes keep from the box's
// faces (so walls, with noise, stay inside it).
struct CaveBox {
  Vec3 size;
  double amp = 0;
  double margin = 0;
};

// Nodes: Poisson-disc samples per level; every level above the first is first seeded with shaft
// tops right over nodes of the level below. Then every node draws its tube radius.
void PlaceNodes(const CaveGeneratorOptions& o, const CaveBox& box, Rng& rng, CaveGraph& g) {
  const Vec3& size = box.size;
  const double margin = box.margin;
  std::vector<double> level_z(o.levels);
  for (int l = 0; l < o.levels; ++l)
    level_z[l] = o.levels == 1 ? size.z() / 2 : margin + 0.5 + l * (size.z() - 2 * margin - 1.0) / (o.levels - 1);
  const double zjit = o.levels == 1 ? o.node_z_jitter_m : std::min(o.node_z_jitter_m, 0.15 * (level_z[1] - level_z[0]));
  std::vector<Node>& nodes = g.nodes;
  std::vector<std::vector<int>>& level_nodes = g.level_nodes;
  std::vector<std::pair<int, int>>& shaft_pairs = g.shaft_pairs;
  level_nodes.assign(o.levels, {});
  auto far_enough = [&](const Vec3& p, int level) {
    for (int i : level_nodes[level])
      if ((nodes[i].p - p).head<2>().norm() < o.min_node_spacing_m) return false;
    return true;
  };
  for (int l = 0; l < o.levels; ++l) {
    if (l > 0) {
      // Shaft tops: above nodes of the level below, chosen far apart from each other.
      std::vector<int> below = level_nodes[l - 1];
      int made = 0;
      for (int tries = 0; tries < 200 && made < o.shafts_per_level_pair; ++tries) {
        const int lower = below[rng.UniformInt(0, static_cast<int>(below.size()) - 1)];
        Vec3 p = nodes[lower].p;
        p.z() = level_z[l];
        if (!far_enough(p, l)) continue;
        bool used = false;
        for (auto& sp : shaft_pairs) used |= sp.first == lower;
        if (used) continue;
        Node n;
        n.p = p;
        n.level = l;
        nodes.push_back(n);
        level_nodes[l].push_back(static_cast<int>(nodes.size()) - 1);
        shaft_pairs.emplace_back(lower, static_cast<int>(nodes.size()) - 1);
        ++made;
      }
    }
    for (int tries = 0; tries < 5000 && static_cast<int>(level_nodes[l].size()) < o.nodes_per_level; ++tries) {
      Vec3 p(rng.Uniform(margin, size.x() - margin), rng.Uniform(margin, size.y() - margin),
             std::clamp(level_z[l] + rng.Uniform(-zjit, zjit), margin, size.z() - margin));
      if (!far_enough(p, l)) continue;
      Node n;
      n.p = p;
      n.level = l;
      nodes.push_back(n);
      level_nodes[l].push_back(static_cast<int>(nodes.size()) - 1);
    }
    Require(level_nodes[l].size() >= 2, "min_node_spacing_m", "fewer than two nodes fit in a level");
  }
  for (auto& n : nodes) n.radius_m = rng.Uniform(o.tunnel_radius_min_m, o.tunnel_radius_max_m);
}

// Edges of a Euclidean minimum spanning tree per level (Prim's algorithm): every node reachable,
// the tree's leaves are the dead ends.
void SpanLevels(CaveGraph& g) {
  for (const auto& ids : g.level_nodes) {
    const size_t n = ids.size();
    std::vector<bool> in(n, false);
    std::vector<double> best(n, std::numeric_limits<double>::infinity());
    std::vector<int> parent(n, -1);
    best[0] = 0;
    for (size_t it = 0; it < n; ++it) {
      size_t u = n;
      for (size_t i = 0; i < n; ++i)
        if (!in[i] && (u == n || best[i] < best[u])) u = i;
      in[u] = true;
      if (parent[u] >= 0) g.edges.push_back({ids[parent[u]], ids[u]});
      for (size_t i = 0; i < n; ++i) {
        const double d = (g.nodes[ids[i]].p - g.nodes[ids[u]].p).norm();
        if (!in[i] && d < best[i]) best[i] = d, parent[i] = static_cast<int>(u);
      }
    }
  }
  g.Recount();
}

// Loop edges between interior nodes of a level (so dead ends stay dead ends): each one picked at
// random among the three shortest remaining candidates.
void AddLoops(const CaveGeneratorOptions& o, Rng& rng, CaveGraph& g) {
  const std::vector<Node>& nodes = g.nodes;
  std::vector<std::tuple<double, int, int>> cand;
  for (size_t i = 0; i < nodes.size(); ++i)
    for (size_t j = i + 1; j < nodes.size(); ++j) {
      if (nodes[i].level != nodes[j].level || g.degree[i] < 2 || g.degree[j] < 2) continue;
      if (g.Connected(static_cast<int>(i), static_cast<int>(j))) continue;
      const double d = (nodes[i].p - nodes[j].p).norm();
      if (d < 2.5 * o.min_node_spacing_m) cand.emplace_back(d, static_cast<int>(i), static_cast<int>(j));
    }
  std::sort(cand.begin(), cand.end());
  for (int k = 0; k < o.loop_edges && !cand.empty(); ++k) {
    const int pick = rng.UniformInt(0, std::min<int>(2, static_cast<int>(cand.size()) - 1));
    Edge e{std::get<1>(cand[pick]), std::get<2>(cand[pick])};
    e.loop = true;
    g.edges.push_back(e);
    cand.erase(cand.begin() + pick);
  }
  g.Recount();
}

// A level without a junction gets one: a spur grown from its first degree-2 node toward the
// freest of 16 directions inside the box, so every level has at least one junction.
void AddSpurs(const CaveGeneratorOptions& o, const CaveBox& box, Rng& rng, CaveGraph& g) {
  const Vec3& size = box.size;
  const double margin = box.margin;
  std::vector<Node>& nodes = g.nodes;
  for (int l = 0; l < o.levels; ++l) {
    bool has_junction = false;
    for (int i : g.level_nodes[l]) has_junction |= g.degree[i] >= 3;
    if (has_junction) continue;
    for (int i : g.level_nodes[l]) {
      if (g.degree[i] != 2) continue;
      Vec3 best_p;
      double best_clear = -1;
      for (int k = 0; k < 16; ++k) {
        const double az = 2 * kPi * k / 16;
        const Vec3 p = nodes[i].p + 0.8 * o.min_node_spacing_m * Vec3(std::cos(az), std::sin(az), 0);
        if ((p.head<2>().array() < margin).any() || p.x() > size.x() - margin || p.y() > size.y() - margin) continue;
        double clear = std::numeric_limits<double>::infinity();
        for (const auto& n : nodes) clear = std::min(clear, (n.p - p).norm());
        if (clear > best_clear) best_clear = clear, best_p = p;
      }
      if (best_clear < 0) continue;
      Node n;
      n.p = best_p;
      n.level = l;
      n.radius_m = rng.Uniform(o.tunnel_radius_min_m, o.tunnel_radius_max_m);
      nodes.push_back(n);
      g.level_nodes[l].push_back(static_cast<int>(nodes.size()) - 1);
      g.edges.push_back({i, static_cast<int>(nodes.size()) - 1});
      break;
    }
    g.Recount();
  }
}

// Capped passages: every node draws its tunnels' height (only when the options cap it, so round
// caves draw nothing here).
void DrawHeights(const CaveGeneratorOptions& o, Rng& rng, CaveGraph& g) {
  if (o.tunnel_height_max_m <= 0) return;
  for (auto& n : g.nodes) n.half_height_m = 0.5 * rng.Uniform(o.tunnel_height_min_m, o.tunnel_height_max_m);
}

// The vertical shafts joining consecutive levels become edges last, so no loop or spur rule
// above counts them.
void AddShafts(CaveGraph& g) {
  for (const auto& sp : g.shaft_pairs) {
    Edge e{sp.first, sp.second};
    e.shaft = true;
    g.edges.push_back(e);
  }
  g.Recount();
}

// Start: the level-0 dead end nearest the box's min corner (the first level-0 node if there is
// none), widened so the vehicle starts with room around it.
void PickStart(const CaveGeneratorOptions& o, const CaveBox& box, CaveGraph& g) {
  const std::vector<Node>& nodes = g.nodes;
  int start_node = -1;
  for (int i : g.level_nodes[0])
    if (g.degree[i] == 1 &&
        (start_node < 0 || nodes[i].p.x() + nodes[i].p.y() < nodes[start_node].p.x() + nodes[start_node].p.y()))
      start_node = i;
  if (start_node < 0) start_node = g.level_nodes[0][0];
  g.nodes[start_node].radius_m = std::max(o.tunnel_radius_max_m, 2.0 + box.amp);
  if (g.nodes[start_node].half_height_m > 0) g.nodes[start_node].half_height_m = 0.5 * o.tunnel_height_max_m;
  g.start_node = start_node;
}

// Chambers (the large voids): at interior nodes in random order, each with room around it inside
// the box and apart from the chambers already placed, until `voids` are made.
void PlaceChambers(const CaveGeneratorOptions& o, const CaveBox& box, Rng& rng, CaveGraph& g) {
  const Vec3& size = box.size;
  const double amp = box.amp;
  std::vector<Node>& nodes = g.nodes;
  std::vector<int> cand;
  for (size_t i = 0; i < nodes.size(); ++i)
    if (g.degree[i] >= 2 && static_cast<int>(i) != g.start_node && !g.IsShaftEnd(static_cast<int>(i)))
      cand.push_back(static_cast<int>(i));
  std::shuffle(cand.begin(), cand.end(), rng.engine());
  int made = 0;
  for (int i : cand) {
    if (made >= o.voids) break;
    Node& n = nodes[i];
    const double room_xy = std::min({n.p.x(), n.p.y(), size.x() - n.p.x(), size.y() - n.p.y()}) - amp - 0.5;
    const double room_z = std::min(n.p.z(), size.z() - n.p.z()) - amp - 0.5;
    const double rxy = std::min(rng.Uniform(o.void_radius_min_m, o.void_radius_max_m), room_xy);
    const double rz = std::min({0.55 * rxy, room_z, o.void_height_max_m > 0 ? 0.5 * o.void_height_max_m : room_z});
    if (rxy < 0.75 * o.void_radius_min_m || rz < 2.0) continue;
    bool near_other = false;
    for (const auto& m : nodes)
      if (m.chamber && (m.p - n.p).norm() < m.chamber_r.x() + rxy + 2.0) near_other = true;
    if (near_other) continue;
    n.chamber = true;
    n.chamber_r = Vec3(rxy, rxy * rng.Uniform(0.7, 1.0), rz);
    ++made;
  }
}

// Narrow openings and steep ramps: on tunnel edges away from the start, in random order, each on
// an edge long enough (outside its end chambers) to hold it; with narrow_on_loops_only, narrow
// openings only on loop edges, with narrow_clear_m only on edges whose midpoint is that far from
// every other edge's axis and from every chamber's extent.
void MarkNarrowAndSteep(const CaveGeneratorOptions& o, Rng& rng, CaveGraph& g) {
  const std::vector<Node>& nodes = g.nodes;
  std::vector<int> cand;
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const Edge& e = g.edges[k];
    if (e.shaft || e.a == g.start_node || e.b == g.start_node) continue;
    cand.push_back(static_cast<int>(k));
  }
  std::shuffle(cand.begin(), cand.end(), rng.engine());
  int narrow = 0, steep = 0;
  const double run = o.steep_rise_m / std::tan(DegToRad(o.steep_slope_deg));
  auto clear = [&](int k) {
    if (o.narrow_clear_m <= 0) return true;
    const Vec3 mid = 0.5 * (nodes[g.edges[k].a].p + nodes[g.edges[k].b].p);
    for (size_t m = 0; m < g.edges.size(); ++m) {
      if (static_cast<int>(m) == k) continue;
      const Vec3 a = nodes[g.edges[m].a].p, ab = nodes[g.edges[m].b].p - a;
      const double t = ab.squaredNorm() > 0 ? std::clamp((mid - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
      if ((mid - a - t * ab).norm() < o.narrow_clear_m) return false;
    }
    for (const Node& n : nodes)
      if (n.chamber && (mid - n.p).norm() < n.chamber_r.maxCoeff() + o.narrow_clear_m) return false;
    return true;
  };
  for (int k : cand) {
    Edge& e = g.edges[k];
    const double len = (nodes[e.a].p - nodes[e.b].p).head<2>().norm();
    const double chamber_len =
        (nodes[e.a].chamber ? nodes[e.a].chamber_r.x() : 0) + (nodes[e.b].chamber ? nodes[e.b].chamber_r.x() : 0);
    const double narrow_len = std::max(8.0, 2.0 * (0.6 + o.narrow_taper_m));
    if (narrow < o.narrow_openings && len - chamber_len > narrow_len && (e.loop || !o.narrow_on_loops_only) &&
        clear(k)) {
      e.narrow = true;
      ++narrow;
    } else if (steep < o.steep_ramps && len - chamber_len > 2 * run + 6.0) {
      e.steep = true;
      ++steep;
    }
  }
}

// Where the vehicle starts: a point on a tunnel axis and the direction along it.
struct StartAxis {
  Vec3 p;
  Vec3 dir;
};

// One edge's tube: its axis sampled every ~0.75 m along a wiggling polyline (a sideways meander, a
// varying radius, the ramp's bump in z, the constriction's narrowing), clamped inside the box and
// appended to `prims` as round-cone segments. Records the tube's length, slope, constriction and
// shaft in `f`; on an edge of the start node, the start 2.5 m along the tube from the dead end.
void AddTube(const CaveGeneratorOptions& o, const CaveBox& box, const CaveGraph& g, const Edge& e, Rng& rng,
             std::vector<Prim>& prims, CaveFeatures& f, StartAxis& start) {
  const Vec3 lo_clamp = Vec3::Constant(box.margin), hi_clamp = box.size - Vec3::Constant(box.margin);
  const int start_node = g.start_node;
  const Node& A = g.nodes[e.a];
  const Node& B = g.nodes[e.b];
  const Vec3 d = B.p - A.p;
  const double len = d.norm();
  const double len_xy = d.head<2>().norm();
  const int n_samples = std::max(2, static_cast<int>(std::ceil(len / 0.75)));
  Vec3 side = Vec3(-d.y(), d.x(), 0);
  side = side.norm() > 1e-9 ? side.normalized() : Vec3::UnitX();
  const double ph1 = rng.Uniform(0, 2 * kPi), ph2 = rng.Uniform(0, 2 * kPi), ph3 = rng.Uniform(0, 2 * kPi);
  const double k1 = std::max(1.0, std::round(len / 25.0)), k2 = 2.0 * k1 + 1.0;
  // Steep ramp: a trapezoidal bump in z along the edge, up when there is room, else down.
  double rise = 0, run = 0, s1 = 0;
  if (e.steep) {
    rise = o.steep_rise_m;
    run = rise / std::tan(DegToRad(o.steep_slope_deg));
    s1 = 3.0 + (A.chamber ? A.chamber_r.x() : 0);
    const double zmax = std::max(A.p.z(), B.p.z()), zmin = std::min(A.p.z(), B.p.z());
    if (zmax + rise > hi_clamp.z()) rise = zmin - rise >= lo_clamp.z() ? -rise : hi_clamp.z() - zmax;
  }
  const double s_end = len_xy - 3.0 - (B.chamber ? B.chamber_r.x() : 0);
  auto bump = [&](double s) {
    if (rise == 0) return 0.0;
    if (s < s1) return 0.0;
    if (s < s1 + run) return rise * (s - s1) / run;
    if (s < s_end - run) return rise;
    if (s < s_end) return rise * (s_end - s) / run;
    return 0.0;
  };
  const double narrow_s = 0.5 * len;
  std::vector<Vec3> pts(n_samples + 1);
  std::vector<double> rad(n_samples + 1), half_h(n_samples + 1, 0.0);
  const bool capped = !e.shaft && A.half_height_m > 0 && B.half_height_m > 0;
  for (int i = 0; i <= n_samples; ++i) {
    const double t = static_cast<double>(i) / n_samples;
    Vec3 p = A.p + t * d;
    double r = A.radius_m + t * (B.radius_m - A.radius_m);
    if (!e.shaft) {
      const double w = o.wiggle_m * std::sin(kPi * t) *
                       (0.7 * std::sin(2 * kPi * k1 * t + ph1) + 0.3 * std::sin(2 * kPi * k2 * t + ph2));
      p += w * side;
      p.z() += bump(t * len_xy);
      r *= 1.0 + 0.15 * std::sin(kPi * t) * std::sin(2 * kPi * (k1 + 1) * t + ph3);
    }
    if (e.narrow) {
      const double ds = std::abs(t * len - narrow_s);
      r = o.narrow_radius_m + (r - o.narrow_radius_m) * Smooth((ds - 0.6) / o.narrow_taper_m);
    }
    pts[i] = p.cwiseMax(lo_clamp).cwiseMin(hi_clamp);
    if (i == 0 || i == n_samples) pts[i] = (i == 0 ? A.p : B.p);
    rad[i] = r;
    if (capped) half_h[i] = A.half_height_m + t * (B.half_height_m - A.half_height_m);
  }
  for (int i = 0; i < n_samples; ++i) {
    Prim pr;
    pr.a = pts[i];
    pr.b = pts[i + 1];
    pr.ra = rad[i];
    pr.rb = rad[i + 1];
    pr.ha = half_h[i];
    pr.hb = half_h[i + 1];
    pr.rough_r = std::min(rad[i], rad[i + 1]);
    if (capped) pr.rough_r = std::min({pr.rough_r, half_h[i], half_h[i + 1]});
    prims.push_back(pr);
    const Vec3 seg = pts[i + 1] - pts[i];
    f.tunnel_length_m += seg.norm();
    const double hz = seg.head<2>().norm();
    f.max_slope_deg = std::max(f.max_slope_deg, RadToDeg(std::atan2(std::abs(seg.z()), hz)));
  }
  for (int i = 0; i <= n_samples; ++i) {
    f.axis_points.push_back(pts[i]);
    f.axis_radii_m.push_back(capped ? std::min(rad[i], half_h[i]) : rad[i]);
  }
  if (e.narrow) f.narrow_openings.push_back(pts[n_samples / 2]), f.narrow_widths_m.push_back(2 * o.narrow_radius_m);
  if (e.shaft) ++f.shafts;
  if (e.a == start_node || e.b == start_node) {
    // 2.5 m along the tube from the dead end, on its axis.
    const bool fwd = e.a == start_node;
    const int idx = std::min(n_samples, static_cast<int>(std::ceil(2.5 / (len / n_samples))));
    start.p = fwd ? pts[idx] : pts[n_samples - idx];
    const Vec3 next = fwd ? pts[std::min(n_samples, idx + 1)] : pts[n_samples - std::min(n_samples, idx + 1)];
    if ((next - start.p).head<2>().norm() > 1e-6) start.dir = (next - start.p).normalized();
  }
}

// With narrow_clear_m: a constriction counts as a narrow opening only where the free space of the
// other tunnels and chambers keeps off its centre by its radius plus two noise amplitudes and
// 0.5 m (the rock between them holds with the noise); a constriction another tunnel's wiggle
// reaches is no narrow opening, and is not reported as one.
void DropWidenedConstrictions(const CaveGeneratorOptions& o, const std::vector<Prim>& prims,
                              const std::vector<int>& narrow_edges, CaveFeatures& f) {
  std::vector<Vec3> kept;
  std::vector<double> widths;
  for (size_t n = 0; n < f.narrow_openings.size(); ++n) {
    const Vec3& p = f.narrow_openings[n];
    double d = std::numeric_limits<double>::infinity();
    for (const Prim& pr : prims)
      if (pr.edge != narrow_edges[n]) d = std::min(d, pr.Distance(p));
    if (d >= o.narrow_radius_m + 2.0 * o.wall_roughness_m + 0.5) {
      kept.push_back(p);
      widths.push_back(f.narrow_widths_m[n]);
    }
  }
  f.narrow_openings = std::move(kept);
  f.narrow_widths_m = std::move(widths);
}

// Every chamber as a main ellipsoid plus three lumps at random offsets, recorded in `f`.
void AddChambers(const CaveGraph& g, Rng& rng, std::vector<Prim>& prims, CaveFeatures& f) {
  for (const Node& n : g.nodes) {
    if (!n.chamber) continue;
    Prim main;
    main.ellipsoid = true;
    main.a = n.p;
    main.radii = n.chamber_r;
    main.rough_r = 10.0;
    prims.push_back(main);
    // Lumps: smaller ellipsoids inside the main one's extent, so the void is irregular.
    for (int k = 0; k < 3; ++k) {
      Prim blob = main;
      const Vec3 off(rng.Uniform(-0.4, 0.4) * n.chamber_r.x(), rng.Uniform(-0.4, 0.4) * n.chamber_r.y(),
                     rng.Uniform(-0.2, 0.2) * n.chamber_r.z());
      blob.a = n.p + off;
      blob.radii = n.chamber_r.cwiseProduct(Vec3(0.6, 0.6, 0.8));
      prims.push_back(blob);
    }
    f.voids.push_back(n.p);
    f.void_radii_m.push_back(n.chamber_r);
  }
}

// The graph's features: junctions, dead ends (not chambers or shaft ends), node and edge counts,
// and its independent cycles (edges - nodes + connected components, components by union-find).
void RecordGraphFeatures(const CaveGraph& g, CaveFeatures& f) {
  std::vector<int> parent(g.nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  int components = static_cast<int>(g.nodes.size());
  for (const auto& e : g.edges) {
    const int ra = root(e.a), rb = root(e.b);
    if (ra != rb) parent[ra] = rb, --components;
  }
  f.loops = static_cast<int>(g.edges.size()) - static_cast<int>(g.nodes.size()) + components;
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.degree[i] >= 3) f.junctions.push_back(g.nodes[i].p);
    if (g.degree[i] == 1 && !g.nodes[i].chamber && !g.IsShaftEnd(static_cast<int>(i)))
      f.dead_ends.push_back(g.nodes[i].p);
  }
  f.nodes = static_cast<int>(g.nodes.size());
  f.edges = static_cast<int>(g.edges.size());
}

// The free space's signed distance (negative inside), sampled at the corners of a voxel grid that
// pads the box by the narrow band and two voxels; values are clamped to [-band, band].
struct SdfGrid {
  double vs = 0;    // voxel size (m)
  double band = 0;  // half-width of the narrow band (m)
  Vec3 origin = Vec3::Zero();
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<float> phi;

  size_t Cell(int i, int j, int k) const { return (static_cast<size_t>(k) * dims.y() + j) * dims.x() + i; }
};

// Samples the union of the primitives on the grid (parallel over z slabs, disjoint writes),
// displaces the field near the surface by fractal noise (rough walls, less in narrow tubes), keeps
// the grid's faces in rock so the surface is closed, and records the free volume in `f`.
SdfGrid SampleSdf(const CaveGeneratorOptions& o, const CaveBox& box, std::vector<Prim>& prims, CaveFeatures& f) {
  const Vec3& size = box.size;
  const double amp = box.amp;
  SdfGrid grid;
  const double vs = grid.vs = o.voxel_size_m;
  const double band = grid.band = 3.0 * vs;
  const double pad = band + 2.0 * vs;
  const Vec3 origin = grid.origin = Vec3::Constant(-pad);
  const Eigen::Vector3i dims = grid.dims = ((size + 2.0 * Vec3::Constant(pad)) / vs).array().ceil().cast<int>() + 1;
  const size_t ncell = static_cast<size_t>(dims.x()) * dims.y() * dims.z();
  grid.phi.assign(ncell, static_cast<float>(band));
  std::vector<float>& phi = grid.phi;
  std::vector<float> rough(ncell, 0.0f);
  const double reach = band + amp;
  for (auto& p : prims) {
    Vec3 ext = p.ellipsoid ? p.radii : Vec3::Constant(std::max(p.ra, p.rb));
    p.lo = (p.ellipsoid ? p.a : p.a.cwiseMin(p.b)) - ext - Vec3::Constant(reach);
    p.hi = (p.ellipsoid ? p.a : p.a.cwiseMax(p.b)) + ext + Vec3::Constant(reach);
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, dims.z()), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k < r.end(); ++k) {
      const double z = origin.z() + k * vs;
      for (const Prim& p : prims) {
        if (z < p.lo.z() || z > p.hi.z()) continue;
        const int i0 = std::max(0, static_cast<int>(std::floor((p.lo.x() - origin.x()) / vs)));
        const int i1 = std::min(dims.x() - 1, static_cast<int>(std::ceil((p.hi.x() - origin.x()) / vs)));
        const int j0 = std::max(0, static_cast<int>(std::floor((p.lo.y() - origin.y()) / vs)));
        const int j1 = std::min(dims.y() - 1, static_cast<int>(std::ceil((p.hi.y() - origin.y()) / vs)));
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            const Vec3 x(origin.x() + i * vs, origin.y() + j * vs, z);
            const double dist = p.Distance(x);
            const size_t c = grid.Cell(i, j, k);
            if (dist < phi[c]) phi[c] = static_cast<float>(dist), rough[c] = static_cast<float>(p.rough_r);
          }
      }
    }
  });
  // Rough walls: displace the field near the surface by noise, less in narrow tubes.
  const FractalNoise noise(DeriveSeed(o.seed, 0x0015E), o.roughness_wavelength_m);
  std::vector<int64_t> slab_free(dims.z(), 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, dims.z()), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k < r.end(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const size_t c = grid.Cell(i, j, k);
          if (amp > 0 && phi[c] < reach && phi[c] > -reach) {
            const double a = amp * std::clamp(rough[c] / 2.0, 0.25, 1.0);
            const Vec3 x(origin.x() + i * vs, origin.y() + j * vs, origin.z() + k * vs);
            phi[c] = static_cast<float>(phi[c] + a * noise(x));
          }
          // Keep the faces of the sampled box in rock, so the surface is closed.
          if (i == 0 || j == 0 || k == 0 || i == dims.x() - 1 || j == dims.y() - 1 || k == dims.z() - 1)
            phi[c] = static_cast<float>(band);
          phi[c] = std::clamp(phi[c], static_cast<float>(-band), static_cast<float>(band));
          if (phi[c] < 0) ++slab_free[k];
        }
  });
  f.sdf_free_volume_m3 = std::accumulate(slab_free.begin(), slab_free.end(), int64_t{0}) * vs * vs * vs;
  return grid;
}

// The zero level set of the field as a triangle mesh (LevelSetMesh). Frees the field once the
// level set holds it.
TriangleMesh MeshSdf(SdfGrid&& sdf, double adaptivity) {
  const double vs = sdf.vs;
  const double band = sdf.band;
  const Vec3& origin = sdf.origin;
  const Eigen::Vector3i& dims = sdf.dims;
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(static_cast<float>(band));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto xform = openvdb::math::Transform::createLinearTransform(vs);
  xform->postTranslate(openvdb::Vec3d(origin.x(), origin.y(), origin.z()));
  grid->setTransform(xform);
  {
    auto acc = grid->getAccessor();
    for (int k = 0; k < dims.z(); ++k)
      for (int j = 0; j < dims.y(); ++j)
        for (int i = 0; i < dims.x(); ++i) {
          const float v = sdf.phi[sdf.Cell(i, j, k)];
          if (v < static_cast<float>(band)) acc.setValue(openvdb::Coord(i, j, k), v);
        }
  }
  sdf.phi.clear();
  sdf.phi.shrink_to_fit();
  return LevelSetMesh(*grid, adaptivity, "cave generator");
}

}  // namespace

// The stages run in this order, and every random draw comes from one generator in it: the order
// of the stages and of the draws inside them is what makes a seed give the same cave.
GeneratedCave GenerateCave(const CaveGeneratorOptions& o) {
  Require(o.tunnel_radius_min_m <= o.tunnel_radius_max_m, "tunnel_radius_min_m",
          "expected tunnel_radius_min_m <= tunnel_radius_max_m");
  Require(o.void_radius_min_m <= o.void_radius_max_m, "void_radius_min_m",
          "expected void_radius_min_m <= void_radius_max_m");
  Require((o.size_m.array() > 0).all(), "size_m", "expected a positive size");
  Require(o.narrow_radius_m < 1.0, "narrow_radius_m", "expected a constriction radius < 1 m (width < 2 m)");
  Require(o.tunnel_height_min_m <= o.tunnel_height_max_m, "tunnel_height_min_m",
          "expected tunnel_height_min_m <= tunnel_height_max_m");
  Require(o.tunnel_height_max_m == 0 || o.tunnel_height_min_m > 2 * o.narrow_radius_m, "tunnel_height_min_m",
          "expected a capped tunnel taller than a constriction (2 * narrow_radius_m)");

  Rng rng(DeriveSeed(o.seed, 0xCA7E));
  CaveBox box;
  box.size = o.size_m;
  box.amp = o.wall_roughness_m;
  box.margin = o.tunnel_radius_max_m + box.amp + 2.0 * o.voxel_size_m + 0.3;
  Require((box.size.array() > 2.0 * box.margin).all(), "size_m", "the box is too small for the tunnel radius");

  // The tunnel graph, its start and its features.
  CaveGraph g;
  PlaceNodes(o, box, rng, g);
  SpanLevels(g);
  AddLoops(o, rng, g);
  AddSpurs(o, box, rng, g);
  DrawHeights(o, rng, g);
  AddShafts(g);
  PickStart(o, box, g);
  PlaceChambers(o, box, rng, g);
  MarkNarrowAndSteep(o, rng, g);

  // The free space as primitives: a tube per edge, ellipsoids per chamber.
  GeneratedCave out;
  CaveFeatures& f = out.features;
  std::vector<Prim> prims;
  StartAxis start{g.nodes[g.start_node].p, Vec3::UnitX()};
  std::vector<int> narrow_edges;
  for (size_t k = 0; k < g.edges.size(); ++k) {
    const size_t first = prims.size();
    AddTube(o, box, g, g.edges[k], rng, prims, f, start);
    for (size_t i = first; i < prims.size(); ++i) prims[i].edge = static_cast<int>(k);
    if (g.edges[k].narrow) narrow_edges.push_back(static_cast<int>(k));
  }
  AddChambers(g, rng, prims, f);
  if (o.narrow_clear_m > 0) DropWidenedConstrictions(o, prims, narrow_edges, f);
  RecordGraphFeatures(g, f);

  // Field, mesh, and the start pose with its clearance to the mesh.
  out.mesh = MeshSdf(SampleSdf(o, box, prims, f), o.adaptivity);
  out.bounds = Aabb{Vec3::Zero(), box.size};
  out.start.x = start.p.x();
  out.start.y = start.p.y();
  out.start.z = start.p.z();
  out.start.yaw = std::atan2(start.dir.y(), start.dir.x());
  const EmbreeScene scene(out.mesh);
  f.start_clearance_m = scene.ClosestDistance(start.p, 50.0);
  return out;
}

}  // namespace cb::world
