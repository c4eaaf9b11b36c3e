// The parking manager's own thread: events and requests from any thread are
// queued and handed to the ParkingManager one at a time, in order, so its
// state needs no locks; between them the loop wakes for the manager's timed
// checks (obstruction timeout, shutdown deadline).
//
// Posting never blocks (the Drive handlers post every report). A request
// (Call) blocks its caller until the manager has answered.
//
// The loop exists before its manager: the ledger announces stalls from the
// moment it opens, and the manager can only be built once the ledger is
// open (its port reads and writes through the ledger). What is posted
// before Start waits in the queue for the manager.
#ifndef VALET_SERVER_MANAGER_MANAGER_LOOP_H_
#define VALET_SERVER_MANAGER_MANAGER_LOOP_H_

#include <atomic>
#include <functional>
#include <future>
#include <memory>
#include <thread>

#include "common/work_queue.h"
#include "server/manager/parking_manager.h"

namespace valet {

class ManagerLoop {
 public:
  // `clock` must be the manager's clock (ms, monotonic).
  explicit ManagerLoop(ManagerClock clock);
  ~ManagerLoop();  // Stop()

  ManagerLoop(const ManagerLoop&) = delete;
  ManagerLoop& operator=(const ManagerLoop&) = delete;

  // Starts the thread that hands events to `manager`. Once, before the
  // first Call (a Call before it waits until then).
  void Start(std::unique_ptr<ParkingManager> manager);
  // Handles what is queued (also what that posts), stops the thread and
  // lets the manager go; events posted after that are dropped, since no
  // manager is left to hear them (a Call then throws std::future_error).
  // Idempotent; not from the manager's own thread.
  void Stop();

  void Post(std::function<void(ParkingManager&)> event);
  // The server drains: the manager hears it before anything still queued
  // (ParkingManager::BeginDrain), so the backlog — reports of a thousand
  // streams, say — is handled without acting on any of it, and requests
  // waiting in Call are answered UNAVAILABLE at once.
  void BeginDrain();

  template <typename T>
  T Call(std::function<T(ParkingManager&)> request) {
    auto promise = std::make_shared<std::promise<T>>();
    std::future<T> answer = promise->get_future();
    Post([promise, request = std::move(request)](ParkingManager& m) {
      promise->set_value(request(m));
    });
    return answer.get();
  }

 private:
  void Run();
  bool TakeDrainRequest();

  ManagerClock clock_;
  // Set by Start before thread_ starts; touched only by thread_ until Stop
  // has joined it.
  std::unique_ptr<ParkingManager> manager_;
  WorkQueue queue_;
  // Set by BeginDrain, taken by the loop before its next event: a flag, not
  // a queued event, because the loop runs what is queued in batches.
  std::atomic<bool> drain_requested_ = false;
  std::thread thread_;
};

}  // namespace valet

#endif  // VALET_SERVER_MANAGER_MANAGER_LOOP_H_
