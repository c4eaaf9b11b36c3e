// QuoteForMessage and CheckCarId: how a caller's text is named in an error
// message, and which car ids are accepted.
#include "common/caller_text.h"

#include <gtest/gtest.h>

#include <string>

namespace valet {
namespace {

TEST(QuoteForMessage, QuotesShortTextWholeAndCutsLongTextAt64Characters) {
  EXPECT_EQ(QuoteForMessage("car-1"), "'car-1'");
  EXPECT_EQ(QuoteForMessage(std::string(64, 'a')), "'" + std::string(64, 'a') + "'");
  EXPECT_EQ(QuoteForMessage(std::string(1000, 'b')),
            "'" + std::string(64, 'b') + "...' (1000 characters)");
}

TEST(CheckCarId, AcceptsLettersDigitsDashUnderscoreDotStartingWithLetterOrDigit) {
  EXPECT_TRUE(CheckCarId("car_id", "car-1").ok());
  EXPECT_TRUE(CheckCarId("car_id", "7.a_b-c").ok());
  EXPECT_TRUE(CheckCarId("car_id", std::string(64, 'x')).ok());
}

TEST(CheckCarId, RefusesEmptyLongAndBadCharactersNamingTheField) {
  const Status empty = CheckCarId("hello.car_id", "");
  EXPECT_EQ(empty.code(), Code::kInvalidArgument);
  EXPECT_EQ(empty.message().rfind("hello.car_id is empty: ", 0), 0u) << empty.message();
  const Status dash = CheckCarId("car_id", "-car");
  EXPECT_EQ(dash.code(), Code::kInvalidArgument);
  EXPECT_NE(dash.message().find("car_id '-car' is invalid"), std::string::npos) << dash.message();
  EXPECT_EQ(CheckCarId("car_id", "car 1").code(), Code::kInvalidArgument);
  const Status huge = CheckCarId("car_id", std::string(65, 'x'));
  EXPECT_EQ(huge.code(), Code::kInvalidArgument);
  EXPECT_NE(huge.message().find("(65 characters)"), std::string::npos) << huge.message();
}

}  // namespace
}  // namespace valet
