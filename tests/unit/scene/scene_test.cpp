// Synthetic scenes (scene/): determinism, region-of-interest consistency, value ranges,
// the mosaic formula in every phase, noise statistics, and the physics each scene claims.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "core/mosaic_phase.h"
#include "scene/fast_math.h"
#include "scene/fresnel.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace polar::scene {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Small sensors keep the tests fast (also under the sanitizers); the layout scales with
// the sensor, so they show the same structures as a full one.
constexpr int kTestW = 320;
constexpr int kTestH = 256;

std::unique_ptr<Scene> make(const std::string &name, std::uint64_t seed = 1, int w = kTestW, int h = kTestH) {
  auto scene = make_scene({.name = name, .seed = seed, .sensor_width = w, .sensor_height = h});
  EXPECT_TRUE(scene.ok()) << scene.message();
  return scene.ok() ? std::move(scene).value() : nullptr;
}

bool same_pixels(const ImageF &a, const ImageF &b) {
  return a.width() == b.width() && a.height() == b.height() &&
         std::memcmp(a.data(), b.data(), a.bytes()) == 0;
}

double max_abs_diff(const ImageF &a, const ImageF &b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(m, double(std::fabs(a.data()[i] - b.data()[i])));
  return m;
}

// Sensor layout written out independently of MosaicPhase: row 0 = 90 45, row 1 = 135 0.
double sensor_filter_radians(int sx, int sy) {
  static const double deg[2][2] = {{90.0, 45.0}, {135.0, 0.0}};
  return deg[sy & 1][sx & 1] * kPi / 180.0;
}

double expected_intensity(const Truth &t, int x, int y, double theta, double scale = 1.0) {
  const double s0 = t.s0.at(x, y), a = t.aolp.at(x, y), d = t.dolp.at(x, y);
  return std::clamp(scale * 0.5 * s0 * (1.0 + d * std::cos(2.0 * (a - theta))), 0.0, 1.0);
}

// AoLP difference as axes (modulo pi), in [0, pi/2].
double axis_difference(double a, double b) {
  double d = std::fmod(std::fabs(a - b), kPi);
  return std::min(d, kPi - d);
}

class EveryScene : public ::testing::TestWithParam<std::string> {};

TEST(SceneCatalog, ListsTheBuiltInScenes) {
  const auto names = scene_names();
  ASSERT_GE(names.size(), 3u);
  for (const char *expected : {"spheres", "ramp", "texture"})
    EXPECT_NE(std::find(names.begin(), names.end(), std::string_view(expected)), names.end()) << expected;
  for (std::string_view n : names)
    EXPECT_NE(describe_scenes().find(std::string(n) + ": "), std::string::npos) << n;
}

TEST(SceneCatalog, UnknownNameIsAnErrorListingTheKnownNames) {
  auto scene = make_scene({.name = "teapot"});
  ASSERT_FALSE(scene.ok());
  EXPECT_NE(scene.message().find("teapot"), std::string::npos) << scene.message();
  for (std::string_view n : scene_names())
    EXPECT_NE(scene.message().find(std::string(n)), std::string::npos) << scene.message();
}

TEST(SceneCatalog, BadSensorSizeNamesTheField) {
  auto narrow = make_scene({.name = "ramp", .sensor_width = 1});
  ASSERT_FALSE(narrow.ok());
  EXPECT_NE(narrow.message().find("sensor_width=1"), std::string::npos) << narrow.message();
  auto tall = make_scene({.name = "ramp", .sensor_height = kMaxSensorSide + 1});
  ASSERT_FALSE(tall.ok());
  EXPECT_NE(tall.message().find("sensor_height"), std::string::npos) << tall.message();
}

TEST(SensorRegionTest, ValidationNamesTheFieldAndRange) {
  SensorRegion r{.offset_x = 10, .offset_y = 0, .width = 2448, .height = 100};
  Status st = r.validate(kSensorWidth, kSensorHeight);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("offset_x=10"), std::string::npos) << st.message();
  EXPECT_NE(st.message().find("[0, 0]"), std::string::npos) << st.message();
  r = SensorRegion{.offset_x = 0, .offset_y = 0, .width = 0, .height = 100};
  st = r.validate(kSensorWidth, kSensorHeight);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("width=0"), std::string::npos) << st.message();
  EXPECT_TRUE(SensorRegion::full().validate(kSensorWidth, kSensorHeight).ok());
}

TEST(SensorRegionTest, MapsDeliveredToSensorPixels) {
  const SensorRegion r{.offset_x = 5, .offset_y = 8, .width = 10, .height = 4, .reverse_x = true};
  EXPECT_EQ(r.sensor_x(0), 14);
  EXPECT_EQ(r.sensor_x(9), 5);
  EXPECT_EQ(r.sensor_y(0), 8);
  EXPECT_EQ(r.sensor_y(3), 11);
  EXPECT_EQ(r.phase(), (MosaicPhase{0, 0})); // first delivered column is sensor column 14
}

TEST_P(EveryScene, SameInputsGiveIdenticalOutput) {
  auto a = make(GetParam(), 42);
  auto b = make(GetParam(), 42); // an independently built instance
  ASSERT_TRUE(a && b);
  Exposure exposure;
  exposure.noise = NoiseModel{.seed = 9};
  const SensorRegion region = SensorRegion::full(kTestW, kTestH);
  ImageF ma, mb;
  Truth ta, tb;
  ASSERT_TRUE(render_frame(*a, 17, region, exposure, ma, &ta).ok());
  ASSERT_TRUE(render_frame(*b, 17, region, exposure, mb, &tb).ok());
  EXPECT_TRUE(same_pixels(ma, mb));
  EXPECT_TRUE(same_pixels(ta.s0, tb.s0));
  EXPECT_TRUE(same_pixels(ta.aolp, tb.aolp));
  EXPECT_TRUE(same_pixels(ta.dolp, tb.dolp));
  // Rendering again with the same instance (other frames in between) changes nothing.
  ImageF again;
  ASSERT_TRUE(render_frame(*a, 3, region, exposure, again).ok());
  ASSERT_TRUE(render_frame(*a, 17, region, exposure, again).ok());
  EXPECT_TRUE(same_pixels(ma, again));
}

TEST_P(EveryScene, SeedsAndFramesChangeTheScene) {
  auto s1 = make(GetParam(), 1);
  auto s2 = make(GetParam(), 2);
  ASSERT_TRUE(s1 && s2);
  const SensorRegion region = SensorRegion::full(kTestW, kTestH);
  Truth a, b, c;
  ASSERT_TRUE(render_truth(*s1, 0, region, a).ok());
  ASSERT_TRUE(render_truth(*s2, 0, region, b).ok());
  ASSERT_TRUE(render_truth(*s1, 12, region, c).ok());
  EXPECT_GT(max_abs_diff(a.s0, b.s0) + max_abs_diff(a.aolp, b.aolp), 0.1) << "seed has no effect";
  EXPECT_GT(max_abs_diff(a.aolp, c.aolp), 0.05) << "frame index has no effect";
  EXPECT_EQ(c.frame, 12u);
  EXPECT_EQ(c.region, region);
}

TEST_P(EveryScene, RegionOfInterestIsACropOfTheFullSensor) {
  auto scene = make(GetParam(), 5);
  ASSERT_TRUE(scene);
  Exposure exposure;
  exposure.noise = NoiseModel{.seed = 77};
  ImageF full_mosaic;
  Truth full;
  ASSERT_TRUE(render_frame(*scene, 4, SensorRegion::full(kTestW, kTestH), exposure, full_mosaic, &full).ok());
  for (int mirror = 0; mirror < 4; ++mirror) {
    const SensorRegion roi{.offset_x = 37, .offset_y = 22, .width = 101, .height = 64,
                           .reverse_x = (mirror & 1) != 0, .reverse_y = (mirror & 2) != 0};
    ImageF mosaic;
    Truth truth;
    ASSERT_TRUE(render_frame(*scene, 4, roi, exposure, mosaic, &truth).ok());
    ASSERT_EQ(mosaic.width(), roi.width);
    ASSERT_EQ(mosaic.height(), roi.height);
    for (int y = 0; y < roi.height; ++y)
      for (int x = 0; x < roi.width; ++x) {
        const int sx = roi.sensor_x(x), sy = roi.sensor_y(y);
        ASSERT_EQ(truth.s0.at(x, y), full.s0.at(sx, sy)) << "mirror " << mirror << " at " << x << "," << y;
        ASSERT_EQ(truth.aolp.at(x, y), full.aolp.at(sx, sy)) << "mirror " << mirror << " at " << x << "," << y;
        ASSERT_EQ(truth.dolp.at(x, y), full.dolp.at(sx, sy)) << "mirror " << mirror << " at " << x << "," << y;
        ASSERT_EQ(mosaic.at(x, y), full_mosaic.at(sx, sy)) << "mirror " << mirror << " at " << x << "," << y;
      }
  }
}

TEST_P(EveryScene, ValuesStayInTheirRanges) {
  auto scene = make(GetParam(), 3, 640, 512);
  ASSERT_TRUE(scene);
  for (std::uint64_t frame : {0u, 1u, 99u, 1000003u}) {
    Truth t;
    ASSERT_TRUE(render_truth(*scene, frame, SensorRegion::full(640, 512), t).ok());
    double max_intensity = 0.0, max_s0 = 0.0;
    for (std::size_t i = 0; i < t.s0.size(); ++i) {
      const float s0 = t.s0.data()[i], a = t.aolp.data()[i], d = t.dolp.data()[i];
      ASSERT_TRUE(std::isfinite(s0) && std::isfinite(a) && std::isfinite(d)) << "pixel " << i;
      ASSERT_GE(s0, 0.0f) << "pixel " << i;
      ASSERT_GE(a, -fast::kHalfPi) << "pixel " << i;
      ASSERT_LT(a, fast::kHalfPi) << "pixel " << i;
      ASSERT_GE(d, 0.0f) << "pixel " << i;
      ASSERT_LE(d, 1.0f) << "pixel " << i;
      max_s0 = std::max(max_s0, double(s0));
      max_intensity = std::max(max_intensity, 0.5 * s0 * (1.0 + d));
    }
    EXPECT_LE(max_intensity, 1.0) << "frame " << frame << ": the brightest filter saturates at nominal exposure";
    EXPECT_LE(max_s0, 1.6) << "frame " << frame;
    EXPECT_GT(max_intensity, 0.5) << "frame " << frame << ": scene is too dark to be useful";
  }
}

TEST_P(EveryScene, MosaicFollowsTheFilterFormulaInEveryPhase) {
  auto scene = make(GetParam(), 8);
  ASSERT_TRUE(scene);
  std::mt19937 rng(123);
  for (int phase = 0; phase < 8; ++phase) {
    // Offsets of every parity, with and without mirroring.
    const SensorRegion roi{.offset_x = 10 + (phase & 1), .offset_y = 6 + ((phase >> 1) & 1), .width = 90,
                           .height = 70, .reverse_x = (phase & 4) != 0, .reverse_y = phase == 7};
    ImageF mosaic;
    Truth t;
    const Exposure exposure{.scale = 0.9f};
    ASSERT_TRUE(render_frame(*scene, 2, roi, exposure, mosaic, &t).ok());
    for (int k = 0; k < 400; ++k) {
      const int x = int(rng() % unsigned(roi.width)), y = int(rng() % unsigned(roi.height));
      const double theta = sensor_filter_radians(roi.sensor_x(x), roi.sensor_y(y));
      ASSERT_NEAR(mosaic.at(x, y), expected_intensity(t, x, y, theta, 0.9), 2e-6)
          << "region " << roi.describe() << " pixel " << x << "," << y;
    }
    // Re-rendering from the stored truth agrees (it rebuilds cos/sin from AoLP).
    ImageF again;
    ASSERT_TRUE(render_mosaic(t, exposure, again).ok());
    EXPECT_LT(max_abs_diff(mosaic, again), 1e-6) << roi.describe();
  }
}

TEST(RenderMosaic, ExplicitPhaseUsesThatPhasesFilters) {
  auto scene = make("ramp", 2);
  ASSERT_TRUE(scene);
  Truth t;
  ASSERT_TRUE(render_truth(*scene, 0, SensorRegion{.offset_x = 0, .offset_y = 0, .width = 64, .height = 48}, t).ok());
  for (std::uint8_t dy = 0; dy < 2; ++dy)
    for (std::uint8_t dx = 0; dx < 2; ++dx) {
      const MosaicPhase phase{dx, dy};
      ImageF mosaic;
      ASSERT_TRUE(render_mosaic(t, phase, {}, mosaic).ok());
      for (int y = 0; y < t.height(); ++y)
        for (int x = 0; x < t.width(); ++x) {
          const double theta = sensor_filter_radians(x + dx, y + dy);
          ASSERT_NEAR(mosaic.at(x, y), expected_intensity(t, x, y, theta), 2e-6)
              << "phase " << phase.name() << " pixel " << x << "," << y;
        }
    }
}

TEST(RenderMosaic, RejectsInconsistentTruth) {
  Truth t;
  t.region = SensorRegion{.offset_x = 0, .offset_y = 0, .width = 8, .height = 8};
  t.s0 = ImageF(8, 8, 1.0f);
  t.aolp = ImageF(8, 8, 0.0f);
  t.dolp = ImageF(8, 7, 0.0f);
  ImageF mosaic;
  Status st = render_mosaic(t, {}, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("dolp 8x7"), std::string::npos) << st.message();
  t.dolp = ImageF(8, 8, 0.0f);
  t.region.width = 9;
  st = render_mosaic(t, {}, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("truth.region"), std::string::npos) << st.message();
}

TEST(RenderFrame, RejectsBadArguments) {
  auto scene = make("ramp");
  ASSERT_TRUE(scene);
  ImageF mosaic;
  Status st = render_frame(*scene, 0, SensorRegion{.offset_x = 0, .offset_y = 300, .width = 10, .height = 10}, {},
                           mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("offset_y=300"), std::string::npos) << st.message();
  st = render_frame(*scene, 0, SensorRegion::full(kTestW, kTestH), Exposure{.scale = -1.0f}, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("scale"), std::string::npos) << st.message();
  Exposure noisy;
  noisy.noise = NoiseModel{.full_scale_electrons = 0.0f};
  st = render_frame(*scene, 0, SensorRegion::full(kTestW, kTestH), noisy, mosaic);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("full_scale_electrons"), std::string::npos) << st.message();
  st = render_frame(*scene, 0, SensorRegion::full(kTestW, kTestH), {}, mosaic, nullptr, 0);
  EXPECT_FALSE(st.ok());
}

TEST(RenderFrame, ResultDoesNotDependOnThreadCount) {
  auto scene = make("spheres", 4);
  ASSERT_TRUE(scene);
  Exposure exposure;
  exposure.noise = NoiseModel{.seed = 3};
  const SensorRegion region{.offset_x = 1, .offset_y = 3, .width = 301, .height = 203, .reverse_y = true};
  ImageF one, many;
  Truth t1, t4;
  ASSERT_TRUE(render_frame(*scene, 6, region, exposure, one, &t1, 1).ok());
  ASSERT_TRUE(render_frame(*scene, 6, region, exposure, many, &t4, 4).ok());
  EXPECT_TRUE(same_pixels(one, many));
  EXPECT_TRUE(same_pixels(t1.aolp, t4.aolp));
}

// A flat grey patch: the noise must have the mean and variance of the model.
Truth flat_truth(int w, int h, float s0, std::uint64_t frame = 0) {
  Truth t;
  t.region = SensorRegion{.offset_x = 0, .offset_y = 0, .width = w, .height = h};
  t.frame = frame;
  t.s0 = ImageF(w, h, s0);
  t.aolp = ImageF(w, h, 0.3f);
  t.dolp = ImageF(w, h, 0.0f);
  return t;
}

TEST(Noise, MeanAndVarianceMatchTheModel) {
  const int w = 256, h = 256;
  const Truth t = flat_truth(w, h, 0.8f);
  Exposure exposure;
  exposure.noise = NoiseModel{.full_scale_electrons = 10000.0f, .read_noise_electrons = 5.0f, .seed = 11};
  ImageF mosaic;
  ASSERT_TRUE(render_mosaic(t, exposure, mosaic).ok());
  const double signal = 0.4; // 0.5 * S0, unpolarized
  const double sigma = std::sqrt(signal * 10000.0 + 25.0) / 10000.0;
  double sum = 0.0, sum2 = 0.0, lag = 0.0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = mosaic.at(x, y) - signal;
      sum += v;
      sum2 += v * v;
      if (x > 0)
        lag += v * (mosaic.at(x - 1, y) - signal);
    }
  const double n = double(w) * h;
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(var / (sigma * sigma), 1.0, 0.03);
  EXPECT_LT(std::fabs(lag / (sum2 * (w - 1) / w)), 0.02) << "neighbouring pixels' noise is correlated";
}

TEST(Noise, ShotNoiseGrowsWithSignalAndReadNoiseRemainsInTheDark) {
  Exposure exposure;
  exposure.noise = NoiseModel{.full_scale_electrons = 1000.0f, .read_noise_electrons = 10.0f, .seed = 1};
  auto measured_sigma = [&](float s0) {
    const Truth t = flat_truth(128, 128, s0);
    ImageF mosaic;
    EXPECT_TRUE(render_mosaic(t, exposure, mosaic).ok());
    double sum = 0.0, sum2 = 0.0;
    for (float v : mosaic.span()) {
      sum += v;
      sum2 += double(v) * v;
    }
    const double n = double(mosaic.size());
    return std::sqrt(sum2 / n - (sum / n) * (sum / n));
  };
  EXPECT_NEAR(measured_sigma(1.0f) / (std::sqrt(0.5 * 1000.0 + 100.0) / 1000.0), 1.0, 0.05);
  EXPECT_NEAR(measured_sigma(0.2f) / (std::sqrt(0.1 * 1000.0 + 100.0) / 1000.0), 1.0, 0.05);
}

TEST(Noise, IsKeyedBySeedFrameAndPixel) {
  const Truth t0 = flat_truth(64, 64, 1.0f, 0);
  const Truth t1 = flat_truth(64, 64, 1.0f, 1);
  Exposure a, b;
  a.noise = NoiseModel{.seed = 1};
  b.noise = NoiseModel{.seed = 2};
  ImageF ma, ma_again, mb, m_next;
  ASSERT_TRUE(render_mosaic(t0, a, ma).ok());
  ASSERT_TRUE(render_mosaic(t0, a, ma_again).ok());
  ASSERT_TRUE(render_mosaic(t0, b, mb).ok());
  ASSERT_TRUE(render_mosaic(t1, a, m_next).ok());
  EXPECT_TRUE(same_pixels(ma, ma_again));
  EXPECT_GT(max_abs_diff(ma, mb), 0.005);
  EXPECT_GT(max_abs_diff(ma, m_next), 0.005);
}

TEST(Noise, ClampsToFullScale) {
  const Truth t = flat_truth(64, 64, 1.98f);
  Exposure exposure{.scale = 1.0f};
  exposure.noise = NoiseModel{.full_scale_electrons = 100.0f, .read_noise_electrons = 0.0f};
  ImageF mosaic;
  ASSERT_TRUE(render_mosaic(t, exposure, mosaic).ok());
  const auto [lo, hi] = std::minmax_element(mosaic.span().begin(), mosaic.span().end());
  EXPECT_GE(*lo, 0.0f);
  EXPECT_EQ(*hi, 1.0f);
}

TEST(Spheres, OcclusionEdgesAreSharpInAolpAndDolp) {
  auto scene = make("spheres", 1, 640, 512);
  ASSERT_TRUE(scene);
  Truth t;
  ASSERT_TRUE(render_truth(*scene, 0, SensorRegion::full(640, 512), t).ok());
  double max_aolp_jump = 0.0, max_dolp_jump = 0.0;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 1; x < t.width(); ++x) {
      if (t.dolp.at(x, y) > 0.05f && t.dolp.at(x - 1, y) > 0.05f)
        max_aolp_jump = std::max(max_aolp_jump, axis_difference(t.aolp.at(x, y), t.aolp.at(x - 1, y)));
      max_dolp_jump = std::max(max_dolp_jump, double(std::fabs(t.dolp.at(x, y) - t.dolp.at(x - 1, y))));
    }
  EXPECT_GT(max_aolp_jump, 1.0) << "no sharp AoLP edge between well-polarized neighbours";
  EXPECT_GT(max_dolp_jump, 0.2) << "no sharp DoLP edge";
}

TEST(Spheres, ObjectsMoveWithTheFrame) {
  auto scene = make("spheres", 1);
  ASSERT_TRUE(scene);
  Truth a, b;
  ASSERT_TRUE(render_truth(*scene, 0, SensorRegion::full(kTestW, kTestH), a).ok());
  ASSERT_TRUE(render_truth(*scene, 30, SensorRegion::full(kTestW, kTestH), b).ok());
  std::size_t changed = 0;
  for (std::size_t i = 0; i < a.dolp.size(); ++i)
    changed += std::fabs(a.dolp.data()[i] - b.dolp.data()[i]) > 0.02f;
  EXPECT_GT(changed, a.dolp.size() / 100) << "objects hardly moved in 30 frames";
}

// Fresnel reflectances, written independently from Snell's law.
void fresnel_reflectance(double n1, double n2, double theta_i, double &rs, double &rp) {
  const double sin_t = n1 / n2 * std::sin(theta_i);
  const double ci = std::cos(theta_i), ct = std::sqrt(1.0 - sin_t * sin_t);
  const double s = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
  const double p = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
  rs = s * s;
  rp = p * p;
}

TEST(Fresnel, DolpFormulasMatchTheReflectances) {
  const double n = kRefractiveIndex;
  for (double deg = 1.0; deg < 89.5; deg += 2.0) {
    const double theta = deg * kPi / 180.0;
    const float sin2 = float(std::sin(theta) * std::sin(theta)), cos_t = float(std::cos(theta));
    double rs, rp;
    fresnel_reflectance(1.0, n, theta, rs, rp);
    EXPECT_NEAR(specular_dolp(sin2, cos_t), (rs - rp) / (rs + rp), 1e-4) << deg << " degrees";
    // Diffuse: light leaving the body at `theta` was refracted from inside at theta_i.
    const double theta_inside = std::asin(std::sin(theta) / n);
    fresnel_reflectance(n, 1.0, theta_inside, rs, rp);
    const double ts = 1.0 - rs, tp = 1.0 - rp;
    EXPECT_NEAR(diffuse_dolp(sin2, cos_t), (tp - ts) / (tp + ts), 1e-4) << deg << " degrees";
  }
  const double brewster = std::atan(n);
  EXPECT_NEAR(specular_dolp(float(std::pow(std::sin(brewster), 2)), float(std::cos(brewster))), 1.0, 1e-5);
  EXPECT_EQ(diffuse_dolp(0.0f, 1.0f), 0.0f);
}

TEST(Ramp, AolpSweepsAcrossXAndDolpRampsDownY) {
  const int w = 400, h = 200;
  auto scene = make("ramp", 0, w, h);
  ASSERT_TRUE(scene);
  Truth t0, t10;
  ASSERT_TRUE(render_truth(*scene, 0, SensorRegion::full(w, h), t0).ok());
  ASSERT_TRUE(render_truth(*scene, 10, SensorRegion::full(w, h), t10).ok());
  int wraps = 0;
  for (int x = 1; x < w; ++x) {
    // Linear in x modulo pi: 1.25 half turns over the width.
    double step = t0.aolp.at(x, 5) - t0.aolp.at(x - 1, 5);
    if (step < -kPi / 2) {
      step += kPi;
      ++wraps;
    }
    ASSERT_NEAR(step, 1.25 * kPi / w, 1e-5) << "x=" << x;
    ASSERT_EQ(t0.aolp.at(x, 5), t0.aolp.at(x, 150)) << "AoLP should not depend on y";
  }
  EXPECT_GE(wraps, 1);
  for (int y = 0; y < h; ++y)
    ASSERT_NEAR(t0.dolp.at(17, y), 0.9 * (y + 0.5) / h, 1e-6) << "y=" << y;
  EXPECT_LT(t0.dolp.at(0, 0), 0.01f);
  EXPECT_GT(t0.dolp.at(0, h - 1), 0.89f);
  // Rotation: half a degree per frame.
  EXPECT_NEAR(axis_difference(t10.aolp.at(100, 50), t0.aolp.at(100, 50)), 5.0 * kPi / 180.0, 1e-5);
  // Gentle S0 gradient.
  EXPECT_GT(t0.s0.at(w - 1, 0), t0.s0.at(0, 0));
  EXPECT_LT(std::fabs(t0.s0.at(1, 1) - t0.s0.at(0, 0)), 0.01f);
}

TEST(Texture, HasFineDetailAndConstantAndSmoothPolarizationRegions) {
  auto scene = make("texture", 6, 640, 512);
  ASSERT_TRUE(scene);
  Truth t;
  ASSERT_TRUE(render_truth(*scene, 0, SensorRegion::full(640, 512), t).ok());
  std::size_t sharp = 0, unpolarized = 0, constant_pairs = 0, smooth_pairs = 0;
  for (int y = 0; y < t.height(); ++y)
    for (int x = 1; x < t.width(); ++x) {
      sharp += std::fabs(t.s0.at(x, y) - t.s0.at(x - 1, y)) > 0.2f;
      unpolarized += t.dolp.at(x, y) == 0.0f;
      const double d = axis_difference(t.aolp.at(x, y), t.aolp.at(x - 1, y));
      constant_pairs += d == 0.0;
      smooth_pairs += d > 1e-4 && d < 0.05;
    }
  const std::size_t n = t.s0.size();
  EXPECT_GT(sharp, n / 100) << "too few intensity edges";
  EXPECT_GT(unpolarized, n / 100) << "no unpolarized region";
  EXPECT_GT(constant_pairs, n / 10) << "no piecewise-constant AoLP regions";
  EXPECT_GT(smooth_pairs, n / 10) << "no smoothly varying AoLP regions";
}

TEST(FastMath, Atan2AndSinCosAreAccurate) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  double worst_atan = 0.0, worst_sc = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const float y = u(rng), x = u(rng);
    worst_atan = std::max(worst_atan, std::fabs(double(fast::atan2(y, x)) - std::atan2(double(y), double(x))));
    const float a = u(rng) * 2.0f;
    float c2, s2;
    fast::cos_sin_double_angle(a, c2, s2);
    worst_sc = std::max(worst_sc, std::fabs(c2 - std::cos(2.0 * a)));
    worst_sc = std::max(worst_sc, std::fabs(s2 - std::sin(2.0 * a)));
  }
  EXPECT_LT(worst_atan, 5e-7);
  EXPECT_LT(worst_sc, 5e-7);
  EXPECT_EQ(fast::atan2(0.0f, 0.0f), 0.0f);
  // AoLP folding: the axis at +pi/2 is reported as -pi/2.
  EXPECT_EQ(fast::half_angle(0.0f, -1.0f), -fast::kHalfPi);
  EXPECT_LT(fast::half_angle(1e-30f, -1.0f), fast::kHalfPi);
}

// polar-synth, run as a program: bad arguments are usage errors (exit 2, naming the flag),
// and a good run writes exactly what the library renders.
class PolarSynthTool : public ::testing::Test {
protected:
  void SetUp() override {
    tool_ = std::filesystem::path(POLAR_BINARY_DIR) / "scene" / "polar-synth";
    if (!std::filesystem::exists(tool_))
      GTEST_SKIP() << tool_ << " is not built";
    dir_ = std::filesystem::path(::testing::TempDir()) / ("polar_synth_test_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) {
      std::filesystem::remove_all(dir_);
      std::filesystem::remove(dir_.string() + ".err");
    }
  }
  // Exit status of the tool; its stderr in `err`.
  int run(const std::string &args, std::string &err) {
    // One file per test process: ctest runs these tests side by side.
    const auto err_file = dir_.string() + ".err";
    const std::string cmd = tool_.string() + " " + args + " >/dev/null 2>" + err_file;
    const int status = std::system(cmd.c_str());
    err.clear();
    if (FILE *f = std::fopen(err_file.c_str(), "r")) {
      char buf[512];
      while (std::fgets(buf, sizeof buf, f))
        err += buf;
      std::fclose(f);
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::filesystem::path tool_, dir_;
};

TEST_F(PolarSynthTool, BadArgumentsAreUsageErrorsNamingTheFlag) {
  const std::string out = " --output-dir " + dir_.string();
  const std::pair<std::string, std::string> cases[] = {
      {"--scene teapot" + out, "teapot"},
      {"--scene ramp --bits 12" + out, "--bits"},
      {"--scene ramp --seed x1" + out, "--seed"},
      {"--scene ramp --frame" + out, "--frame"}, // the next flag is not a number
      {"--scene ramp --width 0" + out, "--width"},
      {"--scene ramp --offset-y 2000 --height 100" + out, "--offset-y"},
      {"--scene ramp --frobnicate" + out, "--frobnicate"},
      {"--scene ramp", "--output-dir"},
  };
  for (const auto &[args, needle] : cases) {
    std::string err;
    EXPECT_EQ(run(args, err), 2) << args;
    EXPECT_NE(err.find(needle), std::string::npos) << args << " -> " << err;
  }
  std::string err;
  EXPECT_EQ(run("--help", err), 0);
}

TEST_F(PolarSynthTool, WritesTheLibrarysMosaicAndTruth) {
  std::string err;
  ASSERT_EQ(run("--scene texture --seed 4 --frame 3 --sensor-width 320 --sensor-height 256 --width 120 --height 90 "
                "--offset-x 33 --offset-y 17 --bits 16 --noise --output-dir " + dir_.string(),
                err),
            0)
      << err;
  auto scene = make("texture", 4);
  ASSERT_TRUE(scene);
  const SensorRegion roi{.offset_x = 33, .offset_y = 17, .width = 120, .height = 90};
  Exposure exposure;
  exposure.noise = NoiseModel{.seed = 4};
  ImageF mosaic;
  Truth truth;
  ASSERT_TRUE(render_frame(*scene, 3, roi, exposure, mosaic, &truth).ok());

  const cv::Mat png = cv::imread((dir_ / "mosaic.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_16UC1);
  ASSERT_EQ(png.cols, roi.width);
  ASSERT_EQ(png.rows, roi.height);
  for (int y = 0; y < roi.height; ++y)
    for (int x = 0; x < roi.width; ++x)
      ASSERT_NEAR(png.at<std::uint16_t>(y, x), std::lround(mosaic.at(x, y) * 65535.0), 1) << x << "," << y;
  const std::pair<const char *, const ImageF *> planes[] = {
      {"truth_s0.tiff", &truth.s0}, {"truth_aolp.tiff", &truth.aolp}, {"truth_dolp.tiff", &truth.dolp}};
  for (const auto &[name, plane] : planes) {
    const cv::Mat t = cv::imread((dir_ / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(t.type(), CV_32FC1) << name;
    ASSERT_EQ(t.cols, roi.width) << name;
    ASSERT_EQ(t.rows, roi.height) << name;
    for (int y = 0; y < roi.height; ++y)
      ASSERT_EQ(0, std::memcmp(t.ptr<float>(y), plane->row(y), sizeof(float) * std::size_t(roi.width)))
          << name << " row " << y;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, EveryScene, ::testing::Values("spheres", "ramp", "texture"),
                         [](const auto &info) { return info.param; });

} // namespace
} // namespace polar::scene
