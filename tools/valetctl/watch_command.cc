// watch: live events (WatchEvents) until Ctrl-C, --count events, or the
// server ends the stream. Rows are printed as they arrive, so a table uses
// fixed column widths rather than aligning over rows it has not seen yet.
#include <pthread.h>
#include <signal.h>

#include <atomic>
#include <memory>
#include <ostream>
#include <thread>

#include "tools/valetctl/commands.h"
#include "tools/valetctl/proto_rows.h"
#include "tools/valetctl/time_text.h"

namespace valet::ctl {
namespace {

struct WatchArgs {
  std::string car;
  int count = 0;
};

Outcome Watch(Ctl& ctl, const WatchArgs& args) {
  // Ctrl-C (SIGINT) and SIGTERM end the watch cleanly: block them before the
  // first gRPC thread exists so every thread inherits the mask, and take
  // them in one thread that cancels the call.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGINT);
  sigaddset(&stop, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);

  AdminClient client = ctl.Client();
  grpc::ClientContext context;
  client.Authorize(context);  // no deadline: a watch runs until stopped
  v1::WatchEventsRequest request;
  if (!args.car.empty()) request.set_car_id(args.car);
  auto reader = client.stub().WatchEvents(&context, request);

  std::atomic<bool> done{false};
  std::atomic<bool> interrupted{false};
  std::thread signals([&] {
    const timespec tick{0, 100'000'000};
    while (!done.load()) {
      if (sigtimedwait(&stop, nullptr, &tick) > 0) {
        interrupted = true;
        context.TryCancel();
        return;
      }
    }
  });

  // The server sends its initial metadata once subscribed: from then on no
  // event is missed, which is what a script waits for before acting.
  reader->WaitForInitialMetadata();
  if (client.Connected()) {
    *ctl.err << "valetctl: watching events at " << client.address() << "; Ctrl-C to stop"
             << std::endl;
  }
  Printer printer(ctl.format(), *ctl.out, EventColumns(), /*stream=*/true);
  v1::Event event;
  int seen = 0;
  while (reader->Read(&event)) {
    printer.Row(EventRecord(event, NowMs()));
    if (args.count > 0 && ++seen >= args.count) {
      context.TryCancel();
      break;
    }
  }
  const grpc::Status status = reader->Finish();
  done = true;
  signals.join();
  if (interrupted || (args.count > 0 && seen >= args.count)) return Outcome::Ok();
  if (status.ok()) {
    *ctl.err << "valetctl: valet-server at " << client.address() << " ended the event stream\n";
    return Outcome::Ok();
  }
  return client.Failed("WatchEvents", status);
}

}  // namespace

void AddWatchCommand(CLI::App& app, Ctl& ctl) {
  auto args = std::make_shared<WatchArgs>();
  auto* cmd = app.add_subcommand(
      "watch", "live events (audit rows, deadlocks, car reports) until Ctrl-C (WatchEvents)");
  cmd->add_option("--car", args->car, "only events about this car");
  cmd->add_option("--count", args->count, "stop after this many events")
      ->check(CLI::PositiveNumber);
  cmd->callback([&ctl, args] { ctl.action = [&ctl, args] { return Watch(ctl, *args); }; });
}

}  // namespace valet::ctl
