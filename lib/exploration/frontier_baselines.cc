#include "exploration/frontier_baselines.h"

#include <octomap/OcTree.h>

#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

#include "mapping/occupancy_map.h"
#include "exploration/homing.h"
#include "exploration/planner_registry.h"

namespace cb::exploration {
namespace {

constexpr uint64_t kNone = std::numeric_limits<uint64_t>::max();

std::string Fmt(const Vec3& p) {
  std::ostringstream os;
  os.precision(3);
  os << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return os.str();
}

}  // namespace

// ---- FreeSpaceDijkstra -----------------------------------------------------------------------

bool FreeSpaceDijkstra::Passable(const mapping::OccupancyMap& map, const Aabb& bounds, const octomap::OcTreeKey& k) {
  auto [it, inserted] = passable_.try_emplace(PackKey(k), uint8_t{0});
  if (inserted) {
    const Vec3 c = map.Center(k);
    it->second = bounds.Contains(c) && map.State(k) == mapping::VoxelState::kFree &&
                 (clearance_m_ <= 0.0 || map.DistanceToObstacle(c, clearance_m_) >= clearance_m_);
  }
  return it->second != 0;
}

uint64_t FreeSpaceDijkstra::Run(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& start,
                                const std::function<bool(uint64_t)>& stop) {
  settled_.clear();
  passable_.clear();
  octomap::OcTreeKey sk;
  if (!map.Key(start, &sk)) return kNone;
  const double res = map.resolution_m();
  using Item = std::pair<double, uint64_t>;  // (cost, packed key): pops in a deterministic order
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  std::unordered_map<uint64_t, double> best;
  const uint64_t s = PackKey(sk);
  open.push({0.0, s});
  best[s] = 0.0;
  while (!open.empty()) {
    const auto [c, u] = open.top();
    open.pop();
    if (settled_.count(u)) continue;
    settled_[u] = static_cast<float>(c);
    if (stop(u)) return u;
    const octomap::OcTreeKey k = UnpackKey(u);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (!dx && !dy && !dz) continue;
          const octomap::OcTreeKey n(static_cast<uint16_t>(k[0] + dx), static_cast<uint16_t>(k[1] + dy),
                                     static_cast<uint16_t>(k[2] + dz));
          const uint64_t pn = PackKey(n);
          if (settled_.count(pn)) continue;
          const double nc = c + res * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          if (nc > max_length_m_) continue;
          auto it = best.find(pn);
          if (it != best.end() && it->second <= nc) continue;
          if (!Passable(map, bounds, n)) continue;
          best[pn] = nc;
          open.push({nc, pn});
        }
  }
  return kNone;
}

double FreeSpaceDijkstra::Cost(uint64_t packed_key) const {
  auto it = settled_.find(packed_key);
  return it == settled_.end() ? std::numeric_limits<double>::infinity() : it->second;
}

// ---- FrontierBaseline ------------------------------------------------------------------------

FrontierBaseline::FrontierBaseline(const FrontierBaselineOptions& options, double goal_tolerance_m)
    : opt_(options),
      goal_tolerance_m_(goal_tolerance_m),
      frontiers_(FrontierOptions{options.min_unknown_neighbors, options.risk_margin_voxels}),
      dijkstra_(options.clearance_m, options.max_path_length_m) {}

void FrontierBaseline::OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                                   const vehicle::State&) {
  frontiers_.Update(map, changes);
}

bool FrontierBaseline::Candidate(const mapping::OccupancyMap& map, const Aabb& bounds, const Vec3& p,
                                 uint64_t key) const {
  const octomap::OcTreeKey k = UnpackKey(key);
  if (!frontiers_.IsSafe(k) || blacklist_.count(key)) return false;
  const Vec3 c = map.Center(k);
  if (!bounds.Contains(c) || (c - p).norm() < opt_.min_frontier_distance_m) return false;
  const double r2 = opt_.blacklist_radius_m * opt_.blacklist_radius_m;
  for (const Vec3& u : unreachable_)
    if ((c - u).squaredNorm() < r2) return false;
  return true;
}

uint64_t FrontierBaseline::NearestFrontier(const PlannerInput& in) {
  return dijkstra_.Run(*in.map, in.bounds, in.state.p,
                       [&](uint64_t u) { return Candidate(*in.map, in.bounds, in.state.p, u); });
}

bool FrontierBaseline::Preamble(const PlannerInput& in, Decision* d) {
  d->frontiers = frontiers_.num_safe();
  if (in.map == nullptr) {
    d->kind = Decision::Kind::kFinished;
    d->reason = name() + ": no map";
    return true;
  }
  if (homing_) {
    d->kind = in.goal_unreachable ? Decision::Kind::kHome : Decision::Kind::kKeep;
    d->reason = name() + ": homing";
    return true;
  }
  if (in.goal_unreachable && have_goal_) {
    blacklist_.insert(goal_key_);
    if (opt_.blacklist_radius_m > 0.0) unreachable_.push_back(in.map->Center(UnpackKey(goal_key_)));
    have_goal_ = false;
  }
  // A frontier reached but not resolved (the LiDAR's ±15° vertical view cannot see it from there:
  // straight above or below) would be the nearest one again at once, and the vehicle would hover
  // between such frontiers for the rest of the mission. Yamauchi (1997) lists a frontier the robot
  // could not resolve as inaccessible; so is a reached one here (a resolved one is gone anyway).
  if (in.goal_reached && have_goal_) {
    blacklist_.insert(goal_key_);
    have_goal_ = false;
  }
  double home_s = 0.0;
  if (in.return_home && BudgetHoming{opt_.home_path_factor, opt_.speed_mps, opt_.home_margin_s}.Due(
                            in.state.p, in.home, in.time_left_s, &home_s)) {
    homing_ = true;
    d->kind = Decision::Kind::kHome;
    d->reason = name() + ": time nearly spent (" + std::to_string(in.time_left_s) + " s left, about " +
                std::to_string(home_s) + " s needed to fly home)";
    return true;
  }
  return false;
}

Decision FrontierBaseline::GoTo(const PlannerInput& in, uint64_t key, const std::string& why) {
  Decision d;
  d.frontiers = frontiers_.num_safe();
  if (key == kNone) {
    homing_ = true;
    have_goal_ = false;
    d.kind = Decision::Kind::kHome;
    d.reason = name() + ": no reachable safe frontier (" + std::to_string(frontiers_.num_safe()) + " safe frontiers, " +
               std::to_string(blacklist_.size()) + " unreachable, " + std::to_string(dijkstra_.settled()) +
               " free voxels searched): exploration over";
    return d;
  }
  have_goal_ = true;
  goal_key_ = key;
  d.kind = Decision::Kind::kGoal;
  d.goal = in.map->Center(UnpackKey(key));
  std::ostringstream os;
  os << name() << ": " << why << " frontier " << Fmt(d.goal) << ", path " << dijkstra_.Cost(key) << " m";
  d.reason = os.str();
  return d;
}

// ---- nearest-frontier ------------------------------------------------------------------------

Decision NearestFrontierPlanner::Plan(const PlannerInput& in) {
  Decision d;
  if (Preamble(in, &d)) return d;
  // Keep the goal while it is still a safe frontier (Yamauchi: go to the frontier, then choose again).
  if (have_goal_ && frontiers_.IsSafe(UnpackKey(goal_key_))) {
    d.kind = Decision::Kind::kKeep;
    d.reason = name() + ": flying to the nearest frontier";
    return d;
  }
  return GoTo(in, NearestFrontier(in), "nearest");
}

// ---- rapid-frontier --------------------------------------------------------------------------

Vec3 RapidFrontierPlanner::FlightDirection(const vehicle::State& s) const {
  if (s.v.norm() >= opt_.min_speed_mps) return s.v.normalized();
  return Vec3(std::cos(s.yaw), std::sin(s.yaw), 0.0);
}

uint64_t RapidFrontierPlanner::InViewFrontier(const PlannerInput& in) {
  const mapping::OccupancyMap& map = *in.map;
  const Vec3 p = in.state.p;
  const Vec3 dir = FlightDirection(in.state);
  const double cos_half = std::cos(DegToRad(opt_.fov_half_angle_deg));
  const double range = opt_.fov_range_m;
  octomap::OcTreeKey lo, hi;
  if (!map.Key(p - Vec3::Constant(range), &lo) || !map.Key(p + Vec3::Constant(range), &hi)) return kNone;
  struct Cand {
    double angle, dist;
    uint64_t key;
  };
  std::vector<Cand> in_view;
  frontiers_.ForEachSafeInBox(lo, hi, [&](const octomap::OcTreeKey& k) {
    const uint64_t key = PackKey(k);
    if (!Candidate(map, in.bounds, p, key)) return;
    const Vec3 f = map.Center(k) - p;
    const double dist = f.norm();
    if (dist > range) return;
    const double c = f.dot(dir) / dist;
    if (c < cos_half) return;
    in_view.push_back({std::acos(std::clamp(c, -1.0, 1.0)), dist, key});
  });
  if (in_view.empty()) return kNone;
  // Reachability: one Dijkstra bounded a little beyond the view range.
  FreeSpaceDijkstra local(opt_.clearance_m, 2.0 * range);
  local.RunAll(map, in.bounds, p);
  uint64_t best = kNone;
  Cand bc{0, 0, 0};
  for (const Cand& c : in_view) {
    if (!std::isfinite(local.Cost(c.key))) continue;
    const bool better =
        best == kNone || c.angle < bc.angle - 1e-12 ||
        (std::abs(c.angle - bc.angle) <= 1e-12 && (c.dist < bc.dist || (c.dist == bc.dist && c.key < bc.key)));
    if (better) {
      best = c.key;
      bc = c;
    }
  }
  return best;
}

Decision RapidFrontierPlanner::Plan(const PlannerInput& in) {
  Decision d;
  if (Preamble(in, &d)) return d;
  // Reactive: every call chooses again from what is in view now (the point of the method is to
  // keep flying fast without stopping at each frontier).
  const uint64_t k = InViewFrontier(in);
  if (k != kNone) {
    if (have_goal_ && k == goal_key_) {
      d.kind = Decision::Kind::kKeep;
      d.reason = name() + ": same frontier in view";
      return d;
    }
    // Cost for the reason line.
    dijkstra_.Run(*in.map, in.bounds, in.state.p, [&](uint64_t u) { return u == k; });
    return GoTo(in, k, "least velocity change, in view:");
  }
  if (have_goal_ && frontiers_.IsSafe(UnpackKey(goal_key_))) {
    d.kind = Decision::Kind::kKeep;
    d.reason = name() + ": nothing in view, flying to the last frontier";
    return d;
  }
  return GoTo(in, NearestFrontier(in), "nothing in view, nearest");
}

namespace {

const RegisterOptionBlock<FrontierBaselineOptions> kFrontierBlock("frontier",
                                                                  "nearest-frontier and rapid-frontier parameters");

const RegisterPlanner kNearestFrontier({
    .name = "nearest-frontier",
    .description = "the nearest frontier by path cost (Yamauchi 1997)",
    .options_key = "frontier",
    .make = [](const PlannerOptions& o, const PlannerContext&) -> std::unique_ptr<ExplorationPlanner> {
      return std::make_unique<NearestFrontierPlanner>(o.block<FrontierBaselineOptions>("frontier"), o.goal_tolerance_m);
    },
});

const RegisterPlanner kRapidFrontier({
    .name = "rapid-frontier",
    .description =
        "the frontier in view that needs the least change of velocity, else the nearest (Cieslewski et al. 2017)",
    .options_key = "frontier",
    .make = [](const PlannerOptions& o, const PlannerContext&) -> std::unique_ptr<ExplorationPlanner> {
      return std::make_unique<RapidFrontierPlanner>(o.block<FrontierBaselineOptions>("frontier"), o.goal_tolerance_m);
    },
});

}  // namespace

}  // namespace cb::exploration
