// The `planner:` block of a scenario: the options every planner shares (name, goal tolerance,
// planning period) and one sub-block per planner that registered options of its own
// (planner.ref, planner.mbplanner, planner.frontier, planner.waypoints; exploration/
// planner_registry.h). The sub-blocks are held type-erased, so this header knows no planner; a
// planner reads its block with PlannerOptions::block<T>(key).
#pragma once

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/options.h"
#include "core/options_json.h"

namespace cb::exploration {

/// One planner's option block, type-erased: it accepts the options visitors (read from YAML, write
/// to YAML, list with docs, probe) for its concrete options type.
class OptionBlock {
 public:
  virtual ~OptionBlock() = default;
  virtual std::unique_ptr<OptionBlock> Clone() const = 0;
  virtual void Accept(const char* key, const char* doc, YamlReader& v) = 0;
  virtual void Accept(const char* key, const char* doc, YamlWriter& v) = 0;
  virtual void Accept(const char* key, const char* doc, OptionLister& v) = 0;
  virtual void Accept(const char* key, const char* doc, VisitProbe& v) = 0;
  virtual void Accept(const char* key, const char* doc, JsonWriter& v) = 0;
};

/// An options type T (an options struct with Visit, or a value the visitors take, such as a list
/// of points) as an OptionBlock.
template <class T>
class TypedOptionBlock final : public OptionBlock {
 public:
  T value{};
  std::unique_ptr<OptionBlock> Clone() const override { return std::make_unique<TypedOptionBlock>(*this); }
  void Accept(const char* key, const char* doc, YamlReader& v) override { v(key, value, doc); }
  void Accept(const char* key, const char* doc, YamlWriter& v) override { v(key, value, doc); }
  void Accept(const char* key, const char* doc, OptionLister& v) override { v(key, value, doc); }
  void Accept(const char* key, const char* doc, VisitProbe& v) override { v(key, value, doc); }
  void Accept(const char* key, const char* doc, JsonWriter& v) override { v(key, value, doc); }
};

/// The registered option blocks, by key, with their default values until read.
class OptionBlocks {
 public:
  OptionBlocks() = default;
  OptionBlocks(const OptionBlocks& other);
  OptionBlocks& operator=(const OptionBlocks& other);
  OptionBlocks(OptionBlocks&&) = default;
  OptionBlocks& operator=(OptionBlocks&&) = default;

  template <class V>
  void Visit(V& v) {
    EnsureRegistered();
    for (auto& [key, entry] : blocks_) entry.block->Accept(key.c_str(), entry.doc.c_str(), v);
  }

  /// The block registered under `key`, as its type T. Throws std::logic_error when no block of that
  /// type is registered there (a programming error).
  template <class T>
  const T& Get(const std::string& key) const {
    return Typed<T>(key)->value;
  }
  template <class T>
  T& Mutable(const std::string& key) {
    return Typed<T>(key)->value;
  }

 private:
  struct Entry {
    std::string doc;
    std::unique_ptr<OptionBlock> block;
  };
  // Adds the default of every registered block not held yet (registration runs before main, an
  // options struct may be made before; so every access completes the set first).
  void EnsureRegistered() const;
  template <class T>
  TypedOptionBlock<T>* Typed(const std::string& key) const {
    EnsureRegistered();
    const auto it = blocks_.find(key);
    auto* typed = it == blocks_.end() ? nullptr : dynamic_cast<TypedOptionBlock<T>*>(it->second.block.get());
    if (typed == nullptr) throw std::logic_error("no planner option block '" + key + "' of the type asked for");
    return typed;
  }
  mutable std::map<std::string, Entry> blocks_;
};

/// The `planner:` block.
struct PlannerOptions {
  /// Which planner flies the mission: one of the registered names (`cavebench options` lists them).
  std::string name = "waypoints";
  /// A goal counts as reached within this distance (m).
  double goal_tolerance_m = 1.0;
  /// Upper bound on the time between two planning calls (s).
  double replan_period_s = 1.0;
  /// The planners' own blocks (planner.<key>), registered with their planners.
  OptionBlocks blocks;

  /// The option block registered under `key` (for example block<RefOptions>("ref")).
  template <class T>
  const T& block(const std::string& key) const {
    return blocks.Get<T>(key);
  }
  template <class T>
  T& mutable_block(const std::string& key) {
    return blocks.Mutable<T>(key);
  }

  template <class V>
  void Visit(V& v) {
    v("name", name, "exploration planner", Check::OneOf(RegisteredPlannerNames()));
    v("goal_tolerance_m", goal_tolerance_m, "goal reached within this distance (m)", Check::Positive());
    v("replan_period_s", replan_period_s, "longest time between planning calls (s)", Check::Positive());
    blocks.Visit(v);
  }

  /// The names of the registered planners, sorted.
  static std::vector<std::string> RegisteredPlannerNames();
};

}  // namespace cb::exploration
