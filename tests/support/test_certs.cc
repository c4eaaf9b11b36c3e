#include "tests/support/test_certs.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <vector>

extern char** environ;

namespace valet::testing {
namespace {

class Openssl {
 public:
  explicit Openssl(std::string dir) : dir_(std::move(dir)), log_(dir_ + "/openssl.log") {}

  // openssl ARGS..., run in the PKI's directory, its output in openssl.log.
  bool Run(std::vector<std::string> args, std::string* why) {
    args.insert(args.begin(), "openssl");
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0600);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, STDIN_FILENO);
    pid_t pid = -1;
    const int rc = posix_spawnp(&pid, "openssl", &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) {
      *why = "cannot run openssl (apt-get install openssl; scripts/install-deps does)";
      return false;
    }
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
    std::ifstream in(log_);
    std::stringstream text;
    text << in.rdbuf();
    std::string line;
    for (const std::string& a : args) line += a + " ";
    *why = "failed: " + line + "\n" + text.str();
    return false;
  }

  std::string Path(const std::string& name) const { return dir_ + "/" + name; }

  bool Key(const std::string& name, std::string* why) {
    return Run({"genpkey", "-algorithm", "EC", "-pkeyopt", "ec_paramgen_curve:P-256", "-out",
                Path(name + ".key")},
               why);
  }

  bool Ca(const std::string& name, const std::string& cn, std::string* why) {
    return Key(name, why) &&
           Run({"req", "-x509", "-new", "-key", Path(name + ".key"), "-sha256", "-days", "2",
                "-subj", "/CN=" + cn, "-addext", "basicConstraints=critical,CA:TRUE", "-addext",
                "keyUsage=critical,keyCertSign,cRLSign", "-out", Path(name + ".pem")},
               why);
  }

  // A leaf certificate `name`.pem for /CN=`cn`, signed by `ca`, with the
  // extensions `ext` (one a line).
  bool Leaf(const std::string& name, const std::string& cn, const std::string& ca,
            const std::string& ext, std::string* why) {
    std::ofstream(Path(name + ".ext")) << ext;
    return Key(name, why) &&
           Run({"req", "-new", "-key", Path(name + ".key"), "-subj", "/CN=" + cn, "-out",
                Path(name + ".csr")},
               why) &&
           Run({"x509", "-req", "-in", Path(name + ".csr"), "-CA", Path(ca + ".pem"), "-CAkey",
                Path(ca + ".key"), "-set_serial", std::to_string(++serial_), "-days", "2",
                "-sha256", "-extfile", Path(name + ".ext"), "-out", Path(name + ".pem")},
               why);
  }

  CertPair Pair(const std::string& name) const {
    return {Path(name + ".pem"), Path(name + ".key")};
  }

 private:
  std::string dir_;
  std::string log_;
  int serial_ = 1;
};

constexpr const char* kServerExt =
    "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
    "extendedKeyUsage=serverAuth\nsubjectAltName=IP:127.0.0.1,DNS:localhost\n";
constexpr const char* kClientExt =
    "basicConstraints=CA:FALSE\nkeyUsage=critical,digitalSignature\n"
    "extendedKeyUsage=clientAuth\n";

}  // namespace

bool MakeTestCerts(const std::string& dir, TestCerts* out, std::string* why) {
  Openssl ssl(dir);
  if (!ssl.Ca("ca", "Valet test CA", why)) return false;
  if (!ssl.Leaf("server", "valet-server", "ca", kServerExt, why)) return false;
  for (const std::string cn : {"car-0", "car-1", "car-2", "operator"}) {
    if (!ssl.Leaf(cn, cn, "ca", kClientExt, why)) return false;
    out->clients[cn] = ssl.Pair(cn);
  }
  if (!ssl.Ca("rogue-ca", "Some other CA", why)) return false;
  if (!ssl.Leaf("rogue-car-1", "car-1", "rogue-ca", kClientExt, why)) return false;
  out->ca = ssl.Path("ca.pem");
  out->server = ssl.Pair("server");
  out->rogue_ca = ssl.Path("rogue-ca.pem");
  out->rogue_car1 = ssl.Pair("rogue-car-1");
  return true;
}

}  // namespace valet::testing
