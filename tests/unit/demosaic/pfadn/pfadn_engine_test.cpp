// The engine around the tiles: mosaic phases other than the network's own, several
// frames in flight on the shared pool delivered in order, and the input checks.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <opencv2/imgcodecs.hpp>

#include "demosaic/pfadn/engine.h"
#include "demosaic/pfadn/pfadn_demosaicer.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_test;

std::unique_ptr<Engine> make_engine(const Model &model, int tile = 48, int threads = 2,
                                    std::shared_ptr<ThreadPool> pool = nullptr) {
  EngineOptions o;
  o.tile_width = o.tile_height = tile;
  o.threads = threads;
  o.pool = std::move(pool);
  o.kernels = reference_layers();
  auto e = Engine::create(model, o);
  EXPECT_TRUE(e.ok()) << e.message();
  return e ? std::move(*e) : nullptr;
}

ImageF crop(const ImageF &in, int x0, int y0, int w, int h) {
  ImageF out(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      out.at(x, y) = in.at(x0 + x, y0 + y);
  return out;
}

// Max difference between a shifted-phase result and the sensor-phase result over the
// pixels at least `margin` away from the shifted image's border.
float interior_diff(const ImageF &shifted, const ImageF &original, int sx, int sy, int margin) {
  float worst = 0.0f;
  for (int y = margin; y < shifted.height() - margin; ++y)
    for (int x = margin; x < shifted.width() - margin; ++x)
      worst = std::max(worst, std::abs(shifted.at(x, y) - original.at(x + sx, y + sy)));
  return worst;
}

TEST(PfadnPhase, OtherPhasesEqualTheNetworkAwayFromTheBorder) {
  const Model model = random_model(5);
  auto engine = make_engine(model);
  const ImageF mosaic = random_mosaic(96, 80, 8);
  PolarPlanes ref;
  RawOutputs ref_raw;
  ASSERT_TRUE(engine->run(mosaic, MosaicPhase{}, ref, &ref_raw).ok());
  // Dropping one column (row) from a sensor-phase image gives phase dx = 1 (dy = 1); the
  // pixel (x, y) of the crop is pixel (x + sx, y + sy) of the original.
  for (auto [sx, sy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}}) {
    SCOPED_TRACE("shift " + std::to_string(sx) + "," + std::to_string(sy));
    const ImageF shifted = crop(mosaic, sx, sy, 96 - 2 * sx, 80 - 2 * sy);
    const MosaicPhase phase = MosaicPhase{}.shifted(sx, sy);
    PolarPlanes out;
    RawOutputs raw;
    ASSERT_TRUE(engine->run(shifted, phase, out, &raw).ok());
    ASSERT_EQ(out.width(), shifted.width());
    ASSERT_EQ(out.height(), shifted.height());
    const int margin = 14; // beyond the network's reach (+12) from the padded border
    EXPECT_LE(interior_diff(raw.intensity, ref_raw.intensity, sx, sy, margin), 1e-5f);
    EXPECT_LE(interior_diff(raw.u, ref_raw.u, sx, sy, margin), 1e-5f);
    EXPECT_LE(interior_diff(raw.v, ref_raw.v, sx, sy, margin), 1e-5f);
    EXPECT_LE(interior_diff(out.dolp, ref.dolp, sx, sy, margin), 1e-5f);
    // Without the phase handling the filters would be misread: the same crop run as if it
    // were in the sensor's phase differs grossly.
    PolarPlanes wrong;
    RawOutputs wrong_raw;
    ASSERT_TRUE(engine->run(shifted, MosaicPhase{}, wrong, &wrong_raw).ok());
    EXPECT_GT(interior_diff(wrong_raw.intensity, ref_raw.intensity, sx, sy, margin), 1e-3f);
  }
}

TEST(PfadnPhase, BordersOfShiftedPhasesArePlausibleWithTheAuthorsWeights) {
  PFADN_REQUIRE_SHARED(golden_dir() / "crop192x256.png");
  PFADN_REQUIRE_SHARED(models_dir() / "PFADN_mitsuba_weights.h5");
  const cv::Mat png = cv::imread((golden_dir() / "crop192x256.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(png.type(), CV_8UC1);
  ImageF mosaic(png.cols, png.rows);
  for (int y = 0; y < png.rows; ++y)
    for (int x = 0; x < png.cols; ++x)
      mosaic.at(x, y) = float(png.at<std::uint8_t>(y, x)) / 255.0f;
  auto engine = make_engine(imported_model("PFADN_mitsuba_weights"), 128);
  PolarPlanes ref;
  ASSERT_TRUE(engine->run(mosaic, MosaicPhase{}, ref).ok());
  for (auto [sx, sy] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}}) {
    SCOPED_TRACE("shift " + std::to_string(sx) + "," + std::to_string(sy));
    const ImageF shifted = crop(mosaic, sx, sy, mosaic.width() - 2 * sx, mosaic.height() - 2 * sy);
    PolarPlanes out;
    ASSERT_TRUE(engine->run(shifted, MosaicPhase{}.shifted(sx, sy), out).ok());
    // Within 4 px of the border: S0 close to the unshifted result, AoLP too where polarised.
    double s0_err = 0, aolp_err = 0;
    int n = 0, na = 0;
    for (int y = 0; y < out.height(); ++y)
      for (int x = 0; x < out.width(); ++x) {
        const bool border = x < 4 || y < 4 || x >= out.width() - 4 || y >= out.height() - 4;
        if (!border)
          continue;
        s0_err += std::abs(out.s0.at(x, y) - ref.s0.at(x + sx, y + sy));
        ++n;
        if (ref.dolp.at(x + sx, y + sy) > 0.1f) {
          double d = std::abs(out.aolp.at(x, y) - ref.aolp.at(x + sx, y + sy));
          d = std::min(d, M_PI - d);
          aolp_err += d * 180.0 / M_PI;
          ++na;
        }
      }
    std::printf("  shift %d,%d border: mean |dS0| %.4f, mean |dAoLP| %.2f deg (%d px)\n", sx, sy, s0_err / n,
                na ? aolp_err / na : 0.0, na);
    EXPECT_LT(s0_err / n, 0.05);
    if (na > 50) {
      EXPECT_LT(aolp_err / na, 5.0);
    }
  }
}

TEST(PfadnEngine, FramesInFlightAreDeliveredInOrderWithTheRightContent) {
  const Model model = random_model(9);
  auto pool = std::make_shared<ThreadPool>(3);
  auto engine = make_engine(model, 32, 0, pool);
  constexpr int kFrames = 6;
  std::vector<ImageF> mosaics;
  for (int i = 0; i < kFrames; ++i)
    mosaics.push_back(random_mosaic(64 + 16 * (i % 3), 48 + 8 * (i % 2), 100 + i));
  std::vector<PolarPlanes> outs(kFrames);
  std::vector<RawOutputs> raws(kFrames);
  std::mutex m;
  std::vector<int> order;
  for (int i = 0; i < kFrames; ++i)
    ASSERT_TRUE(engine
                    ->submit(mosaics[std::size_t(i)], MosaicPhase{}, outs[std::size_t(i)], &raws[std::size_t(i)],
                             [&, i] {
                               std::lock_guard lock(m);
                               order.push_back(i);
                             })
                    .ok());
  pool->wait_idle();
  ASSERT_EQ(order.size(), std::size_t(kFrames));
  for (int i = 0; i < kFrames; ++i)
    EXPECT_EQ(order[std::size_t(i)], i);
  for (int i = 0; i < kFrames; ++i) {
    PolarPlanes sync;
    RawOutputs sync_raw;
    ASSERT_TRUE(engine->run(mosaics[std::size_t(i)], MosaicPhase{}, sync, &sync_raw).ok());
    EXPECT_EQ(max_abs_diff(sync_raw.intensity, raws[std::size_t(i)].intensity), 0.0f) << "frame " << i;
    EXPECT_EQ(max_abs_diff(sync.dolp, outs[std::size_t(i)].dolp), 0.0f) << "frame " << i;
  }
}

TEST(PfadnEngine, TwoEnginesShareOnePool) {
  auto pool = std::make_shared<ThreadPool>(2);
  auto a = make_engine(random_model(1), 32, 0, pool);
  auto b = make_engine(random_model(2), 32, 0, pool);
  const ImageF mosaic = random_mosaic(64, 64, 3);
  PolarPlanes pa, pb, pa2;
  std::atomic<int> done{0};
  ASSERT_TRUE(a->submit(mosaic, MosaicPhase{}, pa, nullptr, [&] { ++done; }).ok());
  ASSERT_TRUE(b->submit(mosaic, MosaicPhase{}, pb, nullptr, [&] { ++done; }).ok());
  pool->wait_idle();
  EXPECT_EQ(done.load(), 2);
  ASSERT_TRUE(a->run(mosaic, MosaicPhase{}, pa2).ok());
  EXPECT_EQ(max_abs_diff(pa.s0, pa2.s0), 0.0f);
  EXPECT_GT(max_abs_diff(pa.s0, pb.s0), 0.0f); // different weights, different result
}

TEST(PfadnEngine, RejectsBadInputWithAMessage) {
  auto engine = make_engine(random_model(4));
  PolarPlanes out;
  auto msg = [&](int w, int h) { return engine->run(ImageF(w, h, 0.5f), MosaicPhase{}, out).message(); };
  EXPECT_NE(msg(31, 40).find("even"), std::string::npos);
  EXPECT_NE(msg(2, 2).find("at least 4x4"), std::string::npos);
  EXPECT_NE(msg(0, 0).find("even"), std::string::npos);
  EXPECT_TRUE(engine->run(ImageF(4, 4, 0.5f), MosaicPhase{}, out).ok());

  EngineOptions bad;
  bad.tile_width = 7;
  auto e = Engine::create(random_model(4), bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.message().find("tile width 7"), std::string::npos);
  EngineOptions no_kernels; // kernels are required: no process-wide default
  auto e0 = Engine::create(random_model(4), no_kernels);
  ASSERT_FALSE(e0.ok());
  EXPECT_NE(e0.message().find("no kernels"), std::string::npos) << e0.message();
  no_kernels.kernels = reference_layers();
  no_kernels.kernels.polar_math = nullptr;
  auto e1 = Engine::create(random_model(4), no_kernels);
  ASSERT_FALSE(e1.ok());
  EXPECT_NE(e1.message().find("polar_math"), std::string::npos) << e1.message();
  Model broken = random_model(4);
  broken.tensors.pop_back();
  auto e2 = Engine::create(broken);
  ASSERT_FALSE(e2.ok());
  EXPECT_NE(e2.message().find("missing"), std::string::npos);
}

TEST(PfadnEngine, OutputsAreInPhysicalUnitsAndRanges) {
  Model model = random_model(6);
  model.intensity_meaning = IntensityMeaning::HalfS0;
  auto engine = make_engine(model);
  const ImageF mosaic = random_mosaic(60, 44, 2);
  PolarPlanes out;
  RawOutputs raw;
  ASSERT_TRUE(engine->run(mosaic, MosaicPhase{}, out, &raw).ok());
  for (std::size_t i = 0; i < out.s0.size(); ++i) {
    EXPECT_FLOAT_EQ(out.s0.data()[i], std::max(2.0f * raw.intensity.data()[i], 0.0f));
    const float a = out.aolp.data()[i], d = out.dolp.data()[i];
    ASSERT_GE(a, -1.5707964f);
    ASSERT_LT(a, 1.5707964f);
    ASSERT_GE(d, 0.0f);
    ASSERT_LE(d, 1.0f);
    EXPECT_NEAR(a, std::remainder(-0.5 * std::atan2(raw.v.data()[i], raw.u.data()[i]), M_PI), 1e-5);
    const float s0 = out.s0.data()[i];
    EXPECT_NEAR(out.s1.data()[i], s0 * d * std::cos(2 * a), 1e-5);
    EXPECT_NEAR(out.s2.data()[i], s0 * d * std::sin(2 * a), 1e-5);
  }
}

TEST(PfadnDemosaicer, LoadsAModelFileAndReportsBadOnes) {
  auto missing = make_pfadn_demosaicer("/nonexistent/model.pfadn");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.message().find("/nonexistent/model.pfadn"), std::string::npos);
}

} // namespace
