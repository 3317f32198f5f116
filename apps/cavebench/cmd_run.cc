#include "apps/cavebench/commands.h"

namespace cb::cli {

void RegisterRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("run", "Run one mission of a scenario (in progress)");
  cmd->callback([] { throw CLI::RuntimeError("run: not built yet", 1); });
}

}  // namespace cb::cli
