#include "core/quality_metrics.h"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>

namespace polar {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(AolpDifference, WrapsAtHalfTurn) {
  EXPECT_NEAR(aolp_difference(0.0, 0.0), 0.0, 1e-12);
  EXPECT_NEAR(aolp_difference(kPi / 2 - 0.01, -kPi / 2 + 0.01), 0.02, 1e-9);
  EXPECT_NEAR(aolp_difference(-kPi / 2, kPi / 2), 0.0, 1e-9);
  EXPECT_NEAR(aolp_difference(0.0, kPi / 2), kPi / 2, 1e-9);
  EXPECT_NEAR(aolp_difference(0.3, 0.1), 0.2, 1e-9);
}

struct Truth {
  ImageF s0{16, 12, 1.0f}, aolp{16, 12, 0.5f}, dolp{16, 12, 0.5f};
};

TEST(MeasureQuality, PerfectEstimateIsInfinitePsnrAndZeroError) {
  Truth t;
  auto q = measure_quality(t.s0, t.aolp, t.dolp, t.s0, t.aolp, t.dolp);
  ASSERT_TRUE(q.ok()) << q.message();
  EXPECT_TRUE(std::isinf(q->s0_psnr_db));
  EXPECT_EQ(q->aolp_mae_deg, 0.0);
  EXPECT_EQ(q->pixels, 16 * 12);
  EXPECT_EQ(q->masked_pixels, 16 * 12);
}

TEST(MeasureQuality, KnownErrors) {
  Truth t;
  ImageF s0(16, 12, 1.02f), aolp(16, 12, 0.5f + float(kPi / 180)), dolp(16, 12, 0.4f);
  auto q = measure_quality(s0, aolp, dolp, t.s0, t.aolp, t.dolp);
  ASSERT_TRUE(q.ok());
  // MSE 4e-4 at peak 2 -> 10*log10(4/4e-4) = 40 dB.
  EXPECT_NEAR(q->s0_psnr_db, 40.0, 1e-3);
  EXPECT_NEAR(q->s0_mae, 0.02, 1e-6);
  EXPECT_NEAR(q->aolp_mae_deg, 1.0, 1e-4);
  EXPECT_NEAR(q->dolp_mae, 0.1, 1e-6);
}

TEST(MeasureQuality, MaskAndBorderSelectPixels) {
  Truth t;
  for (int x = 0; x < 8; ++x)
    for (int y = 0; y < 12; ++y)
      t.dolp.at(x, y) = 0.0f; // angle undefined in the left half
  ImageF aolp = t.aolp;
  for (int y = 0; y < 12; ++y)
    aolp.at(0, y) = -1.0f; // wrong, but in the border and in the unmasked half
  QualityOptions o;
  o.border = 2;
  auto q = measure_quality(t.s0, aolp, t.dolp, t.s0, t.aolp, t.dolp, o);
  ASSERT_TRUE(q.ok());
  EXPECT_EQ(q->pixels, 12 * 8);
  EXPECT_EQ(q->masked_pixels, 6 * 8);
  EXPECT_EQ(q->aolp_mae_deg, 0.0);
}

TEST(MeasureQuality, SizeMismatchNamesThePlane) {
  Truth t;
  ImageF small(8, 8, 0.0f);
  auto q = measure_quality(t.s0, small, t.dolp, t.s0, t.aolp, t.dolp);
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.message().find("aolp is 8x8"), std::string::npos) << q.message();
  QualityOptions o;
  o.border = 6;
  auto b = measure_quality(t.s0, t.aolp, t.dolp, t.s0, t.aolp, t.dolp, o);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("border 6"), std::string::npos);
}

TEST(MeasureSigmaCoverage, CountsTheValidPixelsAndThoseWithinSigmaAcrossTheWrap) {
  // 4x2 inside a border of 1 (6x4 planes): errors 0.1 rad with sigma 0.2 (within), the
  // same across the wrap (pi/2 - 0.05 against -pi/2 + 0.05: 0.1 apart), 0.3 (outside),
  // and one invalid pixel, whatever its error.
  ImageF aolp(6, 4, 0.0f), truth(6, 4, 0.1f), sigma(6, 4, 0.2f);
  ImageU8 validity(6, 4, 0);
  aolp.at(1, 1) = float(std::numbers::pi / 2 - 0.05);
  truth.at(1, 1) = float(-std::numbers::pi / 2 + 0.05);
  truth.at(2, 1) = 0.3f;
  validity.at(3, 1) = 4;
  truth.at(3, 1) = 1.0f;
  validity.at(0, 0) = 1; // in the border: not counted
  auto c = measure_sigma_coverage(aolp, sigma, validity, truth, 1);
  ASSERT_TRUE(c.ok()) << c.message();
  EXPECT_EQ(c->pixels, 8);
  EXPECT_EQ(c->valid, 7);
  EXPECT_EQ(c->within, 6);
  EXPECT_DOUBLE_EQ(c->within_fraction(), 6.0 / 7.0);
  EXPECT_DOUBLE_EQ(c->valid_fraction(), 7.0 / 8.0);

  const ImageU8 small(4, 4, 0);
  auto bad = measure_sigma_coverage(aolp, sigma, small, truth, 1);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("differ in size"), std::string::npos) << bad.message();
  auto border = measure_sigma_coverage(aolp, sigma, validity, truth, 2);
  ASSERT_FALSE(border.ok());
  EXPECT_NE(border.message().find("a border of 2 leaves no pixel of 6x4"), std::string::npos) << border.message();
}

} // namespace
} // namespace polar
