#include <iostream>

#include "server/app/check_lot.h"
#include "server/app/options.h"

int main(int argc, char** argv) {
  const valet::ParsedCommandLine parsed = valet::ParseServerOptions(argc, argv);
  if (parsed.exit_code) return *parsed.exit_code;
  if (parsed.options.check_lot) return valet::CheckLot(parsed.options.lot, std::cout, std::cerr);
  std::cerr << "valet-server: serving is not built yet; use --check-lot\n";
  return 2;
}
