#include "server/lot/graph_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/server/lot/seed_lot.h"
#include "tests/support/temp_dir.h"

namespace valet {
namespace {

using ::testing::HasSubstr;

// Lines: 1 count, 2-4 coordinates, 5-7 adjacency.
constexpr std::string_view kPath3 =
    "3\n"
    "10;10\n"
    "20;10\n"
    "30;10\n"
    "1;2;\n"
    "2;1;3;\n"
    "3;2;\n";

std::string ErrorOf(std::string_view text, bool allow_one_way = false) {
  Result<GraphFile> graph = ParseGraph(text, "t.graph", allow_one_way);
  EXPECT_FALSE(graph.ok()) << "parsed although it should not";
  EXPECT_EQ(graph.status().code(), Code::kInvalidArgument);
  return graph.status().message();
}

std::string Replace(std::string text, std::string_view from, std::string_view to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(ParseGraph, LoadsSeed16AsWritten) {
  Result<GraphFile> graph = ParseGraph(lot_testing::Seed16GraphText(), "seed-16.graph", false);
  ASSERT_TRUE(graph.ok()) << graph.status().ToString();
  EXPECT_EQ(graph->first_id, 1);
  ASSERT_EQ(graph->vertices.size(), 16u);
  for (std::size_t i = 0; i < 16; ++i) EXPECT_EQ(graph->vertices[i].id, static_cast<VertexId>(i + 1));
  EXPECT_EQ(graph->vertices[0].position.x, 20);
  EXPECT_EQ(graph->vertices[0].position.y, 20);
  EXPECT_EQ(graph->vertices[15].position.x, 80);
  EXPECT_EQ(graph->vertices[15].position.y, 80);
  EXPECT_EQ(graph->vertices[5].neighbours, (std::vector<VertexId>{7, 5, 10, 2, 1}));
  EXPECT_EQ(graph->vertices[9].neighbours, (std::vector<VertexId>{9, 13, 14, 11, 6, 7}));
  EXPECT_EQ(graph->vertices[10].neighbours, (std::vector<VertexId>{10, 15, 16, 12}));  // no trailing ';'
}

TEST(ParseGraph, ToleratesCrlfBlankLinesAndSpaces) {
  std::string sloppy = "\r\n";
  for (char c : lot_testing::Seed16GraphText()) {
    if (c == '\n') {
      sloppy += " \r\n\r\n";
    } else if (c == ';') {
      sloppy += " ;\t";
    } else {
      sloppy += c;
    }
  }
  Result<GraphFile> clean = ParseGraph(lot_testing::Seed16GraphText(), "seed-16.graph", false);
  Result<GraphFile> parsed = ParseGraph(sloppy, "sloppy.graph", false);
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  ASSERT_EQ(parsed->vertices.size(), clean->vertices.size());
  for (std::size_t i = 0; i < clean->vertices.size(); ++i) {
    EXPECT_EQ(parsed->vertices[i].neighbours, clean->vertices[i].neighbours);
    EXPECT_EQ(parsed->vertices[i].position.x, clean->vertices[i].position.x);
    EXPECT_EQ(parsed->vertices[i].position.y, clean->vertices[i].position.y);
  }
}

TEST(ParseGraph, AcceptsZeroBasedIdsInAnyOrderAndFractionalCoordinates) {
  Result<GraphFile> graph = ParseGraph("2\n0.5;99.25\n3;4\n1;0\n0;1\n", "z.graph", false);
  ASSERT_TRUE(graph.ok()) << graph.status().ToString();
  EXPECT_EQ(graph->first_id, 0);
  EXPECT_EQ(graph->vertices[0].id, 0);
  EXPECT_EQ(graph->vertices[0].position.x, 0.5);
  EXPECT_EQ(graph->vertices[0].position.y, 99.25);
  EXPECT_EQ(graph->vertices[1].neighbours, std::vector<VertexId>{0});
}

TEST(ParseGraph, AcceptsOneSidedAdjacencyWhenOneWayLanesAllowed) {
  Result<GraphFile> graph = ParseGraph(Replace(std::string(kPath3), "3;2;", "3;"), "t.graph", true);
  ASSERT_TRUE(graph.ok()) << graph.status().ToString();
  EXPECT_TRUE(graph->vertices[2].neighbours.empty());
}

TEST(ParseGraph, RejectsEmptyFile) {
  EXPECT_EQ(ErrorOf(""), "t.graph:1: expected a vertex count, found end of file");
  EXPECT_EQ(ErrorOf("\n \r\n"), "t.graph:3: expected a vertex count, found end of file");
}

TEST(ParseGraph, RejectsCountThatIsNotAPositiveInteger) {
  EXPECT_EQ(ErrorOf("abc\n"), "t.graph:1: expected a positive vertex count, found 'abc'");
  EXPECT_EQ(ErrorOf("\n0\n"), "t.graph:2: expected a positive vertex count, found '0'");
  EXPECT_EQ(ErrorOf("-3\n"), "t.graph:1: expected a positive vertex count, found '-3'");
  EXPECT_EQ(ErrorOf("2.5\n"), "t.graph:1: expected a positive vertex count, found '2.5'");
}

TEST(ParseGraph, RejectsFileEndingInsideCoordinates) {
  EXPECT_EQ(ErrorOf("3\n10;10\n20;10\n"),
            "t.graph:4: expected 3 coordinate lines (the count on line 1), found end of file after 2");
}

TEST(ParseGraph, RejectsFewerCoordinateLinesThanCount) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "30;10\n", "")),
            "t.graph:4: expected coordinate line 3 of 3, found what looks like the adjacency line of "
            "vertex 1: '1;2;' (a coordinate line is missing, or the count on line 1 is too big)");
}

TEST(ParseGraph, RejectsMoreCoordinateLinesThanCount) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "30;10\n", "30;10\n40;10\n")),
            "t.graph:5: expected 3 coordinate lines (the count on line 1), found one more: '40;10'");
}

TEST(ParseGraph, RejectsMoreAdjacencyLinesThanCount) {
  EXPECT_EQ(ErrorOf(std::string(kPath3) + "1;3;\n"),
            "t.graph:8: expected end of file after 3 coordinate and 3 adjacency lines (the count on "
            "line 1), found '1;3;'");
}

TEST(ParseGraph, RejectsFileWithoutAdjacencyLines) {
  EXPECT_EQ(ErrorOf("3\n10;10\n20;10\n30;10\n\n"),
            "t.graph:6: expected 3 adjacency lines after the coordinates, found end of file");
}

TEST(ParseGraph, RejectsMissingAdjacencyLineForAVertex) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "2;1;3;\n", "")),
            "t.graph:7: expected an adjacency line for vertex 2, found end of file after 2 adjacency lines");
}

TEST(ParseGraph, RejectsCoordinateLineWithWrongFieldCount) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "20;10", "20;10;5")),
            "t.graph:3: expected coordinate line 2 of 3 as X;Y, found '20;10;5'");
}

TEST(ParseGraph, RejectsBadNumber) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "20;10", "2O;10")),
            "t.graph:3: expected a number for X, found '2O'");
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "20;10", "20;nan")),
            "t.graph:3: expected a number for Y, found 'nan'");
}

TEST(ParseGraph, RejectsCoordinatesOutsideArena) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "20;10", "100.5;10")),
            "t.graph:3: expected X in 0..100 (the arena), found 100.5");
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "20;10", "20;-1")),
            "t.graph:3: expected Y in 0..100 (the arena), found -1");
}

TEST(ParseGraph, RejectsAdjacencyLineWithoutLeadingId) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "2;1;3;", "x;1;3;")),
            "t.graph:6: expected an adjacency line starting with a vertex id, found 'x;1;3;'");
}

TEST(ParseGraph, RejectsIdsNotStartingAtZeroOrOne) {
  EXPECT_EQ(ErrorOf("2\n1;1\n2;2\n5;6\n6;5\n"),
            "t.graph:4: expected vertex ids starting at 0 or 1, found smallest id 5");
}

TEST(ParseGraph, RejectsAdjacencyLineForUnknownVertex) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "3;2;", "4;2;")),
            "t.graph:7: expected a vertex id in 1..3, found 4");
}

TEST(ParseGraph, RejectsUnknownNeighbourId) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "1;2;", "1;2;9;")),
            "t.graph:5: expected a neighbour id in 1..3, found 9");
}

TEST(ParseGraph, RejectsNeighbourThatIsNotAnId) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "1;2;", "1;two;")),
            "t.graph:5: expected a neighbour id, found 'two'");
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "2;1;3;", "2;1;;3;")),
            "t.graph:6: expected a neighbour id, found an empty field");
}

TEST(ParseGraph, RejectsSelfLoop) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "2;1;3;", "2;1;2;3;")),
            "t.graph:6: expected neighbours of vertex 2 other than itself, found 2 (a self-loop)");
}

TEST(ParseGraph, RejectsDuplicateNeighbour) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "2;1;3;", "2;1;3;1")),
            "t.graph:6: expected each neighbour of vertex 2 once, found 1 twice");
}

TEST(ParseGraph, RejectsDuplicateAdjacencyLine) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "3;2;", "2;1;3;")),
            "t.graph:7: expected one adjacency line per vertex, found a second line for vertex 2 (the "
            "first is line 6)");
}

TEST(ParseGraph, RejectsOneSidedAdjacencyUnlessOneWayLanes) {
  EXPECT_EQ(ErrorOf(Replace(std::string(kPath3), "3;2;", "3;")),
            "t.graph:6: expected vertex 3 to list 2 back (lanes are two-way unless the lot sets "
            "one_way_lanes), found no 2 on line 7");
}

TEST(LoadGraphFile, NamesTheFileInErrors) {
  testing::TempDir dir;
  const auto path = dir.Write("broken.graph", "2\n1;1\n");
  Result<GraphFile> graph = LoadGraphFile(path, false);
  ASSERT_FALSE(graph.ok());
  EXPECT_EQ(graph.status().message(),
            path.string() + ":3: expected 2 coordinate lines (the count on line 1), found end of file after 1");
}

TEST(LoadGraphFile, MissingFileIsNotFound) {
  testing::TempDir dir;
  Result<GraphFile> graph = LoadGraphFile(dir.path() / "absent.graph", false);
  ASSERT_FALSE(graph.ok());
  EXPECT_EQ(graph.status().code(), Code::kNotFound);
  EXPECT_THAT(graph.status().message(), HasSubstr("absent.graph"));
}

}  // namespace
}  // namespace valet
