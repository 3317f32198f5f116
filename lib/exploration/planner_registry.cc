#include "exploration/planner_registry.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/error.h"

namespace cb::exploration {

bool SensorFov::Contains(const Vec3& d, double yaw_rad) const {
  const double horiz = std::hypot(d.x(), d.y());
  const double elevation = std::atan2(d.z(), horiz);
  if (elevation < min_elevation_rad || elevation > max_elevation_rad) return false;
  if (half_azimuth_rad >= kPi || horiz == 0.0) return true;
  return std::abs(WrapAngle(std::atan2(d.y(), d.x()) - yaw_rad)) <= half_azimuth_rad;
}

PlannerRegistry& PlannerRegistry::Global() {
  static PlannerRegistry registry;
  return registry;
}

void PlannerRegistry::Add(PlannerInfo info) {
  if (info.name.empty() || !info.make) throw std::logic_error("a planner registers with a name and a factory");
  if (Find(info.name) != nullptr) throw std::logic_error("planner '" + info.name + "' registered twice");
  planners_.push_back(std::move(info));
}

void PlannerRegistry::AddOptionBlock(OptionBlockInfo info) {
  for (const OptionBlockInfo& b : blocks_)
    if (b.key == info.key) throw std::logic_error("planner option block '" + info.key + "' registered twice");
  blocks_.push_back(std::move(info));
}

const PlannerInfo* PlannerRegistry::Find(const std::string& name) const {
  for (const PlannerInfo& p : planners_)
    if (p.name == name) return &p;
  return nullptr;
}

std::vector<std::string> PlannerRegistry::Names() const {
  std::vector<std::string> names;
  for (const PlannerInfo& p : planners_) names.push_back(p.name);
  std::sort(names.begin(), names.end());
  return names;
}

std::vector<std::string> PlannerOptions::RegisteredPlannerNames() { return PlannerRegistry::Global().Names(); }

OptionBlocks::OptionBlocks(const OptionBlocks& other) { *this = other; }

OptionBlocks& OptionBlocks::operator=(const OptionBlocks& other) {
  if (this == &other) return *this;
  blocks_.clear();
  for (const auto& [key, entry] : other.blocks_) blocks_[key] = Entry{entry.doc, entry.block->Clone()};
  return *this;
}

void OptionBlocks::EnsureRegistered() const {
  const auto& registered = PlannerRegistry::Global().option_blocks();
  if (blocks_.size() == registered.size()) return;
  for (const OptionBlockInfo& b : registered)
    if (blocks_.find(b.key) == blocks_.end()) blocks_[b.key] = Entry{b.doc, b.make_default()};
}

std::unique_ptr<ExplorationPlanner> MakePlanner(const PlannerOptions& options, const PlannerContext& context) {
  const PlannerInfo* info = PlannerRegistry::Global().Find(options.name);
  if (info == nullptr) throw InputError("", "planner.name", "unknown planner '" + options.name + "'");
  ValidatePlannerOptions(options, context.scenario_file);
  return info->make(options, context);
}

void ValidatePlannerOptions(const PlannerOptions& options, const std::string& file) {
  const PlannerInfo* info = PlannerRegistry::Global().Find(options.name);
  if (info != nullptr && info->validate) info->validate(options, file);
}

}  // namespace cb::exploration
