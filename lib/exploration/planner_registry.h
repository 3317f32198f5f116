// The planner registry: every exploration planner registers itself under its name from its own
// source file, with the option block it reads (planner.<key>), a factory and, optionally, a check
// of its options. The mission builds the planner a scenario names through it, and the scenario
// schema takes the list of names and the option blocks from it, so adding a planner touches no
// other planner's file and no list elsewhere (docs/adding-a-planner.md).
//
//   const RegisterOptionBlock<MyOptions> kBlock("mine", "my planner's parameters");
//   const RegisterPlanner kMine({.name = "my-planner", .description = "...", .options_key = "mine",
//                                .make = [](const PlannerOptions& o, const PlannerContext& c) {
//                                  return std::make_unique<MyPlanner>(o.block<MyOptions>("mine"), c);
//                                }});
//
// Registration runs during static initialisation; the exploration library is linked whole
// (lib/exploration/CMakeLists.txt) so that no registration is dropped by the linker.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "exploration/planner.h"
#include "exploration/planner_options.h"

namespace cb::exploration {

struct PlannerInfo {
  std::string name;         // planner.name
  std::string description;  // one line, for `cavebench planners` and the docs
  std::string options_key;  // the planner.<key> block it reads ("": none of its own)
  std::function<std::unique_ptr<ExplorationPlanner>(const PlannerOptions&, const PlannerContext&)> make;
  /// Cross-field checks of its options at scenario load: throws InputError naming `file` and the
  /// key. May be empty.
  std::function<void(const PlannerOptions&, const std::string& file)> validate = nullptr;
};

struct OptionBlockInfo {
  std::string key;  // planner.<key>
  std::string doc;
  std::function<std::unique_ptr<OptionBlock>()> make_default;
};

class PlannerRegistry {
 public:
  static PlannerRegistry& Global();

  /// Adds a planner; a second planner of the same name is a programming error (std::logic_error).
  void Add(PlannerInfo info);
  /// Adds an option block; the same key twice is a programming error.
  void AddOptionBlock(OptionBlockInfo info);

  const PlannerInfo* Find(const std::string& name) const;
  std::vector<std::string> Names() const;  // sorted
  const std::vector<PlannerInfo>& planners() const { return planners_; }
  const std::vector<OptionBlockInfo>& option_blocks() const { return blocks_; }

 private:
  std::vector<PlannerInfo> planners_;
  std::vector<OptionBlockInfo> blocks_;
};

/// Registers a planner (a namespace-scope constant in the planner's .cc).
struct RegisterPlanner {
  explicit RegisterPlanner(PlannerInfo info) { PlannerRegistry::Global().Add(std::move(info)); }
};

/// Registers the option block planner.<key> of options type T (default-constructed defaults).
template <class T>
struct RegisterOptionBlock {
  RegisterOptionBlock(const char* key, const char* doc) {
    PlannerRegistry::Global().AddOptionBlock(
        {key, doc, [] { return std::unique_ptr<OptionBlock>(std::make_unique<TypedOptionBlock<T>>()); }});
  }
};

/// Builds the planner named in options.name. Throws InputError for a name nobody registered or
/// options the planner cannot use.
std::unique_ptr<ExplorationPlanner> MakePlanner(const PlannerOptions& options, const PlannerContext& context = {});

/// The registered planner's own checks of its options (PlannerInfo::validate), at scenario load.
void ValidatePlannerOptions(const PlannerOptions& options, const std::string& file);

}  // namespace cb::exploration
