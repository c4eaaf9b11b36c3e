#include "sim_adapter/sim/sim_server.h"

#include <poll.h>
#include <sys/socket.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <iostream>
#include <utility>
#include <variant>

namespace valet::sim {
namespace {

// A client this far behind gets no more poses until it catches up: a stalled
// reader must cost the simulator nothing, and poses are only worth their latest.
constexpr size_t kMaxClientBacklog = 1 << 20;

using SteadyTime = std::chrono::steady_clock::time_point;

void Log(const std::string& line) { std::cerr << "valet-sim: " << line << std::endl; }

}  // namespace

Result<std::unique_ptr<SimServer>> SimServer::Listen(SimServerOptions options, World world) {
  net::Endpoint bound;
  VALET_ASSIGN_OR_RETURN(auto listener, net::ListenTcp(options.listen, &bound));
  return std::unique_ptr<SimServer>(
      new SimServer(std::move(options), std::move(world), std::move(listener), bound));
}

SimServer::SimServer(SimServerOptions options, World world, net::UniqueFd listener,
                     net::Endpoint bound)
    : options_(std::move(options)),
      world_(std::move(world)),
      listener_(std::move(listener)),
      bound_(std::move(bound)) {}

void SimServer::RequestStop() {
  stop_.store(true);
  wake_.Notify();
}

dss::StatsReport SimServer::Stats() const {
  const WorldStats& s = world_.stats();
  return {s.min_distance, s.contacts, s.ticks};
}

void SimServer::Run() {
  SteadyTime next_tick = std::chrono::steady_clock::now() + options_.tick_period;
  std::vector<pollfd> fds;
  while (!stop_.load()) {
    fds.clear();
    fds.push_back({wake_.read_fd(), POLLIN, 0});
    fds.push_back({listener_.get(), POLLIN, 0});
    for (const auto& c : clients_) {
      const short events = static_cast<short>(POLLIN | (c->output.empty() ? 0 : POLLOUT));
      fds.push_back({c->fd.get(), events, 0});
    }
    const auto wait = std::max(std::chrono::steady_clock::duration::zero(),
                               next_tick - std::chrono::steady_clock::now());
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
    timespec timeout = {static_cast<time_t>(ns / 1'000'000'000), static_cast<long>(ns % 1'000'000'000)};
    if (::ppoll(fds.data(), fds.size(), &timeout, nullptr) < 0 && errno != EINTR) {
      Log("poll failed; stopping");
      return;
    }
    if (fds[0].revents != 0) wake_.Drain();
    if (stop_.load()) break;
    if (fds[1].revents != 0) AcceptClients();
    // clients_ may have grown in AcceptClients; only the polled ones have revents.
    for (size_t i = 0; i + 2 < fds.size(); ++i) {
      Client& c = *clients_[i];
      if (fds[i + 2].revents & (POLLIN | POLLHUP | POLLERR)) ReadFrom(c);
      if (!c.closed && (fds[i + 2].revents & POLLOUT)) Flush(c);
    }
    const SteadyTime now = std::chrono::steady_clock::now();
    if (now >= next_tick) {
      Tick();
      next_tick += options_.tick_period;
      // After a stall, resume the rhythm instead of firing a burst of ticks.
      if (next_tick + options_.tick_period < now) next_tick = now + options_.tick_period;
    }
    std::erase_if(clients_, [](const auto& c) { return c->closed; });
  }
}

void SimServer::AcceptClients() {
  while (true) {
    const int fd = ::accept4(listener_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) {
      if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        Log(std::string("accept failed: ") + net::ErrnoStatus("accept").message());
      }
      return;
    }
    auto c = std::make_unique<Client>();
    c->number = next_client_number_++;
    c->fd = net::UniqueFd(fd);
    Log("client " + std::to_string(c->number) + " connected");
    clients_.push_back(std::move(c));
  }
}

void SimServer::ReadFrom(Client& c) {
  char buf[16 * 1024];
  // Bounded so one chatty client cannot starve the tick.
  for (int reads = 0; reads < 16; ++reads) {
    const ssize_t n = ::recv(c.fd.get(), buf, sizeof buf, 0);
    if (n > 0) {
      c.input.Feed(std::string_view(buf, static_cast<size_t>(n)));
      while (auto message = c.input.Next()) {
        if (message->ok()) {
          Apply(c, **message);
        } else {
          Log("client " + std::to_string(c.number) + ": ignored: " + message->status().message());
        }
      }
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return;
    if (n < 0 && errno == EINTR) continue;
    Log("client " + std::to_string(c.number) + " disconnected" +
        (c.input.HasPartialMessage() ? "; its unfinished message was dropped" : ""));
    c.closed = true;
    return;
  }
}

void SimServer::Apply(Client& c, const std::string& text) {
  auto parsed = dss::ParseClientMessage(text);
  const std::string who = "client " + std::to_string(c.number) + ": ";
  if (!parsed.ok()) {
    Log(who + "ignored malformed command: " + parsed.status().message());
    return;
  }
  struct Visitor {
    SimServer& server;
    Client& client;
    Status operator()(const dss::SetCommand& set) {
      // All or nothing, like the parser: a set naming an unknown robot moves none.
      for (const auto& cmd : set.commands) {
        if (cmd.id >= server.world_.robot_count()) {
          return Status::NotFound("set: no robot " + std::to_string(cmd.id) +
                                  " (robots are 0.." +
                                  std::to_string(server.world_.robot_count() - 1) + ")");
        }
      }
      for (const auto& cmd : set.commands) VALET_RETURN_IF_ERROR(server.world_.Command(cmd));
      if (server.options_.reaction_log && !set.commands.empty()) {
        server.options_.reaction_log->SetReceived(client.reaction, set.commands.front().id,
                                                  std::chrono::steady_clock::now());
      }
      return Status::Ok();
    }
    Status operator()(const dss::PlaceCommand& p) {
      return server.world_.Place(p.id, {{p.x, p.y}, p.angle_rad}).WithContext("place");
    }
    Status operator()(const dss::ObstacleCommand& o) {
      return server.world_
          .SetObstruction(o.present ? std::optional<Vec2>(Vec2{o.x, o.y}) : std::nullopt)
          .WithContext("obstacle");
    }
    Status operator()(const dss::PauseCommand&) {
      server.paused_ = true;
      return Status::Ok();
    }
    Status operator()(const dss::ResumeCommand&) {
      server.paused_ = false;
      return Status::Ok();
    }
    Status operator()(const dss::StatsRequest&) {
      server.Queue(client, dss::FormatStats(server.Stats()));
      return Status::Ok();
    }
  };
  Status status = std::visit(Visitor{*this, c}, *parsed);
  if (!status.ok()) Log(who + "ignored: " + status.message());
}

void SimServer::Queue(Client& c, const std::string& message) {
  if (c.closed) return;
  if (c.output.size() + message.size() > kMaxClientBacklog) {
    if (!c.warned_slow) Log("client " + std::to_string(c.number) + " is not reading; skipping");
    c.warned_slow = true;
    return;
  }
  c.warned_slow = false;
  c.output += message;
  Flush(c);
}

void SimServer::Flush(Client& c) {
  if (c.output.empty()) return;
  auto sent = net::SendSome(c.fd.get(), c.output);
  if (!sent.ok()) {
    Log("client " + std::to_string(c.number) + " lost: " + sent.status().message());
    c.closed = true;
    return;
  }
  c.output.erase(0, *sent);
}

void SimServer::Tick() {
  if (!paused_) world_.Step(options_.tick_s);
  const std::string poses = dss::FormatPoses(world_.Poses());
  for (auto& c : clients_) {
    if (options_.reaction_log && !c->closed) {
      ReactionLog::PosesSent(c->reaction, world_.stats().ticks, std::chrono::steady_clock::now());
    }
    Queue(*c, poses);
  }
}

}  // namespace valet::sim
