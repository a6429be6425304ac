// What a client sets at run time is recorded in the config the camera is next opened with
// (camera/feature_settings.h): each writable feature into its own [camera] key.
#include <gtest/gtest.h>

#include "camera/feature_settings.h"

namespace polar::camera {
namespace {

TEST(FeatureSettings, EachWritableFeatureGoesToItsKey) {
  CameraConfig c;
  EXPECT_TRUE(record_feature_set(c, "ExposureTime", FeatureValue(2500.5)));
  EXPECT_TRUE(record_feature_set(c, "Gain", FeatureValue(std::int64_t(12)))) << "an integer is a float's value too";
  EXPECT_TRUE(record_feature_set(c, "AcquisitionFrameRate", FeatureValue(15.0)));
  EXPECT_TRUE(record_feature_set(c, "Width", FeatureValue(std::int64_t(640))));
  EXPECT_TRUE(record_feature_set(c, "Height", FeatureValue(std::int64_t(480))));
  EXPECT_TRUE(record_feature_set(c, "OffsetX", FeatureValue(std::int64_t(3))));
  EXPECT_TRUE(record_feature_set(c, "OffsetY", FeatureValue(std::int64_t(1))));
  EXPECT_TRUE(record_feature_set(c, "PixelFormat", FeatureValue(std::string("Mono8"))));
  EXPECT_TRUE(record_feature_set(c, "ReverseX", FeatureValue(true)));
  EXPECT_TRUE(record_feature_set(c, "ReverseY", FeatureValue(true)));
  EXPECT_EQ(c.exposure_us, 2500.5);
  EXPECT_EQ(c.gain_db, 12.0);
  EXPECT_EQ(c.frame_rate, 15.0);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  EXPECT_EQ(c.offset_x, 3);
  EXPECT_EQ(c.offset_y, 1);
  EXPECT_EQ(c.pixel_format, "Mono8");
  EXPECT_EQ(c.reverse_x, true);
  EXPECT_EQ(c.reverse_y, true);
  // Every writable allow-listed feature has a key.
  for (const FeatureSpec &spec : allowed_features()) {
    if (!spec.writable || spec.type == FeatureType::Command) // a command changes no setting
      continue;
    CameraConfig fresh;
    const FeatureValue value = spec.type == FeatureType::Float       ? FeatureValue(1.0)
                               : spec.type == FeatureType::Integer   ? FeatureValue(std::int64_t(2))
                               : spec.type == FeatureType::Boolean   ? FeatureValue(true)
                                                                     : FeatureValue(std::string("Mono8"));
    EXPECT_TRUE(record_feature_set(fresh, spec.name, value)) << spec.name << " has no [camera] key";
  }
}

TEST(FeatureSettings, OtherFeaturesAndWrongTypesChangeNothing) {
  CameraConfig c;
  const CameraConfig before = c;
  EXPECT_FALSE(record_feature_set(c, "DeviceTemperature", FeatureValue(40.0)));
  EXPECT_FALSE(record_feature_set(c, "TriggerMode", FeatureValue(std::string("On"))));
  EXPECT_FALSE(record_feature_set(c, "Width", FeatureValue(std::string("wide"))));
  EXPECT_FALSE(record_feature_set(c, "Width", FeatureValue(std::int64_t(1) << 40)));
  EXPECT_FALSE(record_feature_set(c, "ReverseX", FeatureValue(std::int64_t(1))));
  EXPECT_FALSE(record_feature_set(c, "ExposureTime", FeatureValue(true)));
  EXPECT_FALSE(c.width.has_value());
  EXPECT_EQ(c.reverse_x, before.reverse_x);
  EXPECT_FALSE(c.exposure_us.has_value());
}

} // namespace
} // namespace polar::camera
