#include "tools/valetctl/dashboard/live_feed.h"

#include <algorithm>
#include <map>

#include <nlohmann/json.hpp>

#include "tools/valetctl/lot_scene.h"
#include "tools/valetctl/output.h"
#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/svg_render.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl::dashboard {
namespace {

using Json = nlohmann::ordered_json;

// Waited before asking a server that failed or refused again (a restart, no token).
constexpr std::chrono::seconds kRewatch{1};

Json ErrorState(const std::string& message) {
  return {{"at_ms", NowMs()}, {"error", message}};
}

}  // namespace

std::string Frame(const std::string& event, const std::string& json) {
  return "event: " + event + "\ndata: " + json + "\n\n";
}

std::optional<std::string> Subscription::Next(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mu_);
  cv_.wait_for(lock, timeout, [&] { return closed_ || !frames_.empty(); });
  if (closed_ || frames_.empty()) return std::nullopt;
  std::string f = std::move(frames_.front());
  frames_.pop_front();
  return f;
}

bool Subscription::closed() const {
  std::lock_guard lock(mu_);
  return closed_;
}

void Subscription::Push(std::string frame) {
  {
    std::lock_guard lock(mu_);
    frames_.push_back(std::move(frame));
    while (frames_.size() > kMostQueued) frames_.pop_front();
  }
  cv_.notify_one();
}

void Subscription::Close() {
  {
    std::lock_guard lock(mu_);
    closed_ = true;
  }
  cv_.notify_all();
}

LiveFeed::LiveFeed(AdminClient& client, std::chrono::milliseconds poll)
    : client_(client), poll_(poll) {
  poller_ = std::thread([this] { Poll(); });
  watcher_ = std::thread([this] { Watch(); });
}

LiveFeed::~LiveFeed() {
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    if (watch_context_ != nullptr) watch_context_->TryCancel();
  }
  stop_cv_.notify_all();
  CloseAll();
  poller_.join();
  watcher_.join();
}

void LiveFeed::CloseAll() {
  std::vector<std::shared_ptr<Subscription>> subs;
  {
    std::lock_guard lock(mu_);
    closed_ = true;
    for (auto& w : subs_) {
      if (auto s = w.lock()) subs.push_back(std::move(s));
    }
  }
  for (auto& s : subs) s->Close();
}

std::shared_ptr<Subscription> LiveFeed::Subscribe() {
  auto sub = std::make_shared<Subscription>();
  std::lock_guard lock(mu_);
  if (closed_) {
    sub->Close();
    return sub;
  }
  // Oldest first, as they happened; the page lists them newest first.
  for (const std::string& f : recent_) sub->Push(f);
  if (!last_feed_.empty()) sub->Push(last_feed_);
  if (!last_state_.empty()) sub->Push(last_state_);
  std::erase_if(subs_, [](const std::weak_ptr<Subscription>& w) { return w.expired(); });
  subs_.push_back(sub);
  return sub;
}

void LiveFeed::Publish(const std::string& frame, Kind kind) {
  std::vector<std::shared_ptr<Subscription>> subs;
  {
    std::lock_guard lock(mu_);
    if (kind == Kind::kEvent) {
      recent_.push_back(frame);
      while (recent_.size() > kRecentEvents) recent_.pop_front();
    } else if (kind == Kind::kState) {
      last_state_ = frame;
    } else {
      last_feed_ = frame;
    }
    for (auto& w : subs_) {
      if (auto s = w.lock()) subs.push_back(std::move(s));
    }
  }
  for (auto& s : subs) s->Push(frame);
}

void LiveFeed::Poll() {
  std::optional<v1::GetLotReply> lot;  // fetched once; again after a failure
  auto next = std::chrono::steady_clock::now();
  while (true) {
    {
      std::unique_lock lock(mu_);
      if (stop_cv_.wait_until(lock, next, [&] { return stopping_; })) return;
    }
    next += poll_;
    // A slow server must not make the poller race to catch up.
    if (next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now() + poll_;

    v1::ListVerticesReply vertices;
    v1::ListCarsReply cars;
    v1::ListGrantsReply grants;
    v1::GetStatsReply stats;
    std::optional<std::string> failed;
    auto call = [&](const char* rpc, auto method, auto* reply) {
      if (failed) return;
      grpc::ClientContext c;
      client_.Prepare(c);
      const grpc::Status s = (client_.stub().*method)(&c, {}, reply);
      if (!s.ok()) failed = client_.Failed(rpc, s).message;
    };
    if (!lot) {
      v1::GetLotReply got;
      call("GetLot", &v1::Admin::Stub::GetLot, &got);
      if (!failed) lot = got;
    }
    call("ListVertices", &v1::Admin::Stub::ListVertices, &vertices);
    call("ListCars", &v1::Admin::Stub::ListCars, &cars);
    call("ListGrants", &v1::Admin::Stub::ListGrants, &grants);
    call("GetStats", &v1::Admin::Stub::GetStats, &stats);
    if (failed) {
      lot.reset();
      Publish(Frame("state", ErrorState(*failed).dump()), Kind::kState);
      // A server that refuses (no token) or is down is asked again after a
      // second, not 5 times a second: each refusal is a line in its log.
      next = std::max(next, std::chrono::steady_clock::now() + kRewatch);
      continue;
    }
    const std::int64_t now = NowMs();
    Scene scene = SceneFromServer(*lot, vertices, cars, grants, now);
    scene.source = "valet-server at " + client_.address();
    // No clock in the picture: an unchanged lot draws the same SVG, which
    // the page then leaves alone (a vertex being clicked is not replaced).
    scene.when = "live";
    Json state = {{"at_ms", now}, {"lot", lot->name()}, {"svg", RenderSvg(scene)}};
    Json car_rows = Json::array();
    std::map<std::string, int> by_state;
    for (const v1::CarInfo& c : cars.cars()) {
      Json row = ObjectOf(CarColumns(), CarRecord(c));
      bool stale = false;
      for (const SceneCar& sc : scene.cars) {
        if (sc.id == c.car_id()) stale = sc.stale;
      }
      row["stale"] = stale;
      row["pose"] = c.has_pose() ? Json{{"x", c.pose().x()},
                                        {"y", c.pose().y()},
                                        {"heading_rad", c.pose().heading_rad()},
                                        {"at_ms", c.pose().at_ms()}}
                                 : Json(nullptr);
      ++by_state[CarStateText(c.state())];
      car_rows.push_back(std::move(row));
    }
    state["cars"] = std::move(car_rows);
    Json states = Json::object();
    for (const auto& [name, n] : by_state) states[name] = n;
    state["cars_by_state"] = std::move(states);
    Json vertex_states = Json::object();
    for (const SceneVertex& v : scene.vertices) vertex_states[std::to_string(v.id)] = v.state;
    state["vertex_states"] = std::move(vertex_states);
    state["stats"] = ObjectOf(StatsColumns(), StatsRecord(stats));
    Publish(Frame("state", state.dump()), Kind::kState);
  }
}

void LiveFeed::Watch() {
  while (true) {
    grpc::ClientContext context;
    client_.Authorize(context);  // no deadline: it runs until stopped
    {
      std::lock_guard lock(mu_);
      if (stopping_) return;
      watch_context_ = &context;
    }
    auto reader = client_.stub().WatchEvents(&context, v1::WatchEventsRequest{});
    reader->WaitForInitialMetadata();
    if (client_.Connected()) {
      Publish(Frame("feed", Json{{"ok", true}, {"at_ms", NowMs()}}.dump()), Kind::kFeed);
    }
    v1::Event event;
    while (reader->Read(&event)) {
      const std::int64_t now = NowMs();
      Json row = ObjectOf(EventColumns(), EventRecord(event, now));
      if (event.has_audit()) {
        row["grant"] = event.audit().grant_id() == 0 ? Json(nullptr) : Json(event.audit().grant_id());
        row["request"] =
            event.audit().request_id() == 0 ? Json(nullptr) : Json(event.audit().request_id());
        row["at_ms"] = event.audit().at_ms();
      } else {
        row["at_ms"] = now;
      }
      Publish(Frame("event", row.dump()), Kind::kEvent);
    }
    const grpc::Status status = reader->Finish();
    std::unique_lock lock(mu_);
    watch_context_ = nullptr;
    if (stopping_) return;
    lock.unlock();
    const std::string why = status.ok() ? "valet-server ended the event stream"
                                        : client_.Failed("WatchEvents", status).message;
    Publish(Frame("feed", Json{{"ok", false}, {"at_ms", NowMs()}, {"error", why}}.dump()), Kind::kFeed);
    lock.lock();
    if (stop_cv_.wait_for(lock, kRewatch, [&] { return stopping_; })) return;
  }
}

}  // namespace valet::ctl::dashboard
