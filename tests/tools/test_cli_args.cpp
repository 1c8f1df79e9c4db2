// The option parser every rolab command uses (tools/cli.h), on its own.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tools/cli.h"

namespace rolab::tools {
namespace {

const OptionSpec kSpec{{"--quiet", "--help"}, {"--out", "--seeds"}, {"--set"}};

std::string usageMessage(const std::vector<std::string>& argv) {
  try {
    Args("table", argv, kSpec);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(CliArgs, BothSpellingsRepeatsFlagsAndPositionals) {
  const Args a("table", {"s.yaml", "--out=o", "--set", "a=1", "--quiet", "--set=b=2", "--", "-x"}, kSpec);
  EXPECT_EQ(a.value("--out"), "o");
  EXPECT_EQ(a.values("--set"), (std::vector<std::string>{"a=1", "b=2"}));  // "=" after the first stays in the value
  EXPECT_TRUE(a.flag("--quiet"));
  EXPECT_FALSE(a.flag("--help"));
  EXPECT_EQ(a.positional(), (std::vector<std::string>{"s.yaml", "--", "-x"}));
  EXPECT_FALSE(a.value("--seeds").has_value());
  EXPECT_EQ(a.whole("--seeds", 20, 1), 20);
  EXPECT_TRUE(Args("table", {"-h"}, kSpec).flag("--help"));
  EXPECT_EQ(Args("table", {"--seeds", "7"}, kSpec).whole("--seeds", 20, 1), 7);
}

TEST(CliArgs, MistakesGetTheSameMessagesInEveryCommand) {
  EXPECT_EQ(usageMessage({"--seds", "3"}), "unknown option '--seds'; did you mean '--seeds'?");
  EXPECT_EQ(usageMessage({"--colour"}), "unknown option '--colour' (see rolab table --help)");
  EXPECT_EQ(usageMessage({"--out"}), "--out needs a value");
  EXPECT_EQ(usageMessage({"--quiet=1"}), "--quiet takes no value");
  EXPECT_EQ(usageMessage({"--out", "a", "--out=b"}), "--out given more than once");
  EXPECT_EQ(usageMessage({"-x"}), "(accepted)");  // a positional; the command decides
}

TEST(CliArgs, NumbersAreCheckedWholeAndNamed) {
  EXPECT_EQ(parseWhole("--jobs", "12", 1, 4096), 12);
  EXPECT_EQ(parseSeed("--seed", "18446744073709551615"), 18446744073709551615ull);
  EXPECT_DOUBLE_EQ(parsePositive("--fps", "2.5"), 2.5);
  const auto message = [](auto parse) {
    try {
      parse();
    } catch (const UsageError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(message([] { parseWhole("--seeds", "abc", 1); }), "--seeds expects a whole number >= 1, got 'abc'");
  EXPECT_EQ(message([] { parseWhole("--seeds", "3x", 1); }), "--seeds expects a whole number >= 1, got '3x'");
  EXPECT_EQ(message([] { parseWhole("--seeds", "", 1); }), "--seeds expects a whole number >= 1, got ''");
  EXPECT_EQ(message([] { parseWhole("--jobs", "5000", 1, 4096); }), "--jobs expects a whole number from 1 to 4096, got '5000'");
  EXPECT_EQ(message([] { parseSeed("--seed", "-1"); }), "--seed expects a whole number >= 0, got '-1'");
  EXPECT_EQ(message([] { parseSeed("--seed", "18446744073709551616"); }),
            "--seed expects a whole number >= 0, got '18446744073709551616'");
  EXPECT_EQ(message([] { parsePositive("--duration", "0", "seconds"); }),
            "--duration expects a positive number of seconds, got '0'");
  EXPECT_EQ(message([] { parsePositive("--fps", "inf"); }), "--fps expects a positive number, got 'inf'");
}

}  // namespace
}  // namespace rolab::tools
