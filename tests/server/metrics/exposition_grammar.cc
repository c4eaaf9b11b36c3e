#include "tests/server/metrics/exposition_grammar.h"

#include <cmath>
#include <cstdlib>
#include <regex>
#include <set>
#include <sstream>

namespace valet::testing {
namespace {

const std::regex kHelp(R"re(# HELP ([a-zA-Z_:][a-zA-Z0-9_:]*) (.*))re");
const std::regex kType(R"re(# TYPE ([a-zA-Z_:][a-zA-Z0-9_:]*) (counter|gauge|histogram|summary|untyped))re");
const std::regex kSample(
    R"re(([a-zA-Z_:][a-zA-Z0-9_:]*)(\{((?:[a-zA-Z_][a-zA-Z0-9_]*="(?:[^"\\\n]|\\["\\n])*",?)*)\})? ([^ ]+))re");
const std::regex kLabel(R"re(([a-zA-Z_][a-zA-Z0-9_]*)="((?:[^"\\]|\\["\\n])*)")re");

Status Bad(int line, const std::string& why) {
  return Status::InvalidArgument("line " + std::to_string(line) + ": " + why);
}

// The family a sample belongs to: histograms' samples carry a suffix.
std::string FamilyOf(const std::string& name, const std::map<std::string, std::string>& types) {
  for (const char* suffix : {"_bucket", "_sum", "_count"}) {
    const std::string s = suffix;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
      const std::string base = name.substr(0, name.size() - s.size());
      auto it = types.find(base);
      if (it != types.end() && it->second == "histogram") return base;
    }
  }
  return name;
}

bool ParseValue(const std::string& text, double& out) {
  if (text == "+Inf") { out = INFINITY; return true; }
  if (text == "-Inf") { out = -INFINITY; return true; }
  if (text == "NaN") { out = NAN; return true; }
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return end != text.c_str() && *end == '\0';
}

}  // namespace

std::string SeriesKey(const std::string& name, const std::map<std::string, std::string>& labels) {
  std::string key = name;
  if (labels.empty()) return key;
  key += "{";
  bool first = true;
  for (const auto& [k, v] : labels) {
    key += (first ? "" : ",") + k + "=\"" + v + "\"";
    first = false;
  }
  return key + "}";
}

Result<ParsedExposition> ParseExposition(const std::string& text) {
  ParsedExposition out;
  if (!text.empty() && text.back() != '\n') return Status::InvalidArgument("no final newline");
  std::istringstream in(text);
  std::string line;
  int number = 0;
  std::set<std::string> finished;  // families whose samples are behind us
  std::string current;
  while (std::getline(in, line)) {
    ++number;
    std::smatch m;
    if (line.empty()) continue;
    if (line.rfind("# HELP ", 0) == 0) {
      if (!std::regex_match(line, m, kHelp)) return Bad(number, "malformed HELP: " + line);
      if (out.help.count(m[1])) return Bad(number, "second HELP for " + m[1].str());
      out.help[m[1]] = m[2];
      continue;
    }
    if (line.rfind("# TYPE ", 0) == 0) {
      if (!std::regex_match(line, m, kType)) return Bad(number, "malformed TYPE: " + line);
      if (out.types.count(m[1])) return Bad(number, "second TYPE for " + m[1].str());
      out.types[m[1]] = m[2];
      continue;
    }
    if (line[0] == '#') continue;  // a comment
    if (!std::regex_match(line, m, kSample)) return Bad(number, "malformed sample: " + line);
    ParsedSample s;
    s.name = m[1];
    const std::string labels = m[3];
    for (auto it = std::sregex_iterator(labels.begin(), labels.end(), kLabel);
         it != std::sregex_iterator(); ++it) {
      if (!s.labels.emplace((*it)[1], (*it)[2]).second) {
        return Bad(number, "label " + (*it)[1].str() + " twice");
      }
    }
    if (!ParseValue(m[4], s.value)) return Bad(number, "not a number: " + m[4].str());
    const std::string family = FamilyOf(s.name, out.types);
    if (!out.types.count(family)) return Bad(number, s.name + " has no TYPE before it");
    if (family != current) {
      if (finished.count(family)) return Bad(number, family + "'s samples are not together");
      if (!current.empty()) finished.insert(current);
      current = family;
    }
    const std::string key = SeriesKey(s.name, s.labels);
    if (!out.values.emplace(key, s.value).second) return Bad(number, "duplicate series " + key);
    out.samples.push_back(std::move(s));
  }
  // Histograms: buckets cumulative, ending in +Inf equal to _count.
  for (const auto& [family, type] : out.types) {
    if (type != "histogram") continue;
    std::map<std::string, std::vector<std::pair<double, double>>> buckets;  // by other labels
    for (const ParsedSample& s : out.samples) {
      if (s.name != family + "_bucket") continue;
      auto labels = s.labels;
      auto le = labels.find("le");
      if (le == labels.end()) return Status::InvalidArgument(family + " bucket without le");
      double bound = 0;
      if (!ParseValue(le->second, bound)) {
        return Status::InvalidArgument(family + " bucket le=" + le->second);
      }
      labels.erase(le);
      buckets[SeriesKey("", labels)].push_back({bound, s.value});
    }
    for (const auto& [labels, list] : buckets) {
      for (std::size_t i = 1; i < list.size(); ++i) {
        if (!(list[i - 1].first < list[i].first) || list[i - 1].second > list[i].second) {
          return Status::InvalidArgument(family + labels + ": buckets not cumulative");
        }
      }
      if (list.empty() || !std::isinf(list.back().first)) {
        return Status::InvalidArgument(family + labels + ": no +Inf bucket");
      }
      auto count = out.values.find(family + "_count" + labels);
      if (count == out.values.end() || count->second != list.back().second) {
        return Status::InvalidArgument(family + labels + ": _count is not the +Inf bucket");
      }
      if (!out.values.count(family + "_sum" + labels)) {
        return Status::InvalidArgument(family + labels + ": no _sum");
      }
    }
  }
  return out;
}

}  // namespace valet::testing
