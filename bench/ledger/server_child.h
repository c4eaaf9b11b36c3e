// valet-server as a child process, listening on an ephemeral loopback port
// with its own database: the ledger exactly as cars reach it in production.
#ifndef VALET_BENCH_LEDGER_SERVER_CHILD_H_
#define VALET_BENCH_LEDGER_SERVER_CHILD_H_

#include <sys/types.h>

#include <string>

namespace valet::bench {

class ServerChild {
 public:
  // Spawns `binary` on `lot_file` and `db`, its stderr appended to `log`, and
  // waits for its "valet-server listening on HOST:PORT" line.
  // Throws std::runtime_error (with the log's tail) when it does not come up.
  ServerChild(const std::string& binary, const std::string& lot_file, const std::string& db,
              const std::string& log);
  ~ServerChild();  // SIGTERM, then SIGKILL if it has not exited within 10 s
  ServerChild(const ServerChild&) = delete;
  ServerChild& operator=(const ServerChild&) = delete;

  const std::string& address() const { return address_; }

 private:
  void Stop();

  pid_t pid_ = -1;
  int stdout_fd_ = -1;
  std::string address_;
  std::string log_;
};

}  // namespace valet::bench

#endif  // VALET_BENCH_LEDGER_SERVER_CHILD_H_
