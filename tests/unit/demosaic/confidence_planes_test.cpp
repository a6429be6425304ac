// The per-pixel confidence (demosaic/confidence_planes.h): the validity bits where each
// condition holds and nowhere else, the noise model's sigma against the spread of real
// noise, and the calibrated sigma's coverage on rendered scenes with ground truth.
#include <cmath>
#include <gtest/gtest.h>
#include <numbers>
#include <random>
#include <string>

#include "core/quality_metrics.h"
#include "core/stokes.h"
#include "demosaic/confidence_planes.h"
#include "demosaic/demosaicer.h"
#include "kernels/kernel_set.h"
#include "scene/render.h"
#include "scene/scene.h"

namespace polar {
namespace {

// A uniform polarisation field through the filters, with the model's shot and read noise
// at `gain_db` and 12-bit quantisation.
ImageF uniform_mosaic(int size, float s0, float aolp, float dolp, double gain_db, std::uint32_t seed) {
  const SensorNoise sensor;
  const double e = sensor.full_well_electrons / std::pow(10.0, gain_db / 20.0);
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  const MosaicPhase phase{};
  const Stokes s = stokes_from_polarization(s0, aolp, dolp);
  ImageF m(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double i = intensity_through_filter(s, phase.filter_at(x, y));
      const double noisy = i + std::sqrt(i / e + std::pow(sensor.read_noise_electrons / e, 2)) * normal(rng);
      m.at(x, y) = float(std::round(std::clamp(noisy, 0.0, 1.0) * 4095.0) / 4095.0);
    }
  return m;
}

PolarPlanes demosaic(const std::string &method, const ImageF &mosaic, MosaicPhase phase = {}) {
  auto d = make_classical_demosaicer(method, kernels::select_kernel_set());
  EXPECT_TRUE(d.ok()) << d.message();
  PolarPlanes planes;
  EXPECT_TRUE((*d)->demosaic(mosaic, phase, planes).ok());
  return planes;
}

TEST(ConfidencePlanes, TheNoiseModelsSigmaCoversTwoThirdsOfTheErrorsOfOneSuperpixel) {
  // The Stokes vector of each 2x2 cell alone (S1 = I0 - I90, S2 = I45 - I135) has only the
  // noise's error, and the uncalibrated model (gains 1, 0) must predict its spread, at two
  // gains and two polarisation strengths, P at 3 to 18 sigma_P. (Below 2 sigma_P, where
  // the first-order sigma falls short, the unpolarised bit is set. The superpixel method
  // interpolates between cells, which averages noise away: its fitted noise gain is below 1.)
  for (double gain_db : {0.0, 12.0})
    for (float dolp : {0.1f, 0.3f}) {
      const int size = 256, cells = size / 2;
      const ImageF mosaic = uniform_mosaic(size, 0.4f, 0.3f, dolp, gain_db, 7u);
      const MosaicPhase phase{};
      PolarPlanes planes;
      planes.resize(cells, cells);
      for (int cy = 0; cy < cells; ++cy)
        for (int cx = 0; cx < cells; ++cx) {
          float i[4] = {};
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) {
              const int x = 2 * cx + dx, y = 2 * cy + dy;
              i[int(phase.filter_at(x, y))] = mosaic.at(x, y);
            }
          const float s1 = i[int(FilterAngle::Deg0)] - i[int(FilterAngle::Deg90)];
          const float s2 = i[int(FilterAngle::Deg45)] - i[int(FilterAngle::Deg135)];
          planes.s0.at(cx, cy) = i[int(FilterAngle::Deg0)] + i[int(FilterAngle::Deg90)];
          planes.s1.at(cx, cy) = s1;
          planes.s2.at(cx, cy) = s2;
          planes.aolp.at(cx, cy) = 0.5f * std::atan2(s2, s1);
          planes.dolp.at(cx, cy) = std::sqrt(s1 * s1 + s2 * s2) / planes.s0.at(cx, cy);
        }
      ASSERT_TRUE(compute_confidence({nullptr, gain_db, 12}, {}, {1.0, 0.0}, planes, false, true).ok());
      double within = 0;
      for (int y = 0; y < cells; ++y)
        for (int x = 0; x < cells; ++x)
          within += aolp_difference(planes.aolp.at(x, y), 0.3) <= planes.aolp_sigma.at(x, y);
      EXPECT_NEAR(within / double(cells * cells), 0.683, 0.03) << "gain " << gain_db << " dB, DoLP " << dolp;
    }
}

TEST(ConfidencePlanes, EachValidityBitMarksWhereItsConditionHolds) {
  // Left half polarised and bright; right half unpolarised; a dark band; one saturated pixel.
  const int size = 64;
  ImageF mosaic(size, size);
  const MosaicPhase phase{};
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float s0 = y >= 48 ? 0.004f : 0.8f;
      const float dolp = x < 32 ? 0.5f : 0.0f;
      mosaic.at(x, y) = intensity_through_filter(stokes_from_polarization(s0, 0.2f, dolp), phase.filter_at(x, y));
    }
  mosaic.at(10, 10) = 1.0f;
  PolarPlanes planes = demosaic("bilinear", mosaic);
  ASSERT_TRUE(compute_confidence({&mosaic, 0.0, 12}, {}, confidence_calibration("bilinear"), planes).ok());
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const std::uint8_t v = planes.validity.at(x, y);
      const bool near_saturated = std::abs(x - 10) <= 1 && std::abs(y - 10) <= 1;
      EXPECT_EQ(bool(v & kValiditySaturated), near_saturated) << x << "," << y;
      if (y < 46 || y >= 50) { // bilinear blends the rows next to the band's edge
        EXPECT_EQ(bool(v & kValidityDark), y >= 50) << x << "," << y;
      }
      if (x >= 36 && y < 44) {
        EXPECT_TRUE(v & kValidityUnpolarised) << x << "," << y;
      }
      if (x < 28 && y < 44 && !near_saturated) {
        EXPECT_EQ(v, 0) << x << "," << y;
      }
      // Away from the saturated spike (whose gradient the structure term sees) a bright,
      // strongly polarised pixel is sure of its angle.
      if (x < 28 && y < 44 && (std::abs(x - 10) > 3 || std::abs(y - 10) > 3)) {
        EXPECT_LT(planes.aolp_sigma.at(x, y), 0.02f) << x << "," << y;
      }
    }
  // Where there is no polarisation the angle is undefined: the cap, pi / sqrt(12).
  EXPECT_NEAR(planes.aolp_sigma.at(50, 20), std::numbers::pi / std::sqrt(12.0), 0.05);
}

TEST(ConfidencePlanes, OnlyThePlanesAskedForAreFilled) {
  const ImageF mosaic = uniform_mosaic(16, 0.5f, 0.1f, 0.2f, 0.0, 3u);
  PolarPlanes planes = demosaic("bilinear", mosaic);
  ASSERT_TRUE(compute_confidence({&mosaic, 0.0, 12}, {}, {}, planes, false, true).ok());
  EXPECT_TRUE(planes.validity.empty());
  EXPECT_EQ(planes.aolp_sigma.width(), 16);
  // No mosaic is needed for the sigma alone.
  ASSERT_TRUE(compute_confidence({nullptr, 0.0, 12}, {}, {}, planes, false, true).ok());
  ASSERT_TRUE(compute_confidence({&mosaic, 0.0, 12}, {}, {}, planes, true, false).ok());
  EXPECT_TRUE(planes.aolp_sigma.empty());
  EXPECT_EQ(planes.validity.width(), 16);
}

TEST(ConfidencePlanes, BadInputsAreErrorsNamingWhatIsWrong) {
  const ImageF mosaic = uniform_mosaic(16, 0.5f, 0.1f, 0.2f, 0.0, 3u);
  PolarPlanes planes = demosaic("bilinear", mosaic);
  const ImageF small(8, 8, 0.5f);
  Status st = compute_confidence({&small, 0.0, 12}, {}, {}, planes);
  EXPECT_NE(st.message().find("the mosaic is not the planes' size (16x16)"), std::string::npos) << st.message();
  st = compute_confidence({&mosaic, 0.0, 0}, {}, {}, planes);
  EXPECT_NE(st.message().find("bits per pixel 0 outside [1, 16]"), std::string::npos) << st.message();
  ConfidenceSettings bad;
  bad.sensor.full_well_electrons = 0;
  st = compute_confidence({&mosaic, 0.0, 12}, bad, {}, planes);
  EXPECT_NE(st.message().find("full_well_electrons > 0"), std::string::npos) << st.message();
  st = compute_confidence({&mosaic, std::nan(""), 12}, {}, {}, planes);
  EXPECT_NE(st.message().find("finite gain"), std::string::npos) << st.message();
}

TEST(ConfidencePlanes, TheCalibratedSigmaCoversAboutTwoThirdsOfTheErrorsOnRenderedScenes) {
  // Scenes and seeds that the fit (polar-confidence-bench --fit, seeds 1..3) did not see;
  // every built-in scene, noise at two gains. A sigma that ignored the method's own error
  // (structure) covers far less; one that overstated it, far more.
  for (const std::string &method : classical_methods()) {
    SigmaCoverage coverage;
    for (std::string_view name : scene::scene_names())
      for (double gain_db : {0.0, 12.0}) {
        if (name == "lcd") // ambient light only without a screen state (scene/lcd_scene.h): not the fit's scenes
          continue;
        auto made = scene::make_scene({.name = std::string(name), .seed = 101, .sensor_width = 192, .sensor_height = 192});
        ASSERT_TRUE(made.ok()) << made.message();
        scene::Exposure exposure;
        exposure.scale = 0.5f;
        exposure.noise = scene::NoiseModel{.full_scale_electrons = float(10500.0 / std::pow(10.0, gain_db / 20.0)),
                                           .read_noise_electrons = 2.5f,
                                           .seed = 101};
        const auto region = scene::SensorRegion::full(192, 192);
        ImageF mosaic;
        scene::Truth truth;
        ASSERT_TRUE(scene::render_frame(**made, 0, region, exposure, mosaic, &truth).ok());
        PolarPlanes planes = demosaic(method, mosaic, region.phase());
        ASSERT_TRUE(compute_confidence({&mosaic, gain_db, 12}, {}, confidence_calibration(method), planes).ok());
        auto c = measure_sigma_coverage(planes.aolp, planes.aolp_sigma, planes.validity, truth.aolp, 2);
        ASSERT_TRUE(c.ok()) << c.message();
        coverage += *c;
      }
    ASSERT_GT(coverage.valid, 10000) << method;
    EXPECT_NEAR(coverage.within_fraction(), 0.683, 0.08) << method << " over " << coverage.valid << " valid pixels";
  }
}

} // namespace
} // namespace polar
