// closest-frontier: an example exploration planner for cavebench's plugin API.
//
// It flies to the frontier (a free voxel with an unknown face neighbour) closest to the vehicle in
// straight-line distance. Frontiers whose distance lies within tie_tolerance_m of the closest are
// ranked by information gain instead: the number of unknown voxels within gain_radius_m of the
// frontier, the most first (then the closer, then the smaller voxel key, so the choice never
// depends on the order of a hash set). Frontiers closer than min_distance_m or with fewer than
// min_gain unknown voxels around them (shadows behind rock) are passed over. The frontier set is
// kept incrementally from each scan's changed voxels; a goal the path planner could not reach, or
// one reached that is still a frontier, bans the frontiers within ban_radius_m of it. It flies home
// when no frontier is left or when the time left falls below the straight-line time home at
// home_speed_mps plus home_margin_s.
//
// It uses only include/cavebench/planner_api.h: no cavebench library, no OctoMap.
#include <cavebench/planner_api.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using cavebench::Vec3;
using cavebench::Voxel;
using cavebench::VoxelKey;

uint64_t Pack(const VoxelKey& k) { return (uint64_t{k.k[0]} << 32) | (uint64_t{k.k[1]} << 16) | uint64_t{k.k[2]}; }
VoxelKey Offset(const VoxelKey& k, int dx, int dy, int dz) {
  return {{static_cast<uint16_t>(k.k[0] + dx), static_cast<uint16_t>(k.k[1] + dy), static_cast<uint16_t>(k.k[2] + dz)}};
}
constexpr int kFaces[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};

/// A positive number option; OptionError names the key otherwise.
double PositiveOption(const cavebench::PlannerSetup& setup, const std::string& key, double fallback) {
  const auto it = setup.options.find(key);
  if (it == setup.options.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (it->second.empty() || *end != '\0' || !(v > 0.0) || !std::isfinite(v))
    throw cavebench::OptionError(key, "expected a number > 0 (got '" + it->second + "')");
  return v;
}

class ClosestFrontier final : public cavebench::Planner {
 public:
  explicit ClosestFrontier(const cavebench::PlannerSetup& setup) {
    static const char* const kKnown[] = {"tie_tolerance_m", "gain_radius_m",  "min_gain",     "ban_radius_m",
                                         "min_distance_m",  "home_speed_mps", "home_margin_s"};
    for (const auto& [key, value] : setup.options) {
      if (std::find_if(std::begin(kKnown), std::end(kKnown), [&](const char* k) { return key == k; }) ==
          std::end(kKnown)) {
        std::string known;
        for (const char* k : kKnown) known += (known.empty() ? "" : ", ") + std::string(k);
        throw cavebench::OptionError(key, "unknown option of closest-frontier (known: " + known + ")");
      }
    }
    tie_tolerance_m_ = PositiveOption(setup, "tie_tolerance_m", 1.0);
    gain_radius_m_ = PositiveOption(setup, "gain_radius_m", 1.5);
    ban_radius_m_ = PositiveOption(setup, "ban_radius_m", 1.5);
    min_gain_ = static_cast<int>(PositiveOption(setup, "min_gain", 8.0));
    min_distance_m_ = PositiveOption(setup, "min_distance_m", 2.0);
    home_speed_mps_ = PositiveOption(setup, "home_speed_mps", 1.0);
    home_margin_s_ = PositiveOption(setup, "home_margin_s", 10.0);
  }

  void OnScan(const cavebench::ScanUpdate& u) override {
    // A changed voxel can become a frontier, and its face neighbours can stop being ones (a
    // neighbour they bordered is known now): both are checked again.
    for (const cavebench::VoxelChange& c : *u.changes) {
      Recheck(*u.map, c.key);
      for (const auto& f : kFaces) Recheck(*u.map, Offset(c.key, f[0], f[1], f[2]));
    }
  }

  cavebench::PlanAnswer Plan(const cavebench::PlanRequest& r) override {
    if (r.goal_unreachable) banned_.push_back(r.last_goal);
    // A goal reached that is still a frontier is one the sensor cannot clear from there (unknown
    // space behind rock, below the floor): flying to it again would see nothing new.
    if (r.goal_reached && has_goal_ && frontiers_.count(goal_key_)) banned_.push_back(frontiers_.at(goal_key_));
    if (r.map == nullptr) return Done(r, "no map to explore");
    const Vec3 p = r.vehicle.position;
    if (r.return_home && r.time_left_s < cavebench::Distance(p, r.home) / home_speed_mps_ + home_margin_s_)
      return Answer(cavebench::PlanAnswer::Home("closest-frontier: time to fly home"));

    // Keep flying to the current goal while it is still a frontier.
    if (has_goal_ && !r.goal_reached && !r.goal_unreachable && frontiers_.count(goal_key_) &&
        r.bounds.Contains(frontiers_.at(goal_key_)))
      return Answer(cavebench::PlanAnswer::Keep());

    struct Candidate {
      double distance;
      uint64_t key;
      Vec3 center;
    };
    std::vector<Candidate> candidates;
    for (const auto& [k, c] : frontiers_) {
      const double d = cavebench::Distance(c, p);
      if (d < min_distance_m_ || !r.bounds.Contains(c) || Banned(c)) continue;
      candidates.push_back({d, k, c});
    }
    if (candidates.empty()) return Done(r, "no frontier left");
    std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.key < b.key;
    });
    // The closest candidate with at least min_gain unknown voxels around it, then the one with the
    // most of them among the candidates no more than tie_tolerance_m farther. Gains are counted in
    // order of distance and only as far as needed.
    const Candidate* best = nullptr;
    int best_gain = -1;
    double window_end_m = 0.0;  // the tie window: the first candidate with enough gain + tolerance
    for (const Candidate& c : candidates) {
      if (best != nullptr && c.distance > window_end_m) break;
      const int g = Gain(*r.map, c.center);
      if (g < min_gain_) continue;
      if (best == nullptr) window_end_m = c.distance + tie_tolerance_m_;
      if (best == nullptr || g > best_gain) best = &c, best_gain = g;
    }
    if (best == nullptr) return Done(r, "no frontier with enough unknown space around it");
    has_goal_ = true;
    goal_key_ = best->key;
    char why[160];
    std::snprintf(why, sizeof why, "closest-frontier: %.1f m away, %d unknown voxels within %.1f m (%zu candidates)",
                  best->distance, best_gain, gain_radius_m_, candidates.size());
    return Answer(cavebench::PlanAnswer::Goal(best->center, why));
  }

  size_t NumFrontiers() const override { return frontiers_.size(); }

  std::vector<Vec3> FrontierPositions() const override {
    std::vector<std::pair<uint64_t, Vec3>> sorted(frontiers_.begin(), frontiers_.end());
    std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<Vec3> out;
    for (const auto& e : sorted) out.push_back(e.second);
    return out;
  }

 private:
  static bool IsFrontier(const cavebench::MapView& map, const VoxelKey& k) {
    if (map.StateAt(k) != Voxel::kFree) return false;
    for (const auto& f : kFaces)
      if (map.StateAt(Offset(k, f[0], f[1], f[2])) == Voxel::kUnknown) return true;
    return false;
  }
  void Recheck(const cavebench::MapView& map, const VoxelKey& k) {
    if (IsFrontier(map, k))
      frontiers_.emplace(Pack(k), map.CenterOf(k));
    else
      frontiers_.erase(Pack(k));
  }
  bool Banned(const Vec3& c) const {
    for (const Vec3& b : banned_)
      if (cavebench::Distance(b, c) < ban_radius_m_) return true;
    return false;
  }
  /// Unknown voxels whose centres lie within gain_radius_m of `c`, on the map's grid.
  int Gain(const cavebench::MapView& map, const Vec3& c) const {
    VoxelKey k0;
    if (!map.KeyOf(c, &k0)) return 0;
    const double res = map.resolution_m();
    const int n = static_cast<int>(gain_radius_m_ / res);
    int unknown = 0;
    for (int dx = -n; dx <= n; ++dx)
      for (int dy = -n; dy <= n; ++dy)
        for (int dz = -n; dz <= n; ++dz) {
          if ((dx * dx + dy * dy + dz * dz) * res * res > gain_radius_m_ * gain_radius_m_) continue;
          if (map.StateAt(Offset(k0, dx, dy, dz)) == Voxel::kUnknown) ++unknown;
        }
    return unknown;
  }
  cavebench::PlanAnswer Done(const cavebench::PlanRequest& r, const std::string& why) {
    has_goal_ = false;
    return Answer(r.return_home ? cavebench::PlanAnswer::Home("closest-frontier: " + why)
                                : cavebench::PlanAnswer::Finished("closest-frontier: " + why));
  }
  cavebench::PlanAnswer Answer(cavebench::PlanAnswer a) const {
    a.frontiers = frontiers_.size();
    return a;
  }

  double tie_tolerance_m_, gain_radius_m_, ban_radius_m_, min_distance_m_, home_speed_mps_, home_margin_s_;
  int min_gain_;
  std::unordered_map<uint64_t, Vec3> frontiers_;  // packed key -> voxel centre
  std::vector<Vec3> banned_;
  bool has_goal_ = false;
  uint64_t goal_key_ = 0;
};

}  // namespace

CAVEBENCH_PLANNER_PLUGIN(ClosestFrontier, "closest-frontier",
                         "the frontier closest in straight-line distance, ties broken by information gain")
