// The demand of one parking day, drawn from a seed before anything runs, so
// every policy is measured on the same script.
//
//   day:  drop-offs arrive as a non-homogeneous Poisson process with a
//         morning peak; each user comes back for their car at a time drawn
//         around an evening peak (at least `min_stay_s` later, before the
//         day ends). A share of the pick-up requests ask for "any" car.
//   rush: the lot starts with `cars` cars parked; pick-up requests for all
//         of them arrive as a Poisson process at `rush_per_hour`.
#ifndef VALET_BENCH_LOTDAY_DEMAND_H_
#define VALET_BENCH_LOTDAY_DEMAND_H_

#include <cstdint>
#include <string>
#include <vector>

namespace valet::bench::lotday {

enum class Scenario { kDay, kRush };

struct DemandParams {
  Scenario scenario = Scenario::kDay;
  int cars = 100;              // day: expected drop-offs; rush: cars parked at the start
  double hours = 14.0;         // day: 06:00 + hours; rush: requests spread as they come
  double day_start_h = 6.0;    // clock time of t = 0, for the plot
  double morning_peak_h = 8.5; // clock time
  double evening_peak_h = 17.5;
  double peak_sigma_h = 1.0;
  double base_share = 0.25;    // of the peak rate, all day long
  double min_stay_s = 1800;
  double any_share = 0.2;      // pick-up requests for "any" car
  double rush_per_hour = 360;  // rush: pick-up requests per hour
  double battery_min = 0.1;    // batteries at drop-off: uniform in [min, max]
  double battery_max = 0.95;
  std::uint64_t seed = 1;
};

struct Arrival {          // a user drives up to the entrance with their car
  double at_s = 0;
  std::string car_id;
  double battery = 1.0;
};

struct PickupAsk {        // a user asks for their car (or any car)
  double at_s = 0;
  std::string car_id;     // whose user asks
  bool any = false;
};

struct ParkedAtStart {    // rush: parked before the day starts
  std::string car_id;
  double battery = 1.0;
};

struct Demand {
  std::vector<ParkedAtStart> parked;  // rush only
  std::vector<Arrival> arrivals;      // by time
  std::vector<PickupAsk> pickups;     // by time
};

Demand MakeDemand(const DemandParams& params);

// SplitMix64 with a few draws; the same numbers on every platform.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();
  double Uniform();                        // [0, 1)
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  double Exponential(double rate);         // mean 1/rate
  double Normal(double mean, double sigma);

 private:
  std::uint64_t state_;
};

}  // namespace valet::bench::lotday

#endif  // VALET_BENCH_LOTDAY_DEMAND_H_
