#include <iostream>

#include "server/app/check_lot.h"
#include "server/app/options.h"
#include "server/app/serve.h"

int main(int argc, char** argv) {
  // Before any thread exists, so every thread inherits the mask and only
  // Serve's sigwait sees SIGINT/SIGTERM.
  valet::BlockStopSignals();
  const valet::ParsedCommandLine parsed = valet::ParseServerOptions(argc, argv);
  if (parsed.exit_code) return *parsed.exit_code;
  if (parsed.options.check_lot) return valet::CheckLot(parsed.options.lot, std::cout, std::cerr);
  return valet::Serve(parsed.options);
}
