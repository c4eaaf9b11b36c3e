// The independent replay's judgement of hand-written logs: what it must
// flag and what it must let pass, row by row.
#include "server/audit/audit_replay.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace valet {
namespace {

// Rows are written as detail text "path=7,6,5 wait=0". A log in the path
// column's form (migration 0006) moves the path out of the detail into the
// column, as the ledger writes it today; the legacy form leaves it there.
enum class Form { kLegacyDetail, kPathColumn };

class Log {
 public:
  explicit Log(Form form) : form_(form) {}
  Log& Row(std::string kind, std::string car, std::optional<VertexId> vertex,
           std::optional<GrantId> grant, std::optional<RequestId> request, std::string detail) {
    AuditRecord r;
    r.seq = static_cast<AuditSeq>(rows_.size()) + 1;
    r.at_ms = 1000 + r.seq;
    r.kind = ParseAuditKind(kind).value();  // throws (fails the test) on a typo
    if (!car.empty()) r.car_id = std::move(car);
    r.vertex_id = vertex;
    r.grant_id = grant;
    r.request_id = request;
    r.detail = std::move(detail);
    if (form_ == Form::kPathColumn && r.detail.rfind("path=", 0) == 0) {
      const std::size_t end = r.detail.find(' ');
      r.path = ParsePath(r.detail.substr(5, end == std::string::npos ? end : end - 5)).value();
      r.detail = end == std::string::npos ? "" : r.detail.substr(end + 1);
    }
    rows_.push_back(std::move(r));
    return *this;
  }
  std::vector<std::string> Violations() const {
    AuditReplay replay;
    for (const AuditRecord& r : rows_) replay.Feed(r);
    std::vector<std::string> out;
    for (const ReplayViolation& v : replay.violations()) out.push_back(v.what);
    return out;
  }

 private:
  Form form_;
  std::vector<AuditRecord> rows_;
};

// car-1 drives 7 -> 6 -> 5 on a pipelined grant and still occupies 7 and 6
// behind it; car-2 then waits for 6; car-3's path shares vertex 2 with
// car-2's and is free. `paused`: an operator paused car-1 before car-2 asked.
Log OvertakeBehindTrailingHolds(bool paused, Form form) {
  Log log(form);
  log.Row("enter", "car-1", 7, std::nullopt, std::nullopt, "")
      .Row("request", "car-1", 5, std::nullopt, 1, "path=7,6,5 wait=0")
      .Row("grant", "car-1", 5, 1, 1, "path=7,6,5 claims=none")
      .Row("arrive", "car-1", 6, 1, std::nullopt, "")
      .Row("arrive", "car-1", 5, 1, std::nullopt, "grant_done=1");
  if (paused) log.Row("pause", "car-1", std::nullopt, std::nullopt, std::nullopt, "reason=x cars=1");
  log.Row("enter", "car-2", 3, std::nullopt, std::nullopt, "")
      .Row("request", "car-2", 9, std::nullopt, 2, "path=3,2,6,9 wait=1")
      .Row("wait", "car-2", 9, std::nullopt, 2, "blocked_by=vertex 6 occupied by car-1")
      .Row("enter", "car-3", 4, std::nullopt, std::nullopt, "")
      .Row("request", "car-3", 10, std::nullopt, 3, "path=4,2,10 wait=1")
      .Row("grant", "car-3", 10, 2, 3, "path=4,2,10 claims=none");
  return log;
}

// A trailing hold is being left (its robot has reached the next vertex), so
// a waiter behind it is live and may not be overtaken (rules.h R4, F1).
class AuditReplayForms : public ::testing::TestWithParam<Form> {};

TEST_P(AuditReplayForms, AWaiterBehindATrailingHoldIsLiveAndMayNotBeOvertaken) {
  const auto violations = OvertakeBehindTrailingHolds(/*paused=*/false, GetParam()).Violations();
  ASSERT_EQ(violations.size(), 1u);
  EXPECT_NE(violations[0].find("request 3 of car-3 granted before earlier conflicting request 2"),
            std::string::npos)
      << violations[0];
}

// A paused car leaves nothing (F6): the ledger counts the waiter behind it
// as dead, and a dead request holds nobody back (R4). The crash test's
// checker flagged this one in about one run in eight before the replay knew.
TEST_P(AuditReplayForms, AWaiterBehindAPausedCarIsDeadAndMayBeOvertaken) {
  EXPECT_EQ(OvertakeBehindTrailingHolds(/*paused=*/true, GetParam()).Violations(),
            std::vector<std::string>{});
}

INSTANTIATE_TEST_SUITE_P(AuditReplay, AuditReplayForms,
                         ::testing::Values(Form::kLegacyDetail, Form::kPathColumn),
                         [](const ::testing::TestParamInfo<Form>& form) {
                           return form.param == Form::kLegacyDetail ? "LegacyDetail" : "PathColumn";
                         });

}  // namespace
}  // namespace valet
