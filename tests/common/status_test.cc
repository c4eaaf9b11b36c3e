// Status and Result: codes numbered like grpc::StatusCode, their names, and
// the text a Status prints as.
#include "common/status.h"

#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace valet {
namespace {

TEST(Status, EveryCodeHasGrpcsNumberAndName) {
  const std::vector<std::pair<Code, std::pair<int, std::string>>> codes = {
      {Code::kOk, {0, "OK"}},
      {Code::kCancelled, {1, "CANCELLED"}},
      {Code::kInvalidArgument, {3, "INVALID_ARGUMENT"}},
      {Code::kDeadlineExceeded, {4, "DEADLINE_EXCEEDED"}},
      {Code::kNotFound, {5, "NOT_FOUND"}},
      {Code::kAlreadyExists, {6, "ALREADY_EXISTS"}},
      {Code::kPermissionDenied, {7, "PERMISSION_DENIED"}},
      {Code::kResourceExhausted, {8, "RESOURCE_EXHAUSTED"}},
      {Code::kFailedPrecondition, {9, "FAILED_PRECONDITION"}},
      {Code::kAborted, {10, "ABORTED"}},
      {Code::kOutOfRange, {11, "OUT_OF_RANGE"}},
      {Code::kInternal, {13, "INTERNAL"}},
      {Code::kUnavailable, {14, "UNAVAILABLE"}},
      {Code::kDataLoss, {15, "DATA_LOSS"}},
      {Code::kUnauthenticated, {16, "UNAUTHENTICATED"}},
  };
  std::set<std::string> names;
  for (const auto& [code, expected] : codes) {
    EXPECT_EQ(static_cast<int>(code), expected.first) << expected.second;
    EXPECT_EQ(CodeName(code), expected.second);
    names.insert(std::string(CodeName(code)));
  }
  EXPECT_EQ(names.size(), codes.size());  // no two codes share a name
  EXPECT_EQ(CodeName(static_cast<Code>(42)), "UNKNOWN");
}

TEST(Status, UnauthenticatedSaysSoInItsText) {
  const Status s = Status::Unauthenticated("valet.v1.Admin needs an operator token");
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(s.code(), Code::kUnauthenticated);
  EXPECT_EQ(s.ToString(), "UNAUTHENTICATED: valet.v1.Admin needs an operator token");
  EXPECT_EQ(s.WithContext("ListCars").ToString(),
            "UNAUTHENTICATED: ListCars: valet.v1.Admin needs an operator token");
}

TEST(Status, OkPrintsAsOk) {
  EXPECT_TRUE(Status::Ok().ok());
  EXPECT_EQ(Status::Ok().ToString(), "OK");
  EXPECT_EQ(Status::NotFound("car-9").ToString(), "NOT_FOUND: car-9");
}

Result<int> Half(int n) {
  if (n % 2 != 0) return Status::InvalidArgument(std::to_string(n) + " is odd");
  return n / 2;
}

// Two macros on one line and a move-only value: the temporaries must not clash.
Result<std::unique_ptr<int>> Owned(int n) {
  VALET_ASSIGN_OR_RETURN(int half, Half(n)); VALET_ASSIGN_OR_RETURN(int quarter, Half(half));
  return std::make_unique<int>(quarter);
}

Status Quarter(int n, int* out) {
  VALET_ASSIGN_OR_RETURN(const int half, Half(n));
  VALET_ASSIGN_OR_RETURN(*out, Half(half));  // an existing variable
  return Status::Ok();
}

TEST(AssignOrReturn, AssignsTheValueOrReturnsTheStatusUnchanged) {
  int out = -1;
  EXPECT_TRUE(Quarter(12, &out).ok());
  EXPECT_EQ(out, 3);
  const Status odd = Quarter(6, &out);
  EXPECT_EQ(odd.code(), Code::kInvalidArgument);
  EXPECT_EQ(odd.message(), "3 is odd");
  EXPECT_EQ(out, 3);  // untouched by the failed call

  Result<std::unique_ptr<int>> owned = Owned(20);
  ASSERT_TRUE(owned.ok());
  EXPECT_EQ(**owned, 5);
  EXPECT_EQ(Owned(7).status().ToString(), "INVALID_ARGUMENT: 7 is odd");
}

}  // namespace
}  // namespace valet
