#include "server/rpc/session_registry.h"

#include "common/caller_text.h"
#include "common/random_id.h"

#include <random>


namespace valet::rpc {

namespace {
std::int64_t WallMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

std::string SessionRegistry::NewSessionId() { return RandomHexId(); }

void SessionRegistry::Stamp(CarSession& s) {
  s.last_report = SteadyClock::now();
  s.last_report_ms = WallMs();
}

Result<std::shared_ptr<CommandSink>> SessionRegistry::Open(CarSession session) {
  MutexLock lock(mu_);
  std::shared_ptr<CommandSink> replaced;
  auto it = cars_.find(session.car_id);
  if (it != cars_.end()) {
    if (it->second.epoch > session.epoch) {
      return Status::Aborted("a newer session (epoch " + std::to_string(it->second.epoch) +
                             ") of " + session.car_id + " opened meanwhile; this one is fenced");
    }
    replaced = std::move(it->second.sink);
    by_session_.erase(it->second.session_id);
    const CarSession& old = it->second;
    if (!old.instance_id.empty() && old.instance_id != session.instance_id) {
      ReplacedLocked(session.car_id, old.instance_id,
                     "replaced by a newer session of " + session.car_id + " (robot " +
                         std::to_string(session.robot_id) + " on vertex " +
                         std::to_string(session.vertex) + ", epoch " +
                         std::to_string(session.epoch) + ")");
    }
  }
  Stamp(session);
  by_session_[session.session_id] = session.car_id;
  const std::string car = session.car_id;
  cars_[car] = std::move(session);
  return replaced;
}

void SessionRegistry::ReplacedLocked(const std::string& car, const std::string& instance,
                                     std::string why) {
  std::vector<Replaced>& list = replaced_[car];
  std::erase_if(list, [&](const Replaced& r) { return r.instance_id == instance; });
  list.push_back({instance, std::move(why)});
  if (list.size() > kReplacedKept) list.erase(list.begin());
}

std::optional<CarSession> SessionRegistry::Live(const std::string& car_id,
                                                SteadyClock::duration timeout) const {
  MutexLock lock(mu_);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return std::nullopt;
  const CarSession& s = it->second;
  if (!s.sink || s.lost || SteadyClock::now() - s.last_report > timeout) return std::nullopt;
  return s;
}

std::optional<std::string> SessionRegistry::ReplacedBy(const std::string& car_id,
                                                       const std::string& instance_id) const {
  if (instance_id.empty()) return std::nullopt;
  MutexLock lock(mu_);
  auto it = replaced_.find(car_id);
  if (it == replaced_.end()) return std::nullopt;
  for (const Replaced& r : it->second) {
    if (r.instance_id == instance_id) return r.why;
  }
  return std::nullopt;
}

std::optional<CarSession> SessionRegistry::TakeOver(const std::string& car_id,
                                                    const std::string& why) {
  MutexLock lock(mu_);
  auto it = cars_.find(car_id);
  if (it == cars_.end() || it->second.session_id.empty()) return std::nullopt;
  CarSession& s = it->second;
  if (!s.instance_id.empty()) ReplacedLocked(car_id, s.instance_id, why);
  CarSession taken = s;
  s.sink.reset();
  s.lost = true;
  return taken;
}

std::unique_lock<std::mutex> SessionRegistry::LockHello(const std::string& car_id) {
  return std::unique_lock(hello_mu_[std::hash<std::string>{}(car_id) % kHelloStripes]);
}

bool SessionRegistry::ShouldAuditRefusal(const std::string& car_id, const std::string& cause,
                                         SteadyClock::duration every) {
  const auto now = SteadyClock::now();
  MutexLock lock(mu_);
  std::map<std::string, SteadyClock::time_point>& audited = refusals_[car_id];
  std::erase_if(audited, [&](const auto& entry) { return now - entry.second > every; });
  if (audited.count(cause) > 0 || audited.size() >= kRefusalCauses) return false;
  audited[cause] = now;
  return true;
}

void SessionRegistry::ExpectReconnect(const std::string& car_id, Epoch epoch) {
  MutexLock lock(mu_);
  if (cars_.count(car_id) != 0) return;
  CarSession s;
  s.car_id = car_id;
  s.epoch = epoch;
  Stamp(s);
  cars_[car_id] = std::move(s);
}

Result<CarSession> SessionRegistry::Resolve(const std::string& session_id, Epoch epoch) const {
  if (session_id.empty()) {
    return Status::InvalidArgument("session_id is empty; open Fleet.Drive and use the "
                                   "session id of its welcome");
  }
  MutexLock lock(mu_);
  auto at = by_session_.find(session_id);
  if (at == by_session_.end()) {
    return Status::Aborted("unknown session " + QuoteForMessage(session_id) +
                           ": it was replaced by a newer one or the server restarted; "
                           "reopen Fleet.Drive");
  }
  const CarSession& s = cars_.at(at->second);
  if (s.lost) {
    return Status::Aborted("session " + QuoteForMessage(session_id) + " of " + s.car_id +
                           " was lost (stream dropped or heartbeat missed); reopen Fleet.Drive");
  }
  if (s.epoch != epoch) {
    return Status::Aborted("stale epoch " + std::to_string(epoch) + " for " + s.car_id +
                           " (current " + std::to_string(s.epoch) +
                           "); use the epoch of the latest welcome");
  }
  return s;
}

std::optional<CarSession> SessionRegistry::FindCar(const std::string& car_id) const {
  MutexLock lock(mu_);
  auto it = cars_.find(car_id);
  if (it == cars_.end()) return std::nullopt;
  return it->second;
}

std::vector<CarSession> SessionRegistry::All() const {
  MutexLock lock(mu_);
  std::vector<CarSession> out;
  for (const auto& [id, s] : cars_) out.push_back(s);
  return out;
}

std::size_t SessionRegistry::connected() const {
  MutexLock lock(mu_);
  std::size_t n = 0;
  for (const auto& [id, s] : cars_) n += (s.sink && !s.lost) ? 1 : 0;
  return n;
}

CarSession* SessionRegistry::CurrentLocked(const std::string& session_id) {
  auto at = by_session_.find(session_id);
  if (at == by_session_.end()) return nullptr;
  CarSession& s = cars_.at(at->second);
  return s.lost ? nullptr : &s;
}

bool SessionRegistry::Close(const std::string& session_id) {
  MutexLock lock(mu_);
  auto at = by_session_.find(session_id);
  if (at == by_session_.end()) return false;
  CarSession& s = cars_.at(at->second);
  s.sink.reset();
  if (s.lost) return false;
  s.lost = true;
  return true;
}

std::vector<CarSession> SessionRegistry::TakeSilent(SteadyClock::duration timeout) {
  const auto now = SteadyClock::now();
  MutexLock lock(mu_);
  std::vector<CarSession> out;
  for (auto& [id, s] : cars_) {
    if (s.lost || now - s.last_report <= timeout) continue;
    s.lost = true;
    out.push_back(s);
  }
  return out;
}

bool SessionRegistry::Push(const std::string& car_id, const v1::ServerCommand& command) {
  std::shared_ptr<CommandSink> sink;
  {
    MutexLock lock(mu_);
    auto it = cars_.find(car_id);
    if (it == cars_.end() || it->second.lost) return false;
    sink = it->second.sink;
  }
  return sink && sink->Push(command);
}

std::vector<std::pair<std::string, std::shared_ptr<CommandSink>>> SessionRegistry::Sinks() const {
  MutexLock lock(mu_);
  std::vector<std::pair<std::string, std::shared_ptr<CommandSink>>> out;
  for (const auto& [id, s] : cars_) {
    if (s.sink && !s.lost) out.emplace_back(id, s.sink);
  }
  return out;
}

}  // namespace valet::rpc
