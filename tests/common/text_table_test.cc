#include "common/text_table.h"

#include <gtest/gtest.h>

#include <sstream>

#include "common/xml_escape.h"

namespace valet {
namespace {

TextTable Sample() {
  TextTable t({"lot", "ops/s", "note"});
  t.Add({"seed-16", "1234", "x"});
  t.Add({"gen-200", "-5.5"});  // a short row: its missing cells print empty
  return t;
}

// What `print` writes for Sample().
std::string Printed(void (TextTable::*print)(std::ostream&) const) {
  std::ostringstream out;
  (Sample().*print)(out);
  return out.str();
}

TEST(TextTable, MarkdownPadsToTheWidestCellAndRightAlignsNumbers) {
  EXPECT_EQ(Printed(&TextTable::PrintMarkdown),
            "| lot     | ops/s | note |\n"
            "|---------|-------|------|\n"
            "| seed-16 |  1234 | x    |\n"
            "| gen-200 |  -5.5 |      |\n");
}

TEST(TextTable, AlignedPutsTwoSpacesBetweenColumnsAndNoTrailingBlanks) {
  EXPECT_EQ(Printed(&TextTable::PrintAligned),
            "lot      ops/s  note\n"
            "seed-16  1234   x\n"
            "gen-200  -5.5\n");
}

TEST(TextTable, AnAlignedCellLongerThanItsWidthPushesTheRestRight) {
  EXPECT_EQ(AlignedLine({"abcdef", "b", "c"}, {3, 1, 0}), "abcdef  b  c");
  EXPECT_EQ(AlignedLine({"a", ""}, {3, 5}), "a");
  EXPECT_EQ(AlignedLine({}, {}), "");
}

TEST(Csv, QuotesOnlyWhatNeedsItAndDoublesQuotes) {
  EXPECT_EQ(CsvField("plain"), "plain");
  EXPECT_EQ(CsvField("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvField("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(CsvLine({"a", "b,c", ""}), "a,\"b,c\",\n");
}

TEST(XmlEscape, EscapesTheFiveCharactersAndNothingElse) {
  EXPECT_EQ(XmlEscape("a<b>&\"c\"'d' · é"), "a&lt;b&gt;&amp;&quot;c&quot;&apos;d&apos; · é");
  EXPECT_EQ(XmlEscape(""), "");
}

}  // namespace
}  // namespace valet
