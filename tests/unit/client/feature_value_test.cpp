// polarctl's feature values (client/feature_value.h): command-line text to the wire's
// FeatureValue under each --type, and back to text, on fixed inputs and edge cases.
#include <cstdint>

#include <gtest/gtest.h>

#include "feature_value.h"

namespace polarctl {
namespace {

using polar::v1::FeatureValue;

FeatureValue parse(std::string_view text, ValueType type = ValueType::Auto) {
  std::string error;
  auto v = parse_feature_value(text, type, error);
  EXPECT_TRUE(v) << text << ": " << error;
  EXPECT_TRUE(error.empty()) << error;
  return v.value_or(FeatureValue{});
}

std::string parse_error(std::string_view text, ValueType type) {
  std::string error;
  EXPECT_FALSE(parse_feature_value(text, type, error)) << text;
  return error;
}

TEST(FeatureValue, TypeNames) {
  EXPECT_EQ(parse_value_type("auto"), ValueType::Auto);
  EXPECT_EQ(parse_value_type("int"), ValueType::Int);
  EXPECT_EQ(parse_value_type("float"), ValueType::Float);
  EXPECT_EQ(parse_value_type("bool"), ValueType::Bool);
  EXPECT_EQ(parse_value_type("string"), ValueType::String);
  EXPECT_FALSE(parse_value_type("Int"));
  EXPECT_FALSE(parse_value_type(""));
  EXPECT_FALSE(parse_value_type("double"));
}

TEST(FeatureValue, AutoTypesByShape) {
  EXPECT_EQ(parse("true").bool_value(), true);
  EXPECT_EQ(parse("false").value_case(), FeatureValue::kBoolValue);
  EXPECT_EQ(parse("5000").int_value(), 5000);
  EXPECT_EQ(parse("-12").int_value(), -12);
  EXPECT_EQ(parse("0").value_case(), FeatureValue::kIntValue) << "0 is a number, not false, without --type bool";
  EXPECT_DOUBLE_EQ(parse("1.5").float_value(), 1.5);
  EXPECT_DOUBLE_EQ(parse("1e3").float_value(), 1000.0);
  EXPECT_EQ(parse("Mono12p").string_value(), "Mono12p");
  EXPECT_EQ(parse("True").string_value(), "True") << "only lower-case true/false are booleans in auto";
  EXPECT_EQ(parse("12abc").string_value(), "12abc");
  EXPECT_EQ(parse("nan").string_value(), "nan") << "not a finite number";
  EXPECT_EQ(parse("inf").string_value(), "inf");
  EXPECT_EQ(parse("").string_value(), "");
  // Beyond int64: a float, not a wrapped integer.
  const FeatureValue big = parse("9223372036854775808");
  ASSERT_EQ(big.value_case(), FeatureValue::kFloatValue);
  EXPECT_DOUBLE_EQ(big.float_value(), 9223372036854775808.0);
  EXPECT_EQ(parse("9223372036854775807").int_value(), INT64_MAX);
}

TEST(FeatureValue, ExplicitTypes) {
  EXPECT_EQ(parse("42", ValueType::Int).int_value(), 42);
  EXPECT_DOUBLE_EQ(parse("42", ValueType::Float).float_value(), 42.0);
  EXPECT_EQ(parse("42", ValueType::String).string_value(), "42");
  EXPECT_EQ(parse("true", ValueType::String).string_value(), "true");
  EXPECT_EQ(parse("1", ValueType::Bool).bool_value(), true);
  EXPECT_EQ(parse("0", ValueType::Bool).bool_value(), false);
  EXPECT_EQ(parse("True", ValueType::Bool).bool_value(), true);
  EXPECT_EQ(parse("False", ValueType::Bool).bool_value(), false);
}

TEST(FeatureValue, ExplicitTypesThatDoNotFitSayWhatIsAccepted) {
  EXPECT_EQ(parse_error("1.5", ValueType::Int), "VALUE '1.5' is not a 64-bit decimal integer (--type int)");
  EXPECT_EQ(parse_error("", ValueType::Int), "VALUE '' is not a 64-bit decimal integer (--type int)");
  EXPECT_EQ(parse_error("9223372036854775808", ValueType::Int),
            "VALUE '9223372036854775808' is not a 64-bit decimal integer (--type int)");
  EXPECT_EQ(parse_error("inf", ValueType::Float), "VALUE 'inf' is not a finite number (--type float)");
  EXPECT_EQ(parse_error("1.5x", ValueType::Float), "VALUE '1.5x' is not a finite number (--type float)");
  EXPECT_EQ(parse_error("yes", ValueType::Bool), "VALUE 'yes' is not a boolean: true, false, 1 or 0 (--type bool)");
}

TEST(FeatureValue, ValuesAsText) {
  FeatureValue v;
  EXPECT_EQ(feature_value_text(v), "(none)");
  v.set_int_value(-5000);
  EXPECT_EQ(feature_value_text(v), "-5000");
  v.set_float_value(1.5);
  EXPECT_EQ(feature_value_text(v), "1.5");
  v.set_float_value(0.1);
  EXPECT_EQ(feature_value_text(v), "0.1") << "10 significant digits, no binary noise";
  v.set_float_value(1e-12);
  EXPECT_EQ(feature_value_text(v), "1e-12");
  v.set_float_value(30000.0);
  EXPECT_EQ(feature_value_text(v), "30000");
  v.set_bool_value(false);
  EXPECT_EQ(feature_value_text(v), "false");
  v.set_string_value("Mono12p");
  EXPECT_EQ(feature_value_text(v), "Mono12p");
}

TEST(FeatureValue, FeatureLines) {
  polar::v1::Feature f;
  f.set_name("ExposureTime");
  f.mutable_value()->set_float_value(5000);
  f.set_unit("us");
  f.set_writable(true);
  f.set_min(19);
  f.set_max(30000);
  f.set_increment(1);
  EXPECT_EQ(feature_line(f), "ExposureTime = 5000 us  (writable, 19..30000 step 1)");

  polar::v1::Feature e;
  e.set_name("PixelFormat");
  e.mutable_value()->set_string_value("Mono12p");
  e.add_enum_entries("Mono8");
  e.add_enum_entries("Mono12p");
  EXPECT_EQ(feature_line(e), "PixelFormat = Mono12p  (read-only, entries: Mono8 Mono12p)");

  polar::v1::Feature half;
  half.set_name("Gain");
  half.mutable_value()->set_float_value(0.5);
  half.set_writable(true);
  half.set_max(24);
  EXPECT_EQ(feature_line(half), "Gain = 0.5  (writable, ..24)") << "a missing bound stays empty";
}

} // namespace
} // namespace polarctl
