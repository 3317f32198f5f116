// cavebench: a headless, batch benchmark for autonomous MAV exploration in caves.
#include <filesystem>
#include <iostream>

#include "apps/cavebench/commands.h"
#include "core/error.h"

int main(int argc, char** argv) {
  CLI::App app{
      "cavebench: headless benchmark for autonomous MAV exploration planners in caves.\n"
      "Run `cavebench <command> --help` for the options of a command."};
  app.require_subcommand(1);
  // Every option's default shows in --help (subcommands inherit this).
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", std::string("cavebench ") + CAVEBENCH_VERSION);  // project(VERSION)

  cb::cli::RegisterRunCommand(app);
  cb::cli::RegisterWorldgenCommand(app);
  cb::cli::RegisterBenchLidarCommand(app);
  cb::cli::RegisterSweepCommand(app);
  cb::cli::RegisterRenderCommand(app);
  cb::cli::RegisterImportSdfCommand(app);
  cb::cli::RegisterWorldInfoCommand(app);

  app.footer(
      "Exit codes: 0 done; 1 a sweep or run-cell finished but cells failed; 2 bad input (command line,\n"
      "file, key, value, output folder); 3 internal error (a bug: please report it); 130 interrupted\n"
      "(SIGINT, SIGTERM, SIGHUP; partial results written). A single run's end status (collision, stuck,\n"
      "time limit) is in its summary.json, not in the exit code.");

  // A first argument that is not an option names a command: say so when it names none (CLI11
  // would report "A subcommand is required").
  std::string names;
  bool known = false;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    names += (names.empty() ? "" : ", ") + sub->get_name();
    if (argc > 1 && sub->check_name(argv[1])) known = true;
  }
  if (argc > 1 && argv[1][0] != '-' && !known) {
    std::cerr << "cavebench: error: unknown command '" << argv[1] << "' (commands: " << names << ")\n";
    return 2;
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version exit 0, a command's own code (CLI::RuntimeError) passes through, and
    // every command-line error is bad input: 2, whatever CLI11's own code (105-114) is.
    const int code = app.exit(e);
    if (e.get_name() == "RuntimeError" || code == 0) return code;
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the file system refused (not a directory, permission, loop, name too long): bad input.
    std::cerr << "cavebench: error: " << (e.path1().empty() ? std::string() : e.path1().string() + ": ")
              << e.code().message() << "\n";
    return 2;
  } catch (const cb::InputError& e) {
    std::cerr << "cavebench: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "cavebench: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
