#include "exploration/mbplanner.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mapping/occupancy_map.h"
#include "exploration/homing.h"
#include "exploration/planner_registry.h"

namespace cb::exploration {
namespace {

uint64_t Pack(const octomap::OcTreeKey& k) { return uint64_t{k[0]} | (uint64_t{k[1]} << 16) | (uint64_t{k[2]} << 32); }

std::string Fmt(const Vec3& p) {
  std::ostringstream os;
  os.precision(3);
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

}  // namespace

MbPlanner::MbPlanner(const MbplannerOptions& options, double goal_tolerance_m, uint64_t seed)
    : opt_(options), goal_tolerance_m_(goal_tolerance_m), rng_(DeriveSeed(seed, 0x6D62706Cu)) {
  // The ray set: azimuths 0, step, ... < 360°; elevations evenly over the vertical FOV,
  // symmetric about the horizon (one ray at 0 when the FOV is 0).
  const int n_az = std::max(1, static_cast<int>(std::floor(360.0 / opt_.gain_horizontal_step_deg + 1e-9)));
  const int n_el = 1 + static_cast<int>(std::floor(opt_.gain_vertical_fov_deg / opt_.gain_vertical_step_deg + 1e-9));
  for (int a = 0; a < n_az; ++a) {
    const double az = DegToRad(opt_.gain_horizontal_step_deg * a);
    for (int e = 0; e < n_el; ++e) {
      const double el = DegToRad(-0.5 * opt_.gain_vertical_fov_deg + opt_.gain_vertical_step_deg * e);
      rays_.emplace_back(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
  }
}

uint8_t MbPlanner::CachedState(const mapping::OccupancyMap& map, uint64_t packed, const octomap::OcTreeKey& k) {
  auto [it, inserted] = state_cache_.try_emplace(packed, uint8_t{0});
  if (inserted) it->second = static_cast<uint8_t>(map.State(k));
  return it->second;
}

ViewGain MbPlanner::Gain(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p) {
  if (map.num_scans() != cache_scan_) {
    state_cache_.clear();
    cache_scan_ = map.num_scans();
  }
  const octomap::OcTree& tree = map.tree();
  ViewGain g;
  scratch_keys_.clear();
  octomap::KeyRay ray;
  const octomap::point3d origin(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  const double insert_range = map.options().insert_range_m;
  const double range = opt_.gain_within_insert_range ? std::min(opt_.gain_range_m, insert_range) : opt_.gain_range_m;
  for (const Vec3& d : rays_) {
    const Vec3 e = p + d * range;
    if (!tree.computeRayKeys(
            origin, octomap::point3d(static_cast<float>(e.x()), static_cast<float>(e.y()), static_cast<float>(e.z())),
            ray))
      continue;
    for (const octomap::OcTreeKey& k : ray) {
      const uint64_t packed = Pack(k);
      const auto st = static_cast<mapping::VoxelState>(CachedState(map, packed, k));
      scratch_keys_.push_back(packed | (uint64_t{static_cast<uint8_t>(st)} << 56));
      if (st == mapping::VoxelState::kOccupied) break;  // the LiDAR does not see through walls
    }
  }
  // Each distinct voxel counts once (a voxel's state is a function of its key, so sorting on the
  // packed key with the state in the top byte keeps duplicates adjacent).
  std::sort(scratch_keys_.begin(), scratch_keys_.end());
  scratch_keys_.erase(std::unique(scratch_keys_.begin(), scratch_keys_.end()), scratch_keys_.end());
  for (uint64_t pk : scratch_keys_) {
    const uint64_t key_bits = pk & ((uint64_t{1} << 48) - 1);
    const octomap::OcTreeKey k(static_cast<uint16_t>(key_bits & 0xFFFF),
                               static_cast<uint16_t>((key_bits >> 16) & 0xFFFF),
                               static_cast<uint16_t>((key_bits >> 32) & 0xFFFF));
    const Vec3 c = map.Center(k);
    if (!bounds.Contains(c)) continue;
    switch (static_cast<mapping::VoxelState>(pk >> 56)) {
      case mapping::VoxelState::kUnknown:
        ++g.unknown;
        if ((c - p).squaredNorm() > insert_range * insert_range) ++g.unknown_beyond_insert;
        break;
      case mapping::VoxelState::kFree:
        ++g.free;
        break;
      case mapping::VoxelState::kOccupied:
        ++g.occupied;
        break;
    }
  }
  g.gain = opt_.unknown_voxel_gain * static_cast<double>(g.unknown) +
           opt_.free_voxel_gain * static_cast<double>(g.free) +
           opt_.occupied_voxel_gain * static_cast<double>(g.occupied);
  return g;
}

bool MbPlanner::Traversable(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p) const {
  if (!bounds.Contains(p)) return false;
  const mapping::VoxelState st = map.State(p);
  if (st == mapping::VoxelState::kOccupied) return false;
  if (st == mapping::VoxelState::kUnknown && !opt_.allow_unknown) return false;
  return map.DistanceToObstacle(p, opt_.safety_distance_m) >= opt_.safety_distance_m;
}

std::vector<MbVertex> MbPlanner::BuildTree(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p,
                                           const Vec3& v, double heading_rad) {
  std::vector<MbVertex> tree;
  MbVertex root;
  root.p = p;
  root.v = v.norm() > opt_.max_speed_mps ? Vec3(v * (opt_.max_speed_mps / v.norm())) : v;
  tree.push_back(root);
  const int steps = std::max(1, static_cast<int>(std::lround(opt_.primitive_time_s / opt_.dt_s)));
  const double dt = opt_.dt_s;
  const double sep2 = opt_.min_vertex_separation_m * opt_.min_vertex_separation_m;
  const int directed = opt_.samples / 4;  // a quarter of level 1 around the flight direction, ±10°
  const double directed_half = DegToRad(10.0);

  std::vector<int> level_vertices = {0};
  for (int level = 1; level <= opt_.iterations; ++level) {
    std::vector<int> next;
    for (int parent : level_vertices) {
      if (static_cast<int>(tree.size()) >= opt_.max_vertices) break;
      const int wanted = level == 1 ? opt_.samples : (level <= opt_.branch_limit ? opt_.later_samples : 1);
      int good = 0;
      for (int attempt = 0;
           good < wanted && attempt < opt_.max_attempts_per_vertex && static_cast<int>(tree.size()) < opt_.max_vertices;
           ++attempt) {
        const MbVertex par = tree[parent];  // copy: tree may grow
        Vec3 a;
        if (level == 1) {
          double theta, mag;
          if (attempt < directed) {
            theta = heading_rad - directed_half +
                    (directed > 1 ? 2.0 * directed_half * attempt / (directed - 1) : directed_half);
            mag = opt_.max_accel_mps2;
          } else {
            theta = rng_.Uniform(0.0, 2.0 * kPi);
            mag = rng_.Uniform(0.0, opt_.max_accel_mps2);
          }
          a = Vec3(mag * std::cos(theta), mag * std::sin(theta),
                   rng_.Uniform(-opt_.max_vertical_accel_mps2, opt_.max_vertical_accel_mps2));
        } else if (attempt == 0) {
          a = par.a;  // continue the parent's primitive first, as the public code does
        } else {
          const double dir = std::atan2(par.a.y(), par.a.x());
          const double theta = rng_.Uniform(dir - opt_.accel_cone_rad, dir + opt_.accel_cone_rad);
          const double mag = rng_.Uniform(0.0, opt_.max_accel_mps2);
          const double zlo = std::max(par.a.z() - 0.8, -opt_.max_vertical_accel_mps2);
          const double zhi = std::min(par.a.z() + 0.8, opt_.max_vertical_accel_mps2);
          a = Vec3(mag * std::cos(theta), mag * std::sin(theta), zlo < zhi ? rng_.Uniform(zlo, zhi) : zlo);
        }
        // Integrate the primitive, checking every step.
        Vec3 pos = par.p, vel = par.v;
        double length = 0.0;
        int done = 0;
        for (int k = 0; k < steps; ++k) {
          Vec3 nv = vel + a * dt;
          if (nv.norm() > opt_.max_speed_mps) nv *= opt_.max_speed_mps / nv.norm();
          const Vec3 np = pos + vel * dt + 0.5 * dt * dt * a;
          if (!Traversable(map, bounds, np)) break;
          length += (np - pos).norm();
          pos = np;
          vel = nv;
          done = k + 1;
        }
        if (done < std::min(opt_.min_edge_steps, steps)) continue;  // blocked too early: resample
        bool too_close = false;
        for (const MbVertex& u : tree)
          if ((u.p - pos).squaredNorm() < sep2) {
            too_close = true;
            break;
          }
        if (too_close) continue;
        MbVertex nvx;
        nvx.p = pos;
        nvx.v = vel;
        nvx.a = a;
        nvx.parent = parent;
        nvx.level = level;
        nvx.path_length_m = par.path_length_m + length;
        tree[parent].children++;
        next.push_back(static_cast<int>(tree.size()));
        tree.push_back(nvx);
        ++good;
      }
    }
    if (next.empty()) break;
    level_vertices = std::move(next);
  }
  for (size_t i = 1; i < tree.size(); ++i) {
    const ViewGain g = Gain(map, bounds, tree[i].p);
    tree[i].gain = g.gain;
    tree[i].unknown_voxels = g.unknown;
    tree[i].unknown_beyond_insert = g.unknown_beyond_insert;
  }
  return tree;
}

double MbPlanner::PathScore(const std::vector<MbVertex>& tree, int i) const {
  double s = 0.0;
  for (int j = i; j > 0; j = tree[j].parent)
    s += tree[j].gain * std::exp(-opt_.path_length_penalty_per_m * tree[j].path_length_m);
  return s;
}

int MbPlanner::BestLeaf(const std::vector<MbVertex>& tree) const {
  int best = -1;
  double best_score = -1.0;
  for (size_t i = 1; i < tree.size(); ++i) {
    if (tree[i].children > 0) continue;
    const double s = PathScore(tree, static_cast<int>(i));
    if (s > best_score) {  // strict: ties go to the lower index
      best_score = s;
      best = static_cast<int>(i);
    }
  }
  return best;
}

void MbPlanner::Archive(const std::vector<MbVertex>& tree) {
  // One place per cell of edge archive_spacing_m (the best gain seen there).
  const double cell = std::max(opt_.archive_spacing_m, 1e-3);
  auto cell_of = [&](const Vec3& p) {
    const Vec3 c = (p / cell).array().floor();
    return (static_cast<uint64_t>(static_cast<int64_t>(c.x()) & 0x1FFFFF)) |
           (static_cast<uint64_t>(static_cast<int64_t>(c.y()) & 0x1FFFFF) << 21) |
           (static_cast<uint64_t>(static_cast<int64_t>(c.z()) & 0x1FFFFF) << 42);
  };
  std::unordered_map<uint64_t, size_t> index;
  for (size_t i = 0; i < archive_.size(); ++i) index.emplace(cell_of(archive_[i].p), i);
  for (size_t i = 1; i < tree.size(); ++i) {
    if (UnknownGain(tree[i]) < opt_.low_gain_threshold) continue;
    const uint64_t c = cell_of(tree[i].p);
    auto it = index.find(c);
    if (it == index.end()) {
      index.emplace(c, archive_.size());
      archive_.push_back({tree[i].p, UnknownGain(tree[i])});
    } else if (archive_[it->second].gain < UnknownGain(tree[i])) {
      archive_[it->second] = {tree[i].p, UnknownGain(tree[i])};
    }
  }
}

bool MbPlanner::Reposition(const PlannerInput& in, Decision* d) {
  const Vec3& here = in.state.p;
  auto discount = [&](const Vec3& p) { return std::exp(-opt_.reposition_penalty_per_m * (p - here).norm()); };
  std::vector<size_t> order(archive_.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::vector<double> bound(archive_.size());
  for (size_t i = 0; i < archive_.size(); ++i) bound[i] = archive_[i].gain * discount(archive_[i].p);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return bound[a] != bound[b] ? bound[a] > bound[b] : a < b; });
  int best = -1;
  double best_score = -1.0;
  size_t evaluated = 0;
  for (size_t i : order) {
    if (bound[i] <= best_score) break;  // no remaining place can beat the best (gains only fall)
    if ((archive_[i].p - here).norm() < 2.0 * goal_tolerance_m_) continue;
    archive_[i].gain = opt_.unknown_voxel_gain * static_cast<double>(Gain(*in.map, in.bounds, archive_[i].p).unknown);
    ++evaluated;
    if (archive_[i].gain < opt_.low_gain_threshold) continue;
    const double s = archive_[i].gain * discount(archive_[i].p);
    if (s > best_score) {
      best_score = s;
      best = static_cast<int>(i);
    }
  }
  // Drop the places whose re-evaluated gain fell below the threshold.
  const Vec3 chosen = best >= 0 ? archive_[best].p : Vec3::Zero();
  const double chosen_gain = best >= 0 ? archive_[best].gain : 0.0;
  std::erase_if(archive_, [&](const ArchivedPlace& a) { return a.gain < opt_.low_gain_threshold; });
  if (best < 0) return false;
  d->kind = Decision::Kind::kGoal;
  d->goal = chosen;
  std::ostringstream os;
  os << "mbplanner: local gain low for " << low_gain_count_ << " trees; repositioning to archived place " << Fmt(chosen)
     << " gain " << chosen_gain << " (" << evaluated << " of " << order.size() << " places re-evaluated)";
  d->reason = os.str();
  goal_ = chosen;
  have_goal_ = true;
  repositioning_ = true;
  low_gain_count_ = 0;
  return true;
}

Vec3 MbPlanner::GoalOnPath(const std::vector<MbVertex>& tree, const std::vector<int>& path, const Vec3& root,
                           int* goal_vertex, std::vector<Vec3>* through) const {
  through->clear();
  if (opt_.max_traverse_length_m <= 0.0) {
    // Ours: the first vertex at least min_goal_distance_m from the root in a straight line.
    for (int j : path) {
      *goal_vertex = j;
      if ((tree[j].p - root).norm() >= opt_.min_goal_distance_m || j == path.back()) break;
      through->push_back(tree[j].p);
    }
    return tree[*goal_vertex].p;
  }
  // The code (mbtree.cpp getBestPath): the branch's states, root first, until the path length
  // reaches max_traverse_length_m. The edge into vertex j is re-integrated as BuildTree did (same
  // operations, so the same steps) from its parent's state with its acceleration.
  const int steps = std::max(1, static_cast<int>(std::lround(opt_.primitive_time_s / opt_.dt_s)));
  const double dt = opt_.dt_s;
  const double target = opt_.max_traverse_length_m;
  for (int j : path) {
    *goal_vertex = j;
    if (tree[j].path_length_m < target) {
      through->push_back(tree[j].p);
      continue;
    }
    const MbVertex& par = tree[tree[j].parent];
    Vec3 pos = par.p, vel = par.v;
    double length = 0.0;  // summed as BuildTree sums it, so the edge's last step gives its path_length_m
    for (int k = 0; k < steps; ++k) {
      Vec3 nv = vel + tree[j].a * dt;
      if (nv.norm() > opt_.max_speed_mps) nv *= opt_.max_speed_mps / nv.norm();
      const Vec3 np = pos + vel * dt + 0.5 * dt * dt * tree[j].a;
      length += (np - pos).norm();
      pos = np;
      vel = nv;
      if (par.path_length_m + length >= target || pos == tree[j].p) break;
    }
    return pos;
  }
  through->pop_back();  // the leaf is the goal
  return tree[path.back()].p;
}

Decision MbPlanner::SafetyPath(const PlannerInput& in) {
  Decision d;
  // prev_path_ ends where the vehicle is (the goal it reached); one step back is the vertex
  // before it. With nothing left to step back to, the vehicle hovers (the code then alternates
  // between that point and where it is).
  if (prev_path_.size() >= 2) prev_path_.pop_back();
  const Vec3 target = prev_path_.empty() ? in.state.p : prev_path_.back();
  goal_ = target;
  have_goal_ = true;
  safety_path_ = true;
  d.kind = Decision::Kind::kGoal;
  d.goal = target;
  d.reason = "mbplanner: zero gain; safety path back along the previous path to " + Fmt(target) + " (" +
             std::to_string(prev_path_.size()) + " points of it left)";
  return d;
}

Decision MbPlanner::Plan(const PlannerInput& in) {
  Decision d;
  if (in.map == nullptr) {
    d.kind = Decision::Kind::kFinished;
    d.reason = "mbplanner: no map";
    return d;
  }
  if (homing_) {
    d.kind = in.goal_unreachable ? Decision::Kind::kHome : Decision::Kind::kKeep;
    d.reason = "mbplanner: homing";
    return d;
  }
  double home_s = 0.0;
  if (in.return_home && BudgetHoming{opt_.home_path_factor, opt_.max_speed_mps, opt_.home_margin_s}.Due(
                            in.state.p, in.home, in.time_left_s, &home_s)) {
    homing_ = true;
    d.kind = Decision::Kind::kHome;
    d.reason = "mbplanner: time nearly spent (" + std::to_string(in.time_left_s) + " s left, about " +
               std::to_string(home_s) + " s needed to fly home)";
    return d;
  }
  if (in.goal_unreachable && repositioning_) {
    // The path planner found no way to that archived place: forget it.
    std::erase_if(archive_, [&](const ArchivedPlace& a) { return (a.p - in.last_goal).norm() < 1e-6; });
  }
  if (have_goal_ && !in.goal_reached && !in.goal_unreachable) {
    // Receding horizon: keep flying to the current goal while it stays traversable.
    if (repositioning_ || safety_path_ || Traversable(*in.map, in.bounds, goal_)) {
      d.kind = Decision::Kind::kKeep;
      d.reason = "mbplanner: flying to " + Fmt(goal_);
      return d;
    }
  }
  have_goal_ = false;
  repositioning_ = false;
  safety_path_ = false;

  const Vec3& v = in.state.v;
  const double heading = v.head<2>().norm() > 0.2 ? std::atan2(v.y(), v.x()) : in.state.yaw;
  const std::vector<MbVertex> tree = BuildTree(*in.map, in.bounds, in.state.p, v, heading);
  ++trees_built_;
  Archive(tree);
  double best_vertex_gain = 0.0;  // unknown-voxel part
  for (size_t i = 1; i < tree.size(); ++i) best_vertex_gain = std::max(best_vertex_gain, UnknownGain(tree[i]));
  const int leaf = BestLeaf(tree);
  if (leaf < 0 || best_vertex_gain < opt_.low_gain_threshold)
    ++low_gain_count_;
  else
    low_gain_count_ = 0;

  if (opt_.zero_gain == "safety_path" && (leaf < 0 || PathScore(tree, leaf) <= 0.0)) return SafetyPath(in);
  if (leaf < 0 || low_gain_count_ >= opt_.low_gain_iterations) {
    if (opt_.reposition && Reposition(in, &d)) return d;
    // Without repositioning a tree with only free voxels in view is flown on its free-voxel gain.
    if (leaf < 0 || (opt_.reposition && best_vertex_gain <= 0.0)) {
      homing_ = true;
      d.kind = Decision::Kind::kHome;
      d.reason = leaf < 0 ? "mbplanner: no traversable primitive from " + Fmt(in.state.p) +
                                " and no archived place with gain above the threshold"
                          : "mbplanner: nothing unknown in view of the local tree nor of the archive";
      return d;
    }
    // Low but non-zero local gain and nothing better archived: keep exploring locally.
  }

  // The best path, root first, and the goal on it.
  std::vector<int> path;
  for (int j = leaf; j > 0; j = tree[j].parent) path.push_back(j);
  std::reverse(path.begin(), path.end());
  int goal_vertex = path.back();
  std::vector<Vec3> through;
  goal_ = GoalOnPath(tree, path, in.state.p, &goal_vertex, &through);
  prev_path_.assign(1, tree[0].p);
  prev_path_.insert(prev_path_.end(), through.begin(), through.end());
  prev_path_.push_back(goal_);
  have_goal_ = true;
  d.kind = Decision::Kind::kGoal;
  d.goal = goal_;
  // The unknown voxels the best path's views count, and how many of them no scan from there fills.
  size_t path_unknown = 0, path_beyond = 0;
  for (int j : path) {
    path_unknown += tree[j].unknown_voxels;
    path_beyond += tree[j].unknown_beyond_insert;
  }
  std::ostringstream os;
  os << "mbplanner: tree of " << tree.size() << " vertices, best leaf score " << PathScore(tree, leaf)
     << " (best unknown gain " << best_vertex_gain << "), goal " << Fmt(goal_) << " at level "
     << tree[goal_vertex].level << "; archive " << archive_.size() << "; best path's views: " << path_unknown
     << " unknown voxels, " << path_beyond << " beyond the map's insertion range";
  d.reason = os.str();
  return d;
}

namespace {

const RegisterOptionBlock<MbplannerOptions> kMbplannerBlock("mbplanner", "mbplanner parameters (name = mbplanner)");

const RegisterPlanner kMbplanner({
    .name = "mbplanner",
    .description = "motion-primitive trees after mbplanner_ros (Dharmadhikari et al. 2020)",
    .options_key = "mbplanner",
    .make = [](const PlannerOptions& o, const PlannerContext& c) -> std::unique_ptr<ExplorationPlanner> {
      return std::make_unique<MbPlanner>(o.block<MbplannerOptions>("mbplanner"), o.goal_tolerance_m, c.seed);
    },
});

}  // namespace

}  // namespace cb::exploration
