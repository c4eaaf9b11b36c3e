#include "tests/e2e/lot_harness.h"

#include <signal.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "server/audit/audit_replay.h"
#include "server/store/open_store.h"
#include "server/store/sqlite_store.h"
#include "transport/client_channel.h"

namespace valet::testing {
namespace {

using namespace std::chrono_literals;
using SystemClock = std::chrono::system_clock;

const std::string kLots = std::string(VALET_SOURCE_DIR) + "/lots/";

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Tail(const std::string& s, std::size_t n = 6000) {
  return s.size() > n ? s.substr(s.size() - n) : s;
}

// The bearer token of a lot started with Options::operator_token.
void Authorize(grpc::ClientContext& ctx, const std::string& token) {
  if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
}

template <typename Reply, typename Call>
grpc::Status Unary(const std::string& token, Call call, Reply* reply) {
  grpc::ClientContext ctx;
  ctx.set_deadline(SystemClock::now() + 10s);
  Authorize(ctx, token);
  return call(&ctx, reply);
}

}  // namespace

std::array<double, 3> OnVertex(int vertex, double angle_rad) {
  // seed-16 is a 4 x 4 grid, 20 apart from (20, 20), numbered by rows.
  const int i = vertex - 1;
  return {20.0 + 20.0 * (i % 4), 20.0 + 20.0 * (i / 4), angle_rad};
}

std::array<double, 3> OffLot(int i) { return {6.0 + 10.0 * i, 6.0, 0.0}; }

// --- EventLog ---

EventLog::EventLog(v1::Admin::Stub* admin, const std::string& token) {
  Authorize(context_, token);
  reader_ = admin->WatchEvents(&context_, v1::WatchEventsRequest{});
  // Subscribed once the server's initial metadata is in: nothing is missed.
  reader_->WaitForInitialMetadata();
  thread_ = std::thread([this] { Run(); });
}

EventLog::~EventLog() {
  context_.TryCancel();
  if (thread_.joinable()) thread_.join();
}

void EventLog::Run() {
  v1::Event e;
  while (reader_->Read(&e)) {
    std::lock_guard lock(mu_);
    events_.push_back(e);
    cv_.notify_all();
  }
  (void)reader_->Finish();
  std::lock_guard lock(mu_);
  ended_ = true;
  cv_.notify_all();
}

std::optional<v1::AuditEvent> EventLog::WaitAudit(
    const std::function<bool(const v1::AuditEvent&)>& match, std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  std::size_t checked = 0;
  std::optional<v1::AuditEvent> found;
  cv_.wait_for(lock, timeout, [&] {
    for (; checked < events_.size(); ++checked) {
      const v1::Event& e = events_[checked];
      if (e.has_audit() && match(e.audit())) {
        found = e.audit();
        return true;
      }
    }
    return ended_;
  });
  return found;
}

std::optional<v1::AuditEvent> EventLog::WaitAudit(const std::string& kind, const std::string& car,
                                                  std::chrono::milliseconds timeout) {
  return WaitAudit(
      [&](const v1::AuditEvent& a) { return a.kind() == kind && (car.empty() || a.car_id() == car); },
      timeout);
}

std::vector<v1::AuditEvent> EventLog::Audit() const {
  std::lock_guard lock(mu_);
  std::vector<v1::AuditEvent> out;
  for (const v1::Event& e : events_) {
    if (e.has_audit()) out.push_back(e.audit());
  }
  return out;
}

std::vector<v1::Event> EventLog::Events() const {
  std::lock_guard lock(mu_);
  return events_;
}

std::string EventLog::Describe() const {
  std::string out;
  for (const v1::AuditEvent& a : Audit()) {
    out += std::to_string(a.seq()) + " " + a.kind() + " " + a.car_id() + " " +
           (a.has_vertex_id() ? std::to_string(a.vertex_id()) : "-") + " " + a.detail() + "\n";
  }
  return out;
}

// --- LotHarness ---

bool LotHarness::Pipelined() {
  const char* env = std::getenv("VALET_E2E_PIPELINING");
  return env == nullptr || std::string(env) != "false";
}

void LotHarness::StartLot(const std::vector<std::array<double, 3>>& spawn, Options options) {
  // A copy of the bundled lot with the test's obstruction timeout; the graph beside it.
  std::string lot = ReadAll(kLots + options.lot + ".toml");
  lot = std::regex_replace(lot, std::regex("obstruction_timeout_s = [0-9.]+"),
                           "obstruction_timeout_s = " + std::to_string(options.obstruction_timeout_s));
  // The suite runs twice (tests/e2e/CMakeLists.txt): on the default rules,
  // and with VALET_E2E_PIPELINING=false on whole-path grants (rules.h R2).
  // [policy] is the bundled lots' last table.
  if (!Pipelined()) lot += "\npipelining = false\n";
  dir_.Write(options.lot + ".graph", ReadAll(kLots + options.lot + ".graph"));
  lot_file_ = dir_.Write(options.lot + ".toml", lot).string();
  db_file_ = options.db.empty() ? dir_.File("ledger.db") : options.db;
  options_ = options;
  StartSim(spawn, "127.0.0.1:0");
  if (!sim_) return;
  if (!options.operator_token.empty()) {
    tokens_file_ = dir_.Write("operators.tokens", options.operator_token + "\n").string();
    std::filesystem::permissions(tokens_file_, std::filesystem::perms::owner_read |
                                                   std::filesystem::perms::owner_write);
  }
  std::string why;
  server_ = ChildProcess::Start(
      {.binary = VALET_SERVER_BIN,
       .args = ServerArgs("127.0.0.1:0"),
       .log = dir_.File("server.log"),
       .listening_prefix = "valet-server listening on "},
      &why);
  ASSERT_TRUE(server_) << why;
  server_list_ = server_->address();
  for (int i = 0; i < options.standbys; ++i) {
    auto standby = ChildProcess::Start(
        {.binary = VALET_SERVER_BIN,
         .args = ServerArgs("127.0.0.1:0"),
         .log = dir_.File("server.standby." + std::to_string(i) + ".log"),
         .listening_prefix = "valet-server standby on "},
        &why);
    ASSERT_TRUE(standby) << why;
    server_list_ += "," + standby->address();
    standbys_.push_back(std::move(standby));
  }
  channel_ = standbys_.empty()
                 ? grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials())
                 : transport::OpenChannel(server_list_, transport::ClientTlsPem{});
  admin_ = v1::Admin::NewStub(channel_);
  events_ = std::make_unique<EventLog>(admin_.get(), options.operator_token);
}

std::vector<std::string> LotHarness::ServerArgs(const std::string& listen) const {
  std::vector<std::string> args = {"--listen", listen, "--db", db_file_, "--lot", lot_file_,
                                   "--dropoff", options_.dropoff, "--shutdown-deadline-ms",
                                   options_.shutdown_deadline_ms, "--log-level", "debug"};
  if (!options_.db.empty()) {
    args.push_back("--lease-ms");
    args.push_back(options_.lease_ms);
  }
  if (!tokens_file_.empty()) {
    args.push_back("--operator-tokens");
    args.push_back(tokens_file_);
  }
  return args;
}

void LotHarness::FailOver(std::chrono::milliseconds* took) {
  ASSERT_FALSE(standbys_.empty()) << "FailOver needs Options::standbys";
  const std::string killed = server_->address();
  const std::string log = dir_.File("server." + std::to_string(++failovers_) + ".log");
  EXPECT_EQ(server_->Stop(SIGKILL, kLong), 128 + SIGKILL);
  const auto died = std::chrono::steady_clock::now();
  std::optional<std::size_t> next;
  while (!next && std::chrono::steady_clock::now() < died + kLong) {
    for (std::size_t i = 0; i < standbys_.size() && !next; ++i) {
      // A standby's stdout holds a listening line only once it is active.
      if (standbys_[i]->WaitForStdout("valet-server listening on ", 5ms)) next = i;
    }
  }
  ASSERT_TRUE(next) << "no standby took over\n" << Logs();
  if (took != nullptr) {
    *took = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() -
                                                                  died);
  }
  std::string why;
  auto again = ChildProcess::Start({.binary = VALET_SERVER_BIN,
                                    .args = ServerArgs(killed),
                                    .log = log,
                                    .listening_prefix = "valet-server standby on "},
                                   &why);
  ASSERT_TRUE(again) << why;
  server_ = std::move(standbys_[*next]);
  standbys_.erase(standbys_.begin() + static_cast<std::ptrdiff_t>(*next));
  standbys_.push_back(std::move(again));
}

void LotHarness::StartSim(const std::vector<std::array<double, 3>>& spawn,
                          const std::string& listen) {
  std::string spawn_text;
  for (const auto& [x, y, a] : spawn) {
    spawn_text += std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(a) + "\n";
  }
  const std::string n = std::to_string(++sim_starts_);
  const std::string spawn_file = dir_.Write("spawn." + n + ".txt", spawn_text).string();
  std::string why;
  sim_ = ChildProcess::Start({.binary = VALET_SIM_BINARY,
                              .args = {"--listen", listen, "--spawn-file", spawn_file,
                                       "--tick-ms", options_.tick_ms, "--watchdog-ms",
                                       options_.watchdog_ms},
                              .log = dir_.File(sim_starts_ == 1 ? "sim.log" : "sim." + n + ".log"),
                              .listening_prefix = "valet-sim listening on "},
                             &why);
  ASSERT_TRUE(sim_) << why;
  sim_port_ = static_cast<uint16_t>(std::stoi(sim_->address().substr(sim_->address().find(':') + 1)));
}

void LotHarness::RestartSim(const std::vector<std::array<double, 3>>& spawn) {
  ASSERT_TRUE(sim_);
  const std::string address = sim_->address();
  EXPECT_EQ(sim_->Stop(SIGKILL, kLong), 128 + SIGKILL);
  sim_.reset();
  StartSim(spawn, address);
}

std::unique_ptr<ChildProcess> LotHarness::LaunchCar(int robot, const CarSpec& car,
                                                    std::string* log) {
  std::string why;
  // A restarted car logs to a new file, so the old process's log is kept.
  *log = dir_.File(car.car_id + "." + std::to_string(++car_starts_) + ".log");
  auto process = ChildProcess::Start(
      {.binary = VALET_CAR_BIN,
       .args = {"--server", server_list_, "--sim", sim_->address(), "--robot",
                std::to_string(robot), "--car", car.car_id, "--battery", std::to_string(car.battery),
                "--charge-rate", "0.25", "--log-level", "debug"},
       .log = *log,
       .listening_prefix = ""},
      &why);
  EXPECT_TRUE(process) << why;
  return process;
}

void LotHarness::StartCar(int robot, const CarSpec& car) {
  std::string log;
  auto process = LaunchCar(robot, car, &log);
  ASSERT_TRUE(process);
  car_robot_[car.car_id] = robot;
  cars_[car.car_id] = std::move(process);
  ASSERT_TRUE(CarEventually(car.car_id, [](const v1::CarInfo& c) {
    return !c.session_id().empty() && c.state() != v1::CAR_LOST;
  })) << car.car_id << " did not connect\n" << Logs() << ReadAll(log);
}

void LotHarness::KillCar(const std::string& car_id) {
  ASSERT_TRUE(cars_[car_id]);
  EXPECT_EQ(cars_[car_id]->Stop(SIGKILL, kLong), 128 + SIGKILL);
}

void LotHarness::TearDown() {
  if (!sim_) return;
  // Safety, for every test: no robot came closer to another than two radii,
  // nothing touched, and the audit log replays with no broken invariant.
  if (auto stats = SimStats()) {
    EXPECT_GE(stats->min_distance, kTwoRobotRadii) << "robots came too close\n" << Logs();
    EXPECT_EQ(stats->contacts, 0) << Logs();
  } else {
    ADD_FAILURE() << "no stats from valet-sim";
  }
  for (auto& [id, car] : cars_) {
    if (car) car->Stop(SIGTERM, 10s);
  }
  if (server_ && server_->Alive()) server_->Stop(SIGTERM, kLong);
  for (auto& standby : standbys_) standby->Stop(SIGTERM, kLong);
  events_.reset();
  auto source = OpenAuditSource(db_file_);
  ASSERT_TRUE(source.ok()) << source.status().ToString();
  auto verdict = VerifyAudit(**source);
  ASSERT_TRUE(verdict.ok()) << verdict.status().ToString();
  EXPECT_FALSE(verdict->chain_break) << *verdict->chain_break;
  for (const auto& v : verdict->violations) ADD_FAILURE() << "audit seq " << v.seq << ": " << v.what;
  for (const auto& d : verdict->holds_mismatch) ADD_FAILURE() << "holds vs replay: " << d;
}

void LotHarness::Place(int robot, double x, double y, double angle_rad, double within) {
  auto client = SimClient::Connect(sim_port_);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Send("place " + std::to_string(robot) + " " + std::to_string(x) + " " +
                           std::to_string(y) + " " + std::to_string(angle_rad) + "\n"));
  // The command is applied before the next tick's poses go out.
  ASSERT_TRUE(client->PosesUntil([&](const dss::Poses& p) {
    const dss::RobotPose* r = p.Find(robot);
    return r != nullptr && std::hypot(r->x - x, r->y - y) < within;
  }, kLong));
}

bool LotHarness::RobotAtRest(int robot, int ticks) {
  auto client = SimClient::Connect(sim_port_);
  if (!client) return false;
  std::optional<dss::RobotPose> last;
  int still = 0;
  return client->PosesUntil([&](const dss::Poses& p) {
    const dss::RobotPose* r = p.Find(robot);
    if (r == nullptr) return false;
    still = last && std::hypot(r->x - last->x, r->y - last->y) < 1e-6 ? still + 1 : 0;
    last = *r;
    return still >= ticks;
  }, kLong).has_value();
}

void LotHarness::Obstacle(double x, double y) {
  auto client = SimClient::Connect(sim_port_);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Send("obstacle " + std::to_string(x) + " " + std::to_string(y) + "\n"));
  ASSERT_TRUE(client->NextPoses());  // applied by the time the next tick is out
  ASSERT_TRUE(client->NextPoses());
}

void LotHarness::ObstacleOff() {
  auto client = SimClient::Connect(sim_port_);
  ASSERT_TRUE(client);
  ASSERT_TRUE(client->Send("obstacle off\n"));
  ASSERT_TRUE(client->NextPoses());
  ASSERT_TRUE(client->NextPoses());
}

std::optional<dss::StatsReport> LotHarness::SimStats() {
  auto client = SimClient::Connect(sim_port_);
  if (!client || !client->Send("stats\n")) return std::nullopt;
  return client->NextStats();
}

std::optional<dss::Poses> LotHarness::LatestPoses() {
  auto client = SimClient::Connect(sim_port_);
  if (!client) return std::nullopt;
  return client->NextPoses();
}

std::optional<v1::CarInfo> LotHarness::FindCar(const std::string& id) {
  auto cars = Cars();
  auto it = cars.find(id);
  if (it == cars.end()) return std::nullopt;
  return it->second;
}

std::map<std::string, v1::CarInfo> LotHarness::Cars() {
  v1::ListCarsReply reply;
  std::map<std::string, v1::CarInfo> out;
  if (!Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::ListCarsReply* r) {
        return admin_->ListCars(c, {}, r);
      }, &reply).ok()) {
    return out;
  }
  for (const auto& c : reply.cars()) out[c.car_id()] = c;
  return out;
}

grpc::Status LotHarness::SendCar(const std::string& car, int target, v1::SendCarReply* reply) {
  v1::SendCarReply ignored;
  v1::SendCarRequest request;
  request.set_car_id(car);
  request.set_target_vertex_id(target);
  request.set_reason("e2e test");
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::SendCarReply* r) {
    return admin_->SendCar(c, request, r);
  }, reply != nullptr ? reply : &ignored);
}

grpc::Status LotHarness::ResyncCar(const std::string& car, int vertex, const std::string& reason,
                                   v1::ResyncCarReply* reply) {
  v1::ResyncCarReply ignored;
  v1::ResyncCarRequest request;
  request.set_car_id(car);
  request.set_vertex_id(vertex);
  request.set_reason(reason);
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::ResyncCarReply* r) {
    return admin_->ResyncCar(c, request, r);
  }, reply != nullptr ? reply : &ignored);
}

grpc::Status LotHarness::BlockVertex(int vertex, const std::string& reason) {
  v1::BlockVertexRequest request;
  request.set_vertex_id(vertex);
  request.set_reason(reason);
  v1::BlockVertexReply reply;
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::BlockVertexReply* r) {
    return admin_->BlockVertex(c, request, r);
  }, &reply);
}

grpc::Status LotHarness::UnblockVertex(int vertex, const std::string& reason) {
  v1::UnblockVertexRequest request;
  request.set_vertex_id(vertex);
  request.set_reason(reason);
  v1::UnblockVertexReply reply;
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::UnblockVertexReply* r) {
    return admin_->UnblockVertex(c, request, r);
  }, &reply);
}

grpc::Status LotHarness::RequestPickup(const std::string& car, v1::RequestPickupReply* reply) {
  v1::RequestPickupReply ignored;
  v1::RequestPickupRequest request;
  request.set_car_id(car);
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::RequestPickupReply* r) {
    return admin_->RequestPickup(c, request, r);
  }, reply != nullptr ? reply : &ignored);
}

grpc::Status LotHarness::Shutdown(const std::string& reason) {
  v1::ShutdownReply reply;
  v1::ShutdownRequest request;
  request.set_reason(reason);
  return Unary(options_.operator_token, [&](grpc::ClientContext* c, v1::ShutdownReply* r) {
    return admin_->Shutdown(c, request, r);
  }, &reply);
}

bool LotHarness::CarEventually(const std::string& id,
                               const std::function<bool(const v1::CarInfo&)>& done,
                               std::chrono::milliseconds timeout) {
  return Eventually([&] {
    auto car = FindCar(id);
    if (car && done(*car)) return true;
    std::this_thread::sleep_for(20ms);  // poll the server gently
    return false;
  }, timeout);
}

bool LotHarness::RestsAt(const std::string& id, int vertex) {
  return CarEventually(id, [&](const v1::CarInfo& c) {
    return c.vertex_id() == vertex && c.grant().grant_id() == 0 && c.holds_size() == 1 &&
           c.holds(0) == vertex;
  });
}

std::optional<int> LotHarness::WaitServerExit(std::chrono::milliseconds timeout) {
  return server_->Wait(timeout);
}

std::optional<AuditRecord> LotHarness::DbAudit(const std::string& kind) {
  auto source = OpenAuditSource(db_file_);
  if (!source.ok()) return std::nullopt;
  const AuditKind wanted = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
  std::optional<AuditRecord> last;
  (void)(*source)->ReadAudit({}, [&](const AuditRecord& r) {
    if (r.kind == wanted) last = r;
    return true;
  });
  return last;
}

std::string LotHarness::Logs() const {
  return "\n--- server.log (tail)\n" + Tail(server_ ? server_->Log() : "") + "\n--- audit\n" +
         Tail(events_ ? events_->Describe() : "", 12000);
}

}  // namespace valet::testing
