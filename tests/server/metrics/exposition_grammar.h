// A reader of the Prometheus text exposition format (version 0.0.4) strict
// enough to catch what a scraper would refuse or misread: the line grammar,
// HELP/TYPE before a family's samples, one TYPE per family, no duplicate
// series, histogram buckets cumulative with +Inf equal to _count. Used by
// the unit test on the registry's output and by the Prometheus test.
#ifndef VALET_TESTS_SERVER_METRICS_EXPOSITION_GRAMMAR_H_
#define VALET_TESTS_SERVER_METRICS_EXPOSITION_GRAMMAR_H_

#include <map>
#include <string>
#include <vector>

#include "common/status.h"

namespace valet::testing {

struct ParsedSample {
  std::string name;                          // as written: valet_x_bucket
  std::map<std::string, std::string> labels;
  double value = 0;
};

struct ParsedExposition {
  std::map<std::string, std::string> types;  // family → counter|gauge|histogram
  std::map<std::string, std::string> help;
  std::vector<ParsedSample> samples;
  // "name{labels}" → value, for lookups in tests.
  std::map<std::string, double> values;
};

// INVALID_ARGUMENT naming the line and what is wrong with it.
Result<ParsedExposition> ParseExposition(const std::string& text);

// "name{a="x",b="y"}" with labels sorted, as ParsedExposition::values keys it.
std::string SeriesKey(const std::string& name, const std::map<std::string, std::string>& labels);

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_METRICS_EXPOSITION_GRAMMAR_H_
