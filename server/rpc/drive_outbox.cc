#include "server/rpc/drive_outbox.h"

namespace valet::rpc {

DriveOutbox::DriveOutbox(Transport transport) : transport_(std::move(transport)) {}

bool DriveOutbox::Greet(v1::ServerCommand welcome) {
  {
    MutexLock lock(mu_);
    if (closing_ || cancelled_ || broken_ || greeted_) return false;
    queue_.push_front(std::move(welcome));
    greeted_ = true;
  }
  Pump();
  return true;
}

bool DriveOutbox::Push(v1::ServerCommand command) {
  {
    MutexLock lock(mu_);
    if (closing_ || cancelled_ || broken_) return false;
    queue_.push_back(std::move(command));
  }
  Pump();
  return true;
}

void DriveOutbox::Cancel() {
  {
    MutexLock lock(mu_);
    if (finished_) return;
    cancelled_ = true;
    queue_.clear();
  }
  Pump();
}

void DriveOutbox::WriteDone(bool ok) {
  {
    MutexLock lock(mu_);
    writing_ = false;
    if (!ok) {
      broken_ = true;
      queue_.clear();
    }
  }
  Pump();
}

void DriveOutbox::Close() {
  {
    MutexLock lock(mu_);
    closing_ = true;
  }
  Pump();
}

bool DriveOutbox::WhileOpen(const std::function<void()>& then) {
  std::lock_guard call(call_mu_);
  if (finished()) return false;
  then();
  return true;
}

bool DriveOutbox::finished() {
  MutexLock lock(mu_);
  return finished_;
}

void DriveOutbox::Pump() {
  std::lock_guard call(call_mu_);
  const v1::ServerCommand* write = nullptr;
  grpc::Status status;
  {
    MutexLock lock(mu_);
    if (finished_) return;
    if (cancelled_) {
      // At once, even with a write in flight: a car that stopped reading
      // would otherwise keep its stream (and its session) forever.
      status = grpc::Status(grpc::StatusCode::CANCELLED,
                            "the server ended this Drive stream (session replaced or lost)");
    } else if (writing_) {
      return;  // WriteDone pumps again
    } else if (!broken_ && greeted_ && !queue_.empty()) {
      in_flight_ = std::move(queue_.front());
      queue_.pop_front();
      writing_ = true;
      write = &in_flight_;
    } else if (!closing_) {
      return;  // nothing to write yet
    }
    if (write == nullptr) finished_ = true;
  }
  // Outside mu_: the transport may complete inline and call back.
  if (write != nullptr) {
    transport_.start_write(write);
  } else {
    transport_.finish(status);
  }
}

}  // namespace valet::rpc
