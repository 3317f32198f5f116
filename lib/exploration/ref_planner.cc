#include "exploration/ref_planner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/log.h"
#include "mapping/occupancy_map.h"
#include "exploration/homing.h"
#include "exploration/planner_registry.h"

namespace cb::exploration {

RefOptions RefOptions::Resolve(const std::string& preset) const {
  const bool code = preset == "ref-code";
  if (!code && preset != "ref-paper")
    throw InputError("", "planner.name", "REF presets are ref-paper and ref-code, not '" + preset + "'");
  RefOptions o = *this;
  auto fill = [](auto& field, auto paper, auto code_value, bool is_code) {
    if (field < 0) field = is_code ? code_value : paper;
  };
  // ref-paper takes the authors' code value wherever the paper gives none (k, r, the local range);
  // its own reading where the paper has a rule the code lacks (V_beta, the re-selection).
  fill(o.min_unknown_neighbors, 10, 10, code);   // frontier_exploration.launch:23
  fill(o.risk_margin_voxels, 1, 1, code);        // exploration.cpp:424-609 (no occupied neighbour)
  fill(o.cleaning_radius_m, 8.0, 8.0, code);     // frontier_exploration.launch:14
  fill(o.horizontal_fov_deg, 80.0, 80.0, code);  // fov_angle 40, frontier_selection.cpp:120
  fill(o.vertical_fov_deg, 30.0, 0.0, code);     // the VLP-16's; the code has no vertical test
  fill(o.local_range_m, 15.0, 15.0, code);       // frontier_selection.cpp:120
  const bool accept_given = o.goal_acceptance_m > 0.0;
  fill(o.goal_acceptance_m, 0.0, 3.0, code);  // frontier_selection.cpp:279
  // The paper re-takes the argmin at each update (Alg. 2); the code waits for the 3 m acceptance.
  if (o.goal_policy.empty()) o.goal_policy = code || accept_given ? "accept" : "reselect";
  if (o.goal_policy == "accept" && !(o.goal_acceptance_m > 0.0))
    throw InputError("", "planner.ref.goal_acceptance_m", "goal_policy accept needs an acceptance distance above 0 m");
  if (o.local_choice.empty()) o.local_choice = code ? "sector" : "cost";
  if (o.global_choice.empty()) o.global_choice = code ? "distance" : "cost";
  if (o.z_band == "absolute" && (o.z_band_global_min_m > o.z_band_global_max_m))
    throw InputError("", "planner.ref.z_band_global_min_m",
                     "the band's lower bound must not exceed z_band_global_max_m");
  if (o.z_band == "absolute" && (o.z_band_local_min_m > o.z_band_local_max_m))
    throw InputError("", "planner.ref.z_band_local_min_m", "the band's lower bound must not exceed z_band_local_max_m");
  return o;
}

namespace {
FrontierOptions ToFrontierOptions(const RefOptions& o) {
  FrontierOptions f;
  f.min_unknown_neighbors = o.min_unknown_neighbors;
  f.risk_margin_voxels = o.risk_margin_voxels;
  return f;
}

std::string Fmt(const char* format, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, format, args...);
  return buf;
}

bool Better(double cost, uint64_t key, double best_cost, uint64_t best_key) {
  return cost < best_cost || (cost == best_cost && key < best_key);
}
}  // namespace

RefPlanner::RefPlanner(const std::string& preset, const RefOptions& options, double goal_tolerance_m,
                       const SensorFov& fov)
    : preset_(preset),
      options_(options.Resolve(preset)),
      goal_tolerance_m_(goal_tolerance_m),
      fov_(fov),
      frontiers_(ToFrontierOptions(options_)) {}

void RefPlanner::OnMapUpdate(const mapping::OccupancyMap& map, const mapping::ChangeSet& changes,
                             const vehicle::State& state) {
  if (map.num_scans() == 1 && options_.cleaning_radius_m >= map.options().insert_range_m)
    CB_WARN("planner.ref.cleaning_radius_m = "
            << options_.cleaning_radius_m << " m is not below the map's insertion range ("
            << map.options().insert_range_m << " m): the paper requires r < R; few frontiers will survive");
  map_ = &map;
  frontiers_.Update(map, changes);
  if (options_.new_frontiers_beyond_r) {
    // The code's list: re-test the listed frontiers (erased for good once unsafe; within r they
    // are seen, below), then add the newly known voxels that are safe frontiers beyond r.
    std::erase_if(born_, [&](uint64_t k) { return !frontiers_.IsSafe(UnpackKey(k)); });
    const double r2 = options_.cleaning_radius_m * options_.cleaning_radius_m;
    for (const octomap::OcTreeKey& k : changes.newly_known)
      if (frontiers_.IsSafe(k) && (map.Center(k) - state.p).squaredNorm() > r2) born_.insert(PackKey(k));
  }
  if (!options_.forget_seen || options_.cleaning_radius_m <= 0.0) return;
  // The paper's cleaning: after each update, safe frontiers inside the sphere of radius r around
  // the MAV are marked seen (visiting only the blocks of the cube around it).
  const double r = options_.cleaning_radius_m;
  octomap::OcTreeKey lo, hi;
  if (!map.Key(state.p - Vec3::Constant(r), &lo) || !map.Key(state.p + Vec3::Constant(r), &hi)) return;
  const double r2 = r * r;
  frontiers_.ForEachSafeInBox(lo, hi, [&](const octomap::OcTreeKey& k) {
    const Vec3 c = map.Center(k);
    if ((c - state.p).squaredNorm() < r2 && (!options_.seen_in_fov || fov_.Contains(c - state.p, state.yaw)))
      seen_.insert(PackKey(k));
  });
}

bool RefPlanner::Sees(const Vec3& p, const vehicle::State& state) const {
  const double r = options_.cleaning_radius_m;
  if (!(r > 0.0) || (p - state.p).squaredNorm() >= r * r) return false;
  return !options_.seen_in_fov || fov_.Contains(p - state.p, state.yaw);
}

std::vector<Vec3> RefPlanner::FrontierPositions() const {
  std::vector<Vec3> out;
  if (map_ == nullptr) return out;
  for (uint64_t k : frontiers_.SafeFrontiers()) out.push_back(map_->Center(UnpackKey(k)));
  return out;
}

bool RefPlanner::IsCandidate(const mapping::OccupancyMap& map, uint64_t key, const Vec3& p, const vehicle::State& state,
                             const Aabb& bounds, double t_s, SelectionStats* stats) const {
  if (bounds.Volume() > 0.0 && !bounds.Contains(p)) return false;
  if (options_.new_frontiers_beyond_r && !born_.count(key)) return false;  // never in the code's list
  if (Sees(p, state) || (options_.forget_seen && seen_.count(key)) || reached_.count(key)) {
    if (stats) ++stats->seen;
    return false;
  }
  for (const Blacklisted& b : blacklist_)
    if (b.until_s > t_s && (p - b.p).norm() < options_.blacklist_radius_m) {
      if (stats) ++stats->blacklisted;
      return false;
    }
  return true;
}

double RefPlanner::LocalCost(const FrontierScore& s) const {
  return 1.0 / (options_.w_obstacle * std::max(s.d_obs_m, 1e-6)) + options_.w_heading * std::abs(s.alpha_rad);
}

SelectionStats RefPlanner::Select(const mapping::OccupancyMap& map, const vehicle::State& state, const Aabb& bounds,
                                  double t_s) const {
  SelectionStats st = SelectImpl(
      map, [this](auto&& fn) { frontiers_.ForEachSafe(fn); }, state, bounds, t_s);
  st.frontiers = frontiers_.num_frontiers();
  st.safe = frontiers_.num_safe();
  return st;
}

SelectionStats RefPlanner::SelectFrom(const mapping::OccupancyMap& map, const std::vector<uint64_t>& safe_keys,
                                      const vehicle::State& state, const Aabb& bounds, double t_s) const {
  SelectionStats st = SelectImpl(
      map,
      [&safe_keys](auto&& fn) {
        for (uint64_t k : safe_keys) fn(UnpackKey(k));
      },
      state, bounds, t_s);
  st.frontiers = st.safe = safe_keys.size();
  return st;
}

template <class ForEach>
SelectionStats RefPlanner::SelectImpl(const mapping::OccupancyMap& map, ForEach&& for_each, const vehicle::State& state,
                                      const Aabb& bounds, double t_s) const {
  SelectionStats st;
  const Vec3 c = state.p;
  const double half_h = 0.5 * DegToRad(options_.horizontal_fov_deg);
  const double half_v = 0.5 * DegToRad(options_.vertical_fov_deg);
  std::vector<FrontierScore> local, global;
  for_each([&](const octomap::OcTreeKey& k) {
    const uint64_t key = PackKey(k);
    const Vec3 p = map.Center(k);
    if (!IsCandidate(map, key, p, state, bounds, t_s, &st)) return;
    FrontierScore s;
    s.key = key;
    s.position = p;
    const Vec3 d = p - c;
    const double horiz = std::hypot(d.x(), d.y());
    s.alpha_rad = WrapAngle(std::atan2(d.y(), d.x()) - state.yaw);
    s.gamma_rad = std::atan2(d.z(), horiz);
    s.distance_m = d.norm();
    s.local = std::abs(s.alpha_rad) < half_h && (options_.vertical_fov_deg <= 0.0 || std::abs(s.gamma_rad) < half_v) &&
              (options_.local_range_m <= 0.0 || s.distance_m < options_.local_range_m);
    (s.local ? local : global).push_back(s);
  });
  st.local = local.size();
  st.global = global.size();
  st.candidates = st.local + st.global;

  if (!local.empty()) {
    if (options_.local_choice == "sector") {
      // The authors' code: bin by alpha into sectors, the fullest sector, then the smallest |alpha|.
      const double w = DegToRad(options_.sector_deg);
      std::map<int, int> count;
      for (const auto& s : local) ++count[static_cast<int>(std::floor((s.alpha_rad + kPi) / w))];
      int best_bin = 0, best_n = -1;
      double best_center = 0;
      for (const auto& [bin, n] : count) {  // ties: the sector nearer straight ahead, then lower bin
        const double center = std::abs(-kPi + (bin + 0.5) * w);
        if (n > best_n || (n == best_n && center < best_center)) best_bin = bin, best_n = n, best_center = center;
      }
      // z_band = absolute: the code's local band on the frontier's own z (frontier_selection.cpp:342).
      const bool band = options_.z_band == "absolute";
      double best = std::numeric_limits<double>::infinity();
      uint64_t best_key = ~0ull;
      for (const auto& s : local) {
        if (static_cast<int>(std::floor((s.alpha_rad + kPi) / w)) != best_bin) continue;
        const double z = s.position.z();
        const double score =
            std::abs(s.alpha_rad) + (band && (z > options_.z_band_local_max_m || z < options_.z_band_local_min_m)
                                         ? options_.z_band_local_penalty
                                         : 0.0);
        if (Better(score, s.key, best, best_key)) {
          best = score;
          best_key = s.key;
          st.chosen = s;
        }
      }
      st.chosen.cost = best;
    } else {
      // The paper: argmin 1/(W_o d_obs) + W_h |alpha|. d_obs is a map query, so candidates go in
      // increasing heading cost and stop once that plus the smallest possible avoidance cost
      // (d_obs at the search cap) cannot beat the best: exact, far fewer queries.
      std::sort(local.begin(), local.end(), [](const FrontierScore& a, const FrontierScore& b) {
        const double aa = std::abs(a.alpha_rad), bb = std::abs(b.alpha_rad);
        return aa < bb || (aa == bb && a.key < b.key);
      });
      const double min_avoid = 1.0 / (options_.w_obstacle * options_.obstacle_radius_m);
      double best = std::numeric_limits<double>::infinity();
      uint64_t best_key = ~0ull;
      for (auto& s : local) {
        if (options_.w_heading * std::abs(s.alpha_rad) + min_avoid > best) break;
        s.d_obs_m = map.DistanceToObstacle(s.position, options_.obstacle_radius_m);
        s.cost = LocalCost(s);
        if (Better(s.cost, s.key, best, best_key)) {
          best = s.cost;
          best_key = s.key;
          st.chosen = s;
        }
      }
    }
    st.found = true;
  } else if (!global.empty()) {
    double best = std::numeric_limits<double>::infinity();
    uint64_t best_key = ~0ull;
    for (auto& s : global) {
      const double dz = std::abs(s.position.z() - c.z());
      if (options_.global_choice == "distance") {
        s.cost = s.distance_m;
        if (options_.z_band == "relative") {
          s.cost += (dz > options_.z_band_low_m ? options_.z_band_penalty_m : 0.0) +
                    (dz > options_.z_band_high_m ? options_.z_band_penalty_m : 0.0);
        } else if (options_.z_band == "absolute") {
          const double z = s.position.z();
          if (z > options_.z_band_global_max_m || z < options_.z_band_global_min_m)
            s.cost += options_.z_band_global_penalty_m;
        }
      } else {
        s.cost =
            options_.w_heading * std::abs(s.alpha_rad) + options_.w_height * dz + options_.w_distance * s.distance_m;
      }
      if (Better(s.cost, s.key, best, best_key)) {
        best = s.cost;
        best_key = s.key;
        st.chosen = s;
      }
    }
    st.found = true;
  }
  return st;
}

Decision RefPlanner::Plan(const PlannerInput& in) {
  ++decisions_;
  Decision d;
  d.frontiers = frontiers_.num_safe();
  if (in.map == nullptr) {
    d.kind = Decision::Kind::kFinished;
    d.reason = preset_ + ": no map to explore";
    return d;
  }
  const mapping::OccupancyMap& map = *in.map;
  const Vec3 p = in.state.p;
  std::erase_if(blacklist_, [&](const Blacklisted& b) { return b.until_s <= in.t_s; });

  if (in.goal_unreachable) {
    if (homing_) {
      // The map may still change under the path planner: retry a few times before giving up.
      if (++home_failures_ <= kHomeRetries) {
        d.kind = Decision::Kind::kHome;
        d.goal = in.home;
        d.reason = preset_ + Fmt(": no path home, retry %d of %d", home_failures_, kHomeRetries);
        return d;
      }
      d.kind = Decision::Kind::kFinished;
      d.reason = preset_ + Fmt(": no path home after %d tries; ending where the vehicle is", kHomeRetries);
      return d;
    }
    blacklist_.push_back({in.last_goal, in.t_s + options_.blacklist_duration_s});
    have_goal_ = false;
  }
  if (homing_) {
    d.kind = Decision::Kind::kKeep;
    d.reason = preset_ + ": homing";
    return d;
  }
  if (options_.budget_home && in.return_home) {
    const BudgetHoming homing{options_.home_path_factor, options_.home_speed_mps, options_.home_reserve_s};
    double need_s = 0.0;
    if (homing.Due(p, in.home, in.time_left_s, &need_s)) {
      homing_ = true;
      d.kind = Decision::Kind::kHome;
      d.goal = in.home;
      d.reason = preset_ + Fmt(": time budget: %.1f s left, about %.1f s needed to fly home; returning home",
                               in.time_left_s, need_s);
      return d;
    }
  }

  // Goal keeping (goal_policy).
  const bool have_goal_before = have_goal_;
  if (have_goal_) {
    const double dist = (p - goal_).norm();
    const octomap::OcTreeKey gk = UnpackKey(goal_key_);
    bool keep;
    std::string why;
    if (options_.goal_policy == "accept") {
      keep = dist >= options_.goal_acceptance_m && !in.goal_reached;
      why =
          keep ? Fmt("%.1f m to the goal, a new one within %.1f m", dist, options_.goal_acceptance_m) : "goal accepted";
    } else if (options_.goal_policy == "reselect") {
      keep = false;
      why = in.goal_reached || dist < goal_tolerance_m_ ? "goal reached" : "re-selecting";
    } else {
      const bool reached = in.goal_reached || dist < goal_tolerance_m_;
      const bool safe = frontiers_.IsSafe(gk);
      const bool valid = safe && IsCandidate(map, goal_key_, goal_, in.state, in.bounds, in.t_s, nullptr);
      keep = !reached && valid;
      why = reached  ? "goal reached"
            : !safe  ? "goal no longer a safe frontier"
            : !valid ? "goal seen (within r) or blacklisted"
                     : "";
      if (keep) why = Fmt("goal still a valid frontier, %.1f m away", dist);
    }
    // A reached (or accepted) goal frontier is deleted: if the sensor could not resolve it from
    // there, it must not draw the MAV back (seen_in_fov).
    const double accept_m = options_.goal_policy == "accept" ? options_.goal_acceptance_m : 0.0;
    if (!keep && options_.seen_in_fov && (in.goal_reached || dist < std::max(goal_tolerance_m_, accept_m)))
      reached_.insert(goal_key_);
    if (keep) {
      d.kind = Decision::Kind::kKeep;
      d.reason = preset_ + ": keep: " + why + Fmt(" (SF=%zu)", frontiers_.num_safe());
      return d;
    }
    have_goal_ = false;
    d.reason = why + "; ";
  }

  const SelectionStats st = Select(map, in.state, in.bounds, in.t_s);
  const std::string sizes = Fmt("F=%zu SF=%zu C=%zu L=%zu G=%zu (seen %zu, blacklisted %zu)", st.frontiers, st.safe,
                                st.candidates, st.local, st.global, st.seen, st.blacklisted);
  if (!st.found) {
    homing_ = true;
    d.kind = Decision::Kind::kHome;
    d.goal = in.home;
    d.reason = preset_ + ": " + d.reason +
               "no candidate frontier (L and G empty): exploration finished, returning home; " + sizes;
    return d;
  }
  const FrontierScore& c = st.chosen;
  if (options_.goal_policy == "reselect" && have_goal_before && !in.goal_reached && c.key == goal_key_) {
    // The argmin is the goal being flown: keep it (a new goal message would restart its path).
    have_goal_ = true;
    d.kind = Decision::Kind::kKeep;
    d.reason = preset_ + ": keep: the argmin is the current goal; " + sizes;
    return d;
  }
  have_goal_ = true;
  goal_ = c.position;
  goal_key_ = c.key;
  d.kind = Decision::Kind::kGoal;
  d.goal = c.position;
  d.reason = preset_ + ": " + d.reason + sizes +
             Fmt("; NBF %s (%.2f, %.2f, %.2f): cost %.3f, alpha %.1f deg, gamma %.1f deg, distance %.1f m",
                 c.local ? "local" : "global", c.position.x(), c.position.y(), c.position.z(), c.cost,
                 RadToDeg(c.alpha_rad), RadToDeg(c.gamma_rad), c.distance_m) +
             (c.local && options_.local_choice == "cost" ? Fmt(", d_obs %.2f m", c.d_obs_m) : std::string());
  return d;
}

namespace {

const RegisterOptionBlock<RefOptions> kRefBlock(
    "ref", "REF parameters (ref-paper, ref-code); -1 or empty: the preset's value");

std::unique_ptr<ExplorationPlanner> MakeRef(const char* preset, const PlannerOptions& o, const PlannerContext& c) {
  return std::make_unique<RefPlanner>(preset, o.block<RefOptions>("ref"), o.goal_tolerance_m, c.sensor_fov);
}

const RegisterPlanner kRefPaper({
    .name = "ref-paper",
    .description = "REF as its paper writes it (the authors' code where the paper is silent)",
    .options_key = "ref",
    .make = [](const PlannerOptions& o, const PlannerContext& c) { return MakeRef("ref-paper", o, c); },
});

const RegisterPlanner kRefCode({
    .name = "ref-code",
    .description = "REF as the authors' public code does it",
    .options_key = "ref",
    .make = [](const PlannerOptions& o, const PlannerContext& c) { return MakeRef("ref-code", o, c); },
});

}  // namespace

}  // namespace cb::exploration
