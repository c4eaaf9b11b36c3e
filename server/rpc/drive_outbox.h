// The server → car half of one Drive stream. Commands are queued by any
// thread (handlers, the ledger's grant callback) and written in order, after
// the welcome, by the outbox's own thread, so no pusher ever waits on a slow
// car's flow control.
#ifndef VALET_SERVER_RPC_DRIVE_OUTBOX_H_
#define VALET_SERVER_RPC_DRIVE_OUTBOX_H_

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/sync_stream.h>

#include <deque>
#include <functional>
#include <thread>

#include "common/mutex.h"
#include "server/rpc/command_sink.h"
#include "valet/v1/fleet.grpc.pb.h"

namespace valet::rpc {

using DriveStream = grpc::ServerReaderWriter<v1::ServerCommand, v1::CarReport>;

class DriveOutbox final : public CommandSink {
 public:
  // Writes one command to the car; false once the stream is broken.
  using WriteFn = std::function<bool(const v1::ServerCommand&)>;
  // Ends the call from the server's side.
  using CancelFn = std::function<void()>;

  // The outbox of a Drive call. REQUIRES: `context` and `stream` outlive
  // Close(), and the Drive handler calls Close() before it returns. Other
  // threads may keep the outbox (as a CommandSink taken from the session
  // registry) long after that: the watchdog, a reconnecting car.
  DriveOutbox(grpc::ServerContext* context, DriveStream* stream);
  // The same over any transport: `write` and `cancel` are never called
  // after Close() has returned.
  DriveOutbox(WriteFn write, CancelFn cancel);
  ~DriveOutbox() override;

  // The stream's first command (the welcome): written before everything
  // pushed before or after it. Until it is given, pushes wait (a hand-over
  // for this car may commit between its registration and its welcome);
  // closed without one, they are dropped. False once closing or broken.
  bool Greet(v1::ServerCommand welcome);
  bool Push(v1::ServerCommand command) override;
  // Cancels the call unless the outbox is closed: after Close the call's
  // ServerContext may be gone.
  void Cancel() override;
  // Writes what is queued (unless the stream broke), then stops the writer.
  // After Close, Push returns false and Cancel does nothing. Idempotent.
  void Close();

 private:
  void Loop();

  const WriteFn write_;
  const CancelFn cancel_;
  Mutex mu_;
  CondVar cv_;
  std::deque<v1::ServerCommand> queue_ VALET_GUARDED_BY(mu_);
  bool greeted_ VALET_GUARDED_BY(mu_) = false;
  bool closing_ VALET_GUARDED_BY(mu_) = false;
  bool closed_ VALET_GUARDED_BY(mu_) = false;  // the call may be gone once set
  bool broken_ VALET_GUARDED_BY(mu_) = false;
  std::thread writer_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_DRIVE_OUTBOX_H_
