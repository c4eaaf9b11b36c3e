// Who is connected: car id → its Drive session (session id, epoch, stream,
// last report). In memory only: the ledger keeps the durable part (epochs,
// holds); after a restart every car must open Drive again.
//
// Thread-safe; every field is guarded by the one mutex.
#ifndef VALET_SERVER_RPC_SESSION_REGISTRY_H_
#define VALET_SERVER_RPC_SESSION_REGISTRY_H_

#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/mutex.h"
#include "common/status.h"
#include "server/domain/records.h"
#include "server/lot/lot.h"
#include "server/rpc/command_sink.h"

namespace valet::rpc {

using SteadyClock = std::chrono::steady_clock;

struct CarSession {
  std::string car_id;
  std::string session_id;  // empty: a car the ledger knows that has not reconnected yet
  Epoch epoch = 0;
  std::int32_t robot_id = -1;
  // The car process's instance id from its hello (random per process); empty
  // when the client sends none. Tells a process's own reconnect from another
  // process claiming the car.
  std::string instance_id;
  double battery = -1;     // fraction 0..1; -1 never reported
  VertexId vertex = 0;     // where it stands or last arrived
  // The robot's last pose this session reported (a pose report, or an
  // exception's pose); unset until it reports one. What Admin.ResyncCar
  // checks a vertex against (rules.h, C4).
  std::optional<Point> pose;
  // The vertex a resync told the car it stands on, until the car clears its
  // OFF_PATH (it took it). A car that answers with OFF_PATH instead refused
  // it: then only an operator resyncs it again, so the server and the car
  // cannot bounce resyncs and refusals back and forth (rules.h, C5).
  std::optional<VertexId> resync_told;
  SteadyClock::time_point last_report;
  std::int64_t last_report_ms = 0;  // wall clock, for operators
  // The last pose report of this session with its heading, for operators'
  // maps (ListCars' pose); never used to decide anything.
  std::optional<v1::Pose> map_pose;
  std::int64_t map_pose_ms = 0;  // wall clock of that report
  bool lost = false;
  bool paused = false;
  bool obstructed = false;
  bool faulted = false;
  bool handed_over = false;  // told hand_over: its stream ending is the user driving away
  std::shared_ptr<CommandSink> sink;  // null when not connected
};

class SessionRegistry {
 public:
  // A fresh random session id (128 bits, hex).
  static std::string NewSessionId();

  // Registers the car's new session. The older session of the same car, if
  // any, is replaced and its sink returned so the caller can end that stream.
  // ABORTED when a session with a newer epoch is already registered (two
  // reconnects raced; the later Attach won).
  Result<std::shared_ptr<CommandSink>> Open(CarSession session);

  // The car's session if it is live: a stream open, not lost, and a report
  // within `timeout` (the lot's heartbeat timeout).
  std::optional<CarSession> Live(const std::string& car_id, SteadyClock::duration timeout) const;

  // Why the process `instance_id` of `car_id` may not drive it any more (a
  // newer session of the car replaced it, or an operator took the car
  // over), or nullopt. Empty ids are never replaced.
  std::optional<std::string> ReplacedBy(const std::string& car_id,
                                        const std::string& instance_id) const;

  // Admin.TakeOverCar: the car's current session is ended (lost, its sink
  // returned for the caller to cancel) and its process may not come back
  // (ReplacedBy says `why`). nullopt when the registry has no session of it.
  std::optional<CarSession> TakeOver(const std::string& car_id, const std::string& why);

  // One hello of a car at a time: held from the claim check to Open, so two
  // processes saying hello at once are decided one after the other. Striped:
  // a bounded number of mutexes whatever the car ids.
  std::unique_lock<std::mutex> LockHello(const std::string& car_id);

  // Rate limit for audit rows about refused hellos: true when `cause` (what
  // was refused, e.g. "robot=1 vertex=3 live=<session>") is new for the car,
  // or was last audited more than `every` ago; the caller then audits it.
  // At most kRefusalCauses causes per car per `every`, whatever comes.
  bool ShouldAuditRefusal(const std::string& car_id, const std::string& cause,
                          SteadyClock::duration every);

  // A car known to the ledger but not connected (server restart): it gets
  // one heartbeat timeout to reconnect before it is marked lost.
  void ExpectReconnect(const std::string& car_id, Epoch epoch);

  // The session a Fleet call names, if it is the car's current one.
  // INVALID_ARGUMENT: empty id. ABORTED: unknown/replaced/lost session or
  // wrong epoch (fencing).
  Result<CarSession> Resolve(const std::string& session_id, Epoch epoch) const;

  std::optional<CarSession> FindCar(const std::string& car_id) const;
  std::vector<CarSession> All() const;  // by car id
  std::size_t connected() const;

  // Records a report on `session_id` (now = last report) and applies
  // `update` to it. False when the session is no longer current.
  template <typename F>
  bool Touch(const std::string& session_id, F&& update) {
    MutexLock lock(mu_);
    CarSession* s = CurrentLocked(session_id);
    if (s == nullptr) return false;
    Stamp(*s);
    update(*s);
    return true;
  }
  bool Touch(const std::string& session_id) {
    return Touch(session_id, [](CarSession&) {});
  }

  // The stream of `session_id` ended. True when it was the car's current,
  // not-yet-lost session: the caller quarantines the car.
  bool Close(const std::string& session_id);

  // Sessions (and cars awaiting reconnection) silent for longer than
  // `timeout`: marked lost and returned, once each.
  std::vector<CarSession> TakeSilent(SteadyClock::duration timeout);

  // Queues a command to one car. False when it has no open stream.
  bool Push(const std::string& car_id, const v1::ServerCommand& command);
  // Sets a flag on a connected car; false when it has no open stream.
  template <typename F>
  bool Update(const std::string& car_id, F&& update) {
    MutexLock lock(mu_);
    auto it = cars_.find(car_id);
    if (it == cars_.end() || !it->second.sink || it->second.lost) return false;
    update(it->second);
    return true;
  }
  // Every open stream's sink, by car id.
  std::vector<std::pair<std::string, std::shared_ptr<CommandSink>>> Sinks() const;

 private:
  CarSession* CurrentLocked(const std::string& session_id) VALET_REQUIRES(mu_);
  static void Stamp(CarSession& s);

  // Remembers that `instance` of `car` was replaced, and why.
  void ReplacedLocked(const std::string& car, const std::string& instance, std::string why)
      VALET_REQUIRES(mu_);

  struct Replaced {
    std::string instance_id;
    std::string why;
  };
  static constexpr std::size_t kReplacedKept = 8;  // per car, the latest
  static constexpr std::size_t kRefusalCauses = 16;
  static constexpr std::size_t kHelloStripes = 64;

  mutable Mutex mu_;
  std::map<std::string, CarSession> cars_ VALET_GUARDED_BY(mu_);  // by car id
  std::map<std::string, std::vector<Replaced>> replaced_ VALET_GUARDED_BY(mu_);  // by car id
  // car id → cause → when last audited
  std::map<std::string, std::map<std::string, SteadyClock::time_point>> refusals_
      VALET_GUARDED_BY(mu_);
  // Held by the caller of LockHello across a hello, not by this class.
  std::array<std::mutex, kHelloStripes> hello_mu_;
  std::map<std::string, std::string> by_session_ VALET_GUARDED_BY(mu_);  // session id → car id
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_SESSION_REGISTRY_H_
