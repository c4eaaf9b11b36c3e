#include "tests/support/pg_cluster.h"

#include <fcntl.h>
#include <grp.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>

#include "server/store/pg_conn.h"

namespace valet::testing {
namespace {

// The newest /usr/lib/postgresql/N/bin holding initdb, or $VALET_PG_BIN.
std::string FindBinDir() {
  if (const char* env = std::getenv("VALET_PG_BIN"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  int best = -1;
  std::string found;
  for (const auto& entry : std::filesystem::directory_iterator("/usr/lib/postgresql", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    const int version = std::stoi(name);
    if (version > best && std::filesystem::exists(entry.path() / "bin" / "initdb", ec)) {
      best = version;
      found = (entry.path() / "bin").string();
    }
  }
  return found;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

std::unique_ptr<PgCluster> PgCluster::Start(std::string* why) {
  std::unique_ptr<PgCluster> c(new PgCluster());
  c->bin_ = FindBinDir();
  if (c->bin_.empty()) {
    *why = "no PostgreSQL server binaries under /usr/lib/postgresql/*/bin (install Debian's "
           "postgresql package: scripts/install-deps) and VALET_PG_BIN is not set";
    return nullptr;
  }
  const auto& dir = c->dir_.path();
  std::filesystem::create_directory(dir / "sock");
  if (geteuid() == 0) {
    // PostgreSQL refuses to run as root: the cluster belongs to nobody.
    const passwd* pw = getpwnam("nobody");
    if (pw == nullptr) {
      *why = "running as root and there is no user 'nobody' to run PostgreSQL as";
      return nullptr;
    }
    c->drop_privileges_ = true;
    c->uid_ = pw->pw_uid;
    c->gid_ = pw->pw_gid;
    for (const auto& p : {dir, dir / "sock"}) {
      if (chown(p.c_str(), c->uid_, c->gid_) != 0) {
        *why = "cannot chown " + p.string() + " to nobody";
        return nullptr;
      }
    }
  }
  const std::string data = (dir / "data").string();
  if (!c->Run({"initdb", "-D", data, "-U", "valet", "--auth=trust", "-E", "UTF8",
               "--locale=C", "--no-sync", "--no-instructions"},
              why)) {
    return nullptr;
  }
  {
    // Only the unix socket in our directory: no TCP port to collide with
    // another test or a system PostgreSQL.
    std::ofstream conf(data + "/postgresql.conf", std::ios::app);
    conf << "\n# valet tests (tests/support/pg_cluster.cc)\n"
         << "listen_addresses = ''\n"
         << "unix_socket_directories = '" << (dir / "sock").string() << "'\n"
         << "port = 5432\n"
         << "max_connections = 200\n"
         << "shared_buffers = 32MB\n"
         << "log_line_prefix = '%m [%p] '\n";
  }
  if (!c->StartServer(why)) return nullptr;
  return c;
}

PgCluster::~PgCluster() {
  if (running_) {
    std::string ignored;
    (void)Run({"pg_ctl", "-D", dir_.File("data"), "-m", "immediate", "-w", "stop"}, &ignored);
  }
}

bool PgCluster::Run(const std::vector<std::string>& argv, std::string* why) {
  const std::string out_file = dir_.File("command.out");
  std::vector<std::string> args = argv;
  args[0] = bin_ + "/" + argv[0];
  std::vector<char*> ptrs;
  for (std::string& a : args) ptrs.push_back(a.data());
  ptrs.push_back(nullptr);
  const std::string cwd = dir_.path().string();
  const pid_t pid = fork();
  if (pid < 0) {
    *why = "fork failed";
    return false;
  }
  if (pid == 0) {
    // Only async-signal-safe calls until exec.
    const int fd = open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    const int null_in = open("/dev/null", O_RDONLY);
    if (null_in >= 0) dup2(null_in, 0);
    if (drop_privileges_) {
      if (fd >= 0) (void)fchown(fd, uid_, gid_);
      if (setgroups(0, nullptr) != 0 || setgid(gid_) != 0 || setuid(uid_) != 0) _exit(126);
    }
    if (chdir(cwd.c_str()) != 0) _exit(126);
    execv(ptrs[0], ptrs.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  *why = argv[0] + " failed (status " + std::to_string(status) + "): " + ReadFile(out_file);
  return false;
}

bool PgCluster::StartServer(std::string* why) {
  if (!Run({"pg_ctl", "-D", dir_.File("data"), "-l", dir_.File("server.log"), "-w", "-t", "60",
            "start"},
           why)) {
    *why += "\nserver log:\n" + ServerLog();
    return false;
  }
  running_ = true;
  return true;
}

bool PgCluster::StopServer(std::string* why) {
  if (!Run({"pg_ctl", "-D", dir_.File("data"), "-m", "fast", "-w", "-t", "60", "stop"}, why)) {
    return false;
  }
  running_ = false;
  return true;
}

bool PgCluster::RestartServer(std::string* why) {
  const bool ok = Run({"pg_ctl", "-D", dir_.File("data"), "-l", dir_.File("server.log"), "-m",
                       "fast", "-w", "-t", "60", "restart"},
                      why);
  running_ = ok;
  return ok;
}

std::string PgCluster::ServerLog() const { return ReadFile(dir_.File("server.log")); }

std::string PgCluster::Uri(const std::string& name) const {
  return "postgresql:///" + name + "?host=" + socket_dir() + "&port=5432&user=valet";
}

std::string PgCluster::CreateDatabase(std::string* why) {
  auto admin = pg::Connection::Open(Uri("postgres"));
  if (!admin.ok()) {
    *why = admin.status().ToString();
    return "";
  }
  // A database name is an identifier, which cannot be a bound parameter;
  // this one is ours ("valet_test_N").
  const std::string name = "valet_test_" + std::to_string(++next_db_);
  Status made = admin->Exec("CREATE DATABASE " + name);
  if (!made.ok()) {
    *why = made.ToString();
    return "";
  }
  return Uri(name);
}

namespace {
struct Shared {
  std::mutex mu;
  bool tried = false;
  std::string why;
  std::unique_ptr<PgCluster> cluster;
};
Shared& TheShared() {
  static Shared shared;
  return shared;
}
}  // namespace

PgCluster* PgClusterEnvironment::Get(std::string* why) {
  Shared& s = TheShared();
  std::lock_guard lock(s.mu);
  if (!s.tried) {
    s.tried = true;
    s.cluster = PgCluster::Start(&s.why);
    if (s.cluster == nullptr) s.why = "cannot start the test's PostgreSQL cluster: " + s.why;
  }
  if (s.cluster == nullptr) *why = s.why;
  return s.cluster.get();
}

void PgClusterEnvironment::TearDown() {
  Shared& s = TheShared();
  std::lock_guard lock(s.mu);
  s.cluster.reset();
}

}  // namespace valet::testing
