// Every compiled PFADN kernel tier (kernels/pfadn_layers.h) against the scalar reference
// (kernels/reference/pfadn_layers.h) on awkward shapes: widths that are no multiple of
// any vector or register block, every channel count the network uses and a few it does
// not, ReLU on and off. Inputs carry NaN in their padding lanes and in a guard band
// around the window, so a kernel that reads either fails; outputs start as a sentinel
// around the view, so a kernel that writes outside it (or skips the zero padding lanes)
// fails. A tier this CPU cannot run is skipped, not passed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <optional>
#include <vector>

#include "demosaic/pfadn/engine.h"
#include "kernels/kernel_set.h"
#include "kernels/pfadn_layers.h"
#include "kernels/reference/pfadn_layers.h"
#include "layer_test_tensors.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar::pfadn;
using namespace polar::kernels;
using namespace polar::kernels::layer_test;
using polar::kernels::layer_test::Tensor; // not polar::pfadn::Tensor (a model tensor)

// Compares whole buffers (guard band and padding lanes included); the first mismatch
// is reported with its position.
::testing::AssertionResult same_buffers(const Tensor &ref, const Tensor &got) {
  for (std::size_t i = 0; i < ref.buffer.size(); ++i) {
    const float r = ref.buffer[i], g = got.buffer[i];
    const bool ok = (r == kSentinel || g == kSentinel) ? r == g : close(r, g);
    if (!ok)
      return ::testing::AssertionFailure() << "mismatch at " << ref.where(i) << ": reference " << r << ", tier " << g;
  }
  return ::testing::AssertionSuccess();
}

std::string describe_tier(CpuTier t) { return std::string(polar::kernels::tier_name(t)); }

class PfadnLayersTest : public ::testing::TestWithParam<CpuTier> {
protected:
  void SetUp() override {
    if (!polar::kernels::tier_supported(GetParam()))
      GTEST_SKIP() << "this CPU does not support the " << describe_tier(GetParam()) << " tier";
    set_ = kernel_set_for(GetParam());
    if (!set_)
      GTEST_SKIP() << "the " << describe_tier(GetParam()) << " tier was not compiled by this toolchain";
  }
  const PfadnLayerKernels &tier() const { return *set_->pfadn_layers; }
  const KernelSet &tier_set() const { return *set_; }

private:
  std::optional<KernelSet> set_;
};

// ---------------------------------------------------------------------------------
// conv2d

struct ConvCase {
  int k, cin, cout, width, height;
  bool relu;
  int in_stride = 0; // 0: round_up_channels(cin)
};

void check_conv(const PfadnLayerKernels &tier, const ConvCase &c, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << "conv " << c.k << "x" << c.k << " " << c.cin << "->" << c.cout << " out "
                                    << c.width << "x" << c.height << (c.relu ? " relu" : " linear"));
  std::mt19937 rng(seed);
  const int in_ps = c.in_stride ? c.in_stride : round_up_channels(c.cin);
  const Tensor in = random_input(c.width + c.k - 1, c.height + c.k - 1, c.cin, in_ps, rng);
  const Weights w(c.k, c.cin, c.cout, rng);
  const int out_ps = c.cout <= 2 ? c.cout : round_up_channels(c.cout);
  Tensor ref(c.width, c.height, c.cout, out_ps, kSentinel), got(c.width, c.height, c.cout, out_ps, kSentinel);
  Conv2dArgs a;
  a.in = in.view;
  a.weights = &w.w;
  a.relu = c.relu;
  a.out = ref.view;
  reference::conv2d(a);
  a.out = got.view;
  tier.conv2d(a);
  EXPECT_TRUE(same_buffers(ref, got));
}

TEST_P(PfadnLayersTest, Conv2dMatchesTheReferenceOnAwkwardShapes) {
  unsigned seed = 1;
  for (int k : {1, 3, 5})
    for (int cin : {1, 8, 12, 16, 64})
      for (int cout : {1, 2, 8, 12, 16, 64})
        for (int width : {1, 3, 7, 9, 17, 33}) {
          const int height = 1 + (width + cin + k) % 3;
          check_conv(tier(), {k, cin, cout, width, height, (seed & 1) != 0}, seed);
          ++seed;
        }
}

TEST_P(PfadnLayersTest, Conv2dMatchesTheReferenceOnTheNetworksLayers) {
  // The layers of the network at tile-like sizes (kernels/pfadn_layers.h, demosaic/pfadn/tile_plan.h).
  const ConvCase cases[] = {
      {1, 64, 12, 77, 5, true},  // int.shrink, ang.reduce
      {3, 12, 12, 75, 4, true},  // int.map1..4, ang.conv1
      {1, 12, 64, 70, 3, true},  // int.expand
      {3, 12, 8, 41, 6, true},   // ang.conv2
      {5, 8, 2, 133, 3, false},  // the merged u, v heads
      {5, 8, 2, 16, 2, false},   // ... exactly one block
      {5, 8, 1, 21, 2, false},   // one head alone
      {3, 16, 16, 30, 3, true},  // a 16-channel map
      {1, 1, 16, 19, 2, true, 1}, // a 1-channel plane with pixel stride 1
      {3, 2, 12, 19, 2, true, 2}, // a 2-channel map with pixel stride 2
      {3, 20, 24, 13, 2, false}, // channel counts that are no multiple of 8 or 16
      {3, 64, 64, 11, 2, true},  // the widest layer the reference takes (64 outputs)
  };
  unsigned seed = 1000;
  for (const ConvCase &c : cases)
    check_conv(tier(), c, seed++);
}

// ---------------------------------------------------------------------------------
// The planar convs (conv2d_planar, conv2d_hwc_to_planar, conv2d_planar_to_hwc)

// A planar tensor inside a buffer with a guard band of kGuard pixels around every plane,
// rows padded past the guard and planes spaced by a few more floats (so that a kernel
// that assumes a packed layout fails).
struct PlanarTensor {
  std::vector<float> buffer;
  PlanarView view;
  PlanarTensor(int width, int height, int channels, float fill) {
    view.width = width;
    view.height = height;
    view.channels = channels;
    view.row_stride = round_up_row(width + 2 * kGuard) + 3;
    view.plane_stride = (height + 2 * kGuard) * view.row_stride + 5;
    buffer.assign(std::size_t(view.plane_stride) * std::max(channels, 1), fill);
    view.data = buffer.data() + kGuard * view.row_stride + kGuard;
  }
  std::string where(std::size_t i) const {
    const long plane = long(i) / view.plane_stride, rest = long(i) % view.plane_stride;
    std::ostringstream s;
    s << "x=" << rest % view.row_stride - kGuard << " y=" << rest / view.row_stride - kGuard << " channel=" << plane;
    return s.str();
  }
};

PlanarTensor random_planar(int width, int height, int channels, std::mt19937 &rng) {
  PlanarTensor t(width, height, channels, kNaN);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int c = 0; c < channels; ++c)
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
        *t.view.at(x, y, c) = u(rng);
  return t;
}

template <class T>
::testing::AssertionResult same_buffers_of(const T &ref, const T &got) {
  for (std::size_t i = 0; i < ref.buffer.size(); ++i) {
    const float r = ref.buffer[i], g = got.buffer[i];
    const bool ok = (r == kSentinel || g == kSentinel) ? r == g : close(r, g);
    if (!ok)
      return ::testing::AssertionFailure() << "mismatch at " << ref.where(i) << ": reference " << r << ", tier " << g;
  }
  return ::testing::AssertionSuccess();
}

enum class Layouts { PlanarToPlanar, HwcToPlanar, PlanarToHwc };

void check_planar_conv(const PfadnLayerKernels &tier, Layouts layouts, const ConvCase &c, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << (layouts == Layouts::PlanarToPlanar ? "planar->planar"
                                        : layouts == Layouts::HwcToPlanar  ? "hwc->planar"
                                                                           : "planar->hwc")
                                    << " conv " << c.k << "x" << c.k << " " << c.cin << "->" << c.cout << " out "
                                    << c.width << "x" << c.height << (c.relu ? " relu" : " linear"));
  std::mt19937 rng(seed);
  const int in_w = c.width + c.k - 1, in_h = c.height + c.k - 1;
  const Weights w(c.k, c.cin, c.cout, rng);
  if (layouts == Layouts::PlanarToPlanar) {
    const PlanarTensor in = random_planar(in_w, in_h, c.cin, rng);
    PlanarTensor ref(c.width, c.height, c.cout, kSentinel), got(c.width, c.height, c.cout, kSentinel);
    PlanarConvArgs a;
    a.in = in.view;
    a.weights = &w.w;
    a.relu = c.relu;
    a.out = ref.view;
    reference::conv2d_planar(a);
    a.out = got.view;
    tier.conv2d_planar(a);
    EXPECT_TRUE(same_buffers_of(ref, got));
  } else if (layouts == Layouts::HwcToPlanar) {
    const Tensor in = random_input(in_w, in_h, c.cin, c.in_stride ? c.in_stride : round_up_channels(c.cin), rng);
    PlanarTensor ref(c.width, c.height, c.cout, kSentinel), got(c.width, c.height, c.cout, kSentinel);
    HwcToPlanarConvArgs a;
    a.in = in.view;
    a.weights = &w.w;
    a.relu = c.relu;
    a.out = ref.view;
    reference::conv2d_hwc_to_planar(a);
    a.out = got.view;
    tier.conv2d_hwc_to_planar(a);
    EXPECT_TRUE(same_buffers_of(ref, got));
  } else {
    const PlanarTensor in = random_planar(in_w, in_h, c.cin, rng);
    const int out_ps = c.cout <= 2 ? c.cout : round_up_channels(c.cout);
    Tensor ref(c.width, c.height, c.cout, out_ps, kSentinel), got(c.width, c.height, c.cout, out_ps, kSentinel);
    PlanarToHwcConvArgs a;
    a.in = in.view;
    a.weights = &w.w;
    a.relu = c.relu;
    a.out = ref.view;
    reference::conv2d_planar_to_hwc(a);
    a.out = got.view;
    tier.conv2d_planar_to_hwc(a);
    EXPECT_TRUE(same_buffers(ref, got));
  }
}

TEST_P(PfadnLayersTest, PlanarConvsMatchTheReferenceOnAwkwardShapes) {
  // Widths around one and two vectors and the register blocks of every tier, every
  // output-channel grouping (12, 8, 4 and their mixes), kernel sizes 1, 3 and 5.
  unsigned seed = 5000;
  for (Layouts l : {Layouts::PlanarToPlanar, Layouts::HwcToPlanar, Layouts::PlanarToHwc})
    for (int k : {1, 3, 5})
      for (int cin : {1, 8, 12, 64})
        for (int cout : {1, 3, 8, 12, 13, 20, 24, 64})
          for (int width : {1, 5, 15, 16, 17, 33, 47, 49, 97}) {
            const int height = 1 + (width + cin + k + cout) % 3;
            check_planar_conv(tier(), l, {k, cin, cout, width, height, (seed & 1) != 0}, seed);
            ++seed;
          }
}

TEST_P(PfadnLayersTest, PlanarConvsMatchTheReferenceOnTheNetworksLayers) {
  unsigned seed = 6000;
  check_planar_conv(tier(), Layouts::PlanarToPlanar, {3, 12, 12, 75, 4, true}, seed++); // int.map1..4, ang.conv1
  check_planar_conv(tier(), Layouts::PlanarToPlanar, {3, 12, 12, 138, 3, true}, seed++); // a wider tile
  // Row tails of 1..8 pixels past whole vectors, even and odd heights: the avx512 tier
  // computes two rows' tails in one vector.
  for (int width : {17, 18, 20, 22, 24, 66, 68, 70, 72})
    for (int height : {2, 5}) {
      const bool relu = (seed & 1) != 0;
      check_planar_conv(tier(), Layouts::PlanarToPlanar, {3, 12, 12, width, height, relu}, seed++);
    }
  check_planar_conv(tier(), Layouts::PlanarToPlanar, {3, 12, 13, 70, 3, true}, seed++); // groups 12 + 4
  check_planar_conv(tier(), Layouts::PlanarToPlanar, {1, 8, 8, 36, 4, true}, seed++);
  check_planar_conv(tier(), Layouts::HwcToPlanar, {1, 64, 24, 77, 5, true}, seed++);   // int.shrink + ang.reduce
  check_planar_conv(tier(), Layouts::HwcToPlanar, {1, 64, 12, 77, 3, true}, seed++);
  check_planar_conv(tier(), Layouts::PlanarToHwc, {1, 12, 64, 70, 3, true}, seed++);   // int.expand
  check_planar_conv(tier(), Layouts::PlanarToHwc, {3, 12, 8, 41, 6, true}, seed++);    // ang.conv2
  check_planar_conv(tier(), Layouts::PlanarToHwc, {3, 12, 8, 138, 3, false}, seed++);
}

// ---------------------------------------------------------------------------------
// mosaic_conv

struct MosaicCase {
  int cin, cout, width, height;
  bool cube; // parity-stacked quarter-resolution output (block 1) or full-resolution HWC (block 0)
  int in_stride = 0;
};

void check_mosaic(const PfadnLayerKernels &tier, const MosaicCase &c, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << "mosaic conv " << c.cin << "->" << c.cout << " " << c.width << "x" << c.height
                                    << (c.cube ? " into the parity cube" : " at full resolution"));
  std::mt19937 rng(seed);
  const int in_ps = c.in_stride ? c.in_stride : round_up_channels(c.cin);
  const Tensor in = random_input(c.width + 1, c.height + 1, c.cin, in_ps, rng);
  std::vector<Weights> weights;
  weights.reserve(4); // the views point into each element's vectors
  for (int p = 0; p < 4; ++p)
    weights.emplace_back(2, c.cin, c.cout, rng);
  const int cells_x = (c.width + 1) / 2, cells_y = (c.height + 1) / 2;
  auto make_out = [&] {
    return c.cube ? Tensor(cells_x, cells_y, 4 * c.cout, round_up_channels(4 * c.cout), kSentinel)
                  : Tensor(c.width, c.height, c.cout, round_up_channels(c.cout), kSentinel);
  };
  Tensor ref = make_out(), got = make_out();
  auto run = [&](void (*kernel)(const MosaicConvArgs &), Tensor &out) {
    MosaicConvArgs a;
    a.in = in.view;
    a.width = c.width;
    a.height = c.height;
    for (int p = 0; p < 4; ++p) {
      const int r = p >> 1, col = p & 1;
      a.weights[p] = &weights[std::size_t(p)].w;
      a.out_parity[p] = c.cube ? out.view.data + (r + 2 * col) * c.cout : out.at(col, r);
    }
    a.out_cell_row_stride = c.cube ? out.view.row_stride : 2 * out.view.row_stride;
    a.out_cell_pixel_stride = c.cube ? out.view.pixel_stride : 2 * out.view.pixel_stride;
    kernel(a);
  };
  run(reference::mosaic_conv, ref);
  run(tier.mosaic_conv, got);
  EXPECT_TRUE(same_buffers(ref, got));
}

TEST_P(PfadnLayersTest, MosaicConvMatchesTheReference) {
  unsigned seed = 2000;
  const int channels[][3] = {{1, 16, 1}, {16, 16, 0}, {8, 8, 0}, {12, 12, 0}, {1, 64, 1}, {16, 4, 0}, {3, 24, 0}};
  for (const auto &ch : channels)
    for (int width : {1, 2, 3, 7, 9, 17, 33, 40})
      for (int height : {1, 2, 5})
        for (bool cube : {false, true})
          check_mosaic(tier(), {ch[0], ch[1], width, height, cube, ch[2]}, seed++);
}

TEST_P(PfadnLayersTest, MosaicConvMatchesTheReferenceAtTileSize) {
  check_mosaic(tier(), {1, 16, 157, 6, false, 1}, 2900);
  check_mosaic(tier(), {16, 16, 154, 5, true}, 2901);
}

// ---------------------------------------------------------------------------------
// transposed_conv

void check_transposed(const PfadnLayerKernels &tier, int cin, int width, int height, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << "transposed conv " << cin << "->1 out " << width << "x" << height);
  std::mt19937 rng(seed);
  const Tensor in = random_input(width / 2 + 2, height / 2 + 2, cin, round_up_channels(cin), rng);
  std::vector<float> kernel(std::size_t(25) * cin);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (float &v : kernel)
    v = u(rng) * std::sqrt(3.0f / float(6 * cin));
  Tensor ref(width, height, 1, 1, kSentinel), got(width, height, 1, 1, kSentinel);
  TransposedConvArgs a;
  a.in = in.view;
  a.kernel = kernel.data();
  a.bias = 0.25f * u(rng);
  a.out = ref.view;
  reference::transposed_conv(a);
  a.out = got.view;
  tier.transposed_conv(a);
  EXPECT_TRUE(same_buffers(ref, got));
}

TEST_P(PfadnLayersTest, TransposedConvMatchesTheReference) {
  unsigned seed = 3000;
  for (int cin : {64, 1, 8, 12, 16, 20})
    for (int width : {2, 4, 6, 10, 14, 18, 34})
      for (int height : {2, 6})
        check_transposed(tier(), cin, width, height, seed++);
  check_transposed(tier(), 64, 142, 8, seed++); // tile-like
}

// ---------------------------------------------------------------------------------
// upsample_bilinear

void check_upsample(const PfadnLayerKernels &tier, int channels, int width, int height, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << "upsample " << channels << " channels out " << width << "x" << height);
  std::mt19937 rng(seed);
  const int in_w = width / 2 + 2, in_h = height / 2 + 2;
  const int ps = channels <= 2 ? channels : round_up_channels(channels);
  const Tensor in = random_input(in_w, in_h, channels, ps, rng);
  // Tap tables as the engine builds them: neighbours, possibly clamped (equal).
  const auto w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
  std::vector<int> x0(w), x1(w), y0(h), y1(h);
  std::vector<float> fx(w), fy(h);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int x = 0; x < width; ++x) {
    x0[std::size_t(x)] = std::min(x / 2, in_w - 1);
    x1[std::size_t(x)] = std::min(x / 2 + 1 - (x % 5 == 0), in_w - 1);
    fx[std::size_t(x)] = u(rng);
  }
  for (int y = 0; y < height; ++y) {
    y0[std::size_t(y)] = std::min(y / 2, in_h - 1);
    y1[std::size_t(y)] = std::min(y / 2 + 1, in_h - 1);
    fy[std::size_t(y)] = u(rng);
  }
  Tensor ref(width, height, channels, ps, kSentinel), got(width, height, channels, ps, kSentinel);
  UpsampleArgs a;
  a.in = in.view;
  a.x0 = x0.data();
  a.x1 = x1.data();
  a.fx = fx.data();
  a.y0 = y0.data();
  a.y1 = y1.data();
  a.fy = fy.data();
  a.out = ref.view;
  reference::upsample_bilinear(a);
  a.out = got.view;
  tier.upsample_bilinear(a);
  EXPECT_TRUE(same_buffers(ref, got));
}

TEST_P(PfadnLayersTest, UpsampleMatchesTheReference) {
  unsigned seed = 4000;
  for (int channels : {8, 1, 2, 12, 16, 20})
    for (int width : {1, 3, 7, 9, 17, 33})
      check_upsample(tier(), channels, width, 1 + width % 4, seed++);
}

// ---------------------------------------------------------------------------------
// The whole network through the engine with this tier's table.

struct EngineRun {
  polar::PolarPlanes planes;
  RawOutputs raw;
};

EngineRun run_engine(const Model &model, const KernelSet &kernels, const polar::ImageF &mosaic, int tile_w,
                     int tile_h) {
  EngineOptions o;
  o.tile_width = tile_w;
  o.tile_height = tile_h;
  o.threads = 2;
  o.kernels = kernels;
  auto engine = Engine::create(model, o);
  EXPECT_TRUE(engine) << engine.message();
  EngineRun r;
  if (engine) {
    const polar::Status s = (*engine)->run(mosaic, polar::MosaicPhase{}, r.planes, &r.raw);
    EXPECT_TRUE(s) << s.message();
  }
  return r;
}

::testing::AssertionResult same_image(const char *what, const polar::ImageF &ref, const polar::ImageF &got, float tol) {
  if (ref.width() != got.width() || ref.height() != got.height())
    return ::testing::AssertionFailure() << what << ": size differs";
  for (int y = 0; y < ref.height(); ++y)
    for (int x = 0; x < ref.width(); ++x) {
      const float r = ref.at(x, y), g = got.at(x, y);
      if (!(std::abs(g - r) <= tol * std::max(1.0f, std::abs(r))))
        return ::testing::AssertionFailure() << what << " differs at x=" << x << " y=" << y << ": reference " << r
                                             << ", tier " << g;
    }
  return ::testing::AssertionSuccess();
}

void check_engine(const KernelSet &tier, const Model &model, unsigned seed) {
  // Odd tile counts in both directions and tiles that end at awkward offsets.
  const polar::ImageF mosaic = pfadn_test::random_mosaic(110, 78, seed);
  const EngineRun ref = run_engine(model, pfadn_test::reference_layers(), mosaic, 32, 26);
  const EngineRun got = run_engine(model, tier, mosaic, 32, 26);
  EXPECT_TRUE(same_image("raw intensity", ref.raw.intensity, got.raw.intensity, 1e-5f));
  // The normalised (u, v) divides by |(u, v)|, which amplifies the heads' rounding where
  // the vector is short; the raw heads themselves are held to 1e-5 by the layer tests.
  EXPECT_TRUE(same_image("u", ref.raw.u, got.raw.u, 1e-4f));
  EXPECT_TRUE(same_image("v", ref.raw.v, got.raw.v, 1e-4f));
  EXPECT_TRUE(same_image("S0", ref.planes.s0, got.planes.s0, 1e-5f));
}

TEST_P(PfadnLayersTest, EngineWithThisTierEqualsTheReferenceEngine) {
  check_engine(tier_set(), pfadn_test::random_model(7), 11);
}

TEST_P(PfadnLayersTest, EngineWithThisTierEqualsTheReferenceEngineWithTheAuthorsWeights) {
  const auto path = pfadn_test::models_dir() / "PFADN_camera_model_14_11.h5";
  PFADN_REQUIRE_SHARED(path);
  check_engine(tier_set(), pfadn_test::imported_model("PFADN_camera_model_14_11"), 12);
}

INSTANTIATE_TEST_SUITE_P(Tiers, PfadnLayersTest, ::testing::Values(CpuTier::Generic, CpuTier::Avx2, CpuTier::Avx512),
                         [](const ::testing::TestParamInfo<CpuTier> &i) { return describe_tier(i.param); });

TEST(PfadnLayerTiers, TheSelectedTableIsACompiledSupportedTier) {
  const KernelSet set = select_kernel_set();
  ASSERT_NE(set.pfadn_layers, nullptr);
  const auto tier = parse_tier(set.pfadn_layers->name);
  ASSERT_TRUE(tier.has_value()) << set.pfadn_layers->name;
  EXPECT_TRUE(tier_supported(*tier));
  EXPECT_EQ(*tier, set.tier);
  EXPECT_EQ(std::string(pfadn_layers_reference().name), "reference");
}

} // namespace
