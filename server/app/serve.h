// valet-server's serving mode: load the lot, start the gRPC server, print
// where it listens, and drain on SIGINT/SIGTERM or once the lot's ordered
// shutdown (Admin.Shutdown, an obstruction timeout) is complete.
#ifndef VALET_SERVER_APP_SERVE_H_
#define VALET_SERVER_APP_SERVE_H_

#include "server/app/options.h"

namespace valet {

// REQUIRES: SIGINT and SIGTERM are blocked in every thread (BlockStopSignals
// before any thread starts), so Serve can sigwait for them.
// Returns the process exit code: 0 after a clean drain, 1 when the lot,
// the database, the address, a PEM file or the operator token file is
// unusable (the reason is on stderr).
int Serve(const ServerOptions& options);

// Blocks SIGINT, SIGTERM and SIGUSR1 (the server's own "lot stopped") in the
// calling thread; threads started later inherit it.
void BlockStopSignals();

}  // namespace valet

#endif  // VALET_SERVER_APP_SERVE_H_
