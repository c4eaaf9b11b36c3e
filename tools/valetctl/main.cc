// valetctl: the operator's command line for valet-server (see
// docs/valetctl.md). Everything happens in RunValetctl; main only binds it
// to the process's streams.
#include <iostream>

#include "tools/valetctl/app.h"

int main(int argc, char** argv) {
  return valet::ctl::RunValetctl(argc, argv, std::cout, std::cerr);
}
