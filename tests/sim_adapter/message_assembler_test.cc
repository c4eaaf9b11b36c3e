#include "sim_adapter/message_assembler.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "sim_adapter/protocol.h"

namespace valet::dss {
namespace {

// Every message (or error text prefixed with "ERROR: ") the assembler has ready.
std::vector<std::string> Drain(MessageAssembler& a) {
  std::vector<std::string> out;
  while (auto m = a.Next()) out.push_back(m->ok() ? **m : "ERROR: " + m->status().message());
  return out;
}

TEST(MessageAssembler, NeedsTheNewlineBeforeHandingOutALine) {
  MessageAssembler a;
  a.Feed("poses 0");
  EXPECT_FALSE(a.Next().has_value());
  EXPECT_TRUE(a.HasPartialMessage());
  a.Feed("\n");
  EXPECT_EQ(Drain(a), std::vector<std::string>{"poses 0"});
  EXPECT_FALSE(a.HasPartialMessage());
}

TEST(MessageAssembler, SplitAtEveryByteGivesTheSameMessages) {
  const std::string stream =
      "poses 2 0 1 2 3 4 5 6 7 1 2 3 4 5 6 7 8\r\n"
      "poses 2\r\n0 1 2 3 4 5 6 7\r\n\r\n1 2 3 4 5 6 7 8\r\n"
      "stats min_distance 1 contacts 0 ticks 3\n";
  const std::vector<std::string> expected = {
      "poses 2 0 1 2 3 4 5 6 7 1 2 3 4 5 6 7 8",
      "poses 2\n0 1 2 3 4 5 6 7\n1 2 3 4 5 6 7 8",
      "stats min_distance 1 contacts 0 ticks 3",
  };
  for (size_t cut = 0; cut <= stream.size(); ++cut) {
    for (size_t cut2 = cut; cut2 <= stream.size(); cut2 += 7) {
      MessageAssembler a;
      a.Feed(std::string_view(stream).substr(0, cut));
      a.Feed(std::string_view(stream).substr(cut, cut2 - cut));
      a.Feed(std::string_view(stream).substr(cut2));
      ASSERT_EQ(Drain(a), expected) << "cut at " << cut << " and " << cut2;
    }
  }
}

TEST(MessageAssembler, ByteByByte) {
  const std::string stream = "set 1\n0 1 1 0 0 0\nstats\n";
  MessageAssembler a;
  std::vector<std::string> got;
  for (char c : stream) {
    a.Feed(std::string_view(&c, 1));
    for (auto& m : Drain(a)) got.push_back(m);
  }
  EXPECT_EQ(got, (std::vector<std::string>{"set 1\n0 1 1 0 0 0", "stats"}));
  auto set = ParseSet(got[0]);
  ASSERT_TRUE(set.ok()) << set.status().ToString();
}

TEST(MessageAssembler, ATruncatedMultiLineMessageIsReportedAndTheNextOneKept) {
  MessageAssembler a;
  a.Feed("poses 3\n0 1 2 3 4 5 6 7\nposes 1 0 1 2 3 4 5 6 7\n");
  auto messages = Drain(a);
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(ParsePoses(messages[0]).status().message(),
            "poses 3: truncated, expected 3 robot lines, found 1");
  EXPECT_TRUE(ParsePoses(messages[1]).ok());
}

TEST(MessageAssembler, GarbageLinesComeOutOneByOneForTheParserToReject) {
  MessageAssembler a;
  a.Feed("hello\n\n   \n12 13\nstats\n");
  EXPECT_EQ(Drain(a), (std::vector<std::string>{"hello", "12 13", "stats"}));
}

TEST(MessageAssembler, AHeaderWithABadCountIsASingleLine) {
  MessageAssembler a;
  a.Feed("poses 99999\nposes x\nset -2\n");
  EXPECT_EQ(Drain(a), (std::vector<std::string>{"poses 99999", "poses x", "set -2"}));
}

TEST(MessageAssembler, DropsAnOverlongLineAndRecovers) {
  MessageAssembler a;
  const std::string junk(MessageAssembler::kMaxLineBytes + 10, 'x');
  a.Feed(junk.substr(0, 1000));
  a.Feed(junk.substr(1000));
  a.Feed("still junk\nposes 0\n");
  auto messages = Drain(a);
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_EQ(messages[0], "ERROR: line longer than 262144 bytes discarded");
  EXPECT_EQ(messages[1], "poses 0");
}

}  // namespace
}  // namespace valet::dss
