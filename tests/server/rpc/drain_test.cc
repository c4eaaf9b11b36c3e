// SIGTERM while the parking manager has work in flight or due (issue 21): a
// pick-up dispatch granted, a pick-up queued for a charging car, a drop-off
// waiting for a spot. During the drain the charging car reaches
// battery_charged and a spot frees — before the fix each such event
// dispatched a car, was refused (the server drains) and retried on every
// later event, and the process never exited. Now it exits 0 within the
// drain timeout plus the documented bound, and no mission starts once the
// drain began.
//
// seed-16: drop-off 1, pick-up 4, chargers 13 and 16, parking 2 3 5 8 9 12 14 15.
#include <signal.h>

#include <map>
#include <set>

#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

constexpr auto kDrainTimeout = std::chrono::milliseconds(1500);
// docs/operating.md: the process ends within the drain timeout plus 1 s.
constexpr auto kDrainBound = std::chrono::milliseconds(1000);

v1::CarReport Battery(double battery) {
  v1::CarReport r;
  r.mutable_battery()->set_battery(battery);
  return r;
}

class DrainTest : public RpcTest {
 protected:
  DrainTest() { manager_flags_ = {"--dropoff", "auto"}; }

  CarClient& Car(const std::string& id, std::int32_t vertex, double battery) {
    auto car = std::make_unique<CarClient>(channel_, id);
    grpc::Status s = car->Open(vertex, battery);
    EXPECT_TRUE(s.ok()) << id << ": " << s.error_message();
    car->StartHeartbeats();
    cars_[id] = std::move(car);
    return *cars_[id];
  }

  grpc::Status Pickup(const std::optional<std::string>& car, v1::RequestPickupReply* reply) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    v1::RequestPickupRequest r;
    if (car) r.set_car_id(*car);
    return admin_->RequestPickup(&ctx, r, reply);
  }

  std::size_t Count(const std::string& kind) {
    v1::QueryAuditRequest q;
    q.set_kind(kind);
    return Audit(q).size();
  }

  std::map<std::string, std::unique_ptr<CarClient>> cars_;
};

bool IsShutdown(const v1::ServerCommand& c) { return c.has_shutdown(); }

TEST_F(DrainTest, SigtermWithMissionsInFlightAndDueExitsWithinTheBoundAndStartsNothing) {
  StartServer(BundledLot("seed-16"),
              {"--drain-timeout-ms", std::to_string(kDrainTimeout.count())});
  for (std::int32_t spot : {2, 3, 5, 8, 9, 12, 14, 15}) Car("p" + std::to_string(spot), spot, 0.8);
  CarClient& charging = Car("car-c", 13, 0.5);
  Car("car-h", 16, 0.5);
  ASSERT_TRUE(Eventually([&] { return Count("charge_start") == 2; }));
  Car("car-d", 1, 0.8);  // dropped off at once; every spot is taken
  ASSERT_TRUE(Eventually([&] { return Count("dropoff_wait") == 1; }));
  v1::RequestPickupReply queued;
  ASSERT_TRUE(Pickup(std::string("car-c"), &queued).ok());
  EXPECT_EQ(queued.position(), 1);  // still charging
  v1::RequestPickupReply served;
  ASSERT_TRUE(Pickup(std::nullopt, &served).ok());
  ASSERT_FALSE(served.car_id().empty());  // a parked car is on its way to pick-up
  CarClient& driving = *cars_.at(served.car_id());
  const auto nav = driving.Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(nav.has_value());
  const v1::Grant& grant = nav->navigate().grant();
  ASSERT_GE(grant.path_size(), 3);
  const std::int32_t spot = grant.path(0);
  const auto before = Audit();
  ASSERT_FALSE(before.empty());
  const std::int64_t last_seq = before.back().seq();

  const auto sigterm = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(server_->pid(), SIGTERM), 0);
  // The cars hear `shutdown` but keep their streams open (the drain waits
  // its whole timeout) and keep reporting: car-c is charged, the car on its
  // way to pick-up leaves its parking spot (a spot frees for car-d), car-h
  // is charged too.
  ASSERT_TRUE(charging.Await(IsShutdown).has_value());
  ASSERT_TRUE(charging.Report(Battery(0.95)));
  ASSERT_TRUE(driving.Await(IsShutdown).has_value());
  ASSERT_TRUE(driving.Arrived(grant.path(1)));
  ASSERT_TRUE(driving.Departed(spot));
  ASSERT_TRUE(cars_.at("car-h")->Report(Battery(0.95)));
  for (int i = 0; i < 20; ++i) ASSERT_TRUE(charging.Report(Battery(0.96)));

  const auto code = server_->AwaitExit(kDrainTimeout + kDrainBound + 5s);
  const auto took = std::chrono::steady_clock::now() - sigterm;
  ASSERT_TRUE(code.has_value()) << "no exit after SIGTERM\n" << server_->Log();
  EXPECT_EQ(*code, 0);
  EXPECT_LT(took, kDrainTimeout + kDrainBound)
      << std::chrono::duration_cast<std::chrono::milliseconds>(took).count() << " ms";
  const std::string log = server_->Log();
  EXPECT_EQ(log.find("drain_overrun"), std::string::npos) << log;
  server_.reset();

  // The departure during the drain reached the ledger (so the manager had
  // something to act on), and nothing was started or retried after SIGTERM.
  auto source = SqliteAuditSource::Open(db());
  ASSERT_TRUE(source.ok());
  AuditQuery after;
  after.after_seq = static_cast<AuditSeq>(last_seq);
  std::vector<AuditRecord> rows;
  ASSERT_TRUE((*source)->ReadAudit(after, [&](const AuditRecord& r) {
    rows.push_back(r);
    return true;
  }).ok());
  bool released = false;
  for (const AuditRecord& r : rows) {
    released = released || (r.kind == AuditKind::kRelease && r.car_id == served.car_id() &&
                            r.vertex_id == spot);
    EXPECT_NE(r.kind, AuditKind::kDispatch) << r.detail;
    EXPECT_NE(r.kind, AuditKind::kDispatchFailed) << r.car_id.value_or("-") << " " << r.detail;
    EXPECT_NE(r.kind, AuditKind::kCharged) << r.car_id.value_or("-");
  }
  EXPECT_TRUE(released);
  // And over the whole run: at most one dispatch_failed per car and cause.
  std::set<std::string> causes;
  for (const AuditRecord& r : AuditInDb("dispatch_failed")) {
    EXPECT_TRUE(causes.insert(r.car_id.value_or("-") + " " + r.detail).second) << r.detail;
  }
}

}  // namespace
}  // namespace valet::testing
