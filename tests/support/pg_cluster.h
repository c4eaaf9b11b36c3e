// Test support: a real PostgreSQL cluster of the test's own — initdb into a
// temporary directory, the server listening only on a unix socket in that
// directory (no TCP port to collide with anything), trust authentication for
// the superuser `valet`, stopped and removed with the object. When the test
// runs as root (CI does) initdb and postgres run as `nobody`, since
// PostgreSQL refuses to run as root. The binaries come from
// /usr/lib/postgresql/<newest>/bin (Debian's postgresql package), or from
// $VALET_PG_BIN when set.
//
// One cluster per test binary: PgClusterEnvironment::Get starts it when a
// test first asks (a binary's SQLite-only tests never pay for it) and the
// environment stops it after the last test; tests take fresh databases from it.
#ifndef VALET_TESTS_SUPPORT_PG_CLUSTER_H_
#define VALET_TESTS_SUPPORT_PG_CLUSTER_H_

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "tests/support/temp_dir.h"

namespace valet::testing {

class PgCluster {
 public:
  // initdb and start; nullptr with `why` filled when either failed.
  static std::unique_ptr<PgCluster> Start(std::string* why);
  ~PgCluster();  // stops the server (immediate) and removes the directory
  PgCluster(const PgCluster&) = delete;
  PgCluster& operator=(const PgCluster&) = delete;

  // A new empty database; its libpq URI. Empty with `why` filled on failure.
  std::string CreateDatabase(std::string* why);
  // The URI of database `name` of this cluster.
  std::string Uri(const std::string& name) const;

  // pg_ctl stop -m fast / start / restart -m fast, each waiting until done.
  bool StopServer(std::string* why);
  bool StartServer(std::string* why);
  bool RestartServer(std::string* why);

  const std::string& bin_dir() const { return bin_; }
  std::string socket_dir() const { return dir_.File("sock"); }
  // postgres's own log (log_line_prefix with the pid), for failure messages.
  std::string ServerLog() const;

 private:
  PgCluster() = default;
  // Runs bin_/argv[0] with argv[1..] as the cluster's owner; its stdout and
  // stderr go to `why` when it fails.
  bool Run(const std::vector<std::string>& argv, std::string* why);

  TempDir dir_;
  std::string bin_;
  bool running_ = false;
  int next_db_ = 0;
  bool drop_privileges_ = false;
  unsigned uid_ = 0, gid_ = 0;
};

// The shared cluster of a test binary. Register once per binary:
//   static auto* const kPg = ::testing::AddGlobalTestEnvironment(new PgClusterEnvironment);
class PgClusterEnvironment : public ::testing::Environment {
 public:
  void TearDown() override;
  // The running cluster, started on the first call; nullptr with `why`
  // filled when it cannot start (then every later call says the same).
  static PgCluster* Get(std::string* why);
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_PG_CLUSTER_H_
