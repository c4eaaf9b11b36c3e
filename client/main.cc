// valet-car: one car of the lot. Drives its robot in the dss simulator
// (valet-sim or dss) and talks to valet-server over valet.v1.Fleet.
// The control loop runs once per pose update of its robot, never on a timer.
#include <grpcpp/grpcpp.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "client/car.h"
#include "client/session.h"
#include "sim_adapter/dss_link.h"
#include "sim_adapter/net.h"
#include "transport/client_channel.h"

namespace {

std::atomic<bool> g_stop{false};

extern "C" void OnSignal(int) { g_stop.store(true); }

struct Flags {
  std::string server = "127.0.0.1:50051";
  std::string sim = "127.0.0.1:54321";
  int robot = 0;
  std::string car;
  double battery = 1;
  double speed = 10;
  double charge_rate = 0.02;
  std::string law = "heading";
  double sim_tick_ms = 100;
  std::string log_level = "info";
  valet::transport::ClientTls tls;  // --tls-*: plaintext when none is given
};

// How long a wait for the server or the simulator may take before the car
// says so in its log (it keeps waiting: either may come up later).
constexpr std::chrono::seconds kPatience{5};

void InstallSignalHandlers() {
  struct sigaction action = {};
  action.sa_handler = OnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

// The lot from the server, retried with backoff until it answers or a
// signal. A refusal no retry can change sets *refused instead.
std::optional<valet::car::LotMap> WaitForLot(const std::shared_ptr<grpc::Channel>& channel,
                                             const std::string& address, std::string* refused) {
  std::chrono::milliseconds backoff{100};
  bool said = false;
  while (!g_stop.load()) {
    auto lot = valet::car::FetchLot(channel, kPatience);
    if (lot.ok()) return std::move(lot).value();
    if (lot.status().code() != valet::Code::kUnavailable) {
      *refused = lot.status().message();
      return std::nullopt;
    }
    if (!said) {
      spdlog::warn("event=waiting_for_server server={} why=\"{}\"", address, lot.status().message());
      said = true;
    }
    std::this_thread::sleep_for(backoff);  // a retry pause, not the control loop
    backoff = std::min(backoff * 2, std::chrono::milliseconds(3000));
  }
  return std::nullopt;
}

std::optional<valet::dss::RobotPose> WaitForFirstPose(valet::dss::DssLink& link,
                                                      std::uint64_t* sequence) {
  bool said = false;
  while (!g_stop.load()) {
    auto snapshot = link.WaitForPoses(*sequence, std::chrono::milliseconds(200));
    if (!snapshot) {
      if (!said && !link.IsConnected()) {
        spdlog::warn("event=waiting_for_simulator why=\"{}\"", link.counters().last_error);
        said = true;
      }
      continue;
    }
    *sequence = snapshot->sequence;
    if (const valet::dss::RobotPose* own = snapshot->poses.Find(link.robot_id())) return *own;
    if (!said) {
      spdlog::warn("event=waiting_for_robot robot={} why=\"not listed in the simulator's poses\"",
                   link.robot_id());
      said = true;
    }
  }
  return std::nullopt;
}

int Run(const Flags& flags) {
  auto endpoint = valet::net::ParseEndpoint(flags.sim);
  if (!endpoint.ok()) {
    std::cerr << "valet-car: --sim: " << endpoint.status().message() << "\n";
    return 2;
  }
  const std::string car_id = flags.car.empty() ? "car-" + std::to_string(flags.robot) : flags.car;
  // Before anything starts: a bad TLS flag or file is a usage error.
  auto channel = valet::transport::OpenChannel(flags.server, flags.tls);
  if (!channel.ok()) {
    std::cerr << "valet-car: " << channel.status().message() << "\n";
    return 2;
  }
  valet::dss::DssLinkOptions link_options;
  link_options.sim = *endpoint;
  link_options.robot_id = flags.robot;
  auto link = valet::dss::DssLink::Start(std::move(link_options));
  if (!link.ok()) {
    std::cerr << "valet-car: " << link.status().message() << "\n";
    return 2;
  }
  spdlog::info("event=channel car={} server={} transport={}", car_id, flags.server,
               flags.tls.enabled() ? (flags.tls.cert.empty() ? "tls" : "mtls") : "plaintext");
  std::string refused_map;
  auto lot = WaitForLot(*channel, flags.server, &refused_map);
  if (!refused_map.empty()) {
    spdlog::error("event=refused car={} why=\"{}\" retrying cannot help", car_id, refused_map);
    return 3;
  }
  std::uint64_t sequence = 0;
  auto first = lot ? WaitForFirstPose(**link, &sequence) : std::nullopt;
  if (!lot || !first) {
    spdlog::info("event=exit car={} why=\"signal before start\"", car_id);
    return 0;
  }
  spdlog::info("event=lot car={} vertices={} radius={} ir_threshold={}", car_id,
               lot->vertices.size(), lot->policy.vertex_radius,
               lot->policy.ir_obstruction_threshold);

  valet::car::SessionOptions session_options;
  session_options.car_id = car_id;
  session_options.robot_id = flags.robot;
  valet::car::Session session(*channel, session_options);
  valet::car::CarOptions car_options;
  car_options.car_id = car_id;
  car_options.law = flags.law;
  car_options.cruise_speed_per_s = flags.speed;
  car_options.battery = flags.battery;
  car_options.charge_per_s = flags.charge_rate;
  car_options.sim_tick_s = flags.sim_tick_ms / 1000.0;
  auto car = valet::car::Car::Create(car_options, std::move(lot).value(), &session, *first,
                                     std::chrono::steady_clock::now(), sequence);
  if (!car.ok()) {
    spdlog::error("event=cannot_start car={} why=\"{}\"", car_id, car.status().message());
    return 1;
  }
  bool wheels_known = false;
  while (!g_stop.load() && !(*car)->finished() && !session.refused()) {
    auto snapshot = (*link)->WaitForPoses(sequence, std::chrono::milliseconds(100));
    const auto now = std::chrono::steady_clock::now();
    const valet::dss::RobotPose* own =
        snapshot ? snapshot->poses.Find(flags.robot) : nullptr;
    if (snapshot) sequence = snapshot->sequence;
    if (own == nullptr) {
      (*car)->Idle(now, (*link)->IsStale());
      wheels_known = false;  // a reconnected simulator must hear from us again
      continue;
    }
    const valet::car::WheelSpeeds wheels = (*car)->Tick(*own, now, sequence);
    // Every tick: a dropped line must not leave the robot on an old command.
    if (valet::Status sent = (*link)->SendWheels(wheels.left_per_s, wheels.right_per_s); !sent.ok()) {
      if (wheels_known) spdlog::warn("event=wheels_not_sent why=\"{}\"", sent.message());
      wheels_known = false;
    } else {
      wheels_known = true;
    }
  }
  // Stopped: the robot must not roll on after the car is gone.
  const valet::Status zero = (*link)->SendWheels(0, 0);
  // Give the link's thread a pose cycle to write the line out.
  (*link)->WaitForPoses(sequence, std::chrono::milliseconds(200));
  const std::optional<valet::car::Refusal> refused = session.refused();
  spdlog::info("event=exit car={} wheels_zeroed={} why=\"{}\"", car_id, zero.ok(),
               g_stop.load() ? "signal"
               : refused     ? "refused by the server: " + refused->code + ": " + refused->message
                             : "told by the server");
  session.Stop();
  // 3, 4, 5: the server refused this process for good (client/README.md, Exit codes).
  return refused && !g_stop.load() ? refused->exit_code : 0;
}

}  // namespace

int main(int argc, char** argv) {
  InstallSignalHandlers();
  Flags flags;
  CLI::App app{"valet-car: one car of the Valet parking lot"};
  app.add_option("--server", flags.server, "valet-server address HOST:PORT, or several HOST:PORT,HOST:PORT (an active and its standbys: calls go to the SERVING one)")->capture_default_str();
  app.add_option("--sim", flags.sim, "dss simulator address HOST:PORT")->capture_default_str();
  app.add_option("--robot", flags.robot, "this car's robot id in the simulator (from 0)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--car", flags.car, "car id (default car-N for --robot N)");
  app.add_option("--battery", flags.battery, "battery at start, fraction 0..1")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  app.add_option("--speed", flags.speed, "cruise speed, sim units per second")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  app.add_option("--charge-rate", flags.charge_rate,
                 "battery fraction gained per second at a charging vertex")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  app.add_option("--control-law", flags.law, "heading (speed by cos delta, turns in place) or paper")
      ->check(CLI::IsMember({"heading", "paper"}))
      ->capture_default_str();
  app.add_option("--sim-tick-ms", flags.sim_tick_ms,
                 "simulated ms between two poses messages (dss and valet-sim: 100, whatever "
                 "their wall-clock rate); bounds how far a pose may move in one tick")
      ->check(CLI::Range(1.0, 10000.0))
      ->capture_default_str();
  app.add_option("--log-level", flags.log_level, "log verbosity")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}))
      ->capture_default_str();
  app.add_option("--tls-ca", flags.tls.ca,
                 "PEM CA that signed valet-server's certificate; turns TLS on");
  app.add_option("--tls-cert", flags.tls.cert,
                 "PEM client certificate for a server with --tls-ca (its common name must be "
                 "this car's id); turns TLS on");
  app.add_option("--tls-key", flags.tls.key, "PEM private key of --tls-cert");
  app.add_option("--tls-server-name", flags.tls.server_name,
                 "name to check in the server's certificate (default: the host of --server)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  // Logs go to stderr, as valet-server's do: a parent that reads only the
  // first lines of stdout (or none) must never block the car on a full pipe.
  spdlog::set_default_logger(spdlog::stderr_color_mt("valet-car"));
  spdlog::set_level(spdlog::level::from_str(flags.log_level));
  return Run(flags);
}
