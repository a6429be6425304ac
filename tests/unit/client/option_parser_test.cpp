// polarctl's option parser (client/option_parser.h): flags, values, aliases, positional
// arguments, defaults, numbers, and the usage errors that name the flag.
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "option_parser.h"

namespace polarctl {
namespace {

class OptionParserTest : public ::testing::Test {
protected:
  OptionParserTest() : p("polarctl thing [--json] -o DIR NAME...", "Does a thing.") {
    p.add_value("output-dir", "DIR", "where the files go");
    p.add_alias("-o", "output-dir");
    p.add_value("timeout", "MS", "how long to wait", "5000");
    p.add_value("interval", "S", "seconds between lines", "1");
    p.add_flag("json", "print JSON");
  }
  OptionParser::Outcome parse(std::vector<std::string_view> args) { return p.parse(Args(args)); }

  OptionParser p;
};

TEST_F(OptionParserTest, ValuesFlagsAndPositionalsInAnyOrder) {
  ASSERT_EQ(parse({"a", "--output-dir", "/tmp/x", "b", "--json", "c"}), OptionParser::Outcome::Ok);
  EXPECT_EQ(p.value("output-dir"), "/tmp/x");
  EXPECT_TRUE(p.has("json"));
  EXPECT_EQ(p.positional(), (std::vector<std::string>{"a", "b", "c"}));
}

TEST_F(OptionParserTest, InlineValuesAndAliases) {
  ASSERT_EQ(parse({"--timeout=250", "-o", "out"}), OptionParser::Outcome::Ok);
  EXPECT_EQ(p.value("timeout"), "250");
  EXPECT_EQ(p.value("output-dir"), "out");
  EXPECT_TRUE(p.has("output-dir")) << "an alias sets the long flag";
  OptionParser q("u", "d");
  q.add_value("name", "N", "h");
  ASSERT_EQ(q.parse(Args(std::vector<std::string_view>{"--name="})), OptionParser::Outcome::Ok);
  EXPECT_EQ(q.value("name"), "") << "an empty inline value is a value";
}

TEST_F(OptionParserTest, TheLastOfARepeatedFlagWins) {
  ASSERT_EQ(parse({"--timeout", "1", "--timeout=2"}), OptionParser::Outcome::Ok);
  EXPECT_EQ(p.value("timeout"), "2");
}

TEST_F(OptionParserTest, EveryValueOfARepeatedFlagInOrder) {
  ASSERT_EQ(parse({"-o", "a", "--output-dir=b", "--json", "--output-dir", "c"}), OptionParser::Outcome::Ok);
  EXPECT_EQ(p.values("output-dir"), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(p.value("output-dir"), "c");
  EXPECT_TRUE(p.values("timeout").empty()) << "a fallback is not a value given";
  EXPECT_TRUE(p.values("json").empty()) << "flags have no values";
}

TEST_F(OptionParserTest, DefaultsAreValuesButNotPresence) {
  ASSERT_EQ(parse({}), OptionParser::Outcome::Ok);
  EXPECT_FALSE(p.has("timeout"));
  EXPECT_EQ(p.value("timeout"), "5000");
  EXPECT_FALSE(p.has("output-dir"));
  EXPECT_EQ(p.value("output-dir"), std::nullopt);
  EXPECT_EQ(p.value("not-declared"), std::nullopt);
  EXPECT_FALSE(p.has("json"));
}

TEST_F(OptionParserTest, DashesAloneArePositional) {
  ASSERT_EQ(parse({"-", "--", "-x"}), OptionParser::Outcome::Ok);
  EXPECT_EQ(p.positional(), (std::vector<std::string>{"-", "--", "-x"}));
}

TEST_F(OptionParserTest, UsageErrorsNameTheFlag) {
  EXPECT_EQ(parse({"--bogus"}), OptionParser::Outcome::UsageError);
  EXPECT_EQ(p.error(), "unknown option --bogus");

  OptionParser q("u", "d");
  q.add_flag("json", "h");
  EXPECT_EQ(q.parse(Args(std::vector<std::string_view>{"--json=yes"})), OptionParser::Outcome::UsageError);
  EXPECT_EQ(q.error(), "option --json takes no value");

  OptionParser r("u", "d");
  r.add_value("output-dir", "DIR", "h");
  EXPECT_EQ(r.parse(Args(std::vector<std::string_view>{"--output-dir"})), OptionParser::Outcome::UsageError);
  EXPECT_EQ(r.error(), "option --output-dir needs a value (DIR)");
}

TEST_F(OptionParserTest, HelpStopsTheParseWhereItStands) {
  EXPECT_EQ(parse({"x", "-h"}), OptionParser::Outcome::Help);
  OptionParser q("u", "d");
  EXPECT_EQ(q.parse(Args(std::vector<std::string_view>{"--help", "--bogus"})), OptionParser::Outcome::Help)
      << "what follows --help is not read";
  OptionParser r("u", "d");
  EXPECT_EQ(r.parse(Args(std::vector<std::string_view>{"--bogus", "--help"})), OptionParser::Outcome::UsageError)
      << "what comes before it is";
}

TEST_F(OptionParserTest, HelpListsEveryFlagWithAliasAndDefault) {
  const std::string help = p.help();
  EXPECT_EQ(help.rfind("usage: polarctl thing [--json] -o DIR NAME...\n\nDoes a thing.\n\noptions:\n", 0), 0u) << help;
  EXPECT_NE(help.find("  -o, --output-dir DIR      where the files go\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --timeout MS              how long to wait (default: 5000)\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --json                    print JSON\n"), std::string::npos) << help;
  EXPECT_NE(help.find("  --help                    show this help\n"), std::string::npos) << help;
}

TEST_F(OptionParserTest, LongFlagNamesPushTheHelpToTheNextLine) {
  OptionParser q("u", "d");
  q.add_value("a-very-long-option-name", "VALUE", "explained");
  EXPECT_NE(q.help().find("  --a-very-long-option-name VALUE\n" + std::string(28, ' ') + "explained\n"),
            std::string::npos)
      << q.help();
}

TEST_F(OptionParserTest, IntegersWithinTheirRange) {
  ASSERT_EQ(parse({"--timeout", "600000"}), OptionParser::Outcome::Ok);
  std::string error;
  EXPECT_EQ(p.integer("timeout", 1, 600000, error), 600000);
  EXPECT_TRUE(error.empty());
  EXPECT_FALSE(p.integer("timeout", 1, 599999, error));
  EXPECT_EQ(error, "--timeout '600000' is not an integer in [1, 599999]");
  EXPECT_FALSE(p.integer("output-dir", 0, 1, error)) << "no value, no default: nullopt";
}

TEST_F(OptionParserTest, IntegerErrors) {
  for (const char *bad : {"", "12ms", "1.0", "0x10", "99999999999999999999"}) {
    OptionParser q("u", "d");
    q.add_value("count", "N", "h");
    const std::string arg = std::string("--count=") + bad;
    ASSERT_EQ(q.parse(Args(std::vector<std::string_view>{arg})), OptionParser::Outcome::Ok);
    std::string error;
    EXPECT_FALSE(q.integer("count", 0, 1000, error)) << bad;
    EXPECT_EQ(error, "--count '" + std::string(bad) + "' is not an integer in [0, 1000]");
  }
  ASSERT_EQ(parse({}), OptionParser::Outcome::Ok);
  std::string error;
  EXPECT_EQ(p.integer("timeout", 1, 10000, error), 5000) << "the default is converted too";
}

TEST_F(OptionParserTest, RealNumbers) {
  std::string error;
  ASSERT_EQ(parse({"--interval", "0.25"}), OptionParser::Outcome::Ok);
  EXPECT_DOUBLE_EQ(*p.real("interval", 0.1, 3600.0, error), 0.25);
  EXPECT_FALSE(p.real("interval", 0.5, 3600.0, error));
  EXPECT_EQ(error, "--interval '0.25' is not a number in [0.5, 3600]");
  for (const char *bad : {"nan", "inf", "1s", ""}) {
    OptionParser q("u", "d");
    q.add_value("interval", "S", "h");
    const std::string arg = std::string("--interval=") + bad;
    ASSERT_EQ(q.parse(Args(std::vector<std::string_view>{arg})), OptionParser::Outcome::Ok);
    EXPECT_FALSE(q.real("interval", 0.0, 10.0, error)) << bad;
  }
}

} // namespace
} // namespace polarctl
