// A real valet-server on an ephemeral port with a temp database, an Admin
// stub, and helpers to make cars and to check the audit log once the server
// has stopped.
#ifndef VALET_TESTS_SERVER_RPC_RPC_FIXTURE_H_
#define VALET_TESTS_SERVER_RPC_RPC_FIXTURE_H_

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>

#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "server/audit/audit_replay.h"
#include "server/store/sqlite_store.h"
#include "tests/server/rpc/car_client.h"
#include "tests/server/rpc/server_process.h"
#include "tests/support/temp_dir.h"
#include "valet/v1/admin.grpc.pb.h"

namespace valet::testing {

inline std::string BundledLot(const std::string& name) {
  return std::string(VALET_SOURCE_DIR) + "/lots/" + name + ".toml";
}

class RpcTest : public ::testing::Test {
 protected:
  // Starts the server on `lot` (path of a lot file); the database is kept
  // across restarts of the same test.
  void StartServer(const std::string& lot = BundledLot("seed-16"),
                   std::vector<std::string> extra = {}) {
    extra.insert(extra.begin(), manager_flags_.begin(), manager_flags_.end());
    server_ = std::make_unique<ServerProcess>(
        ServerProcess::Options{lot, db(), dir_.File("server.log"), std::move(extra)});
    ASSERT_TRUE(server_->Start()) << server_->why();
    channel_ = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
    admin_ = v1::Admin::NewStub(channel_);
  }

  // A copy of bundled lot `name` with policy.pipelining set to `on` (rules.h
  // F1-F5; the default is on): for tests of one rule set whatever the
  // default, e.g. R2's whole-path waits.
  std::string LotWithPipelining(const std::string& name, bool on) {
    const std::string path = dir_.File(name + (on ? "-pipelined" : "-whole-path") + ".toml");
    std::ifstream in(BundledLot(name));
    std::ofstream out(path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("graph", 0) == 0) {
        line = "graph = \"" + std::string(VALET_SOURCE_DIR) + "/lots/" + name + ".graph\"";
      }
      if (line.rfind("pipelining", 0) == 0) continue;
      out << line << "\n";
      if (line == "[policy]") out << "pipelining = " << (on ? "true" : "false") << "\n";
    }
    return path;
  }

  // The server exits by itself (ordered shutdown); it must exit 0 within `within`.
  void AwaitServerExit(std::chrono::milliseconds within = std::chrono::seconds(20)) {
    ASSERT_TRUE(server_);
    const auto code = server_->AwaitExit(within);
    ASSERT_TRUE(code.has_value()) << "valet-server did not exit within " << within.count()
                                  << " ms\n" << server_->Log();
    EXPECT_EQ(*code, 0) << server_->Log();
    server_.reset();
  }

  // SIGTERM; the server must exit 0 within `within`.
  void StopServer(std::chrono::milliseconds within = std::chrono::seconds(20)) {
    if (!server_) return;
    const auto code = server_->Stop(SIGTERM, within);
    ASSERT_TRUE(code.has_value()) << "valet-server did not exit within " << within.count()
                                  << " ms of SIGTERM\n" << server_->Log();
    EXPECT_EQ(*code, 0) << server_->Log();
    server_.reset();
  }

  void TearDown() override {
    StopServer();
    if (!HasFatalFailure()) ExpectAuditConsistent();
    if (HasFailure()) {
      std::ifstream log(dir_.File("server.log"));
      std::cerr << "---- server log\n" << log.rdbuf();
    }
  }

  // Hash chain, replay from empty (no vertex ever held twice) and the holds
  // table must agree: read from the database the server wrote.
  void ExpectAuditConsistent() {
    auto source = SqliteAuditSource::Open(db());
    ASSERT_TRUE(source.ok()) << source.status().ToString();
    auto verdict = VerifyAudit(**source);
    ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
    EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
    for (const auto& v : verdict->violations) ADD_FAILURE() << "seq " << v.seq << ": " << v.what;
    for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << d;
  }

  std::unique_ptr<CarClient> Car(const std::string& id, std::int32_t vertex) {
    auto car = std::make_unique<CarClient>(channel_, id);
    grpc::Status s = car->Open(vertex);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    return car;
  }

  std::map<std::int32_t, v1::VertexInfo> Vertices() {
    grpc::ClientContext ctx;
    v1::ListVerticesReply reply;
    EXPECT_TRUE(admin_->ListVertices(&ctx, {}, &reply).ok());
    std::map<std::int32_t, v1::VertexInfo> out;
    for (const auto& v : reply.vertices()) out[v.vertex_id()] = v;
    return out;
  }

  std::map<std::string, v1::CarInfo> Cars() {
    grpc::ClientContext ctx;
    v1::ListCarsReply reply;
    EXPECT_TRUE(admin_->ListCars(&ctx, {}, &reply).ok());
    std::map<std::string, v1::CarInfo> out;
    for (const auto& c : reply.cars()) out[c.car_id()] = c;
    return out;
  }

  // Audit rows of `kind` read from the database (the server may have exited).
  std::vector<AuditRecord> AuditInDb(const std::string& kind) {
    std::vector<AuditRecord> rows;
    auto source = SqliteAuditSource::Open(db());
    EXPECT_TRUE(source.ok()) << source.status().ToString();
    if (!source.ok()) return rows;
    AuditQuery q;
    q.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
    Status read = (*source)->ReadAudit(q, [&](const AuditRecord& r) {
      rows.push_back(r);
      return true;
    });
    EXPECT_TRUE(read.ok()) << read.ToString();
    return rows;
  }

  // Audit rows matching `query`, oldest first.
  std::vector<v1::AuditEvent> Audit(const v1::QueryAuditRequest& query = {}) {
    grpc::ClientContext ctx;
    auto reader = admin_->QueryAudit(&ctx, query);
    std::vector<v1::AuditEvent> rows;
    v1::AuditEvent e;
    while (reader->Read(&e)) rows.push_back(e);
    grpc::Status s = reader->Finish();
    EXPECT_TRUE(s.ok()) << s.error_message();
    return rows;
  }

  // Waits (up to `timeout`) until `done()`; the server answers within
  // milliseconds, the timeout only bounds a broken run.
  template <typename F>
  bool Eventually(F&& done, std::chrono::milliseconds timeout = std::chrono::seconds(15)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return done();
  }

  // A lot file beside the database: seed-16's graph and roles with other
  // policy numbers (e.g. a short heartbeat timeout).
  std::string SeedLotWith(const std::string& policy_lines) {
    const std::string path = dir_.File("lot.toml");
    std::ofstream out(path);
    out << "name = \"seed-16\"\ngraph = \"" << VALET_SOURCE_DIR << "/lots/seed-16.graph\"\n"
        << "[roles]\ndropoff = [1]\npickup = [4]\ncharging = [13, 16]\n"
        << "parking = [2, 3, 5, 8, 9, 12, 14, 15]\n[policy]\n" << policy_lines << "\n";
    return path;
  }

  std::string db() const { return dir_.File("valet.db"); }

  // Most tests drive the ledger by hand, car by car: the parking manager
  // must not send a car that enters at drop-off anywhere by itself (the
  // server's default, said explicitly). The manager's tests use auto.
  std::vector<std::string> manager_flags_ = {"--dropoff", "operator"};

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::Admin::Stub> admin_;
};

// An expected failure: code and a message that contains `text`.
#define EXPECT_RPC_ERROR(status, code_, text)                                  \
  do {                                                                         \
    const ::grpc::Status s_ = (status);                                        \
    EXPECT_EQ(s_.error_code(), ::grpc::StatusCode::code_) << s_.error_message(); \
    EXPECT_NE(s_.error_message().find(text), std::string::npos)                \
        << "message: " << s_.error_message();                                  \
  } while (0)

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_RPC_FIXTURE_H_
