// The conventional process_* metrics (Prometheus client conventions) read
// from /proc/self at each scrape: CPU seconds, resident memory, threads,
// open file descriptors, start time.
#ifndef VALET_SERVER_METRICS_PROCESS_METRICS_H_
#define VALET_SERVER_METRICS_PROCESS_METRICS_H_

#include "server/metrics/registry.h"

namespace valet::metrics {

void AddProcessMetrics(Registry& registry);

}  // namespace valet::metrics

#endif  // VALET_SERVER_METRICS_PROCESS_METRICS_H_
