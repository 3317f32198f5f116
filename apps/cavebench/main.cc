// cavebench: a headless, batch benchmark for autonomous MAV exploration in caves.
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
  app.set_version_flag("--version", std::string("cavebench 0.1.0"));

  cb::cli::RegisterRunCommand(app);
  cb::cli::RegisterWorldgenCommand(app);
  cb::cli::RegisterBenchLidarCommand(app);
  cb::cli::RegisterSweepCommand(app);
  cb::cli::RegisterRenderCommand(app);
  cb::cli::RegisterImportSdfCommand(app);
  cb::cli::RegisterWorldInfoCommand(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const cb::InputError& e) {
    std::cerr << "cavebench: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "cavebench: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
