// Session: the car's side of valet.v1.Fleet over gRPC.
//
// One thread keeps the Drive stream: it waits until the car stands on a
// vertex (a hello must say where), says hello, hands the welcome and every
// command to the car's inbox, and when the stream drops reconnects with
// exponential backoff and says hello again (the server resyncs the car from
// the vertex it reports). A second thread sends the car's reports in order
// — arrival and release as the unary ReportArrival / ReleaseVertex, so a
// refusal comes back as a status — and a heartbeat whenever the car has
// been silent for the welcome's heartbeat interval.
//
// A refusal that no retry can change ends the reconnecting: see refused().
// Every hello carries the process's instance id, so the server tells this
// process's own reconnects from another process claiming the car.
//
// Reports made while disconnected are dropped, not kept: the resync at the
// next hello settles the holds, and the car repeats what still holds
// (an obstruction, its battery) once welcomed.
#ifndef VALET_CLIENT_SESSION_H_
#define VALET_CLIENT_SESSION_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "client/lot_map.h"
#include "common/status.h"
#include "valet/v1/fleet.grpc.pb.h"

namespace valet::car {

// What the session tells the car, in order.
struct SessionEvent {
  enum class Kind {
    kCommand,        // `command` came on the Drive stream (the first one of a stream is welcome)
    kDisconnected,   // the stream dropped; `detail` says why
    kGranted,        // a ReservePath of the car's was granted: `grant`
    kReserveFailed,  // a ReservePath of the car's failed: `detail`
  };
  Kind kind = Kind::kCommand;
  v1::ServerCommand command;
  v1::Grant grant;
  std::string detail;
};

struct HelloInfo {
  VertexId vertex = 0;  // the vertex the car stands on
  double battery = 1;
};

struct SessionOptions {
  std::string car_id;
  int robot_id = 0;
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{3000};
  std::chrono::milliseconds call_timeout{5000};   // unary calls other than waiting reservations
  std::chrono::milliseconds reserve_timeout{600'000};  // a waiting ReservePath
};

// The numbers of the server's policy that a car uses (GetMap and the welcome
// carry the same message).
LotPolicy PolicyFromProto(const v1::Policy& policy);

// The lot as the server has it (Fleet.GetMap: policy, positions, roles):
// a hello needs the radius before any welcome. UNAVAILABLE when the server
// is not up yet or did not answer in `timeout` (worth retrying);
// FAILED_PRECONDITION for any other refusal, with the server's code and
// message (a retry would hear the same).
Result<LotMap> FetchLot(const std::shared_ptr<grpc::Channel>& channel,
                        std::chrono::milliseconds timeout);

// Why the server will not let this process drive the car, for good.
struct Refusal {
  // valet-car's exit code (client/README.md, Exit codes): 3 PERMISSION_DENIED
  // or UNAUTHENTICATED (who the car is or what it presents is wrong); 4
  // ALREADY_EXISTS (another live process drives this car); 5 ABORTED at
  // hello (a newer session of this car replaced this process, or an
  // operator took the car over).
  int exit_code = 3;
  std::string code;     // "PERMISSION_DENIED", "ALREADY_EXISTS", ...
  std::string message;  // the server's
};

// The Refusal a Drive that ended with `status` before any welcome means, or
// nullopt when a retry may help (the server is down, the vertex is taken).
std::optional<Refusal> RefusalOf(const grpc::Status& status);

class Session {
 public:
  // Starts the threads; nothing is sent before SetHello names a vertex.
  Session(std::shared_ptr<grpc::Channel> channel, SessionOptions options);
  ~Session();  // Stop()
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Cancels the stream and every call, and joins the threads.
  void Stop();

  // What a hello would say now; nullopt while the car is between vertices
  // (a reconnect then waits until it stands somewhere).
  void SetHello(std::optional<HelloInfo> hello);

  // Queue reports for the current stream (dropped while disconnected).
  void Send(v1::CarReport report);
  void ReportArrival(VertexId vertex);
  void ReleaseVertex(VertexId vertex);
  // ReservePath to `target` with wait=true, on a thread of its own; the
  // outcome arrives as kGranted or kReserveFailed. One at a time.
  void ReserveTarget(VertexId target);

  // Everything that happened since the last call, oldest first.
  std::vector<SessionEvent> TakeEvents();
  bool connected() const;

  // Set once a hello was refused for good (RefusalOf): a certificate naming
  // another car, another live process driving this car, or this process
  // replaced. Retrying cannot change the answer, so the session stops
  // trying; valet-car stops its wheels and exits with refused()->exit_code.
  std::optional<Refusal> refused() const;
  // This process's id in every hello (random, 128 bits, hex).
  const std::string& instance_id() const { return instance_id_; }

 private:
  struct Outgoing {
    enum class Kind { kReport, kArrival, kRelease } kind;
    v1::CarReport report;
    VertexId vertex = 0;
  };
  using Stream = grpc::ClientReaderWriter<v1::CarReport, v1::ServerCommand>;

  void RunStream();  // connect, read, reconnect
  void RunWriter();  // reports and heartbeats
  void RunReserve(VertexId target);
  // One stream, hello to end; returns why it ended and the final status in `ended`.
  std::string Connect(const HelloInfo& hello, bool* welcomed, grpc::Status* ended);
  void Deliver(SessionEvent event);
  void Write(Outgoing& out);

  const std::shared_ptr<grpc::Channel> channel_;
  const SessionOptions options_;
  const std::string instance_id_;
  const std::unique_ptr<v1::Fleet::Stub> fleet_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ = false;                        // guarded by mu_
  std::optional<Refusal> refused_;               // guarded by mu_
  std::optional<HelloInfo> hello_;               // guarded by mu_
  std::deque<SessionEvent> events_;              // guarded by mu_
  std::deque<Outgoing> outbox_;                  // guarded by mu_
  // The live stream, set between welcome and its end.
  grpc::ClientContext* stream_context_ = nullptr;  // guarded by mu_
  Stream* stream_ = nullptr;                     // guarded by mu_
  std::string session_id_;                       // guarded by mu_
  std::int64_t epoch_ = 0;                       // guarded by mu_
  std::chrono::milliseconds heartbeat_interval_{1000};  // guarded by mu_
  grpc::ClientContext* reserve_context_ = nullptr;  // guarded by mu_
  bool reserving_ = false;                       // guarded by mu_
  std::mutex write_mu_;  // one Write at a time; Finish waits for it
  std::chrono::milliseconds backoff_;            // the stream thread's only

  std::thread stream_thread_;
  std::thread writer_thread_;
  std::thread reserve_thread_;
};

}  // namespace valet::car

#endif  // VALET_CLIENT_SESSION_H_
