// Subcommands of the cavebench CLI. Each lives in its own cmd_*.cc and registers itself on the
// top-level CLI11 app; the callback it installs does the work and returns through
// CLI::RuntimeError with the exit code. InputErrors propagate to main(), which prints them.
#pragma once

#include <CLI/CLI.hpp>

namespace cb::cli {

void RegisterRunCommand(CLI::App& app);
void RegisterWorldgenCommand(CLI::App& app);
void RegisterBenchLidarCommand(CLI::App& app);
void RegisterSweepCommand(CLI::App& app);  // sweep, run-cell, collect, table
void RegisterRenderCommand(CLI::App& app);
void RegisterImportSdfCommand(CLI::App& app);
void RegisterWorldInfoCommand(CLI::App& app);

}  // namespace cb::cli
