#include "world/mine_generator.h"

#include <openvdb/openvdb.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "world/embree_scene.h"
#include "world/level_set_mesh.h"
#include "world/mesh_io.h"

namespace cb::world {

MineGeneratorOptions MinePreset(uint64_t seed) {
  MineGeneratorOptions o;
  o.seed = seed;
  return o;
}

namespace {

// A drift or a ramp: a prism along x or y with a rectangular profile. Its floor rises linearly
// from floor_a at the axis start to floor_b at the axis end (a ramp), or is flat.
struct Drift {
  bool along_x = true;
  double s0 = 0, s1 = 0;  // extent along the axis (m)
  double c = 0;           // the axis' position across (y for along_x, else x) (m)
  double half_w = 2.5;    // half width (m)
  double height = 4.0;    // floor to roof (m)
  double floor_a = 0, floor_b = 0;
  double ramp_a = 0, ramp_b = 0;  // the ramp's floor rises between these axis positions

  double Floor(double s) const {
    if (ramp_b <= ramp_a) return floor_a;
    const double t = std::clamp((s - ramp_a) / (ramp_b - ramp_a), 0.0, 1.0);
    return floor_a + t * (floor_b - floor_a);
  }
  // Signed distance (negative inside), exact for the flat prisms, a bound scaled by the slope's
  // cosine across the floor and roof of a ramp.
  double Distance(const Vec3& p) const {
    const double s = along_x ? p.x() : p.y(), u = along_x ? p.y() : p.x();
    const double mid = 0.5 * (s0 + s1), half_len = 0.5 * (s1 - s0);
    const double f = Floor(s);
    const double grade = ramp_b > ramp_a ? (floor_b - floor_a) / (ramp_b - ramp_a) : 0.0;
    const double cos_t = 1.0 / std::sqrt(1.0 + grade * grade);
    const double half_h = 0.5 * height;
    const double qx = std::abs(s - mid) - half_len, qy = std::abs(u - c) - half_w;
    const double qz = (std::abs(p.z() - (f + half_h)) - half_h) * cos_t;
    const double ox = std::max(qx, 0.0), oy = std::max(qy, 0.0), oz = std::max(qz, 0.0);
    return std::sqrt(ox * ox + oy * oy + oz * oz) + std::min(std::max({qx, qy, qz}), 0.0);
  }
  Vec3 Lo() const {
    const double fl = std::min(floor_a, floor_b);
    return along_x ? Vec3(s0, c - half_w, fl) : Vec3(c - half_w, s0, fl);
  }
  Vec3 Hi() const {
    const double top = std::max(floor_a, floor_b) + height;
    return along_x ? Vec3(s1, c + half_w, top) : Vec3(c + half_w, s1, top);
  }
};

void Require(bool ok, const char* key, const std::string& what) {
  if (!ok) throw InputError("", key, what);
}

// The drift network: per level, main drifts along x (rows of y) and cross-cuts between
// neighbouring rows at columns of x; ramps in the middle of pillar rows between levels.
struct MineLayout {
  std::vector<Drift> drifts;
  Vec3 start = Vec3::Zero();
  CaveFeatures features;
};

MineLayout Layout(const MineGeneratorOptions& o) {
  Rng rng(DeriveSeed(o.seed, 0x313E));
  MineLayout out;
  CaveFeatures& f = out.features;
  const double m = o.edge_margin_m;
  const int rows = o.main_drifts;
  const int cols = std::max(2, static_cast<int>(std::floor((o.size_m.x() - 2 * m) / o.cross_cut_spacing_m)) + 1);
  const double dy = (o.size_m.y() - 2 * m) / (rows - 1);
  const double dx = (o.size_m.x() - 2 * m) / (cols - 1);
  auto row_y = [&](int j) { return m + j * dy; };
  auto col_x = [&](int i) { return m + i * dx; };
  auto floor_of = [&](int l) { return o.first_floor_m + l * o.level_spacing_m; };
  auto draw = [&](Drift& d) {
    d.half_w = 0.5 * rng.Uniform(o.width_min_m, o.width_max_m);
    d.height = rng.Uniform(o.height_min_m, o.height_max_m);
  };
  // Ramps first: each level pair gets its ramps in distinct pillar rows, from column a (lower
  // level) to column b (upper level), so the cross-cuts they pass over can be left out.
  const double run = o.level_spacing_m / o.ramp_grade;
  const int span = std::max(1, static_cast<int>(std::ceil(run / dx)));
  Require(span + 1 < cols, "ramp_grade", "the ramps do not fit along the mine (raise ramp_grade or size_m)");
  // skip[l][j][i]: cross-cut (row j to j+1, column i) of level l is not driven.
  // force[l][j][i]: it is, a ramp ends in it. reach[l]: the column every main drift of level l
  // reaches at least (past the ramps' ends).
  using Flags = std::vector<std::vector<std::vector<bool>>>;
  Flags skip(o.levels, std::vector<std::vector<bool>>(rows - 1, std::vector<bool>(cols)));
  Flags force = skip;
  std::vector<int> reach_col(o.levels, cols / 2);
  for (int l = 0; l + 1 < o.levels; ++l) {
    std::vector<int> pillar_rows(rows - 1);
    for (int j = 0; j < rows - 1; ++j) pillar_rows[j] = j;
    std::shuffle(pillar_rows.begin(), pillar_rows.end(), rng.engine());
    for (int k = 0; k < o.ramps_per_level_pair && k < rows - 1; ++k) {
      const int j = pillar_rows[k];
      const int a = rng.UniformInt(1, cols - 2 - span);
      const int b = a + span;
      for (int i = a + 1; i < b; ++i) skip[l][j][i] = skip[l + 1][j][i] = true;
      force[l][j][a] = force[l + 1][j][b] = true;
      reach_col[l] = std::max(reach_col[l], a + 1);
      reach_col[l + 1] = std::max(reach_col[l + 1], b + 1);
      Drift r;
      r.along_x = true;
      r.c = 0.5 * (row_y(j) + row_y(j + 1));
      draw(r);
      r.s0 = col_x(a);
      r.s1 = col_x(b);
      r.ramp_a = r.s0 + 3.0;
      r.ramp_b = r.s1 - 3.0;
      r.floor_a = floor_of(l);
      r.floor_b = floor_of(l + 1);
      out.drifts.push_back(r);
      ++f.shafts;
      f.edges += 1;
      f.tunnel_length_m += std::hypot(r.s1 - r.s0, r.floor_b - r.floor_a);
      f.max_slope_deg = std::max(f.max_slope_deg, RadToDeg(std::atan2(r.floor_b - r.floor_a, r.ramp_b - r.ramp_a)));
    }
  }
  for (int l = 0; l < o.levels; ++l) {
    // Main drifts: the first row of the first level runs the whole length (the start is on it);
    // the others end short with probability short_drift_fraction, at a column past the middle.
    std::vector<double> row_end(rows);
    for (int j = 0; j < rows; ++j) {
      Drift d;
      d.along_x = true;
      d.c = row_y(j);
      draw(d);
      d.s0 = col_x(0) - d.half_w;
      const bool full = (l == 0 && j == 0) || rng.Uniform() >= o.short_drift_fraction || reach_col[l] > cols - 2;
      const int last = full ? cols - 1 : rng.UniformInt(reach_col[l], cols - 2);
      d.s1 = col_x(last) + (full ? d.half_w : 0.6 * o.cross_cut_spacing_m);
      d.floor_a = d.floor_b = floor_of(l);
      row_end[j] = col_x(last);
      if (!full) f.dead_ends.push_back(Vec3(d.s1, d.c, d.floor_a + 0.5 * d.height));
      out.drifts.push_back(d);
      ++f.edges;
      f.tunnel_length_m += d.s1 - d.s0;
      if (l == 0 && j == 0) out.start = Vec3(d.s0 + 6.0, d.c, d.floor_a + 0.5 * d.height);
    }
    // Cross-cuts: column 0 and the ramps' ends always (every main drift joins the network at
    // column 0), the others with probability cross_cut_keep, where both main drifts reach.
    for (int j = 0; j + 1 < rows; ++j)
      for (int i = 0; i < cols; ++i) {
        const bool keep = rng.Uniform() < o.cross_cut_keep;
        if (skip[l][j][i] || col_x(i) > std::min(row_end[j], row_end[j + 1])) continue;
        if (i > 0 && !keep && !force[l][j][i]) continue;
        Drift d;
        d.along_x = false;
        d.c = col_x(i);
        draw(d);
        d.s0 = row_y(j);
        d.s1 = row_y(j + 1);
        d.floor_a = d.floor_b = floor_of(l);
        out.drifts.push_back(d);
        ++f.edges;
        f.nodes += 2;
        f.tunnel_length_m += d.s1 - d.s0;
      }
  }
  return out;
}

// The union's signed distance, sampled in the 8^3-voxel tiles that some primitive's box (grown
// by the narrow band) reaches, parallel over tiles; values below the band are set in the level set
// in tile order. Returns the free volume (voxels with a negative value times the voxel volume).
double SampleInto(const MineGeneratorOptions& o, const std::vector<Drift>& drifts, openvdb::FloatGrid& grid) {
  const double vs = o.voxel_size_m;
  const float band = static_cast<float>(3.0 * vs);
  constexpr int kTile = 8;
  const double pad = band + 2.0 * vs;
  const Vec3 origin = Vec3::Constant(-pad);
  const Eigen::Vector3i dims = ((o.size_m + 2.0 * Vec3::Constant(pad)) / vs).array().ceil().cast<int>() + 1;
  const Eigen::Vector3i tiles = (dims.array() + kTile - 1) / kTile;
  const int64_t num_tiles = static_cast<int64_t>(tiles.x()) * tiles.y() * tiles.z();
  struct TileValues {
    std::vector<std::pair<openvdb::Coord, float>> values;
    int64_t free = 0;
  };
  std::vector<TileValues> out(num_tiles);
  const double reach = band + vs;
  tbb::parallel_for(tbb::blocked_range<int64_t>(0, num_tiles), [&](const tbb::blocked_range<int64_t>& r) {
    std::vector<const Drift*> near;
    for (int64_t t = r.begin(); t < r.end(); ++t) {
      const int ti = static_cast<int>(t % tiles.x()), tj = static_cast<int>((t / tiles.x()) % tiles.y()),
                tk = static_cast<int>(t / (static_cast<int64_t>(tiles.x()) * tiles.y()));
      const Vec3 lo = origin + vs * Vec3(ti * kTile, tj * kTile, tk * kTile);
      const Vec3 hi = lo + Vec3::Constant(vs * (kTile - 1));
      near.clear();
      for (const Drift& d : drifts) {
        const Vec3 a = d.Lo() - Vec3::Constant(reach), b = d.Hi() + Vec3::Constant(reach);
        if ((hi.array() >= a.array()).all() && (lo.array() <= b.array()).all()) near.push_back(&d);
      }
      if (near.empty()) continue;
      TileValues& tv = out[t];
      for (int k = tk * kTile; k < std::min(dims.z(), (tk + 1) * kTile); ++k)
        for (int j = tj * kTile; j < std::min(dims.y(), (tj + 1) * kTile); ++j)
          for (int i = ti * kTile; i < std::min(dims.x(), (ti + 1) * kTile); ++i) {
            const Vec3 x = origin + vs * Vec3(i, j, k);
            double phi = band;
            for (const Drift* d : near) phi = std::min(phi, d->Distance(x));
            // The faces of the sampled box stay in rock, so the surface is closed.
            if (i == 0 || j == 0 || k == 0 || i == dims.x() - 1 || j == dims.y() - 1 || k == dims.z() - 1) phi = band;
            const float v = std::clamp(static_cast<float>(phi), -band, band);
            if (v < band) tv.values.emplace_back(openvdb::Coord(i, j, k), v);
            if (v < 0) ++tv.free;
          }
    }
  });
  auto acc = grid.getAccessor();
  int64_t free = 0;
  for (const TileValues& tv : out) {
    for (const auto& [c, v] : tv.values) acc.setValue(c, v);
    free += tv.free;
  }
  auto xform = openvdb::math::Transform::createLinearTransform(vs);
  xform->postTranslate(openvdb::Vec3d(origin.x(), origin.y(), origin.z()));
  grid.setTransform(xform);
  return static_cast<double>(free) * vs * vs * vs;
}

}  // namespace

GeneratedCave GenerateMine(const MineGeneratorOptions& o) {
  Require(o.width_min_m <= o.width_max_m, "width_min_m", "expected width_min_m <= width_max_m");
  Require(o.height_min_m <= o.height_max_m, "height_min_m", "expected height_min_m <= height_max_m");
  Require(o.height_max_m < o.level_spacing_m, "level_spacing_m", "expected level_spacing_m > height_max_m");
  Require(o.first_floor_m + (o.levels - 1) * o.level_spacing_m + o.height_max_m + 1.0 < o.size_m.z(), "size_m",
          "the levels do not fit in the box's height");
  Require(2 * o.edge_margin_m < o.size_m.x() && 2 * o.edge_margin_m < o.size_m.y() &&
              o.edge_margin_m > 0.5 * o.width_max_m + 1.0,
          "edge_margin_m", "expected the drifts inside the box");

  MineLayout layout = Layout(o);
  GeneratedCave out;
  out.features = layout.features;
  openvdb::initialize();
  auto grid = openvdb::FloatGrid::create(static_cast<float>(3.0 * o.voxel_size_m));
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  out.features.sdf_free_volume_m3 = SampleInto(o, layout.drifts, *grid);
  out.mesh = LevelSetMesh(*grid, o.adaptivity, "mine generator");
  out.bounds = Aabb{Vec3::Zero(), o.size_m};
  out.start.x = layout.start.x();
  out.start.y = layout.start.y();
  out.start.z = layout.start.z();
  out.start.yaw = 0.0;
  const EmbreeScene scene(out.mesh);
  out.features.start_clearance_m = scene.ClosestDistance(layout.start, 50.0);
  return out;
}

}  // namespace cb::world
