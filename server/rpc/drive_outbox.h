// The server → car half of one Drive stream. Commands are queued by any
// thread (handlers, the ledger's grant callback) and written in order, after
// the welcome, one at a time as the transport completes each write, so no
// pusher ever waits on a slow car's flow control and no thread waits for
// the car at all.
//
// The outbox also decides when the call ends (it calls `finish` exactly
// once), because only it knows whether a write is still in flight; after
// `finish`, it never touches the transport again. That is what makes it
// safe for threads that keep the sink long after the stream ended (the
// heartbeat watchdog, a reconnecting car) to call Cancel at any time.
#ifndef VALET_SERVER_RPC_DRIVE_OUTBOX_H_
#define VALET_SERVER_RPC_DRIVE_OUTBOX_H_

#include <grpcpp/grpcpp.h>

#include <deque>
#include <functional>
#include <mutex>

#include "common/mutex.h"
#include "server/rpc/command_sink.h"
#include "valet/v1/fleet.pb.h"

namespace valet::rpc {

class DriveOutbox final : public CommandSink {
 public:
  // What the outbox drives. `start_write` starts one write of `*command`
  // (which stays valid until its completion) and never blocks; the
  // transport reports the completion with WriteDone. `finish` ends the call
  // with a status. Neither is called with the outbox's lock held, so either
  // may run the transport's completions inline.
  struct Transport {
    std::function<void(const v1::ServerCommand* command)> start_write;
    std::function<void(const grpc::Status& status)> finish;
  };

  explicit DriveOutbox(Transport transport);

  // The stream's first command (the welcome): written before everything
  // pushed before or after it. Until it is given, pushes wait (a hand-over
  // for this car may commit between its registration and its welcome);
  // closed without one, they are dropped. False once closing or broken.
  bool Greet(v1::ServerCommand welcome);
  bool Push(v1::ServerCommand command) override;
  // Ends the call now (CANCELLED): what is queued is dropped. Does nothing
  // once the call has finished.
  void Cancel() override;
  // The transport's completion of the write it was last given.
  void WriteDone(bool ok);
  // No more pushes; the call finishes (OK) once what is queued is written,
  // or at once if the stream broke. Idempotent.
  void Close();

  // Runs `then` (the transport's next read) unless the call has finished,
  // and keeps it from finishing meanwhile. False when it had finished.
  bool WhileOpen(const std::function<void()>& then);

  // True once `finish` has been called.
  bool finished();

 private:
  // Starts the next write, or finishes the call, if the state calls for it.
  void Pump();

  const Transport transport_;
  // Held from deciding a transport call to making it, so no `finish` slips
  // in between (a write or read after Finish would reach a freed call).
  // Recursive: the transport may complete inline, back into the outbox.
  std::recursive_mutex call_mu_;
  Mutex mu_;
  std::deque<v1::ServerCommand> queue_ VALET_GUARDED_BY(mu_);
  v1::ServerCommand in_flight_ VALET_GUARDED_BY(mu_);
  bool writing_ VALET_GUARDED_BY(mu_) = false;
  bool greeted_ VALET_GUARDED_BY(mu_) = false;
  bool closing_ VALET_GUARDED_BY(mu_) = false;
  bool cancelled_ VALET_GUARDED_BY(mu_) = false;
  bool broken_ VALET_GUARDED_BY(mu_) = false;
  bool finished_ VALET_GUARDED_BY(mu_) = false;  // the call may be gone once set
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_DRIVE_OUTBOX_H_
