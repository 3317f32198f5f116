// A planner plugin that reports what it was given, for plugin_planner_test.cc: its Plan reason
// lists the setup (seed, sensor, options) and what the map answered for the last scan's first
// changed voxel; FrontierPositions are the centres of the last scan's changes, in order; the goal
// is the vehicle's position plus option `step` along x, or NaN with `goal: nan`.
#include <cavebench/planner_api.h>

#include <cstdio>
#include <limits>
#include <string>
#include <vector>

namespace {

class Probe final : public cavebench::Planner {
 public:
  explicit Probe(const cavebench::PlannerSetup& setup) : setup_(setup) {
    for (const auto& [key, value] : setup.options) {
      if (key == "step")
        step_ = std::stod(value);
      else if (key == "goal")
        nan_goal_ = value == "nan";
      else if (key == "bad")
        throw cavebench::OptionError("bad", "this option is refused");
    }
  }

  void OnScan(const cavebench::ScanUpdate& u) override {
    changes_ = *u.changes;
    occupied_ = free_ = 0;
    for (const auto& c : changes_) (c.state == cavebench::Voxel::kOccupied ? occupied_ : free_) += 1;
    map_report_.clear();
    if (!changes_.empty()) {
      const cavebench::VoxelChange& c = changes_.front();
      cavebench::VoxelKey k;
      const bool has_key = u.map->KeyOf(c.center, &k);
      const cavebench::Vec3 back = u.map->CenterOf(k);
      char buf[256];
      std::snprintf(buf, sizeof buf, " first_state=%d key_state=%d key_same=%d center_back=%.6f,%.6f,%.6f res=%g",
                    static_cast<int>(u.map->StateAt(c.center)), static_cast<int>(u.map->StateAt(c.key)),
                    has_key && k == c.key ? 1 : 0, back.x, back.y, back.z, u.map->resolution_m());
      map_report_ = buf;
    }
  }

  cavebench::PlanAnswer Plan(const cavebench::PlanRequest& r) override {
    std::string opts;
    for (const auto& [key, value] : setup_.options) opts += key + "=" + value + ";";
    char buf[256];
    std::snprintf(buf, sizeof buf, "seed=%llu range=%g half_azimuth=%g t=%g left=%g occupied=%d free=%d opts=%s",
                  static_cast<unsigned long long>(setup_.seed), setup_.sensor.max_range_m,
                  setup_.sensor.half_azimuth_rad, r.t_s, r.time_left_s, occupied_, free_, opts.c_str());
    cavebench::Vec3 goal = r.vehicle.position + cavebench::Vec3{step_, 0.0, 0.0};
    if (nan_goal_) goal.y = std::numeric_limits<double>::quiet_NaN();
    cavebench::PlanAnswer a = cavebench::PlanAnswer::Goal(goal, std::string(buf) + map_report_);
    a.frontiers = changes_.size();
    return a;
  }

  size_t NumFrontiers() const override { return changes_.size(); }
  std::vector<cavebench::Vec3> FrontierPositions() const override {
    std::vector<cavebench::Vec3> out;
    for (const auto& c : changes_) out.push_back(c.center);
    return out;
  }

 private:
  cavebench::PlannerSetup setup_;
  double step_ = 1.0;
  bool nan_goal_ = false;
  std::vector<cavebench::VoxelChange> changes_;
  int occupied_ = 0, free_ = 0;
  std::string map_report_;
};

}  // namespace

CAVEBENCH_PLANNER_PLUGIN(Probe, "probe", "reports what it was given")
