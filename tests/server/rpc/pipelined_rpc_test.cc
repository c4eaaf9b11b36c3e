// Pipelined grants through a real server (rules.h F1-F4): a follower is
// granted behind a car driving away, hears on its Drive stream the moment
// each claimed vertex is handed to it, and, when the car ahead stops
// instead, is cut and gets the rest of its way as a Navigate in its old
// FIFO place. TearDown replays the audit log (F3: no car passes a claim).
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

class PipelinedRpcTest : public RpcTest {
 protected:
  // car-a drives 1 -> 6 -> 10 -> 14; car-b asks for 2 -> 6 -> 7 -> 3, which
  // only 6 shares: it is granted at once, behind car-a on 6.
  void GrantBehind() {
    StartServer(LotWithPipelining("seed-16", true));
    a_ = Car("car-a", 1);
    b_ = Car("car-b", 2);
    ASSERT_TRUE(a_->ReservePath({1, 6, 10, 14}, false, &ra_).ok());
    ASSERT_EQ(ra_.grant().claims_size(), 0);
    grpc::Status s = b_->ReservePath({2, 6, 7, 3}, false, &rb_);
    ASSERT_TRUE(s.ok()) << s.error_message();
    ASSERT_EQ(rb_.grant().claims_size(), 1);
    EXPECT_EQ(rb_.grant().claims(0).vertex_id(), 6);
    EXPECT_EQ(rb_.grant().claims(0).after(), "car-a");
    EXPECT_EQ(std::vector<int>(rb_.grant().ahead().begin(), rb_.grant().ahead().end()),
              (std::vector<int>{7, 3}));
  }

  void TearDown() override {
    // Streams half-closed first: the server's drain need not wait for them.
    for (auto* car : {&a_, &b_}) {
      if (*car) (*car)->Finish();
    }
    RpcTest::TearDown();
  }

  std::unique_ptr<CarClient> a_, b_;
  v1::ReservePathReply ra_, rb_;
};

TEST_F(PipelinedRpcTest, TheFollowerIsClearedOnItsStreamTheMomentTheLeaderLeaves) {
  GrantBehind();
  // Not before: entering 6 now would put two robots on it.
  grpc::Status early = b_->Arrive(6);
  EXPECT_EQ(early.error_code(), grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_NE(early.error_message().find("held by car-a"), std::string::npos)
      << early.error_message();
  ASSERT_TRUE(a_->Arrive(6).ok());
  ASSERT_TRUE(a_->Release(1).ok());
  ASSERT_TRUE(a_->Arrive(10).ok());
  EXPECT_FALSE(b_->Await([](const v1::ServerCommand& c) { return c.has_cleared(); }, 200ms))
      << "cleared while car-a was still on 6";
  ASSERT_TRUE(a_->Release(6).ok());
  auto cleared = b_->Await([](const v1::ServerCommand& c) { return c.has_cleared(); });
  ASSERT_TRUE(cleared);
  EXPECT_EQ(cleared->cleared().grant_id(), rb_.grant().grant_id());
  EXPECT_EQ(cleared->cleared().vertex_id(), 6);
  EXPECT_EQ(cleared->cleared().from(), "car-a");
  ASSERT_TRUE(b_->Drive(rb_.grant()).ok());
  const auto handoffs = AuditInDb("handoff");
  ASSERT_EQ(handoffs.size(), 1u);
  EXPECT_EQ(handoffs[0].car_id, "car-b");
  EXPECT_EQ(handoffs[0].vertex_id, 6);
}

TEST_F(PipelinedRpcTest, ALeaderThatStopsCutsTheFollowerWhoseRestComesAsNavigate) {
  GrantBehind();
  // car-a gives its grant up before it reaches 6 (it releases its target):
  // 6 will not be freed by its driving, so car-b is cut before it.
  ASSERT_TRUE(a_->Release(14).ok());
  auto cut = b_->Await([](const v1::ServerCommand& c) { return c.has_cut(); });
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->cut().grant().grant_id(), rb_.grant().grant_id());
  EXPECT_EQ(std::vector<int>(cut->cut().grant().path().begin(), cut->cut().grant().path().end()),
            (std::vector<int>{2}));
  EXPECT_EQ(cut->cut().before(), 6);
  EXPECT_EQ(cut->cut().requeued_request_id(), rb_.request_id());
  EXPECT_FALSE(cut->cut().reason().empty());
  // car-a frees what it still holds ahead; car-b's rest is granted in its
  // old place and pushed to it.
  ASSERT_TRUE(a_->Release(10).ok());
  ASSERT_TRUE(a_->Release(6).ok());
  auto rest = b_->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(rest);
  const v1::Grant& g = rest->navigate().grant();
  EXPECT_GT(g.grant_id(), rb_.grant().grant_id());
  EXPECT_EQ(std::vector<int>(g.path().begin(), g.path().end()), (std::vector<int>{2, 6, 7, 3}));
  EXPECT_EQ(g.claims_size(), 0);
  ASSERT_TRUE(b_->Drive(g).ok());
  EXPECT_EQ(AuditInDb("cut").size(), 1u);
}

// rules.h F6 through Admin.Pause: the paused leader's follower is cut before
// 6 at once; after Resume its rest is granted again behind car-a and pushed
// as a Navigate, and it is handed 6 once car-a has left it.
TEST_F(PipelinedRpcTest, PausingTheLeaderCutsTheFollowerAndResumingGrantsItAgain) {
  GrantBehind();
  auto admin = [&](bool pause) {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + 10s);
    if (pause) {
      v1::PauseRequest r;
      r.set_car_id("car-a");
      r.set_reason("person on the lane");
      v1::PauseReply reply;
      return admin_->Pause(&ctx, r, &reply);
    }
    v1::ResumeRequest r;
    r.set_car_id("car-a");
    r.set_reason("lane clear");
    v1::ResumeReply reply;
    return admin_->Resume(&ctx, r, &reply);
  };
  ASSERT_TRUE(admin(true).ok());
  auto cut = b_->Await([](const v1::ServerCommand& c) { return c.has_cut(); });
  ASSERT_TRUE(cut);
  EXPECT_EQ(cut->cut().before(), 6);
  EXPECT_EQ(cut->cut().requeued_request_id(), rb_.request_id());
  EXPECT_EQ(cut->cut().reason(), "car-a is paused by an operator");
  ASSERT_TRUE(admin(false).ok());
  auto rest = b_->Await([](const v1::ServerCommand& c) { return c.has_navigate(); });
  ASSERT_TRUE(rest);
  const v1::Grant& g = rest->navigate().grant();
  ASSERT_EQ(g.claims_size(), 1);
  EXPECT_EQ(g.claims(0).vertex_id(), 6);
  EXPECT_EQ(g.claims(0).after(), "car-a");
  ASSERT_TRUE(a_->Drive(ra_.grant()).ok());
  ASSERT_TRUE(b_->Drive(g).ok());
  const auto cuts = AuditInDb("cut");
  ASSERT_EQ(cuts.size(), 1u);
  EXPECT_NE(cuts[0].detail.find("cause=pause"), std::string::npos) << cuts[0].detail;
}

}  // namespace
}  // namespace valet::testing
