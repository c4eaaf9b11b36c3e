// The ledger's published view (Ledger::View, issue 15): reads never enter
// the writer's queue, so a read answers while a commit is stuck on the disk;
// a caller reads its own writes; a published view never changes.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

#include "tests/server/ledger/ledger_fixture.h"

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

}  // namespace
}  // namespace valet
