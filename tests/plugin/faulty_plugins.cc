// Planner plugins that go wrong in one way each, for the plugin loader's bad-input tests
// (plugin_test.sh). FAULT selects the way; every variant is built from this file as its own library.
#include <cavebench/planner_api.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#define FAULT_BAD_VERSION 1
#define FAULT_NO_ENTRY 2
#define FAULT_THROW_CREATE 3
#define FAULT_THROW_PLAN 4
#define FAULT_NAN_GOAL 5
#define FAULT_OUTSIDE_GOAL 6
#define FAULT_CRASH 7
#define FAULT_THROW_SCAN 8

namespace {

class Faulty final : public cavebench::Planner {
 public:
  explicit Faulty(const cavebench::PlannerSetup&) {
#if FAULT == FAULT_THROW_CREATE
    throw std::runtime_error("cannot start: no GPU found");
#endif
  }
  cavebench::PlanAnswer Plan(const cavebench::PlanRequest& r) override {
    // A few sane goals first, so that the fault comes in the middle of a flight.
    if (r.t_s < 3.0) return cavebench::PlanAnswer::Goal(r.vehicle.position, "hold");
#if FAULT == FAULT_THROW_PLAN
    throw std::runtime_error("index out of range in the frontier table");
#elif FAULT == FAULT_NAN_GOAL
    return cavebench::PlanAnswer::Goal({std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0}, "nan");
#elif FAULT == FAULT_OUTSIDE_GOAL
    return cavebench::PlanAnswer::Goal(r.bounds.max + cavebench::Vec3{5.0, 0.0, 0.0}, "outside");
#elif FAULT == FAULT_CRASH
    std::abort();
#else
    return cavebench::PlanAnswer::Goal(r.vehicle.position, "hold");
#endif
  }
  void OnScan(const cavebench::ScanUpdate& u) override {
#if FAULT == FAULT_THROW_SCAN
    if (u.vehicle.position.x > -1e9 && ++scans_ > 20) throw std::runtime_error("frontier table full");
#endif
  }

 private:
  int scans_ = 0;
};

}  // namespace

#if FAULT == FAULT_BAD_VERSION
extern "C" __attribute__((visibility("default"))) const cavebench::PluginInfo* cavebench_planner_plugin() {
  static const cavebench::PluginInfo info{CAVEBENCH_PLANNER_API_VERSION + 1, "from-the-future", "a newer API", nullptr,
                                          nullptr};
  return &info;
}
#elif FAULT == FAULT_NO_ENTRY
extern "C" __attribute__((visibility("default"))) int some_other_function() { return 1; }
#else
CAVEBENCH_PLANNER_PLUGIN(Faulty, "faulty", "a planner plugin that goes wrong on purpose")
#endif
