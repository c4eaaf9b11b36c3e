#include "bench/lotday/demand.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace valet::bench::lotday {

std::uint64_t Rng::Next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double Rng::Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

double Rng::Exponential(double rate) { return -std::log(1.0 - Uniform()) / rate; }

double Rng::Normal(double mean, double sigma) {
  const double u1 = 1.0 - Uniform();
  const double u2 = Uniform();
  return mean + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

namespace {

std::string CarName(int i) { return "car-" + std::to_string(i + 1); }

// Rate shape of the drop-offs over the day (1 at the peak).
double MorningShape(const DemandParams& p, double t_s) {
  const double h = p.day_start_h + t_s / 3600.0;
  const double z = (h - p.morning_peak_h) / p.peak_sigma_h;
  return p.base_share + (1.0 - p.base_share) * std::exp(-0.5 * z * z);
}

Demand MakeDay(const DemandParams& p, Rng& rng) {
  Demand d;
  const double end_s = p.hours * 3600.0;
  // Drop-offs stop min_stay before the end, so everyone can come back.
  const double last_arrival_s = std::max(0.0, end_s - p.min_stay_s - 600.0);
  // Integral of the shape (numerically), to scale the peak rate to `cars`.
  double integral = 0;
  const double step = 10.0;
  for (double t = 0; t < last_arrival_s; t += step) integral += MorningShape(p, t) * step;
  if (integral <= 0 || p.cars <= 0) return d;
  const double peak_rate = p.cars / integral;  // per second, at the peak
  // Thinning (Lewis & Shedler): candidates at the peak rate, kept by the shape.
  int i = 0;
  for (double t = rng.Exponential(peak_rate); t < last_arrival_s; t += rng.Exponential(peak_rate)) {
    if (rng.Uniform() >= MorningShape(p, t)) continue;
    d.arrivals.push_back({t, CarName(i++), rng.Uniform(p.battery_min, p.battery_max)});
  }
  for (const Arrival& a : d.arrivals) {
    const double evening_s = (p.evening_peak_h - p.day_start_h) * 3600.0;
    double at = rng.Normal(evening_s, p.peak_sigma_h * 3600.0);
    at = std::clamp(at, a.at_s + p.min_stay_s, end_s - 60.0);
    at = std::max(at, a.at_s + p.min_stay_s);
    d.pickups.push_back({at, a.car_id, rng.Uniform() < p.any_share});
  }
  std::sort(d.pickups.begin(), d.pickups.end(), [](const PickupAsk& a, const PickupAsk& b) {
    return a.at_s != b.at_s ? a.at_s < b.at_s : a.car_id < b.car_id;
  });
  return d;
}

Demand MakeRush(const DemandParams& p, Rng& rng) {
  Demand d;
  std::vector<std::string> order;
  for (int i = 0; i < p.cars; ++i) {
    d.parked.push_back({CarName(i), rng.Uniform(p.battery_min, p.battery_max)});
    order.push_back(CarName(i));
  }
  for (std::size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.Next() % i]);
  const double rate = p.rush_per_hour / 3600.0;
  double t = 0;
  for (const std::string& car : order) {
    t += rng.Exponential(rate);
    d.pickups.push_back({t, car, rng.Uniform() < p.any_share});
  }
  return d;
}

}  // namespace

Demand MakeDemand(const DemandParams& params) {
  Rng rng(params.seed * 0x9E3779B97F4A7C15ULL + (params.scenario == Scenario::kRush ? 7 : 3));
  return params.scenario == Scenario::kDay ? MakeDay(params, rng) : MakeRush(params, rng);
}

}  // namespace valet::bench::lotday
