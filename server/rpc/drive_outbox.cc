#include "server/rpc/drive_outbox.h"

namespace valet::rpc {

DriveOutbox::DriveOutbox(grpc::ServerContext* context, DriveStream* stream)
    : DriveOutbox([stream](const v1::ServerCommand& c) { return stream->Write(c); },
                  [context] { context->TryCancel(); }) {}

DriveOutbox::DriveOutbox(WriteFn write, CancelFn cancel)
    : write_(std::move(write)), cancel_(std::move(cancel)), writer_([this] { Loop(); }) {}

DriveOutbox::~DriveOutbox() { Close(); }

bool DriveOutbox::Greet(v1::ServerCommand welcome) {
  {
    MutexLock lock(mu_);
    if (closing_ || broken_ || greeted_) return false;
    queue_.push_front(std::move(welcome));
    greeted_ = true;
  }
  cv_.NotifyOne();
  return true;
}

bool DriveOutbox::Push(v1::ServerCommand command) {
  {
    MutexLock lock(mu_);
    if (closing_ || broken_) return false;
    queue_.push_back(std::move(command));
  }
  cv_.NotifyOne();
  return true;
}

void DriveOutbox::Cancel() {
  // Held across the cancel so Close cannot return (and the handler free the
  // call) between the check and the call; gRPC's TryCancel only flags the
  // call and never calls back into the outbox.
  MutexLock lock(mu_);
  if (!closed_) cancel_();
}

void DriveOutbox::Close() {
  {
    MutexLock lock(mu_);
    closing_ = true;
  }
  cv_.NotifyOne();
  if (writer_.joinable()) writer_.join();
  MutexLock lock(mu_);
  closed_ = true;
}

void DriveOutbox::Loop() {
  while (true) {
    v1::ServerCommand next;
    {
      MutexLock lock(mu_);
      while (!closing_ && (queue_.empty() || !greeted_)) cv_.Wait(mu_);
      if (queue_.empty() || broken_ || !greeted_) return;
      next = std::move(queue_.front());
      queue_.pop_front();
    }
    if (!write_(next)) {
      MutexLock lock(mu_);
      broken_ = true;
      queue_.clear();
    }
  }
}

}  // namespace valet::rpc
