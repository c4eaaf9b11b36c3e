// The ledger's published view (Ledger::View, issue 15): reads never enter
// the writer's queue, so a read answers while a commit is stuck on the disk;
// a caller reads its own writes; a published view never changes.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include "tests/server/ledger/car_driver.h"
#include "tests/server/ledger/ledger_fixture.h"
#include "tests/server/ledger/view_check.h"

namespace valet {
namespace {

// A SQLite store whose commits wait at a gate the test opens: the writer
// thread is stuck in a commit, as on a slow disk.
class GatedStore final : public Store {
 public:
  explicit GatedStore(std::unique_ptr<Store> inner) : inner_(std::move(inner)) {}
  Result<LedgerImage> Load() override { return inner_->Load(); }
  Status Commit(std::span<const Change> changes) override {
    std::unique_lock lock(mu_);
    ++arrived_;
    cv_.notify_all();
    cv_.wait(lock, [&] { return open_; });
    return inner_->Commit(changes);
  }
  void Close() {
    std::lock_guard lock(mu_);
    open_ = false;
  }
  void Open() {
    std::lock_guard lock(mu_);
    open_ = true;
    cv_.notify_all();
  }
  int arrived() {
    std::lock_guard lock(mu_);
    return arrived_;
  }
  // True once `n` commits reached the gate.
  bool AwaitArrived(int n) {
    std::unique_lock lock(mu_);
    return cv_.wait_for(lock, std::chrono::seconds(30), [&] { return arrived_ >= n; });
  }

 private:
  std::unique_ptr<Store> inner_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool open_ = true;
  int arrived_ = 0;
};

class LedgerViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto inner = OpenStore(dir_.File("view.db"));
    ASSERT_TRUE(inner.ok()) << inner.status().ToString();
    auto gated = std::make_unique<GatedStore>(std::move(inner).value());
    gate_ = gated.get();
    auto opened = Ledger::Open(lot_, std::move(gated));
    ASSERT_TRUE(opened.ok()) << opened.status().ToString();
    ledger_ = std::move(opened).value();
  }

  testing::TempDir dir_;
  const Lot lot_ = testing::LoadBundledLot("seed-16");
  GatedStore* gate_ = nullptr;
  std::unique_ptr<Ledger> ledger_;
};

TEST_F(LedgerViewTest, ACallerReadsItsOwnWritesAndAPublishedViewNeverChanges) {
  auto a = ledger_->Attach("car-a", 1);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  const std::shared_ptr<const LedgerView> before = ledger_->View();
  const std::size_t holds_before = before->state.holds.size();
  auto granted = ledger_->Reserve({"car-a", a->epoch, {1, 6, 2}, false});
  ASSERT_TRUE(granted.ok()) << granted.status().ToString();
  ASSERT_EQ(granted->kind, ReserveOutcome::Kind::kGranted);
  const std::shared_ptr<const LedgerView> after = ledger_->View();
  EXPECT_GT(after->version, before->version);
  EXPECT_EQ(after->state.ActiveGrantOf("car-a")->grant_id, granted->grant.grant_id)
      << "the view published before Reserve returned lacks its grant";
  EXPECT_EQ(before->state.holds.size(), holds_before) << "a published view changed";
  EXPECT_EQ(before->state.ActiveGrantOf("car-a"), nullptr);
  auto snap = ledger_->ReadSnapshot();
  ASSERT_TRUE(snap.ok());
  EXPECT_EQ(snap->active_grants.size(), 1u);
}

TEST_F(LedgerViewTest, AReadAnswersWhileTheWriterIsStuckInACommit) {
  auto a = ledger_->Attach("car-a", 1);
  ASSERT_TRUE(a.ok());
  const int committed = gate_->arrived();
  gate_->Close();
  std::future<Result<ReserveOutcome>> stuck = std::async(std::launch::async, [&] {
    return ledger_->Reserve({"car-a", a->epoch, {1, 6, 2}, false});
  });
  ASSERT_TRUE(gate_->AwaitArrived(committed + 1)) << "the Reserve never reached the store";
  // The writer is inside Commit; a read through its queue would wait here.
  std::future<Result<LedgerSnapshot>> read =
      std::async(std::launch::async, [&] { return ledger_->ReadSnapshot(); });
  // Destroyed before the future: a failed assertion opens the gate before
  // the futures' destructors wait for the stuck calls.
  struct OpenOnExit {
    GatedStore* gate;
    ~OpenOnExit() { gate->Open(); }
  } open_on_exit{gate_};
  ASSERT_EQ(read.wait_for(std::chrono::seconds(10)), std::future_status::ready)
      << "the read waited for the writer's commit";
  auto snap = read.get();
  ASSERT_TRUE(snap.ok()) << snap.status().ToString();
  EXPECT_TRUE(snap->active_grants.empty()) << "an uncommitted grant was visible";
  EXPECT_EQ(snap->cars.size(), 1u);
  EXPECT_EQ(std::future_status::timeout, stuck.wait_for(std::chrono::milliseconds(0)))
      << "the gate did not hold the commit: the test tested nothing";
  gate_->Open();
  auto outcome = stuck.get();
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(ledger_->ReadSnapshot()->active_grants.size(), 1u);
}

// Views are recycled and brought up to date from the records of the
// commits they missed; one a reader still holds is not reused, and one too
// far behind is replaced by a whole copy. Random operations of eight cars,
// some views held across several of them so that every path is taken;
// after each operation (the writer idle: the call has been answered) the
// newest view must be exactly the committed records.
TEST(LedgerViewReplay, EveryPublishedViewIsExactlyTheCommittedRecords) {
  testing::LedgerFixture fx("seed-16", 64, "", true);
  std::vector<std::unique_ptr<testing::CarDriver>> cars;
  std::vector<VertexId> starts;
  for (const Vertex& v : fx.lot().vertices()) {
    if (v.role != Role::kNone) starts.push_back(v.id);
  }
  for (int i = 0; i < 8; ++i) {
    cars.push_back(std::make_unique<testing::CarDriver>(fx.ledger(), fx.heard(),
                                                        "car-" + std::to_string(i), 500 + i));
    ASSERT_EQ(cars.back()->Start(starts[static_cast<std::size_t>(i)]), std::nullopt);
  }
  std::vector<std::shared_ptr<const LedgerView>> held;
  std::uint64_t versions_seen = 0;
  std::uint64_t last_version = fx.ledger().View()->version;
  for (int step = 0; step < 300; ++step) {
    auto& car = *cars[static_cast<std::size_t>(step % 8)];
    if (auto failure = car.Step(nullptr)) ADD_FAILURE() << *failure;
    const std::shared_ptr<const LedgerView> view = fx.ledger().View();
    if (view->version != last_version) ++versions_seen;
    last_version = view->version;
    const std::string wrong = testing::ViewDiffersFromStore(view->state, fx.db_path());
    ASSERT_EQ(wrong, "") << "after step " << step << " (" << car.car() << "), view "
                         << view->version;
    // Hold every seventh view for five steps: the pool then has none to
    // reuse, or only one too old to catch up.
    if (step % 7 == 0) held.push_back(view);
    if (held.size() > 0 && step % 7 == 5) held.erase(held.begin());
  }
  EXPECT_GT(versions_seen, 100u) << "the cars changed too little to test the replay";
}

}  // namespace
}  // namespace valet
