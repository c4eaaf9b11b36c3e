// Bad input over every request message of valet.v1.Fleet and valet.v1.Admin
// (issue 9), as a table: each row names the RPC, the field, the bad value,
// the call, and the documented status code and message (fleet.proto's and
// admin.proto's comments, docs/operating.md's status-code table). Around
// every row the server's database is dumped whole through a separate
// read-only connection and compared: a refusal changes nothing.
//
// What "nothing" means follows docs/design.md invariant 6 (every change of state
// is audited, "deny" included): a fail-fast ReservePath that conflicts is a
// decision of the ledger and appends exactly its "request" and "deny" rows;
// those rows are asserted one by one (kind, car, detail). Every other
// refusal appends nothing. No column is excluded from the comparison: the
// schema has no volatile column (a car's last report lives in memory, not in
// the database), and audit rows are compared whole, at_ms included, since a
// row written before the call must not change after it.
//
// One server plays the whole table on seed-16. The scene it is played in:
//   car-a stands on 1 (drop-off) with grant 1,6,5 (6 and 5 reserved);
//   car-b stands on 2 (parking), idle;
//   car-c stood on 9 and was lost (9 quarantined), its session fenced;
//   car-d stands on 11, idle (a car that is not driving away: never followed);
//   15 is blocked by an operator; 14 is free.
// seed-16 edges: 1-6 2-6 5-6 6-7 6-10 3-7 4-7 7-8 7-10 9-10 10-11 10-13
// 10-14 11-12 11-15 11-16; 6 7 10 11 are intersections (no role).
#include <cmath>
#include <functional>
#include <limits>

#include "tests/server/rpc/rpc_fixture.h"
#include "tests/support/db_dump.h"

namespace valet::testing {
namespace {

using grpc::StatusCode;

// An audit row a refusal appends by design (only ReservePath's deny does).
struct AuditRow {
  std::string kind;
  std::string car;
  std::string detail;
  std::string path = {};  // the path column as stored ("1,6,10"); empty: NULL
};

struct Case {
  std::string rpc;    // "Fleet.ReservePath"
  std::string field;  // "path"
  std::string bad;    // what is wrong with it
  std::function<grpc::Status()> call;
  StatusCode code;
  std::string message;               // a substring of the error message
  std::vector<AuditRow> appended{};  // audit rows the refusal writes, in order
};

std::string Huge(char c = 'x') { return std::string(64 * 1024, c); }           // 64 KiB
std::string OverLimit(char c = 'x') { return std::string(2 * 1024 * 1024, c); } // > 1 MiB
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// What a server message says of a 64 KiB value: its head and its length.
std::string HugeNamed(char c = 'x') {
  return "'" + std::string(64, c) + "...' (65536 characters)";
}

class BadInputTest : public RpcTest {
 protected:
  void SetUp() override {
    // Cars in this test send nothing for long stretches while rows run: a
    // long heartbeat timeout keeps the watchdog from marking them lost
    // (which would change the database under a row).
    StartServer(SeedLotWith("heartbeat_timeout_s = 600"));
    fleet_ = v1::Fleet::NewStub(channel_);
  }

  void TearDown() override {
    // Closed before the server stops: its drain would otherwise wait its
    // whole timeout for these open Drive streams.
    a_.reset();
    b_.reset();
    RpcTest::TearDown();
  }

  // The scene above; every row must leave it as it found it.
  void SetScene() {
    a_ = Car("car-a", 1);
    b_ = Car("car-b", 2);
    auto c = Car("car-c", 9);
    d_ = Car("car-d", 11);
    ASSERT_TRUE(a_ && b_ && c && d_);
    v1::ReservePathReply r;
    ASSERT_TRUE(a_->ReservePath({1, 6, 5}, false, &r).ok());
    grant_a_ = r.grant().grant_id();
    c_session_ = c->session();
    c->Cut();
    ASSERT_TRUE(Eventually([&] { return Cars()["car-c"].state() == v1::CAR_LOST; }));
    v1::BlockVertexRequest block;
    block.set_vertex_id(15);
    block.set_reason("scene");
    v1::BlockVertexReply ignored;
    ASSERT_TRUE(Admin(&v1::Admin::Stub::BlockVertex, block, &ignored).ok());
    Barrier();
  }

  // Every car report posted to the parking manager before this call has
  // been handled once it returns: DropOff runs on the manager's thread, in
  // order, and an unknown car is refused there without a change (during an
  // ordered shutdown the manager refuses it for that, just as well).
  void Barrier() {
    v1::DropOffRequest r;
    r.set_car_id("no-such-car");
    v1::DropOffReply ignored;
    const grpc::Status s = Admin(&v1::Admin::Stub::DropOff, r, &ignored);
    const bool by_manager =
        s.error_code() == StatusCode::NOT_FOUND ||
        (s.error_code() == StatusCode::FAILED_PRECONDITION &&
         s.error_message().find("no new missions") != std::string::npos);
    ASSERT_TRUE(by_manager) << s.error_code() << ": " << s.error_message();
  }

  template <typename Req, typename Rep>
  grpc::Status Admin(grpc::Status (v1::Admin::Stub::*call)(grpc::ClientContext*, const Req&, Rep*),
                     const Req& req, Rep* rep) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    return ((*admin_).*call)(&ctx, req, rep);
  }
  template <typename Req, typename Rep>
  grpc::Status Fleet(grpc::Status (v1::Fleet::Stub::*call)(grpc::ClientContext*, const Req&, Rep*),
                     const Req& req) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    Rep rep;
    return ((*fleet_).*call)(&ctx, req, &rep);
  }
  // A server stream's final status (the stream must end by itself: a
  // refused request does at once).
  template <typename Req, typename Ev>
  grpc::Status Stream(std::unique_ptr<grpc::ClientReader<Ev>> (v1::Admin::Stub::*call)(
                          grpc::ClientContext*, const Req&),
                      const Req& req) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    auto reader = ((*admin_).*call)(&ctx, req);
    Ev e;
    while (reader->Read(&e)) {
    }
    return reader->Finish();
  }

  // Fleet requests with car-b's session unless the row says otherwise.
  v1::ReservePathRequest ReserveB() {
    v1::ReservePathRequest r;
    r.set_session_id(b_->session());
    r.set_epoch(b_->epoch());
    return r;
  }
  v1::ReservePathRequest ReservePathB(const std::vector<std::int32_t>& path) {
    v1::ReservePathRequest r = ReserveB();
    r.mutable_path();  // set, even when empty
    for (std::int32_t v : path) r.mutable_path()->add_vertex_ids(v);
    return r;
  }
  template <typename Req>
  Req As(const CarClient& car, std::int32_t vertex) {
    Req r;
    r.set_session_id(car.session());
    r.set_epoch(car.epoch());
    r.set_vertex_id(vertex);
    return r;
  }
  template <typename Req>
  Req With(const std::string& session, std::int64_t epoch, std::int32_t vertex) {
    Req r;
    r.set_session_id(session);
    r.set_epoch(epoch);
    r.set_vertex_id(vertex);
    return r;
  }

  // Sends `report` on `car`'s stream and waits for the server's
  // ReportRejected, returned as a status (OK if none came: accepted).
  grpc::Status Rejected(CarClient& car, const v1::CarReport& report, const std::string& name) {
    if (!car.Report(report)) return {StatusCode::INTERNAL, "the stream is closed"};
    auto cmd = car.Await([](const v1::ServerCommand& c) { return c.has_rejected(); }, 10s);
    if (!cmd) return grpc::Status::OK;
    if (cmd->rejected().report() != name) {
      return {StatusCode::UNKNOWN, "rejected report is '" + cmd->rejected().report() +
                                       "', expected '" + name + "': " + cmd->rejected().message()};
    }
    return {static_cast<StatusCode>(cmd->rejected().code()), cmd->rejected().message()};
  }
  // A fresh Drive stream's first message is `first`; its final status.
  grpc::Status OpenWith(const v1::CarReport& first) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    auto stream = fleet_->Drive(&ctx);
    stream->Write(first);
    v1::ServerCommand cmd;
    if (stream->Read(&cmd)) {
      // Welcomed: the bad hello was accepted. End the stream; the row fails.
      ctx.TryCancel();
      while (stream->Read(&cmd)) {
      }
      stream->Finish();
      return grpc::Status::OK;
    }
    return stream->Finish();
  }
  v1::CarReport Hello(const std::string& car, std::int32_t vertex, double battery = 0.5,
                      std::int32_t robot = 3) {
    v1::CarReport r;
    r.mutable_hello()->set_car_id(car);
    r.mutable_hello()->set_vertex_id(vertex);
    r.mutable_hello()->set_battery(battery);
    r.mutable_hello()->set_robot_id(robot);
    return r;
  }

  // Opens the 64 WatchEvents streams the server allows, then a 65th: its status.
  grpc::Status SixtyFifthWatcher() {
    struct Watcher {
      grpc::ClientContext ctx;
      std::unique_ptr<grpc::ClientReader<v1::Event>> reader;
    };
    std::vector<std::unique_ptr<Watcher>> open;
    for (int i = 0; i < 64; ++i) {
      auto w = std::make_unique<Watcher>();
      w->reader = admin_->WatchEvents(&w->ctx, v1::WatchEventsRequest{});
      w->reader->WaitForInitialMetadata();  // sent once subscribed
      open.push_back(std::move(w));
    }
    const grpc::Status s = Stream(&v1::Admin::Stub::WatchEvents, v1::WatchEventsRequest{});
    for (auto& w : open) {
      w->ctx.TryCancel();
      v1::Event e;
      while (w->reader->Read(&e)) {
      }
      w->reader->Finish();
    }
    return s;
  }

  DbDump Dump() {
    std::string error;
    auto dump = DumpDatabase(db(), &error);
    EXPECT_TRUE(dump.has_value()) << error;
    return dump.value_or(DbDump{});
  }

  // Every table identical; the audit table the same rows plus exactly `appended`.
  void ExpectOnly(const DbDump& before, const DbDump& after, const std::vector<AuditRow>& appended) {
    EXPECT_EQ(DiffDumps(before, after, {"audit"}), "");
    const DbTable& b = before.tables.at("audit");
    const DbTable& a = after.tables.at("audit");
    ASSERT_EQ(a.rows.size(), b.rows.size() + appended.size()) << DiffDumps(before, after);
    for (std::size_t i = 0; i < b.rows.size(); ++i) {
      ASSERT_EQ(a.rows[i], b.rows[i]) << "audit row " << i << " changed";
    }
    const int kind = a.Column("kind"), car = a.Column("car_id"), detail = a.Column("detail"),
              path = a.Column("path");
    for (std::size_t i = 0; i < appended.size(); ++i) {
      const auto& row = a.rows[b.rows.size() + i];
      EXPECT_EQ(TextOf(row[kind]), appended[i].kind) << "appended row " << i;
      EXPECT_EQ(TextOf(row[car]), appended[i].car) << "appended row " << i;
      EXPECT_EQ(TextOf(row[detail]), appended[i].detail) << "appended row " << i;
      EXPECT_EQ(TextOf(row[path]), appended[i].path) << "appended row " << i;
    }
  }

  void Play(const std::vector<Case>& cases) {
    for (const Case& c : cases) {
      SCOPED_TRACE(c.rpc + " " + c.field + ": " + c.bad);
      const DbDump before = Dump();
      const grpc::Status s = c.call();
      EXPECT_EQ(s.error_code(), c.code) << s.error_message();
      EXPECT_NE(s.error_message().find(c.message), std::string::npos)
          << "message: " << s.error_message().substr(0, 300) << "\nexpected: " << c.message;
      // A refusal that says too much is as bad as one that says too little.
      EXPECT_LE(s.error_message().size(), 1000u);
      ExpectOnly(before, Dump(), c.appended);
      ++played_;
    }
  }

  std::vector<Case> FleetUnaryCases();
  std::vector<Case> DriveCases();
  std::vector<Case> AdminCases();

  std::unique_ptr<v1::Fleet::Stub> fleet_;
  std::unique_ptr<CarClient> a_, b_, d_;
  std::string c_session_;
  std::int64_t grant_a_ = 0;
  int played_ = 0;
};

std::vector<Case> BadInputTest::FleetUnaryCases() {
  using RP = v1::ReservePathRequest;
  using RV = v1::ReleaseVertexRequest;
  using RA = v1::ReportArrivalRequest;
  const auto reserve = [this](RP r) { return [this, r] { return Fleet(&v1::Fleet::Stub::ReservePath, r); }; };
  const auto release = [this](RV r) { return [this, r] { return Fleet(&v1::Fleet::Stub::ReleaseVertex, r); }; };
  const auto arrive = [this](RA r) { return [this, r] { return Fleet(&v1::Fleet::Stub::ReportArrival, r); }; };
  const std::string b = b_->session();
  const std::int64_t be = b_->epoch();
  auto target = [&](std::int32_t t) {
    RP r = ReserveB();
    r.set_target_vertex_id(t);
    return r;
  };
  auto session = [&](const std::string& s, std::int64_t e) {
    RP r = target(14);
    r.set_session_id(s);
    r.set_epoch(e);
    return r;
  };
  std::vector<std::int32_t> long_path(100000);
  for (std::size_t i = 0; i < long_path.size(); ++i) long_path[i] = i % 2 == 0 ? 2 : 6;
  RP over_limit = ReservePathB({});
  for (int i = 0; i < 400000; ++i) over_limit.mutable_path()->add_vertex_ids(1000000);
  RP unset = ReserveB();  // neither target nor path

  const std::string S = "Fleet.ReservePath", L = "Fleet.ReleaseVertex", A = "Fleet.ReportArrival";
  return {
      // ---- ReservePath
      {S, "session_id", "empty", reserve(session("", be)), StatusCode::INVALID_ARGUMENT,
       "session_id is empty; open Fleet.Drive"},
      {S, "session_id", "unknown", reserve(session("0123abcd", be)), StatusCode::ABORTED,
       "unknown session '0123abcd'"},
      {S, "session_id", "64 KiB", reserve(session(Huge('s'), be)), StatusCode::ABORTED,
       "unknown session " + HugeNamed('s')},
      {S, "session_id", "a lost car's session", reserve(session(c_session_, 1)),
       StatusCode::ABORTED, "of car-c was lost"},
      {S, "epoch", "zero", reserve(session(b, 0)), StatusCode::ABORTED,
       "stale epoch 0 for car-b (current 1)"},
      {S, "epoch", "negative", reserve(session(b, -1)), StatusCode::ABORTED, "stale epoch -1"},
      {S, "epoch", "newer than the car's", reserve(session(b, be + 1)), StatusCode::ABORTED,
       "stale epoch 2"},
      {S, "epoch", "int64 max", reserve(session(b, std::numeric_limits<std::int64_t>::max())),
       StatusCode::ABORTED, "use the epoch of the latest welcome"},
      {S, "destination", "neither target nor path", reserve(unset), StatusCode::INVALID_ARGUMENT,
       "set target_vertex_id (the server plans) or path (explicit)"},
      {S, "target_vertex_id", "not in the lot", reserve(target(99)), StatusCode::INVALID_ARGUMENT,
       "unknown target vertex 99 in lot 'seed-16'"},
      {S, "target_vertex_id", "zero", reserve(target(0)), StatusCode::INVALID_ARGUMENT,
       "unknown target vertex 0"},
      {S, "target_vertex_id", "negative", reserve(target(-1)), StatusCode::INVALID_ARGUMENT,
       "unknown target vertex -1"},
      {S, "target_vertex_id", "int32 max",
       reserve(target(std::numeric_limits<std::int32_t>::max())), StatusCode::INVALID_ARGUMENT,
       "unknown target vertex 2147483647"},
      {S, "target_vertex_id", "an intersection", reserve(target(10)), StatusCode::INVALID_ARGUMENT,
       "intersection"},
      {S, "target_vertex_id", "where the car stands", reserve(target(2)),
       StatusCode::FAILED_PRECONDITION, "car-b already stands on target 2; choose another target"},
      {S, "path", "empty", reserve(ReservePathB({})), StatusCode::INVALID_ARGUMENT,
       "a path needs at least 2 vertices (where the car stands, then the target); got 0"},
      {S, "path", "one vertex", reserve(ReservePathB({2})), StatusCode::INVALID_ARGUMENT,
       "a path needs at least 2 vertices"},
      {S, "path", "a vertex not in the lot", reserve(ReservePathB({2, 6, 99})),
       StatusCode::INVALID_ARGUMENT, "unknown vertex 99 in lot 'seed-16'"},
      {S, "path", "a negative vertex", reserve(ReservePathB({2, -6})), StatusCode::INVALID_ARGUMENT,
       "unknown vertex -6"},
      {S, "path", "not connected", reserve(ReservePathB({2, 10, 14})), StatusCode::INVALID_ARGUMENT,
       "path is not connected: no edge from 2 to 10"},
      {S, "path", "a vertex twice", reserve(ReservePathB({2, 6, 7, 6, 5})),
       StatusCode::INVALID_ARGUMENT, "path visits vertex 6 twice"},
      {S, "path", "back to its start", reserve(ReservePathB({2, 6, 2})),
       StatusCode::INVALID_ARGUMENT, "path visits vertex 2 twice"},
      {S, "path", "ends on an intersection", reserve(ReservePathB({2, 6})),
       StatusCode::INVALID_ARGUMENT, "target 6 has no role (lane or intersection)"},
      {S, "path", "not starting where the car stands", reserve(ReservePathB({3, 7, 4})),
       StatusCode::FAILED_PRECONDITION,
       "the path starts at 3 but car-b stands on 2; a path must start where the car stands"},
      {S, "path", "100k vertices (under the 1 MiB limit)", reserve(ReservePathB(long_path)),
       StatusCode::INVALID_ARGUMENT,
       "path has 100000 vertices but lot 'seed-16' has only 16; a path visits each vertex at "
       "most once"},
      {S, "path", "over the 1 MiB message limit", reserve(over_limit),
       StatusCode::RESOURCE_EXHAUSTED, "larger than max"},
      // 6 is car-a's, but car-a drives through it: pipelined, only car-d's
      // 11 is in the way (rules.h F1).
      {S,
       "path",
       "a vertex another car stands on (fail fast)",
       reserve(ReservePathB({2, 6, 10, 11, 16})),
       StatusCode::FAILED_PRECONDITION,
       "path 2,6,10,11,16 not granted: vertex 11 occupied by car-d; retry later, or set wait "
       "to queue for it",
       {{"request", "car-b", "wait=0", "2,6,10,11,16"},
        {"deny", "car-b", "blocked_by=vertex 11 occupied by car-d"}}},
      // Target booking (rules.h R3): refused before the request is recorded.
      {S, "path", "a target another car's grant ends at", reserve(ReservePathB({2, 6, 5})),
       StatusCode::FAILED_PRECONDITION, "target 5 is booked by car-a (grant "},
      {S, "path", "a blocked target", reserve(ReservePathB({2, 6, 10, 11, 15})),
       StatusCode::FAILED_PRECONDITION,
       "target 15 is blocked by an operator; unblock it first or choose another target"},
      {S, "session", "a car that already has a grant",
       [this] {
         RP r;
         r.set_session_id(a_->session());
         r.set_epoch(a_->epoch());
         r.set_target_vertex_id(14);
         return Fleet(&v1::Fleet::Stub::ReservePath, r);
       },
       StatusCode::FAILED_PRECONDITION,
       "car-a already has grant " + std::to_string(grant_a_) + " (1,6,5) in progress"},

      // ---- ReleaseVertex
      {L, "session_id", "empty", release(With<RV>("", be, 2)), StatusCode::INVALID_ARGUMENT,
       "session_id is empty"},
      {L, "session_id", "unknown", release(With<RV>("feedbeef", be, 2)), StatusCode::ABORTED,
       "unknown session 'feedbeef'"},
      {L, "session_id", "64 KiB", release(With<RV>(Huge('s'), be, 2)), StatusCode::ABORTED,
       HugeNamed('s')},
      {L, "session_id", "a lost car's session", release(With<RV>(c_session_, 1, 9)),
       StatusCode::ABORTED, "of car-c was lost"},
      {L, "epoch", "stale", release(With<RV>(b, be - 1, 2)), StatusCode::ABORTED,
       "stale epoch 0 for car-b"},
      {L, "vertex_id", "not in the lot", release(As<RV>(*b_, 99)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex 99 in lot 'seed-16'"},
      {L, "vertex_id", "zero", release(As<RV>(*b_, 0)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex 0"},
      {L, "vertex_id", "negative", release(As<RV>(*b_, -2)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex -2"},
      {L, "vertex_id", "another car's occupied vertex", release(As<RV>(*b_, 1)),
       StatusCode::PERMISSION_DENIED,
       "vertex 1 is held by car-a, not car-b; a car can only touch its own holds"},
      {L, "vertex_id", "another car's reserved vertex", release(As<RV>(*b_, 6)),
       StatusCode::PERMISSION_DENIED, "vertex 6 is held by car-a, not car-b"},
      {L, "vertex_id", "a lost car's quarantined vertex", release(As<RV>(*b_, 9)),
       StatusCode::PERMISSION_DENIED, "vertex 9 is held by car-c, not car-b"},
      {L, "vertex_id", "an operator's blocked vertex", release(As<RV>(*b_, 15)),
       StatusCode::PERMISSION_DENIED, "vertex 15 is held by an operator block, not car-b"},
      {L, "vertex_id", "a free vertex", release(As<RV>(*b_, 14)), StatusCode::FAILED_PRECONDITION,
       "car-b holds no vertex 14 (it is free)"},
      {L, "vertex_id", "the only vertex the car holds", release(As<RV>(*b_, 2)),
       StatusCode::FAILED_PRECONDITION, "vertex 2 is the only vertex car-b holds"},

      // ---- ReportArrival
      {A, "session_id", "empty", arrive(With<RA>("", be, 6)), StatusCode::INVALID_ARGUMENT,
       "session_id is empty"},
      {A, "session_id", "unknown", arrive(With<RA>("feedbeef", be, 6)), StatusCode::ABORTED,
       "unknown session 'feedbeef'"},
      {A, "session_id", "64 KiB", arrive(With<RA>(Huge('s'), be, 6)), StatusCode::ABORTED,
       HugeNamed('s')},
      {A, "epoch", "stale", arrive(With<RA>(a_->session(), a_->epoch() + 7, 6)),
       StatusCode::ABORTED, "stale epoch 8 for car-a"},
      {A, "vertex_id", "not in the lot", arrive(As<RA>(*a_, 99)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex 99 in lot 'seed-16'"},
      {A, "vertex_id", "negative", arrive(As<RA>(*a_, -1)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex -1"},
      {A, "vertex_id", "not granted (free)", arrive(As<RA>(*a_, 10)),
       StatusCode::FAILED_PRECONDITION,
       "car-a has no reservation for vertex 10; it must not drive onto it"},
      {A, "vertex_id", "not granted (car without a grant)", arrive(As<RA>(*b_, 14)),
       StatusCode::FAILED_PRECONDITION, "car-b has no reservation for vertex 14"},
      {A, "vertex_id", "another car's reserved vertex", arrive(As<RA>(*b_, 6)),
       StatusCode::PERMISSION_DENIED, "vertex 6 is held by car-a, not car-b"},
      {A, "vertex_id", "an operator's blocked vertex", arrive(As<RA>(*a_, 15)),
       StatusCode::PERMISSION_DENIED, "vertex 15 is held by an operator block, not car-a"},
  };
}

std::vector<Case> BadInputTest::DriveCases() {
  const std::string D = "Fleet.Drive";
  auto on = [this](CarClient* car, v1::CarReport r, std::string name) {
    return [this, car, r, name] { return Rejected(*car, r, name); };
  };
  auto arrived = [](std::int32_t v) {
    v1::CarReport r;
    r.mutable_arrived()->set_vertex_id(v);
    return r;
  };
  auto departed = [](std::int32_t v) {
    v1::CarReport r;
    r.mutable_departed()->set_vertex_id(v);
    return r;
  };
  auto stopping = [](std::int32_t v) {
    v1::CarReport r;
    r.mutable_stopping_at()->set_vertex_id(v);
    return r;
  };
  auto battery = [](double b) {
    v1::CarReport r;
    r.mutable_battery()->set_battery(b);
    return r;
  };
  auto exception = [](int level, int kind, std::int32_t vertex, std::string detail) {
    v1::CarReport r;
    r.mutable_exception()->set_level(static_cast<v1::ExceptionLevel>(level));
    r.mutable_exception()->set_kind(static_cast<v1::ExceptionKind>(kind));
    r.mutable_exception()->set_vertex_id(vertex);
    r.mutable_exception()->set_detail(std::move(detail));
    return r;
  };
  auto pose = [](double x, double y, double heading, std::int32_t next) {
    v1::CarReport r;
    r.mutable_pose()->set_x(x);
    r.mutable_pose()->set_y(y);
    r.mutable_pose()->set_heading_rad(heading);
    r.mutable_pose()->set_next_vertex_id(next);
    return r;
  };
  auto open = [this](v1::CarReport first) { return [this, first] { return OpenWith(first); }; };
  v1::CarReport heartbeat;
  heartbeat.mutable_heartbeat();
  v1::CarReport empty;  // no report set
  CarClient* a = a_.get();
  CarClient* b = b_.get();
  const int U = v1::URGENT, O = v1::OBSTRUCTION;

  return {
      // ---- the stream's first message: hello
      {D, "first message", "none: the car half-closes at once",
       [this] {
         grpc::ClientContext ctx;
         ctx.set_deadline(std::chrono::system_clock::now() + 10s);
         auto stream = fleet_->Drive(&ctx);
         stream->WritesDone();
         v1::ServerCommand cmd;
         while (stream->Read(&cmd)) {
         }
         return stream->Finish();
       },
       StatusCode::INVALID_ARGUMENT, "the stream closed before its hello; send hello first"},
      {D, "first message", "a heartbeat before the hello", open(heartbeat),
       StatusCode::INVALID_ARGUMENT, "the first Drive message must be hello (car id, robot id, "
                                     "battery, vertex); got heartbeat"},
      {D, "first message", "an empty report before the hello", open(empty),
       StatusCode::INVALID_ARGUMENT, "the first Drive message must be hello"},
      // hello.car_id is checked first, named as the field, before any lookup.
      {D, "hello.car_id", "empty", open(Hello("", 3)), StatusCode::INVALID_ARGUMENT,
       "hello.car_id is empty: use 1-64 letters, digits, '-', '_' or '.'"},
      {D, "hello.car_id", "not a valid id", open(Hello("#x", 3)), StatusCode::INVALID_ARGUMENT,
       "hello.car_id '#x' is invalid: use 1-64 letters, digits, '-', '_' or '.'"},
      {D, "hello.car_id", "a space in it", open(Hello("car 1", 3)), StatusCode::INVALID_ARGUMENT,
       "hello.car_id 'car 1' is invalid"},
      {D, "hello.car_id", "invalid, with other bad fields too", open(Hello("#x", 99, kNaN, -1)),
       StatusCode::INVALID_ARGUMENT, "hello.car_id '#x' is invalid"},
      {D, "hello.car_id", "65 characters", open(Hello(std::string(65, 'c'), 3)),
       StatusCode::INVALID_ARGUMENT, "hello.car_id '" + std::string(64, 'c') +
                                         "...' (65 characters) is invalid"},
      {D, "hello.car_id", "64 KiB", open(Hello(Huge('c'), 3)), StatusCode::INVALID_ARGUMENT,
       "hello.car_id " + HugeNamed('c') + " is invalid"},
      {D, "hello.car_id", "64 KiB, other bad fields too", open(Hello(Huge('c'), 99, kNaN, -1)),
       StatusCode::INVALID_ARGUMENT, "hello.car_id " + HugeNamed('c') + " is invalid"},
      {D, "hello.car_id", "over the 1 MiB message limit", open(Hello(OverLimit('c'), 3)),
       StatusCode::RESOURCE_EXHAUSTED, "larger than max"},
      {D, "hello.robot_id", "negative", open(Hello("car-n", 3, 0.5, -1)),
       StatusCode::INVALID_ARGUMENT, "hello.robot_id must be >= 0 (dss ids start at 0), got -1"},
      {D, "hello.battery", "above 1", open(Hello("car-n", 3, 1.5)), StatusCode::INVALID_ARGUMENT,
       "battery must be a fraction in 0..1, got 1.5"},
      {D, "hello.battery", "negative", open(Hello("car-n", 3, -0.01)),
       StatusCode::INVALID_ARGUMENT, "battery must be a fraction in 0..1"},
      {D, "hello.battery", "NaN", open(Hello("car-n", 3, kNaN)), StatusCode::INVALID_ARGUMENT,
       "battery must be a fraction in 0..1"},
      {D, "hello.battery", "infinite", open(Hello("car-n", 3, kInf)), StatusCode::INVALID_ARGUMENT,
       "battery must be a fraction in 0..1"},
      {D, "hello.vertex_id", "not in the lot", open(Hello("car-n", 99)),
       StatusCode::INVALID_ARGUMENT, "unknown vertex 99 in lot 'seed-16'"},
      {D, "hello.vertex_id", "zero", open(Hello("car-n", 0)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex 0"},
      {D, "hello.vertex_id", "negative", open(Hello("car-n", -3)), StatusCode::INVALID_ARGUMENT,
       "unknown vertex -3"},
      {D, "hello.vertex_id", "another car stands there", open(Hello("car-n", 1)),
       StatusCode::FAILED_PRECONDITION, "vertex 1 is occupied by car-a; car-n cannot stand there"},
      {D, "hello.vertex_id", "another car reserved it", open(Hello("car-n", 6)),
       StatusCode::FAILED_PRECONDITION, "vertex 6 is reserved by car-a; car-n cannot stand there"},
      {D, "hello.vertex_id", "an operator blocked it", open(Hello("car-n", 15)),
       StatusCode::FAILED_PRECONDITION, "vertex 15 is blocked by an operator block"},
      {D, "hello.vertex_id", "a lost car resyncs onto another car's vertex", open(Hello("car-c", 2)),
       StatusCode::FAILED_PRECONDITION, "vertex 2 is occupied by car-b; car-c cannot stand there"},

      // ---- reports after the welcome: refused on the stream as ReportRejected
      {D, "hello", "a second hello on the stream", on(a, Hello("car-a", 1), "hello"),
       StatusCode::INVALID_ARGUMENT, "hello is only the first message of a stream"},
      {D, "report", "none set", on(a, empty, "empty"), StatusCode::INVALID_ARGUMENT,
       "empty report: set one of pose, arrived, departed, exception, battery, heartbeat, stopping_at"},
      {D, "arrived.vertex_id", "not in the lot", on(a, arrived(99), "arrived"),
       StatusCode::INVALID_ARGUMENT, "unknown vertex 99"},
      {D, "arrived.vertex_id", "zero", on(a, arrived(0), "arrived"), StatusCode::INVALID_ARGUMENT,
       "unknown vertex 0"},
      {D, "arrived.vertex_id", "not granted", on(a, arrived(14), "arrived"),
       StatusCode::FAILED_PRECONDITION, "car-a has no reservation for vertex 14"},
      {D, "arrived.vertex_id", "another car's vertex", on(a, arrived(2), "arrived"),
       StatusCode::PERMISSION_DENIED, "vertex 2 is held by car-b, not car-a"},
      {D, "arrived.vertex_id", "an operator's blocked vertex", on(b, arrived(15), "arrived"),
       StatusCode::PERMISSION_DENIED, "vertex 15 is held by an operator block, not car-b"},
      {D, "departed.vertex_id", "not in the lot", on(a, departed(99), "departed"),
       StatusCode::INVALID_ARGUMENT, "unknown vertex 99"},
      {D, "departed.vertex_id", "negative", on(a, departed(-1), "departed"),
       StatusCode::INVALID_ARGUMENT, "unknown vertex -1"},
      {D, "departed.vertex_id", "another car's vertex", on(b, departed(1), "departed"),
       StatusCode::PERMISSION_DENIED, "vertex 1 is held by car-a, not car-b"},
      {D, "departed.vertex_id", "a quarantined vertex", on(a, departed(9), "departed"),
       StatusCode::PERMISSION_DENIED, "vertex 9 is held by car-c, not car-a"},
      {D, "departed.vertex_id", "a free vertex", on(a, departed(14), "departed"),
       StatusCode::FAILED_PRECONDITION, "car-a holds no vertex 14 (it is free)"},
      {D, "departed.vertex_id", "the only vertex the car holds", on(b, departed(2), "departed"),
       StatusCode::FAILED_PRECONDITION, "vertex 2 is the only vertex car-b holds"},
      {D, "exception.level", "unspecified", on(a, exception(0, O, 1, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.level must be WARNING, URGENT, CRITICAL or FATAL"},
      {D, "exception.level", "not in the enum", on(a, exception(42, O, 1, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.level must be"},
      {D, "exception.level", "negative", on(a, exception(-1, O, 1, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.level must be"},
      {D, "exception.kind", "unspecified", on(a, exception(U, 0, 1, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.kind must be set (OBSTRUCTION, LOCALISATION_LOST"},
      {D, "exception.kind", "not in the enum", on(a, exception(U, 99, 1, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.kind must be set"},
      {D, "exception.vertex_id", "not in the lot", on(a, exception(U, O, 99, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.vertex_id 99 is not in the lot"},
      {D, "exception.vertex_id", "negative", on(a, exception(U, O, -4, ""), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.vertex_id -4 is not in the lot"},
      {D, "exception.detail", "501 characters", on(a, exception(U, O, 1, std::string(501, 'd')), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.detail has 501 characters; at most 500"},
      {D, "exception.detail", "64 KiB", on(a, exception(U, O, 1, Huge('d')), "exception"),
       StatusCode::INVALID_ARGUMENT, "exception.detail has 65536 characters; at most 500"},
      {D, "battery.battery", "above 1", on(a, battery(1.01), "battery"),
       StatusCode::INVALID_ARGUMENT, "battery must be a fraction in 0..1"},
      {D, "battery.battery", "negative", on(a, battery(-0.5), "battery"),
       StatusCode::INVALID_ARGUMENT, "battery must be a fraction in 0..1, got -0.5"},
      {D, "battery.battery", "NaN", on(a, battery(kNaN), "battery"), StatusCode::INVALID_ARGUMENT,
       "battery must be a fraction in 0..1"},
      {D, "battery.battery", "-infinity", on(a, battery(-kInf), "battery"),
       StatusCode::INVALID_ARGUMENT, "battery must be a fraction in 0..1"},
      {D, "stopping_at.vertex_id", "not in the lot", on(a, stopping(99), "stopping_at"),
       StatusCode::INVALID_ARGUMENT, "unknown vertex 99"},
      {D, "stopping_at.vertex_id", "not on the car's grant", on(a, stopping(14), "stopping_at"),
       StatusCode::FAILED_PRECONDITION,
       "vertex 14 is not on the part of grant " + std::to_string(grant_a_) +
           " that car-a still holds"},
      {D, "stopping_at.vertex_id", "a car without a grant", on(b, stopping(2), "stopping_at"),
       StatusCode::FAILED_PRECONDITION, "car-b has no grant in progress"},
      {D, "pose.x", "NaN", on(a, pose(kNaN, 1, 0, 0), "pose"), StatusCode::INVALID_ARGUMENT,
       "pose.x must be a finite number, got nan"},
      {D, "pose.x", "infinite", on(a, pose(kInf, 1, 0, 0), "pose"), StatusCode::INVALID_ARGUMENT,
       "pose.x must be a finite number, got inf"},
      {D, "pose.y", "NaN", on(a, pose(1, kNaN, 0, 6), "pose"), StatusCode::INVALID_ARGUMENT,
       "pose.y must be a finite number, got nan"},
      {D, "pose.y", "-infinity", on(a, pose(1, -kInf, 0, 6), "pose"),
       StatusCode::INVALID_ARGUMENT, "pose.y must be a finite number, got -inf"},
      {D, "pose.heading_rad", "NaN", on(a, pose(1, 1, kNaN, 6), "pose"),
       StatusCode::INVALID_ARGUMENT, "pose.heading_rad must be a finite number, got nan"},
      {D, "pose.heading_rad", "infinite", on(a, pose(1, 1, kInf, 6), "pose"),
       StatusCode::INVALID_ARGUMENT, "pose.heading_rad must be a finite number, got inf"},
      {D, "pose.next_vertex_id", "not in the lot", on(a, pose(1, 1, 0, 99), "pose"),
       StatusCode::INVALID_ARGUMENT, "pose.next_vertex_id 99 is not in the lot"},
      {D, "pose.next_vertex_id", "negative", on(a, pose(1, 1, 0, -2), "pose"),
       StatusCode::INVALID_ARGUMENT, "pose.next_vertex_id -2 is not in the lot"},
      // A well-formed pose is not refused: the next rejection on the stream
      // is the bad battery sent after it, not the pose.
      {D, "pose", "well formed, then a bad battery",
       [this, a, pose, battery] {
         a->Report(pose(12.5, -3, 1.5, 6));
         a->Report(pose(12.5, -3, 1.5, 0));
         return Rejected(*a, battery(2), "battery");
       },
       StatusCode::INVALID_ARGUMENT, "battery must be a fraction in 0..1, got 2"},
      // heartbeat: no fields.
  };
}

std::vector<Case> BadInputTest::AdminCases() {
  auto send = [this](std::string car, std::int32_t target, std::string reason) {
    v1::SendCarRequest r;
    r.set_car_id(std::move(car));
    r.set_target_vertex_id(target);
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::SendCarReply rep;
      return Admin(&v1::Admin::Stub::SendCar, r, &rep);
    };
  };
  auto drop = [this](std::string car) {
    v1::DropOffRequest r;
    r.set_car_id(std::move(car));
    return [this, r] {
      v1::DropOffReply rep;
      return Admin(&v1::Admin::Stub::DropOff, r, &rep);
    };
  };
  auto pickup = [this](std::string car) {
    v1::RequestPickupRequest r;
    r.set_car_id(std::move(car));
    return [this, r] {
      v1::RequestPickupReply rep;
      return Admin(&v1::Admin::Stub::RequestPickup, r, &rep);
    };
  };
  auto shutdown = [this](std::string reason) {
    v1::ShutdownRequest r;
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::ShutdownReply rep;
      return Admin(&v1::Admin::Stub::Shutdown, r, &rep);
    };
  };
  auto pause = [this](std::string car, std::string reason) {
    v1::PauseRequest r;
    r.set_car_id(std::move(car));
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::PauseReply rep;
      return Admin(&v1::Admin::Stub::Pause, r, &rep);
    };
  };
  auto resume = [this](std::string car, std::string reason) {
    v1::ResumeRequest r;
    r.set_car_id(std::move(car));
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::ResumeReply rep;
      return Admin(&v1::Admin::Stub::Resume, r, &rep);
    };
  };
  auto block = [this](std::int32_t v, std::string reason) {
    v1::BlockVertexRequest r;
    r.set_vertex_id(v);
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::BlockVertexReply rep;
      return Admin(&v1::Admin::Stub::BlockVertex, r, &rep);
    };
  };
  auto unblock = [this](std::int32_t v, std::string reason) {
    v1::UnblockVertexRequest r;
    r.set_vertex_id(v);
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::UnblockVertexReply rep;
      return Admin(&v1::Admin::Stub::UnblockVertex, r, &rep);
    };
  };
  auto force = [this](std::int32_t v, std::string reason) {
    v1::ForceReleaseRequest r;
    r.set_vertex_id(v);
    r.set_reason(std::move(reason));
    return [this, r] {
      v1::ForceReleaseReply rep;
      return Admin(&v1::Admin::Stub::ForceRelease, r, &rep);
    };
  };
  auto roles = [this](int role) {
    v1::ListVerticesRequest r;
    r.set_role(static_cast<v1::Role>(role));
    return [this, r] {
      v1::ListVerticesReply rep;
      return Admin(&v1::Admin::Stub::ListVertices, r, &rep);
    };
  };
  auto audit = [this](std::function<void(v1::QueryAuditRequest&)> fill) {
    v1::QueryAuditRequest r;
    fill(r);
    return [this, r] { return Stream(&v1::Admin::Stub::QueryAudit, r); };
  };
  auto watch = [this](std::string car) {
    v1::WatchEventsRequest r;
    r.set_car_id(std::move(car));
    return [this, r] { return Stream(&v1::Admin::Stub::WatchEvents, r); };
  };
  const std::string long_reason(501, 'r');
  const StatusCode IA = StatusCode::INVALID_ARGUMENT, FP = StatusCode::FAILED_PRECONDITION,
                   NF = StatusCode::NOT_FOUND;
  const std::string invalid_id = "is invalid: use 1-64 letters, digits, '-', '_' or '.'";

  // GetLot, ListCars, ListGrants, GetStats and VerifyAudit (and Fleet.GetMap) take no field:
  // there is no bad value to give them, so they have no row.
  return {
      {"Admin.ListVertices", "role", "not in the enum", roles(42), IA,
       "unknown role 42; use ROLE_NONE..ROLE_PARKING"},
      {"Admin.ListVertices", "role", "negative", roles(-1), IA, "unknown role -1"},

      {"Admin.SendCar", "car_id", "empty", send("", 14, "x"), IA, "car_id is empty"},
      {"Admin.SendCar", "car_id", "not a valid id", send("#x", 14, "x"), IA,
       "car_id '#x' " + invalid_id},
      {"Admin.SendCar", "car_id", "64 KiB", send(Huge('c'), 14, "x"), IA,
       "car_id " + HugeNamed('c') + " is invalid"},
      {"Admin.SendCar", "car_id", "unknown", send("ghost", 14, "x"), NF,
       "unknown car 'ghost'; see ListCars"},
      {"Admin.SendCar", "car_id", "a lost car", send("car-c", 14, "x"), FP,
       "car-c is not connected (no open Fleet.Drive stream)"},
      {"Admin.SendCar", "car_id", "a car that already has a grant", send("car-a", 14, "x"), FP,
       "car-a already has grant " + std::to_string(grant_a_)},
      {"Admin.SendCar", "target_vertex_id", "not in the lot", send("car-b", 99, "x"), IA,
       "unknown target vertex 99 in lot 'seed-16'"},
      {"Admin.SendCar", "target_vertex_id", "zero", send("car-b", 0, "x"), IA,
       "unknown target vertex 0"},
      {"Admin.SendCar", "target_vertex_id", "negative", send("car-b", -14, "x"), IA,
       "unknown target vertex -14"},
      {"Admin.SendCar", "target_vertex_id", "an intersection", send("car-b", 7, "x"), IA,
       "intersection"},
      {"Admin.SendCar", "target_vertex_id", "where the car stands", send("car-b", 2, "x"), FP,
       "car-b already stands on target 2; choose another target"},
      {"Admin.SendCar", "reason", "501 characters", send("car-b", 14, long_reason), IA,
       "reason has 501 characters; at most 500"},
      {"Admin.SendCar", "reason", "over the 1 MiB message limit", send("car-b", 14, OverLimit()),
       StatusCode::RESOURCE_EXHAUSTED, "larger than max"},

      {"Admin.DropOff", "car_id", "empty", drop(""), IA,
       "car_id is empty: name the car left at drop-off"},
      {"Admin.DropOff", "car_id", "not a valid id", drop("car a"), IA,
       "car_id 'car a' " + invalid_id},
      {"Admin.DropOff", "car_id", "64 KiB", drop(Huge('c')), IA, HugeNamed('c')},
      {"Admin.DropOff", "car_id", "unknown", drop("ghost"), NF,
       "unknown car 'ghost'; see ListCars"},
      {"Admin.DropOff", "car_id", "a lost car", drop("car-c"), FP,
       "car-c is not connected; it cannot be sent anywhere until it reopens Fleet.Drive"},
      {"Admin.DropOff", "car_id", "a car not on drop-off", drop("car-b"), FP,
       "car-b stands on vertex 2 (parking), not on a drop-off vertex; drive it to drop-off first"},
      {"Admin.DropOff", "car_id", "a car driving a grant", drop("car-a"), FP,
       "car-a is driving a grant; drop it off once it stands"},

      // car_id empty is valid here: any ready car.
      {"Admin.RequestPickup", "car_id", "not a valid id", pickup("-car"), IA,
       "car_id '-car' " + invalid_id},
      {"Admin.RequestPickup", "car_id", "64 KiB", pickup(Huge('c')), IA, HugeNamed('c')},
      {"Admin.RequestPickup", "car_id", "unknown", pickup("ghost"), NF,
       "unknown car 'ghost' (or it has left the lot); see ListCars"},

      {"Admin.Shutdown", "reason", "empty", shutdown(""), IA,
       "reason is required: say why, for the audit log"},
      {"Admin.Shutdown", "reason", "501 characters", shutdown(long_reason), IA,
       "reason has 501 characters; at most 500"},
      {"Admin.Shutdown", "reason", "64 KiB", shutdown(Huge('r')), IA,
       "reason has 65536 characters; at most 500"},

      {"Admin.Pause", "reason", "empty", pause("car-a", ""), IA, "reason is required"},
      {"Admin.Pause", "reason", "empty, every car", pause("", ""), IA, "reason is required"},
      {"Admin.Pause", "reason", "501 characters", pause("", long_reason), IA,
       "reason has 501 characters; at most 500"},
      {"Admin.Pause", "car_id", "not a valid id", pause("#x", "x"), IA,
       "car_id '#x' " + invalid_id},
      {"Admin.Pause", "car_id", "64 KiB", pause(Huge('c'), "x"), IA, HugeNamed('c')},
      {"Admin.Pause", "car_id", "unknown", pause("ghost", "x"), NF, "unknown car 'ghost'"},
      {"Admin.Pause", "car_id", "a lost car", pause("car-c", "x"), FP, "car-c is not connected"},

      {"Admin.Resume", "reason", "empty", resume("car-a", ""), IA, "reason is required"},
      {"Admin.Resume", "reason", "501 characters", resume("", long_reason), IA,
       "reason has 501 characters; at most 500"},
      {"Admin.Resume", "car_id", "not a valid id", resume("#x", "x"), IA,
       "car_id '#x' " + invalid_id},
      {"Admin.Resume", "car_id", "64 KiB", resume(Huge('c'), "x"), IA, HugeNamed('c')},
      {"Admin.Resume", "car_id", "unknown", resume("ghost", "x"), NF, "unknown car 'ghost'"},
      {"Admin.Resume", "car_id", "a lost car", resume("car-c", "x"), FP, "car-c is not connected"},

      {"Admin.BlockVertex", "vertex_id", "not in the lot", block(99, "x"), IA,
       "unknown vertex 99 in lot 'seed-16'"},
      {"Admin.BlockVertex", "vertex_id", "zero", block(0, "x"), IA, "unknown vertex 0"},
      {"Admin.BlockVertex", "vertex_id", "int32 min",
       block(std::numeric_limits<std::int32_t>::min(), "x"), IA, "unknown vertex -2147483648"},
      {"Admin.BlockVertex", "vertex_id", "already blocked", block(15, "x"), FP,
       "vertex 15 is already blocked"},
      {"Admin.BlockVertex", "vertex_id", "a car stands there", block(1, "x"), FP,
       "vertex 1 is occupied by car-a; wait until it is free or force-release it first"},
      {"Admin.BlockVertex", "vertex_id", "reserved by a car", block(5, "x"), FP,
       "vertex 5 is reserved by car-a"},
      {"Admin.BlockVertex", "vertex_id", "quarantined", block(9, "x"), FP,
       "vertex 9 is quarantined by car-c"},
      {"Admin.BlockVertex", "reason", "empty", block(14, ""), IA, "reason is required"},
      {"Admin.BlockVertex", "reason", "501 characters", block(14, long_reason), IA,
       "reason has 501 characters; at most 500"},

      {"Admin.UnblockVertex", "vertex_id", "not in the lot", unblock(99, "x"), IA,
       "unknown vertex 99 in lot 'seed-16'"},
      {"Admin.UnblockVertex", "vertex_id", "negative", unblock(-15, "x"), IA, "unknown vertex -15"},
      {"Admin.UnblockVertex", "vertex_id", "free, not blocked", unblock(14, "x"), FP,
       "vertex 14 is not blocked"},
      {"Admin.UnblockVertex", "vertex_id", "a car's, not blocked", unblock(1, "x"), FP,
       "vertex 1 is not blocked"},
      {"Admin.UnblockVertex", "reason", "empty", unblock(15, ""), IA, "reason is required"},
      {"Admin.UnblockVertex", "reason", "501 characters", unblock(15, long_reason), IA,
       "reason has 501 characters; at most 500"},

      {"Admin.ForceRelease", "vertex_id", "not in the lot", force(99, "x"), IA,
       "unknown vertex 99 in lot 'seed-16'"},
      {"Admin.ForceRelease", "vertex_id", "zero", force(0, "x"), IA, "unknown vertex 0"},
      {"Admin.ForceRelease", "vertex_id", "free", force(14, "x"), FP, "vertex 14 is already free"},
      {"Admin.ForceRelease", "reason", "empty", force(9, ""), IA, "reason is required"},
      {"Admin.ForceRelease", "reason", "501 characters", force(9, long_reason), IA,
       "reason has 501 characters; at most 500"},

      {"Admin.QueryAudit", "limit", "negative", audit([](auto& q) { q.set_limit(-1); }), IA,
       "limit must be 0 (default 1000) to 100000, got -1"},
      {"Admin.QueryAudit", "limit", "above 100000", audit([](auto& q) { q.set_limit(100001); }), IA,
       "limit must be 0 (default 1000) to 100000, got 100001"},
      {"Admin.QueryAudit", "after_seq", "negative", audit([](auto& q) { q.set_after_seq(-1); }), IA,
       "after_seq must be >= 0 (0: from the first row), got -1"},
      {"Admin.QueryAudit", "since_ms/until_ms", "an empty range", audit([](auto& q) {
         q.set_since_ms(10);
         q.set_until_ms(10);
       }),
       IA, "since_ms must be before until_ms (the range is [since_ms, until_ms))"},
      {"Admin.QueryAudit", "since_ms/until_ms", "reversed", audit([](auto& q) {
         q.set_since_ms(20);
         q.set_until_ms(10);
       }),
       IA, "since_ms must be before until_ms"},
      {"Admin.QueryAudit", "since_ms", "negative", audit([](auto& q) { q.set_since_ms(-1); }), IA,
       "since_ms and until_ms are ms since the Unix epoch and must be >= 0"},
      {"Admin.QueryAudit", "until_ms", "negative", audit([](auto& q) { q.set_until_ms(-5); }), IA,
       "must be >= 0"},
      {"Admin.QueryAudit", "kind", "set but empty", audit([](auto& q) { q.set_kind(""); }), IA,
       "kind is empty; leave it unset for every kind"},
      {"Admin.QueryAudit", "kind", "not a kind any row can have",
       audit([](auto& q) { q.set_kind("Grant"); }), IA,
       "kind 'Grant' can match no row: it is none of the audit kinds (enter, resync, request, "
       "grant,"},
      {"Admin.QueryAudit", "kind", "a word that is no audit kind",
       audit([](auto& q) { q.set_kind("granted"); }), IA,
       "kind 'granted' can match no row: it is none of the audit kinds ("},
      {"Admin.QueryAudit", "kind", "64 KiB", audit([](auto& q) { q.set_kind(Huge('k')); }), IA,
       "kind " + HugeNamed('k') + " can match no row"},
      {"Admin.QueryAudit", "car_id", "set but empty", audit([](auto& q) { q.set_car_id(""); }), IA,
       "car_id is empty; leave it unset for every car"},
      {"Admin.QueryAudit", "car_id", "not a valid id", audit([](auto& q) { q.set_car_id("a b"); }),
       IA, "car_id 'a b' " + invalid_id},
      {"Admin.QueryAudit", "car_id", "64 KiB", audit([](auto& q) { q.set_car_id(Huge('c')); }), IA,
       HugeNamed('c')},
      {"Admin.QueryAudit", "vertex_id", "not in the lot",
       audit([](auto& q) { q.set_vertex_id(99); }), IA,
       "vertex_id 99 is not in lot 'seed-16'; see ListVertices"},
      {"Admin.QueryAudit", "vertex_id", "negative", audit([](auto& q) { q.set_vertex_id(-1); }), IA,
       "vertex_id -1 is not in lot 'seed-16'"},

      // car_id unset watches everything; a car not in the lot yet may be watched.
      {"Admin.WatchEvents", "car_id", "set but empty", watch(""), IA,
       "car_id is empty; leave it unset for every car"},
      {"Admin.WatchEvents", "car_id", "not a valid id", watch("#x"), IA,
       "car_id '#x' " + invalid_id},
      {"Admin.WatchEvents", "car_id", "64 KiB", watch(Huge('c')), IA, HugeNamed('c')},
      {"Admin.WatchEvents", "(the call)", "a 65th stream at once",
       [this] { return SixtyFifthWatcher(); }, StatusCode::RESOURCE_EXHAUSTED,
       "at most 64 WatchEvents streams at once; close one first"},
  };
}

TEST_F(BadInputTest, EveryFleetAndAdminRequestRefusesBadValuesPreciselyAndChangesNothing) {
  SetScene();
  if (HasFatalFailure()) return;
  const DbDump start = Dump();
  ASSERT_FALSE(start.tables.empty());
  // The dump sees what the scene wrote: the comparison is not vacuous.
  // 1 5 6 (car-a), 2 (car-b), 9 (car-c), 11 (car-d), 15
  ASSERT_EQ(start.tables.at("holds").rows.size(), 7u);
  ASSERT_EQ(start.tables.at("cars").rows.size(), 4u);

  Play(FleetUnaryCases());
  Play(DriveCases());
  Play(AdminCases());

  // A pick-up already requested: car-a on drop-off is not ready (neither
  // parked nor charged), so a first request queues it (two audit rows, by
  // design); asking again is refused and writes nothing.
  v1::RequestPickupRequest pickup;
  pickup.set_car_id("car-a");
  v1::RequestPickupReply queued;
  ASSERT_TRUE(Admin(&v1::Admin::Stub::RequestPickup, pickup, &queued).ok());
  ASSERT_TRUE(queued.queued());
  const DbDump queued_start = Dump();
  // Rows the plays wrote by design: the fail-fast request and its deny (2),
  // then this pick-up's request and queued rows (2); refusals write none.
  ASSERT_EQ(queued_start.tables.at("audit").rows.size(), start.tables.at("audit").rows.size() + 4);
  Play({{"Admin.RequestPickup", "car_id", "a car whose pick-up is already queued",
         [&] {
           v1::RequestPickupReply again;
           return Admin(&v1::Admin::Stub::RequestPickup, pickup, &again);
         },
         StatusCode::FAILED_PRECONDITION, "a pick-up of car-a is already queued"}});
  Barrier();

  // The whole table together: the scene is as it was, but for the denied
  // request's two audit rows (booking refusals write none) and the queued
  // pick-up, which the parking manager keeps durable (issue 16: its
  // pickup_queue row and the last pick-up id) — the refused second request
  // changed nothing at all.
  const DbDump end = Dump();
  EXPECT_EQ(DiffDumps(queued_start, end, {"audit"}), "");
  EXPECT_EQ(DiffDumps(start, end, {"audit", "pickup_queue", "manager_counters"}), "");
  EXPECT_EQ(end.tables.at("pickup_queue").rows.size(), 1u);
  // (and the queued pick-up's two).
  EXPECT_EQ(end.tables.at("audit").rows.size(), start.tables.at("audit").rows.size() + 4);
  // The cars are where they were and still connected: no row cost a session.
  auto cars = Cars();
  EXPECT_EQ(cars["car-a"].state(), v1::CAR_DRIVING);
  EXPECT_EQ(cars["car-b"].state(), v1::CAR_IDLE);
  EXPECT_EQ(cars["car-c"].state(), v1::CAR_LOST);
  EXPECT_EQ(cars.count("car-n"), 0u);
  std::cerr << "bad-input rows played: " << played_ << "\n";
}

// The same requests, well formed, once the lot is shut down (Admin.Shutdown):
// refused as the state forbids (FAILED_PRECONDITION), with nothing written.
// car-a still drives its grant, so the ordered shutdown waits for it (up to
// a deadline far beyond this test) and the server stays up meanwhile.
TEST_F(BadInputTest, AfterShutdownNewWorkIsRefusedAndNothingIsWritten) {
  StopServer();
  StartServer(SeedLotWith("heartbeat_timeout_s = 600"), {"--shutdown-deadline-ms", "600000"});
  fleet_ = v1::Fleet::NewStub(channel_);
  SetScene();
  if (HasFatalFailure()) return;
  v1::ShutdownRequest down;
  down.set_reason("drill");
  v1::ShutdownReply told;
  ASSERT_TRUE(Admin(&v1::Admin::Stub::Shutdown, down, &told).ok());
  ASSERT_EQ(told.stopping_size(), 1);
  ASSERT_TRUE(a_->Await([](const v1::ServerCommand& c) { return c.has_stop_at_next_vertex(); }));
  Barrier();  // the manager's shutdown rows are written
  const StatusCode FP = StatusCode::FAILED_PRECONDITION;
  v1::ReservePathRequest reserve;
  reserve.set_session_id(b_->session());
  reserve.set_epoch(b_->epoch());
  reserve.set_target_vertex_id(14);
  v1::SendCarRequest send;
  send.set_car_id("car-b");
  send.set_target_vertex_id(14);
  v1::DropOffRequest drop;
  drop.set_car_id("car-a");
  v1::RequestPickupRequest pickup;
  pickup.set_car_id("car-b");
  Play({
      {"Fleet.ReservePath", "(the call)", "after Admin.Shutdown",
       [&] { return Fleet(&v1::Fleet::Stub::ReservePath, reserve); }, FP,
       "the lot is shut down (drill); no new reservations are accepted until the server restarts"},
      {"Admin.SendCar", "(the call)", "after Admin.Shutdown",
       [&] {
         v1::SendCarReply r;
         return Admin(&v1::Admin::Stub::SendCar, send, &r);
       },
       FP, "the lot is shut down (drill)"},
      {"Admin.DropOff", "(the call)", "after Admin.Shutdown",
       [&] {
         v1::DropOffReply r;
         return Admin(&v1::Admin::Stub::DropOff, drop, &r);
       },
       FP, "the lot is shutting down (drill); no new missions"},
      {"Admin.RequestPickup", "(the call)", "after Admin.Shutdown",
       [&] {
         v1::RequestPickupReply r;
         return Admin(&v1::Admin::Stub::RequestPickup, pickup, &r);
       },
       FP, "the lot is shutting down (drill); no new missions"},
      {"Admin.Shutdown", "(the call)", "a second time",
       [&] {
         v1::ShutdownReply r;
         return Admin(&v1::Admin::Stub::Shutdown, down, &r);
       },
       FP, "already shut down"},
  });
}

// A comparison that cannot fail proves nothing: the dump must see a change
// made by a call that is accepted, and DiffDumps must name it.
TEST_F(BadInputTest, TheDumpSeesAnAcceptedChange) {
  SetScene();
  if (HasFatalFailure()) return;
  const DbDump before = Dump();
  v1::BlockVertexRequest r;
  r.set_vertex_id(14);
  r.set_reason("dump check");
  v1::BlockVertexReply rep;
  ASSERT_TRUE(Admin(&v1::Admin::Stub::BlockVertex, r, &rep).ok());
  const DbDump after = Dump();
  const std::string diff = DiffDumps(before, after, {"audit"});
  EXPECT_NE(diff.find("holds row"), std::string::npos) << diff;
  EXPECT_EQ(after.tables.at("audit").rows.size(), before.tables.at("audit").rows.size() + 1);
  EXPECT_NE(DiffDumps(before, after).find("audit row added"), std::string::npos);
}

}  // namespace
}  // namespace valet::testing
