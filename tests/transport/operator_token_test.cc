// valetctl's side of the operator token: the file's one token, the file's
// mode, and --token-file over $VALET_OPERATOR_TOKEN.
#include "transport/operator_token.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include "tests/support/temp_dir.h"

namespace valet::transport {
namespace {

TEST(OperatorToken, TheOneTokenOfTheFile) {
  auto token = ParseOperatorToken("# valetctl token\n\n  s3cret-token-value \r\n", "f");
  ASSERT_TRUE(token.ok()) << token.status().ToString();
  EXPECT_EQ(*token, "s3cret-token-value");
  EXPECT_FALSE(ParseOperatorToken("# only a comment\n", "f").ok());
  const auto two = ParseOperatorToken("first-token\nsecond-token\n", "f");
  EXPECT_FALSE(two.ok());
  EXPECT_NE(two.status().message().find("f:2"), std::string::npos) << two.status().message();
  const auto spaced = ParseOperatorToken("not one word\n", "f");
  EXPECT_FALSE(spaced.ok());
  EXPECT_EQ(spaced.status().message().find("not one word"), std::string::npos);
}

TEST(OperatorToken, FileMustBePrivate) {
  testing::TempDir dir;
  const std::string path = dir.Write("token", "s3cret-token-value\n").string();
  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  const auto shared = ReadOperatorToken(path);
  ASSERT_FALSE(shared.ok());
  EXPECT_NE(shared.status().message().find("chmod 600 " + path), std::string::npos)
      << shared.status().message();
  ASSERT_EQ(chmod(path.c_str(), 0600), 0);
  const auto mine = ReadOperatorToken(path);
  ASSERT_TRUE(mine.ok()) << mine.status().ToString();
  EXPECT_EQ(*mine, "s3cret-token-value");
  const auto missing = ReadOperatorToken(dir.File("absent"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("--token-file " + dir.File("absent")),
            std::string::npos);
}

TEST(OperatorToken, FileWinsOverTheVariable) {
  testing::TempDir dir;
  const std::string path = dir.Write("token", "from-the-file\n").string();
  ASSERT_EQ(chmod(path.c_str(), 0600), 0);
  auto both = ChooseOperatorToken(path, "from-the-variable");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->value_or(""), "from-the-file");
  auto env = ChooseOperatorToken("", "from-the-variable");
  ASSERT_TRUE(env.ok());
  EXPECT_EQ(env->value_or(""), "from-the-variable");
  auto none = ChooseOperatorToken("", nullptr);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  auto blank = ChooseOperatorToken("", "  ");
  ASSERT_TRUE(blank.ok());
  EXPECT_FALSE(blank->has_value());
  EXPECT_FALSE(ChooseOperatorToken("", "two words").ok());
}

}  // namespace
}  // namespace valet::transport
