// Status and Result<T>: how Valet's core reports an expected failure.
//
// The core (lot, planner, ledger, manager) never throws for bad input and
// never includes gRPC; it returns a Status whose Code maps one-to-one onto a
// grpc::StatusCode at the RPC edge (ToGrpc in server/rpc/convert.h). Bugs are
// assertions, not Statuses.
#ifndef VALET_COMMON_STATUS_H_
#define VALET_COMMON_STATUS_H_

#include <cassert>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace valet {

// Numbered like grpc::StatusCode so the mapping at the edge is obvious.
enum class Code {
  kOk = 0,
  kCancelled = 1,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,  // the caller's credentials are missing or not accepted
};

std::string_view CodeName(Code code);

class [[nodiscard]] Status {
 public:
  Status() = default;  // OK
  Status(Code code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return {}; }
  static Status InvalidArgument(std::string m) { return {Code::kInvalidArgument, std::move(m)}; }
  static Status NotFound(std::string m) { return {Code::kNotFound, std::move(m)}; }
  static Status AlreadyExists(std::string m) { return {Code::kAlreadyExists, std::move(m)}; }
  static Status PermissionDenied(std::string m) { return {Code::kPermissionDenied, std::move(m)}; }
  static Status FailedPrecondition(std::string m) { return {Code::kFailedPrecondition, std::move(m)}; }
  static Status Aborted(std::string m) { return {Code::kAborted, std::move(m)}; }
  static Status Unavailable(std::string m) { return {Code::kUnavailable, std::move(m)}; }
  static Status ResourceExhausted(std::string m) { return {Code::kResourceExhausted, std::move(m)}; }
  static Status DeadlineExceeded(std::string m) { return {Code::kDeadlineExceeded, std::move(m)}; }
  static Status Cancelled(std::string m) { return {Code::kCancelled, std::move(m)}; }
  static Status OutOfRange(std::string m) { return {Code::kOutOfRange, std::move(m)}; }
  static Status Internal(std::string m) { return {Code::kInternal, std::move(m)}; }
  static Status DataLoss(std::string m) { return {Code::kDataLoss, std::move(m)}; }
  static Status Unauthenticated(std::string m) { return {Code::kUnauthenticated, std::move(m)}; }

  bool ok() const { return code_ == Code::kOk; }
  Code code() const { return code_; }
  const std::string& message() const { return message_; }
  // "FAILED_PRECONDITION: vertex 7 is held by car-2"
  std::string ToString() const;

  // A copy whose message is prefixed with context ("lots/a.toml: ...").
  Status WithContext(std::string_view context) const;

 private:
  Code code_ = Code::kOk;
  std::string message_;
};

// Either a value or a non-OK Status.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : v_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(v_).ok() && "Result built from an OK Status");
  }

  bool ok() const { return std::holds_alternative<T>(v_); }
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(v_);
  }
  T& value() & { assert(ok()); return std::get<T>(v_); }
  const T& value() const& { assert(ok()); return std::get<T>(v_); }
  T&& value() && { assert(ok()); return std::get<T>(std::move(v_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> v_;
};

}  // namespace valet

// Returns early from the enclosing function when `expr` is not OK.
#define VALET_RETURN_IF_ERROR(expr)            \
  do {                                         \
    ::valet::Status valet_status_ = (expr);    \
    if (!valet_status_.ok()) return valet_status_; \
  } while (0)

// Declares or assigns `lhs` from the value of `expr`, a Result<T>, or returns
// its Status from the enclosing function when it is not OK:
//   VALET_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
// `lhs` may be a declaration (`auto x`, `const Lot lot`) or an existing
// variable; it must not contain an unparenthesised comma. The enclosing
// function returns Status or any Result<U>. It expands to several
// statements, so it stands on its own in a block, never as the body of an
// unbraced if/else/for. For a failure that needs context added to its
// message, write the check out instead.
#define VALET_ASSIGN_OR_RETURN(lhs, ...)                                             \
  VALET_ASSIGN_OR_RETURN_IMPL_(VALET_STATUS_CONCAT_(valet_result_, __COUNTER__), lhs, \
                               __VA_ARGS__)
#define VALET_ASSIGN_OR_RETURN_IMPL_(result, lhs, ...) \
  auto result = (__VA_ARGS__);                         \
  if (!result.ok()) return result.status();            \
  lhs = std::move(result).value()
#define VALET_STATUS_CONCAT_(a, b) VALET_STATUS_CONCAT_INNER_(a, b)
#define VALET_STATUS_CONCAT_INNER_(a, b) a##b

#endif  // VALET_COMMON_STATUS_H_
