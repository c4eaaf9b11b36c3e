#include "server/app/options.h"

#include <string>

#include <CLI/CLI.hpp>

namespace valet {

ParsedCommandLine ParseServerOptions(int argc, char** argv) {
  ParsedCommandLine parsed;
  std::string lot = std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml";
  CLI::App app{"valet-server: the Valet parking-lot reservation server"};
  app.add_option("--lot", lot, "lot file (TOML) naming the graph, roles and policy")->capture_default_str();
  app.add_flag("--check-lot", parsed.options.check_lot, "load and validate the lot, print its summary, exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CLI11 reports --help and bad flags by exception; exit() prints the
    // message and gives the exit code (0 for --help).
    parsed.exit_code = app.exit(e) == 0 ? 0 : 2;
  }
  parsed.options.lot = lot;
  return parsed;
}

}  // namespace valet
