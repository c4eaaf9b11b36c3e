#include "bench/fleet/paper_locking.h"

#include <algorithm>
#include <stdexcept>

namespace valet::bench {

PaperLocking PaperLocking::Variant4() {
  return {Scope::kWholePath, Order::kById, ReleaseAt::kMissionEnd, false, "variant-4"};
}
PaperLocking PaperLocking::CSharp() {
  return {Scope::kWholePath, Order::kById, ReleaseAt::kLeaving, false, "csharp"};
}
PaperLocking PaperLocking::Semaphore() {
  return {Scope::kWholePath, Order::kPathOrder, ReleaseAt::kLeaving, true, "semaphore"};
}
PaperLocking PaperLocking::NextVertex() {
  return {Scope::kNextVertex, Order::kPathOrder, ReleaseAt::kLeaving, false, "next-vertex"};
}

namespace {

constexpr int kNobody = -1;

class PaperStrategy final : public Strategy {
 public:
  PaperStrategy(PaperLocking locking, const Lot& lot, int cars, FleetWorld& world)
      : l_(std::move(locking)), lot_(lot), world_(world),
        holder_(lot.vertices().size(), kNobody), queue_(lot.vertices().size()),
        cars_(static_cast<std::size_t>(cars)) {}

  std::string name() const override { return l_.name; }

  void Join(int car, VertexId vertex) override { Take(car, vertex); }
  void Rejoin(int car, VertexId vertex) override {
    if (holder_[Index(vertex)] != kNobody) {
      throw std::logic_error("fleet model: towed car " + std::to_string(car) +
                             " returns to vertex " + std::to_string(vertex) + " held by car " +
                             std::to_string(holder_[Index(vertex)]));
    }
    Take(car, vertex);
  }

  bool Start(int car, const std::vector<VertexId>& path) override {
    CarLocks& c = cars_[At(car)];
    c.pending.clear();
    if (l_.scope == PaperLocking::Scope::kNextVertex) return true;
    std::vector<VertexId> wanted(path.begin() + 1, path.end());
    if (l_.order == PaperLocking::Order::kById) std::sort(wanted.begin(), wanted.end());
    c.pending.assign(wanted.begin(), wanted.end());
    if (l_.global_semaphore) {
      if (gate_ != kNobody) {
        gate_queue_.push_back(car);
        return false;
      }
      gate_ = car;
    }
    return Acquire(car);
  }

  bool Enter(int car, VertexId next) override {
    if (l_.scope == PaperLocking::Scope::kWholePath) return true;  // locked at Start
    cars_[At(car)].pending = {next};
    return Acquire(car);
  }

  void Left(int car, VertexId vertex) override {
    if (l_.release == PaperLocking::ReleaseAt::kLeaving) Release(car, vertex);
  }

  void Arrived(int car, VertexId vertex, bool target) override {
    if (!target || l_.release != PaperLocking::ReleaseAt::kMissionEnd) return;
    const std::set<VertexId> held = cars_[At(car)].held;
    for (VertexId v : held) {
      if (v != vertex) Release(car, v);
    }
  }

  void Abort(int car) override {
    CarLocks& c = cars_[At(car)];
    if (c.waiting_on) {
      auto& q = queue_[Index(*c.waiting_on)];
      q.erase(std::remove(q.begin(), q.end(), car), q.end());
      c.waiting_on.reset();
    }
    gate_queue_.erase(std::remove(gate_queue_.begin(), gate_queue_.end(), car), gate_queue_.end());
    c.pending.clear();
    const std::set<VertexId> held = c.held;
    for (VertexId v : held) Release(car, v);
    if (gate_ == car) PassGate();
  }

 private:
  struct CarLocks {
    std::set<VertexId> held;
    std::deque<VertexId> pending;        // still to lock, in order
    std::optional<VertexId> waiting_on;  // queued for this one
  };

  std::size_t Index(VertexId v) const { return lot_.IndexOf(v); }
  static std::size_t At(int car) { return static_cast<std::size_t>(car); }

  void Take(int car, VertexId v) {
    holder_[Index(v)] = car;
    cars_[At(car)].held.insert(v);
  }

  // Locks `pending` in order; false when queued behind a holder.
  bool Acquire(int car) {
    CarLocks& c = cars_[At(car)];
    while (!c.pending.empty()) {
      const VertexId v = c.pending.front();
      const int h = holder_[Index(v)];
      if (h == car) {
        c.pending.pop_front();
      } else if (h == kNobody) {
        Take(car, v);
        c.pending.pop_front();
      } else {
        queue_[Index(v)].push_back(car);
        c.waiting_on = v;
        ReportCycleFrom(car);
        return false;
      }
    }
    if (l_.global_semaphore && gate_ == car) PassGate();
    return true;
  }

  void Release(int car, VertexId v) {
    CarLocks& c = cars_[At(car)];
    if (c.held.erase(v) == 0) return;
    holder_[Index(v)] = kNobody;
    auto& q = queue_[Index(v)];
    if (q.empty()) return;
    const int next = q.front();
    q.pop_front();
    CarLocks& n = cars_[At(next)];
    n.waiting_on.reset();
    Take(next, v);
    n.pending.pop_front();
    if (Acquire(next)) world_.Resume(next);
  }

  // The semaphore goes to the next car in line, which starts acquiring.
  void PassGate() {
    gate_ = kNobody;
    while (!gate_queue_.empty()) {
      const int next = gate_queue_.front();
      gate_queue_.pop_front();
      gate_ = next;
      if (!Acquire(next)) return;  // it holds the gate while it waits
      world_.Resume(next);         // got everything at once; Acquire passed the gate on
      if (gate_ != kNobody) return;
    }
  }

  // Each waiting car waits for exactly one holder, so a cycle through `car`
  // is found by following holders until the chain ends or comes back.
  void ReportCycleFrom(int car) {
    std::vector<int> chain = {car};
    int x = holder_[Index(*cars_[At(car)].waiting_on)];
    while (x != kNobody && x != car) {
      if (std::find(chain.begin(), chain.end(), x) != chain.end()) return;  // a cycle not through car
      chain.push_back(x);
      const auto& w = cars_[At(x)].waiting_on;
      if (!w) return;
      x = holder_[Index(*w)];
    }
    if (x == car) world_.Deadlock(chain);
  }

  PaperLocking l_;
  const Lot& lot_;
  FleetWorld& world_;
  std::vector<int> holder_;              // by vertex index
  std::vector<std::deque<int>> queue_;   // FIFO per vertex
  std::vector<CarLocks> cars_;
  int gate_ = kNobody;                   // the global semaphore's holder
  std::deque<int> gate_queue_;
};

}  // namespace

std::unique_ptr<Strategy> MakePaperStrategy(const PaperLocking& locking, const Lot& lot, int cars,
                                            FleetWorld& world) {
  return std::make_unique<PaperStrategy>(locking, lot, cars, world);
}

}  // namespace valet::bench
