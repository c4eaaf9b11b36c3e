// The process the crash test kills: 4 threads of model cars hammer a ledger
// on DB and print "grant <id>" for every grant once the ledger has answered
// (so it is committed). It runs until killed.
//   ledger_crash_child DB SEED
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "tests/server/ledger/car_driver.h"

namespace {

void Say(const std::string& line) {
  const std::string text = line + "\n";
  // One write(2) per line: nothing buffered in this process is lost to SIGKILL.
  if (write(STDOUT_FILENO, text.data(), text.size()) < 0) std::_Exit(3);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: ledger_crash_child DB SEED\n");
    return 2;
  }
  using namespace valet;
  auto lot = LoadLotFile(std::string(VALET_SOURCE_DIR) + "/lots/seed-16.toml");
  if (!lot.ok()) return 2;
  auto store = SqliteStore::Open(argv[1]);
  if (!store.ok()) {
    std::fprintf(stderr, "%s\n", store.status().ToString().c_str());
    return 2;
  }
  valet::testing::Announcements heard;
  LedgerOptions options;
  options.listener.on_granted = [&](RequestId id, const Grant& g) { heard.Post(id, g); };
  auto ledger = Ledger::Open(*lot, std::move(store).value(), std::move(options));
  if (!ledger.ok()) {
    std::fprintf(stderr, "%s\n", ledger.status().ToString().c_str());
    return 2;
  }
  const VertexId starts[] = {1, 4, 13, 16};
  const auto seed = static_cast<std::uint32_t>(std::atoi(argv[2]));
  // Every car enters (or resyncs) before any drives: a car driving first
  // could otherwise take another's start vertex before it entered.
  std::vector<std::unique_ptr<valet::testing::CarDriver>> cars;
  for (int i = 0; i < 4; ++i) {
    cars.push_back(std::make_unique<valet::testing::CarDriver>(
        **ledger, heard, "car-" + std::to_string(i), seed * 10 + i));
    if (auto failure = cars.back()->Start(starts[i])) {
      Say("failure " + *failure);
      std::_Exit(1);
    }
  }
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      valet::testing::CarDriver& car = *cars[static_cast<std::size_t>(i)];
      while (true) {
        auto failure = car.Step([](const Grant& g) { Say("grant " + std::to_string(g.grant_id)); });
        if (failure) {
          Say("failure " + *failure);
          std::_Exit(1);
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  return 0;
}
