// How credential files are read: token lines with their numbers (messages
// name the line, never the token), and PEM files refused by the flag's name.
#include "common/credential_files.h"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/support/temp_dir.h"

namespace valet {
namespace {

TEST(TokenLinesTest, SkipsBlanksAndCommentsAndKeepsFileLineNumbers) {
  const auto lines = TokenLines("# operators\n\n  first-token \r\n\t# indented comment\nsecond");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].number, 3u);
  EXPECT_EQ(lines[0].text, "first-token");
  EXPECT_EQ(lines[1].number, 5u);
  EXPECT_EQ(lines[1].text, "second");
  EXPECT_TRUE(TokenLines("").empty());
  EXPECT_TRUE(TokenLines("\n \n# only a comment\n").empty());
}

TEST(TokenLinesTest, PrintableMeansNoBlankControlOrNonAscii) {
  EXPECT_TRUE(IsPrintableToken("abc-DEF_123.~!"));
  EXPECT_FALSE(IsPrintableToken("two words"));
  EXPECT_FALSE(IsPrintableToken("tab\there"));
  EXPECT_FALSE(IsPrintableToken(std::string("nul\0x", 5)));
  EXPECT_FALSE(IsPrintableToken("caf\xc3\xa9"));
}

TEST(ReadPemFileTest, NamesTheFlagWhenTheFileIsMissingOrNotPem) {
  testing::TempDir dir;
  const std::string missing = dir.File("nowhere.pem");
  auto absent = ReadPemFile("--tls-ca", missing);
  ASSERT_FALSE(absent.ok());
  EXPECT_EQ(absent.status().code(), Code::kInvalidArgument);
  EXPECT_EQ(absent.status().message(), "--tls-ca " + missing + ": cannot read the file");

  const std::string der = dir.File("cert.der");
  std::ofstream(der) << "\x30\x82\x01\x0a binary";
  auto not_pem = ReadPemFile("--tls-cert", der);
  ASSERT_FALSE(not_pem.ok());
  EXPECT_NE(not_pem.status().message().find("--tls-cert " + der + ": not a PEM file"),
            std::string::npos);

  const std::string pem = dir.File("ca.pem");
  const std::string text = "-----BEGIN CERTIFICATE-----\nMIIB\n-----END CERTIFICATE-----\n";
  std::ofstream(pem) << text;
  auto read = ReadPemFile("--tls-ca", pem);
  ASSERT_TRUE(read.ok()) << read.status().message();
  EXPECT_EQ(*read, text);
}

}  // namespace
}  // namespace valet
