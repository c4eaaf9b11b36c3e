// valet-server's command line. Kept apart from main.cc so serving flags can be
// added here without touching the entry point.
#ifndef VALET_SERVER_APP_OPTIONS_H_
#define VALET_SERVER_APP_OPTIONS_H_

#include <filesystem>
#include <optional>

namespace valet {

struct ServerOptions {
  std::filesystem::path lot;  // defaults to the bundled seed-16 lot
  bool check_lot = false;     // validate the lot, print its summary, exit
};

struct ParsedCommandLine {
  ServerOptions options;
  // Set when parsing already decided the run (--help → 0, a bad flag → 2);
  // CLI11 has printed what the user needs.
  std::optional<int> exit_code;
};

ParsedCommandLine ParseServerOptions(int argc, char** argv);

}  // namespace valet

#endif  // VALET_SERVER_APP_OPTIONS_H_
