// A small `valet-bench lotday` run, both policies, both scenarios: it
// completes (exit 0: every cell ran without a model error and drained —
// every pick-up asked for was handed over and the lot is empty), its table
// has a row per policy with no deadlock and nothing unserved, and the SVG
// plot is written. No figure is judged: this is a benchmark.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/process.h"

namespace valet::testing {
namespace {

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(' ');
  const auto b = s.find_last_not_of(' ');
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// The Markdown table's rows as column name → cell.
std::vector<std::map<std::string, std::string>> ParseTable(const std::string& text) {
  std::vector<std::vector<std::string>> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '|') continue;
    std::vector<std::string> cells;
    std::stringstream cut(line.substr(1));
    for (std::string cell; std::getline(cut, cell, '|');) cells.push_back(Trim(cell));
    lines.push_back(cells);
  }
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.size() < 2) return rows;
  for (std::size_t i = 2; i < lines.size(); ++i) {  // after the header and the separator
    std::map<std::string, std::string> row;
    for (std::size_t c = 0; c < lines[0].size() && c < lines[i].size(); ++c) row[lines[0][c]] = lines[i][c];
    rows.push_back(row);
  }
  return rows;
}

TEST(LotdaySmoke, BothPoliciesDrainTheDayAndTheRush) {
  const std::filesystem::path dir = std::filesystem::path(VALET_BENCH_SCRATCH) / "lotday";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto svg = dir / "lotday.svg";
  const auto out = dir / "stdout.txt";
  const auto err = dir / "stderr.txt";
  const std::string args = "lotday --lots gen-200-3bays --cars 12 --hours 3 --scenario day,rush "
                           "--policy baseline,nearest --seed 3 --svg " + svg.string() + " --dir " + dir.string();
  std::string why;
  auto child = ChildProcess::Start(
      {.binary = "/bin/sh",
       .args = {"-c", std::string("exec ") + VALET_BENCH_BIN + " " + args + " > " + out.string()},
       .log = err.string(),
       .listening_prefix = ""},
      &why);
  ASSERT_TRUE(child) << why;
  const std::optional<int> code = child->Wait(std::chrono::seconds(50));
  if (!code) child->Stop(SIGKILL, std::chrono::seconds(10));
  const std::string output = "\n--- stdout\n" + ReadAll(out) + "\n--- stderr\n" + ReadAll(err);
  ASSERT_EQ(code, 0) << output;

  const auto rows = ParseTable(ReadAll(out));
  ASSERT_EQ(rows.size(), 4u) << output;
  std::map<std::string, int> per_policy;
  for (const auto& row : rows) {
    ++per_policy[row.at("policy")];
    EXPECT_EQ(row.at("lot"), "gen-200-3bays");
    EXPECT_EQ(row.at("deadlocks"), "0") << output;
    EXPECT_EQ(row.at("unserved"), "0") << output;
    EXPECT_GT(std::stoi(row.at("pick-ups")), 0) << output;
    if (row.at("scenario") == "rush") {
      EXPECT_EQ(row.at("pick-ups"), "12") << output;
    }
  }
  EXPECT_EQ(per_policy["baseline"], 2) << output;
  EXPECT_EQ(per_policy["nearest"], 2) << output;

  const std::string plot = ReadAll(svg);
  EXPECT_EQ(plot.rfind("<?xml", 0), 0u) << plot.substr(0, 200);
  EXPECT_NE(plot.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(plot.find("</svg>"), std::string::npos);
  EXPECT_NE(plot.find("<polyline"), std::string::npos);
  EXPECT_NE(plot.find("baseline"), std::string::npos);
  EXPECT_NE(plot.find("nearest"), std::string::npos);
}

}  // namespace
}  // namespace valet::testing
