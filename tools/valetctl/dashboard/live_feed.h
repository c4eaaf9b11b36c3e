// What the page sees move: a snapshot of the lot polled at a fixed rate
// (ListVertices, ListCars, ListGrants, GetStats, drawn as the map's SVG) and
// the server's WatchEvents stream, both fanned out to every open page as
// server-sent events. One poller and one watch for all pages, so ten open
// tabs cost valet-server what one does.
#ifndef VALET_TOOLS_VALETCTL_DASHBOARD_LIVE_FEED_H_
#define VALET_TOOLS_VALETCTL_DASHBOARD_LIVE_FEED_H_

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "tools/valetctl/admin_client.h"

namespace valet::ctl::dashboard {

// One page's queue of SSE frames ("event: NAME\ndata: JSON\n\n").
class Subscription {
 public:
  // The next frame, waiting up to `timeout`; nullopt on timeout or once closed.
  std::optional<std::string> Next(std::chrono::milliseconds timeout);
  bool closed() const;

 private:
  friend class LiveFeed;
  void Push(std::string frame);
  void Close();
  static constexpr std::size_t kMostQueued = 2000;  // a stalled page loses its oldest frames
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> frames_;
  bool closed_ = false;
};

class LiveFeed {
 public:
  // Starts the poller (every `poll`) and the watch. The client is the
  // dashboard's own (its token), shared with the API.
  LiveFeed(AdminClient& client, std::chrono::milliseconds poll);
  ~LiveFeed();  // stops both threads and closes every subscription

  // A new page: it gets the latest state and the recent events at once.
  std::shared_ptr<Subscription> Subscribe();
  // Ends every page's stream (and those opened later), so the HTTP server's
  // threads are free to stop.
  void CloseAll();

  static constexpr std::size_t kRecentEvents = 200;

 private:
  void Poll();
  void Watch();
  enum class Kind { kState, kEvent, kFeed };  // kept: the latest, the recent, the latest
  void Publish(const std::string& frame, Kind kind);

  AdminClient& client_;
  std::chrono::milliseconds poll_;
  std::mutex mu_;
  std::condition_variable stop_cv_;
  bool stopping_ = false;                               // guarded by mu_
  bool closed_ = false;                                 // guarded by mu_; CloseAll was called
  grpc::ClientContext* watch_context_ = nullptr;        // guarded by mu_; cancelled to stop
  std::vector<std::weak_ptr<Subscription>> subs_;       // guarded by mu_
  std::string last_state_;                              // guarded by mu_
  std::string last_feed_;                               // guarded by mu_
  std::deque<std::string> recent_;                      // guarded by mu_; event frames
  std::thread poller_;
  std::thread watcher_;
};

// An SSE frame.
std::string Frame(const std::string& event, const std::string& json);

}  // namespace valet::ctl::dashboard

#endif  // VALET_TOOLS_VALETCTL_DASHBOARD_LIVE_FEED_H_
