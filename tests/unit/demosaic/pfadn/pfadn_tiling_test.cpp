// Seam-free tiling: stitched tiles equal whole-image inference, for the default tile,
// awkward tiles and awkward image sizes; the tile plan and grid; bounded scratch and its
// channel counts.
#include <gtest/gtest.h>

#include "demosaic/pfadn/engine.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar;
using namespace polar::pfadn;
using namespace pfadn_test;

std::unique_ptr<Engine> make_engine(const Model &model, int tile_w, int tile_h, int threads = 2) {
  EngineOptions o;
  o.tile_width = tile_w;
  o.tile_height = tile_h;
  o.threads = threads;
  o.kernels = reference_layers();
  auto e = Engine::create(model, o);
  EXPECT_TRUE(e.ok()) << e.message();
  return e ? std::move(*e) : nullptr;
}

float max_aolp_diff(const ImageF &a, const ImageF &b) {
  float worst = 0.0f;
  for (std::size_t i = 0; i < a.size(); ++i) {
    float d = std::abs(a.data()[i] - b.data()[i]);
    d = std::min(d, 3.14159265f - d); // AoLP is periodic in pi
    worst = std::max(worst, d);
  }
  return worst;
}

void expect_same(const PolarPlanes &a, const RawOutputs &ra, const PolarPlanes &b, const RawOutputs &rb,
                 const std::string &what) {
  int x = 0, y = 0;
  EXPECT_LE(max_abs_diff(ra.intensity, rb.intensity, &x, &y), 1e-5f) << what << " raw intensity at " << x << "," << y;
  EXPECT_LE(max_abs_diff(ra.u, rb.u, &x, &y), 1e-5f) << what << " u at " << x << "," << y;
  EXPECT_LE(max_abs_diff(ra.v, rb.v, &x, &y), 1e-5f) << what << " v at " << x << "," << y;
  EXPECT_LE(max_abs_diff(a.s0, b.s0, &x, &y), 1e-5f) << what << " s0 at " << x << "," << y;
  EXPECT_LE(max_abs_diff(a.s1, b.s1, &x, &y), 1e-5f) << what << " s1 at " << x << "," << y;
  EXPECT_LE(max_abs_diff(a.s2, b.s2, &x, &y), 1e-5f) << what << " s2 at " << x << "," << y;
  EXPECT_LE(max_abs_diff(a.dolp, b.dolp, &x, &y), 1e-5f) << what << " dolp at " << x << "," << y;
  EXPECT_LE(max_aolp_diff(a.aolp, b.aolp), 1e-5f) << what << " aolp";
}

struct Size {
  int width, height;
};
void PrintTo(const Size &s, std::ostream *os) { *os << s.width << "x" << s.height; }

class PfadnTiling : public ::testing::TestWithParam<Size> {};

TEST_P(PfadnTiling, StitchedTilesEqualWholeImage) {
  const Size s = GetParam();
  const Model model = random_model(7);
  const ImageF mosaic = random_mosaic(s.width, s.height, 11);
  // Whole-image inference: one tile covering everything.
  auto whole_engine = make_engine(model, std::max(s.width, 8), std::max(s.height, 8), 1);
  ASSERT_TRUE(whole_engine);
  PolarPlanes whole;
  RawOutputs whole_raw;
  ASSERT_TRUE(whole_engine->run(mosaic, MosaicPhase{}, whole, &whole_raw).ok());

  // The outputs must not be degenerate, or equality would prove nothing.
  float lo = INFINITY, hi = -INFINITY;
  for (float v : whole_raw.intensity.span()) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi - lo, 1e-2f);

  std::vector<Size> tiles = {Size{128, 128}, Size{40, 56}, Size{66, 30}};
  if (s.width * s.height <= 40000)
    tiles.push_back(Size{8, 8}); // the smallest tile: almost all halo
  for (Size tile : tiles) {
    auto engine = make_engine(model, tile.width, tile.height);
    ASSERT_TRUE(engine);
    PolarPlanes tiled;
    RawOutputs tiled_raw;
    ASSERT_TRUE(engine->run(mosaic, MosaicPhase{}, tiled, &tiled_raw).ok());
    expect_same(whole, whole_raw, tiled, tiled_raw,
                std::to_string(s.width) + "x" + std::to_string(s.height) + " in tiles of " +
                    std::to_string(tile.width) + "x" + std::to_string(tile.height));
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, PfadnTiling,
                         ::testing::Values(Size{150, 100}, Size{100, 150}, Size{2448, 40}, Size{262, 198},
                                           Size{4, 4}, Size{6, 10}, Size{130, 132}),
                         [](const auto &info) {
                           return std::to_string(info.param.width) + "x" + std::to_string(info.param.height);
                         });

TEST(PfadnTilingReal, AuthorsWeightsStitchSeamlessly) {
  PFADN_REQUIRE_SHARED(models_dir() / "PFADN_camera_model_14_11.h5");
  const Model &model = imported_model("PFADN_camera_model_14_11");
  const ImageF mosaic = random_mosaic(200, 136, 5);
  auto whole_engine = make_engine(model, 200, 136, 1);
  auto tiled_engine = make_engine(model, 40, 56);
  PolarPlanes whole, tiled;
  RawOutputs whole_raw, tiled_raw;
  ASSERT_TRUE(whole_engine->run(mosaic, MosaicPhase{}, whole, &whole_raw).ok());
  ASSERT_TRUE(tiled_engine->run(mosaic, MosaicPhase{}, tiled, &tiled_raw).ok());
  expect_same(whole, whole_raw, tiled, tiled_raw, "camera model, tiles 40x56");
}

TEST(PfadnTilePlan, WindowsStayInsideTheImageAndCoverTheTile) {
  for (int len : {4, 6, 40, 100, 256, 2448})
    for (int tile : {8, 40, 128}) {
      for (int begin = 0; begin < len; begin += tile) {
        const Span out{begin, std::min(begin + tile, len)};
        const AxisPlan p = plan_axis(out, len);
        SCOPED_TRACE("len " + std::to_string(len) + " tile " + std::to_string(out.begin) + ".." +
                     std::to_string(out.end));
        for (int t = 0; t < kTileTensorCount; ++t) {
          const bool cells = t != kMosaicIn && t != kBlock0 && t != kAngUp && t != kUV && t != kIntensity;
          const int limit = cells ? len / 2 : len;
          EXPECT_GE(p.computed[t].begin, 0) << t;
          EXPECT_LE(p.computed[t].end, limit) << t;
          EXPECT_LE(p.window[t].begin, p.computed[t].begin) << t;
          EXPECT_GE(p.window[t].end, p.computed[t].end) << t;
        }
        EXPECT_EQ(p.window[kBlock0].begin % 2, 0); // parity is preserved
        EXPECT_EQ(p.window[kUV], out);
        EXPECT_EQ(p.at_end, p.window[kCube].end == len / 2);
        if (out.end == len) {
          EXPECT_TRUE(p.at_end);
        }
        if (p.at_end) { // the border rule's source row is present
          EXPECT_LE(p.window[kBlock0].begin, len - 3);
        }
      }
    }
}

TEST(PfadnTilePlan, HaloMatchesTheReceptiveField) {
  // A tile in the middle of a large image reads the mosaic exactly as far as the
  // network reaches from its pixels: -11..+12 from odd pixels (-10..+11 from even ones),
  // so from the first odd pixel out.begin + 1 to the last pixel out.end - 1 (odd).
  const Span out{1000, 1128};
  const AxisPlan p = plan_axis(out, 4000);
  EXPECT_EQ(p.window[kMosaicIn].begin, out.begin + 1 - kIntensityReachBefore);
  EXPECT_EQ(p.window[kMosaicIn].end, out.end - 1 + kIntensityReachAfter + 1);
}

TEST(PfadnTileGrid, CoversTheImageWithEvenBalancedTiles) {
  for (auto [w, h, tw, th] : {std::array{2448, 2048, 128, 128}, std::array{2448, 2040, 128, 128},
                              std::array{100, 150, 40, 56}, std::array{130, 4, 128, 128}, std::array{4, 4, 8, 8}}) {
    const auto tiles = make_tile_grid(w, h, tw, th);
    ImageU8 covered(w, h, 0);
    for (const auto &t : tiles) {
      EXPECT_EQ(t[0].begin % 2, 0);
      EXPECT_EQ(t[1].begin % 2, 0);
      EXPECT_EQ(t[0].size() % 2, 0);
      EXPECT_EQ(t[1].size() % 2, 0);
      EXPECT_LE(t[0].size(), tw);
      EXPECT_LE(t[1].size(), th);
      EXPECT_GE(t[0].size(), std::min(tw, w) / 2); // no sliver tiles
      for (int y = t[1].begin; y < t[1].end; ++y)
        for (int x = t[0].begin; x < t[0].end; ++x)
          ++covered.at(x, y);
    }
    for (auto c : covered.span())
      ASSERT_EQ(c, 1);
  }
}

TEST(PfadnScratch, IsAllocatedOnceAndNeverGrows) {
  const Model model = random_model(3);
  auto engine = make_engine(model, 64, 48);
  ASSERT_TRUE(engine);
  const std::size_t before = engine->scratch_bytes_per_worker();
  EXPECT_GT(before, 0u);
  EXPECT_LT(before, 16u << 20); // bounded by the tile size, not the frame size
  for (Size s : {Size{300, 200}, Size{64, 48}, Size{2, 2} /* rejected */, Size{250, 66}}) {
    PolarPlanes out;
    const ImageF mosaic = random_mosaic(s.width, s.height, 1);
    (void)engine->run(mosaic, MosaicPhase{}, out);
  }
  EXPECT_EQ(engine->scratch_bytes_per_worker(), before);
}

// Each tile tensor has the channels of the layer that produces it (network.h), and the
// pixel stride of the kernels' data layout (kernels/pfadn_layers.h).
TEST(PfadnScratch, TensorChannelsComeFromTheNetworkDescription) {
  EXPECT_EQ(tensor_channels(kMosaicIn), 1);
  EXPECT_EQ(tensor_channels(kBlock0), kFeatureChannels);
  EXPECT_EQ(tensor_channels(kCube), kCubeChannels);
  for (TileTensor t : {kInt1, kInt2, kInt3, kInt4, kInt5, kAng1, kAng2})
    EXPECT_EQ(tensor_channels(t), 12) << t;
  EXPECT_EQ(tensor_channels(kInt6), kCubeChannels);
  EXPECT_EQ(tensor_channels(kAng3), layer(kAngConv2).out_channels);
  EXPECT_EQ(tensor_channels(kAngUp), layer(kAngHeadU).in_channels);
  EXPECT_EQ(tensor_channels(kUV), 2);
  EXPECT_EQ(tensor_channels(kIntensity), 1);
  EXPECT_EQ(tensor_channels(kDolpCells), 1);
  EXPECT_EQ(tensor_pixel_stride(kInt1), 16);
  EXPECT_EQ(tensor_pixel_stride(kAng3), 8);
  EXPECT_EQ(tensor_pixel_stride(kCube), 64);
  EXPECT_EQ(tensor_pixel_stride(kUV), 2);
  EXPECT_EQ(tensor_pixel_stride(kIntensity), 1);
}

} // namespace
