// eval::Json read back: parse() is the inverse of dump() for what rolab writes, and malformed
// text is reported with its line and column.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "eval/json.h"

namespace rolab::eval {
namespace {

TEST(JsonParse, ReadsEveryKindOfValue) {
  const Json j = Json::parse(
      R"({"n": -1.5e2, "s": "a\"b\\c\n\u00e9", "t": true, "f": false, "z": null, "a": [1, [2], {}], "o": {"k": "v"}})",
      "test");
  ASSERT_TRUE(j.isObject());
  EXPECT_DOUBLE_EQ(j.number("n"), -150.0);
  EXPECT_EQ(j.text("s"), "a\"b\\c\n\xc3\xa9");
  EXPECT_TRUE(j.find("t")->isBool());
  EXPECT_TRUE(j.find("t")->boolean());
  EXPECT_FALSE(j.find("f")->boolean());
  EXPECT_TRUE(j.find("z")->isNull());
  ASSERT_TRUE(j.find("a")->isArray());
  ASSERT_EQ(j.find("a")->items().size(), 3u);
  EXPECT_DOUBLE_EQ(j.find("a")->items()[0].number(), 1.0);
  EXPECT_TRUE(j.find("a")->items()[2].isObject());
  EXPECT_EQ(j.find("o")->text("k"), "v");
  EXPECT_EQ(j.members().size(), 7u);
  EXPECT_EQ(j.members()[0].first, "n");  // file order
  // Wrong kinds read as "nothing": NaN, an empty string, no elements.
  EXPECT_TRUE(std::isnan(j.number("s")));
  EXPECT_EQ(j.text("n"), "");
  EXPECT_TRUE(j.find("n")->items().empty());
  EXPECT_EQ(j.find("missing"), nullptr);
}

TEST(JsonParse, RoundTripsWhatDumpWrites) {
  Json j = Json::object();
  j["pi"] = 3.141592653589793;
  j["big"] = 123456789012L;
  j["name"] = "tab\there";
  j["list"] = Json::array();
  j["list"].push(true);
  j["list"].push(Json());
  j["nested"]["x"] = 0.1;
  const std::string text = j.dump();
  EXPECT_EQ(Json::parse(text, "dump").dump(), text);
  EXPECT_EQ(Json::parse(text, "dump").number("pi"), 3.141592653589793);
}

TEST(JsonParse, MalformedTextNamesWhereAndLineColumn) {
  try {
    Json::parse("{\n  \"a\": 1,\n  \"b\" 2\n}", "metrics.json");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "metrics.json:3:7: expected ':'");
  }
  for (const char* bad : {"", "[1, 2", "{\"a\": }", "\"open", "[1] x", "tru"}) {
    EXPECT_THROW(Json::parse(bad, "x"), std::runtime_error) << bad;
  }
  EXPECT_THROW(Json::parseFile("/nonexistent/rolab.json"), std::runtime_error);
}

}  // namespace
}  // namespace rolab::eval
