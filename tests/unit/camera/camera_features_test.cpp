// The allow-list of run-time camera features and the validation of requested values
// against the bounds a camera reports.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "camera/camera_features.h"

namespace polar::camera {
namespace {

const FeatureSpec &spec(std::string_view name) {
  const FeatureSpec *s = find_allowed_feature(name);
  EXPECT_NE(s, nullptr) << name;
  return *s;
}

std::string message_of(const FeatureResult<FeatureValue> &r) {
  return is_error(r) ? error_of(r).message : std::string();
}

TEST(CameraFeatures, AllowListIsTheDocumentedOne) {
  for (std::string_view name : {"ExposureTime", "Gain", "AcquisitionFrameRate", "Width", "Height", "OffsetX", "OffsetY",
                                "PixelFormat", "ReverseX", "ReverseY"}) {
    ASSERT_NE(find_allowed_feature(name), nullptr) << name;
    EXPECT_NE(allowed_feature_names().find(std::string(name)), std::string::npos) << name;
  }
  EXPECT_EQ(allowed_features().size(), 12u);
  // TriggerSoftware: a command, executed by a set of true, with nothing to read.
  EXPECT_EQ(spec("TriggerSoftware").type, FeatureType::Command);
  EXPECT_TRUE(spec("TriggerSoftware").writable);
  EXPECT_FALSE(spec("TriggerSoftware").geometry);
  EXPECT_FALSE(is_error(validate_feature_value(spec("TriggerSoftware"), {}, FeatureValue(true))));
  for (const FeatureValue &v : {FeatureValue(false), FeatureValue(std::int64_t(1)), FeatureValue(std::string("go"))}) {
    const auto r = validate_feature_value(spec("TriggerSoftware"), {}, v);
    ASSERT_TRUE(is_error(r)) << feature_value_text(v);
    EXPECT_EQ(error_of(r).code, FeatureErrorCode::InvalidValue);
    EXPECT_NE(message_of(r).find("true (executes the command)"), std::string::npos) << message_of(r);
  }
  EXPECT_NE(command_read_error(spec("TriggerSoftware")).message.find("no value to read"), std::string::npos);
  // control.proto names DeviceTemperature as an example of a get: readable, never writable.
  ASSERT_NE(find_allowed_feature("DeviceTemperature"), nullptr);
  EXPECT_FALSE(spec("DeviceTemperature").writable);
  EXPECT_EQ(spec("DeviceTemperature").type, FeatureType::Float);
  EXPECT_EQ(spec("DeviceTemperature").unit, "C");
  EXPECT_TRUE(spec("ExposureTime").writable);
  EXPECT_EQ(writable_feature_names().find("DeviceTemperature"), std::string::npos);
  EXPECT_NE(allowed_feature_names().find("DeviceTemperature"), std::string::npos);
  EXPECT_EQ(find_allowed_feature("DeviceReset"), nullptr);
  EXPECT_EQ(find_allowed_feature("exposuretime"), nullptr) << "names are case-sensitive, as in GenICam";
  // Geometry features restart the stream; the others do not.
  EXPECT_TRUE(spec("Width").geometry);
  EXPECT_TRUE(spec("PixelFormat").geometry);
  EXPECT_TRUE(spec("ReverseY").geometry);
  EXPECT_FALSE(spec("ExposureTime").geometry);
  EXPECT_FALSE(spec("AcquisitionFrameRate").geometry);
}

TEST(CameraFeatures, IntegerBoundsAndIncrement) {
  FeatureBounds b;
  b.int_min = 16;
  b.int_max = 2448;
  b.int_increment = 4;
  const FeatureSpec &width = spec("Width");
  EXPECT_FALSE(is_error(validate_feature_value(width, b, FeatureValue(std::int64_t(16)))));
  EXPECT_FALSE(is_error(validate_feature_value(width, b, FeatureValue(std::int64_t(2448)))));
  EXPECT_FALSE(is_error(validate_feature_value(width, b, FeatureValue(std::int64_t(640)))));
  for (std::int64_t bad : {std::int64_t(12), std::int64_t(2452), std::int64_t(642), std::int64_t(-4)}) {
    const auto r = validate_feature_value(width, b, FeatureValue(bad));
    ASSERT_TRUE(is_error(r)) << bad;
    EXPECT_EQ(error_of(r).code, FeatureErrorCode::InvalidValue);
    EXPECT_EQ(error_of(r).feature, "Width");
    EXPECT_NE(message_of(r).find("Width"), std::string::npos) << message_of(r);
    EXPECT_NE(message_of(r).find(std::to_string(bad)), std::string::npos) << message_of(r);
    EXPECT_NE(message_of(r).find("16..2448 in steps of 4"), std::string::npos) << message_of(r);
  }
  // An increment of zero (a camera quirk) means any integer in range.
  b.int_increment = 0;
  EXPECT_FALSE(is_error(validate_feature_value(width, b, FeatureValue(std::int64_t(17)))));
}

TEST(CameraFeatures, IntegerFeaturesRefuseOtherTypes) {
  FeatureBounds b;
  b.int_max = 100;
  for (const FeatureValue &v : {FeatureValue(10.0), FeatureValue(true), FeatureValue(std::string("10"))}) {
    const auto r = validate_feature_value(spec("OffsetX"), b, v);
    ASSERT_TRUE(is_error(r));
    EXPECT_NE(message_of(r).find("accepted: integer"), std::string::npos) << message_of(r);
  }
}

TEST(CameraFeatures, FloatRangeAcceptsIntegersAndRefusesNonFinite) {
  FeatureBounds b;
  b.float_min = 10.0;
  b.float_max = 1e6;
  const FeatureSpec &exposure = spec("ExposureTime");
  const auto ok = validate_feature_value(exposure, b, FeatureValue(std::int64_t(5000)));
  ASSERT_FALSE(is_error(ok));
  EXPECT_DOUBLE_EQ(std::get<double>(value_of(ok)), 5000.0) << "an integer becomes the feature's float";
  EXPECT_FALSE(is_error(validate_feature_value(exposure, b, FeatureValue(10.0))));
  EXPECT_FALSE(is_error(validate_feature_value(exposure, b, FeatureValue(1e6))));
  for (double bad :
       {9.99, 1e6 + 1, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    const auto r = validate_feature_value(exposure, b, FeatureValue(bad));
    ASSERT_TRUE(is_error(r)) << bad;
    EXPECT_NE(message_of(r).find("ExposureTime"), std::string::npos);
    EXPECT_NE(message_of(r).find("10..1000000 us"), std::string::npos) << message_of(r);
  }
  EXPECT_TRUE(is_error(validate_feature_value(exposure, b, FeatureValue(true))));
}

TEST(CameraFeatures, BooleansAndEnumerations) {
  FeatureBounds b;
  EXPECT_FALSE(is_error(validate_feature_value(spec("ReverseX"), b, FeatureValue(true))));
  const auto wrong = validate_feature_value(spec("ReverseX"), b, FeatureValue(std::int64_t(1)));
  ASSERT_TRUE(is_error(wrong));
  EXPECT_NE(message_of(wrong).find("boolean"), std::string::npos) << message_of(wrong);

  b.entries = {"Mono8", "Mono12p", "PolarizeMono12p"};
  EXPECT_FALSE(is_error(validate_feature_value(spec("PixelFormat"), b, FeatureValue(std::string("Mono12p")))));
  const auto r = validate_feature_value(spec("PixelFormat"), b, FeatureValue(std::string("BayerRG8")));
  ASSERT_TRUE(is_error(r));
  EXPECT_NE(message_of(r).find("\"BayerRG8\""), std::string::npos) << message_of(r);
  EXPECT_NE(message_of(r).find("Mono8, Mono12p, PolarizeMono12p"), std::string::npos) << message_of(r);
  b.entries.clear();
  EXPECT_NE(message_of(validate_feature_value(spec("PixelFormat"), b, FeatureValue(std::string("Mono8"))))
                .find("none available"),
            std::string::npos);
}

TEST(CameraFeatures, ValueText) {
  EXPECT_EQ(feature_value_text(FeatureValue(std::int64_t(-3))), "-3");
  EXPECT_EQ(feature_value_text(FeatureValue(1500.5)), "1500.5");
  EXPECT_EQ(feature_value_text(FeatureValue(false)), "false");
  EXPECT_EQ(feature_value_text(FeatureValue(std::string("Mono8"))), "\"Mono8\"");
}

} // namespace
} // namespace polar::camera
