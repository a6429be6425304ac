// The bf16 PFADN layers (kernels/pfadn_layers_bf16.h) against their scalar twin
// (kernels/reference/pfadn_layers_bf16.h) on awkward shapes, with NaN in padding lanes and
// guard bands and a sentinel around every output, as the fp32 tiers are tested
// (pfadn_layers_test.cpp). The twin rounds exactly the inputs and weights the kernel
// rounds; a product of two bf16 values is exact in fp32, so the two differ only in the
// order of the fp32 additions — as an fp32 tier differs from the fp32 reference — and the
// same 1e-5 relative tolerance holds. Then: the twin against fp32 within the bound of
// bf16 rounding, the uncovered shapes bit for bit the fp32 kernels, the whole engine in
// bf16 against its twin and within a stated bound of fp32, and the factory's precision.
// Skipped (not passed) on a CPU without AVX512_BF16 or a build without the kernels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "demosaic/demosaic_factory.h"
#include "demosaic/pfadn/engine.h"
#include "kernels/cpu_tier.h"
#include "kernels/kernel_set.h"
#include "kernels/pfadn_layers_bf16.h"
#include "kernels/reference/pfadn_layers.h"
#include "kernels/reference/pfadn_layers_bf16.h"
#include "layer_test_tensors.h"
#include "pfadn_test_support.h"

namespace {

using namespace polar::kernels;
using namespace polar::pfadn;
using namespace polar::kernels::layer_test;
using polar::kernels::layer_test::Tensor; // not polar::pfadn::Tensor (a model tensor)

// `exact`: bit for bit (the sentinel included); else within close().
::testing::AssertionResult same_buffers(const Tensor &ref, const Tensor &got, bool exact = false) {
  for (std::size_t i = 0; i < ref.buffer.size(); ++i) {
    const float r = ref.buffer[i], g = got.buffer[i];
    const bool ok = (exact || r == kSentinel || g == kSentinel) ? std::memcmp(&r, &g, sizeof r) == 0 : close(r, g);
    if (!ok)
      return ::testing::AssertionFailure() << "mismatch at " << ref.where(i) << ": reference " << r << ", bf16 " << g;
  }
  return ::testing::AssertionSuccess();
}

class Bf16Test : public ::testing::Test {
protected:
  void SetUp() override {
    if (!cpu_has_avx512_bf16())
      GTEST_SKIP() << "this CPU has no AVX512_BF16";
    table_ = pfadn_layers_avx512_bf16();
    if (!table_)
      GTEST_SKIP() << "this build did not compile the AVX512_BF16 kernels";
  }
  const PfadnLayerKernels &bf16() const { return *table_; }

private:
  const PfadnLayerKernels *table_ = nullptr;
};

// ---------------------------------------------------------------------------------
// Rounding

std::uint16_t bits_of(float v) {
  std::uint32_t u = 0;
  std::memcpy(&u, &v, sizeof u);
  return std::uint16_t(u >> 16);
}

float from_bits(std::uint32_t u) {
  float v = 0.0f;
  std::memcpy(&v, &u, sizeof v);
  return v;
}

TEST(Bf16Rounding, RoundsToNearestTiesToEvenFlushesDenormalsAndKeepsNaN) {
  EXPECT_EQ(bf16_bits(1.0f), bits_of(1.0f));
  EXPECT_EQ(bf16_bits(-2.5f), bits_of(-2.5f));
  // 1 + 2^-8 is half-way between 1 and 1 + 2^-7: ties to the even one (1).
  EXPECT_EQ(round_to_bf16(1.0f + 0x1p-8f), 1.0f);
  // 1 + 3 * 2^-8 is half-way between 1 + 2^-7 and 1 + 2^-6: ties to even (1 + 2^-6).
  EXPECT_EQ(round_to_bf16(1.0f + 3 * 0x1p-8f), 1.0f + 0x1p-6f);
  EXPECT_EQ(round_to_bf16(1.0f + 0x1p-8f + 0x1p-20f), 1.0f + 0x1p-7f); // above half-way: up
  EXPECT_EQ(round_to_bf16(from_bits(0x3f80ffffu)), 1.0f + 0x1p-7f);
  EXPECT_EQ(round_to_bf16(std::numeric_limits<float>::max()), std::numeric_limits<float>::infinity());
  EXPECT_EQ(bf16_bits(from_bits(0x00000001u)), 0x0000u);  // denormal -> +0
  EXPECT_EQ(bf16_bits(from_bits(0x80400000u)), 0x8000u);  // denormal -> -0
  EXPECT_TRUE(std::isnan(round_to_bf16(kNaN)));
  EXPECT_TRUE(std::isnan(round_to_bf16(from_bits(0x7f800001u)))); // a NaN that would round to infinity
  EXPECT_EQ(round_to_bf16(std::numeric_limits<float>::infinity()), std::numeric_limits<float>::infinity());
}

// ---------------------------------------------------------------------------------
// conv2d

struct ConvCase {
  int k, cin, cout, width, height;
  bool relu;
  int in_stride = 0;
};

struct ConvRun {
  Tensor in, ref, got;
  Weights w;
};

void check_conv(void (*kernel)(const Conv2dArgs &), void (*oracle)(const Conv2dArgs &), const ConvCase &c,
                unsigned seed, bool exact = false) {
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
  oracle(a);
  a.out = got.view;
  kernel(a);
  EXPECT_TRUE(same_buffers(ref, got, exact));
}

TEST_F(Bf16Test, Conv2dMatchesItsTwinOnAwkwardShapes) {
  unsigned seed = 1;
  for (int k : {1, 3, 5})
    for (int cin : {1, 2, 3, 8, 12, 16, 64})
      for (int cout : {1, 2, 8, 12, 16, 24, 64})
        for (int width : {1, 3, 7, 9, 17, 33}) {
          const int height = 1 + (width + cin + k) % 3;
          check_conv(bf16().conv2d, reference_bf16::conv2d, {k, cin, cout, width, height, (seed & 1) != 0}, seed);
          ++seed;
        }
}

TEST_F(Bf16Test, Conv2dMatchesItsTwinOnTheNetworksLayers) {
  const ConvCase cases[] = {
      {1, 64, 12, 77, 5, true},   // int.shrink, ang.reduce (bf16)
      {3, 12, 12, 75, 4, true},   // int.map1..4, ang.conv1 (fp32: kBf16MinConvInChannels)
      {1, 12, 64, 70, 3, true},   // int.expand (fp32)
      {3, 12, 8, 41, 6, true},    // ang.conv2 (fp32)
      {5, 8, 2, 133, 3, false},   // the merged u, v heads (fp32)
      {3, 16, 16, 30, 3, true},   // a 16-channel map
      {3, 2, 12, 19, 2, true, 2}, // a 2-channel map with pixel stride 2
      {3, 20, 24, 13, 2, false},  // channel counts that are no multiple of 8 or 16
      {3, 64, 64, 11, 2, true},   // the widest layer the reference takes
      {3, 16, 12, 1100, 2, true}, // wider than one ring chunk (column chunks)
      {1, 64, 64, 700, 2, true},  // ... with 32 pairs per pixel
      {7, 64, 16, 40, 2, true},   // the most taps covered
  };
  unsigned seed = 1000;
  for (const ConvCase &c : cases)
    check_conv(bf16().conv2d, reference_bf16::conv2d, c, seed++);
}

TEST_F(Bf16Test, UncoveredConvShapesAreTheFp32KernelBitForBit) {
  const PfadnLayerKernels &fp32 = *pfadn_layers_avx512();
  const ConvCase cases[] = {
      {5, 8, 2, 133, 3, false},  // the heads: cout <= 4
      {5, 8, 1, 21, 2, false},
      {1, 1, 16, 19, 2, true, 1}, // one input channel
      {3, 12, 12, 75, 4, true},   // fewer than kBf16MinConvInChannels
      {1, 12, 64, 70, 3, true},
  };
  unsigned seed = 1500;
  for (const ConvCase &c : cases)
    check_conv(bf16().conv2d, fp32.conv2d, c, seed++, true);
}

// ---------------------------------------------------------------------------------
// mosaic_conv

struct MosaicCase {
  int cin, cout, width, height;
  bool cube;
  int in_stride = 0;
};

void check_mosaic(void (*kernel)(const MosaicConvArgs &), void (*oracle)(const MosaicConvArgs &),
                  const MosaicCase &c, unsigned seed, bool exact = false) {
  SCOPED_TRACE(::testing::Message() << "mosaic conv " << c.cin << "->" << c.cout << " " << c.width << "x" << c.height
                                    << (c.cube ? " into the parity cube" : " at full resolution"));
  std::mt19937 rng(seed);
  const int in_ps = c.in_stride ? c.in_stride : round_up_channels(c.cin);
  const Tensor in = random_input(c.width + 1, c.height + 1, c.cin, in_ps, rng);
  std::vector<Weights> weights;
  weights.reserve(4);
  for (int p = 0; p < 4; ++p)
    weights.emplace_back(2, c.cin, c.cout, rng);
  const int cells_x = (c.width + 1) / 2, cells_y = (c.height + 1) / 2;
  auto make_out = [&] {
    return c.cube ? Tensor(cells_x, cells_y, 4 * c.cout, round_up_channels(4 * c.cout), kSentinel)
                  : Tensor(c.width, c.height, c.cout, round_up_channels(c.cout), kSentinel);
  };
  Tensor ref = make_out(), got = make_out();
  auto run = [&](void (*k)(const MosaicConvArgs &), Tensor &out) {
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
    k(a);
  };
  run(oracle, ref);
  run(kernel, got);
  EXPECT_TRUE(same_buffers(ref, got, exact));
}

TEST_F(Bf16Test, MosaicConvMatchesItsTwin) {
  unsigned seed = 2000;
  const int channels[][3] = {{16, 16, 0}, {8, 8, 0}, {12, 12, 0}, {16, 4, 0}, {3, 24, 0}, {2, 16, 2}, {16, 64, 0}};
  for (const auto &ch : channels)
    for (int width : {1, 2, 3, 7, 9, 17, 33, 40})
      for (int height : {1, 2, 5})
        for (bool cube : {false, true})
          check_mosaic(bf16().mosaic_conv, reference_bf16::mosaic_conv, {ch[0], ch[1], width, height, cube, ch[2]},
                       seed++);
}

TEST_F(Bf16Test, MosaicConvMatchesItsTwinAtTileSizeAndBeyondOneChunk) {
  check_mosaic(bf16().mosaic_conv, reference_bf16::mosaic_conv, {16, 16, 154, 5, true}, 2901);
  check_mosaic(bf16().mosaic_conv, reference_bf16::mosaic_conv, {16, 16, 2101, 3, true}, 2902);
  check_mosaic(bf16().mosaic_conv, reference_bf16::mosaic_conv, {16, 16, 2100, 2, false}, 2903);
}

TEST_F(Bf16Test, TheOneChannelMosaicBlockIsTheFp32KernelBitForBit) {
  const PfadnLayerKernels &fp32 = *pfadn_layers_avx512();
  check_mosaic(bf16().mosaic_conv, fp32.mosaic_conv, {1, 16, 157, 6, false, 1}, 2950, true);
  check_mosaic(bf16().mosaic_conv, fp32.mosaic_conv, {1, 64, 33, 5, false, 1}, 2951, true);
}

// ---------------------------------------------------------------------------------
// The twin against fp32: the rounding's bound.

// Each product v * k of the twin is (v (1 + d1)) (k (1 + d2)) with |d1|, |d2| <= 2^-9
// (round to nearest, 8 significant bits), so the rounded sum differs from the exact one
// by at most (2^-8 + 2^-18) * sum |v k|; the fp32 sums' own rounding adds a few ulps.
TEST(Bf16Twin, DiffersFromFp32WithinTheRoundingBound) {
  std::mt19937 rng(77);
  const int k = 3, cin = 16, cout = 16, width = 40, height = 4;
  const Tensor in = random_input(width + k - 1, height + k - 1, cin, 16, rng);
  const Weights w(k, cin, cout, rng);
  Tensor ref(width, height, cout, 16, kSentinel), got(width, height, cout, 16, kSentinel);
  Conv2dArgs a;
  a.in = in.view;
  a.weights = &w.w;
  a.relu = false;
  a.out = ref.view;
  reference::conv2d(a);
  a.out = got.view;
  reference_bf16::conv2d(a);
  int differ = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      for (int co = 0; co < cout; ++co) {
        double magnitude = 0.0;
        for (int ky = 0; ky < k; ++ky)
          for (int kx = 0; kx < k; ++kx)
            for (int ci = 0; ci < cin; ++ci)
              magnitude += std::abs(double(in.view.at(x + kx, y + ky)[ci]) *
                                    w.kernel[(std::size_t(ky * k + kx) * cin + ci) * w.w.co_stride + co]);
        const double bound = (0x1p-8 + 0x1p-18) * magnitude + 1e-5 * std::max(1.0f, std::abs(ref.at(x, y)[co]));
        const double d = std::abs(double(got.at(x, y)[co]) - double(ref.at(x, y)[co]));
        EXPECT_LE(d, bound) << "x=" << x << " y=" << y << " co=" << co;
        differ += d > 0.0;
      }
  EXPECT_GT(differ, width * height * cout / 2) << "the twin did not round";
}

// ---------------------------------------------------------------------------------
// The table

TEST_F(Bf16Test, TheTableIsTheAvx512TableWithTwoEntriesReplaced) {
  const PfadnLayerKernels &fp32 = *pfadn_layers_avx512();
  EXPECT_EQ(std::string(bf16().name), "avx512-bf16");
  EXPECT_NE(bf16().conv2d, fp32.conv2d);
  EXPECT_NE(bf16().mosaic_conv, fp32.mosaic_conv);
  EXPECT_EQ(bf16().transposed_conv, fp32.transposed_conv);
  EXPECT_EQ(bf16().upsample_bilinear, fp32.upsample_bilinear);
  EXPECT_EQ(std::string(pfadn_layers_reference_bf16().name), "reference-bf16");
}

// ---------------------------------------------------------------------------------
// The whole network

struct EngineRun {
  polar::PolarPlanes planes;
  RawOutputs raw;
};

EngineRun run_engine(const Model &model, const KernelSet &kernels, const polar::ImageF &mosaic) {
  EngineOptions o;
  o.tile_width = 32;
  o.tile_height = 26;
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

::testing::AssertionResult same_image(const char *what, const polar::ImageF &ref, const polar::ImageF &got,
                                      float tol) {
  if (ref.width() != got.width() || ref.height() != got.height())
    return ::testing::AssertionFailure() << what << ": size differs";
  for (int y = 0; y < ref.height(); ++y)
    for (int x = 0; x < ref.width(); ++x) {
      const float r = ref.at(x, y), g = got.at(x, y);
      if (!(std::abs(g - r) <= tol * std::max(1.0f, std::abs(r))))
        return ::testing::AssertionFailure() << what << " differs at x=" << x << " y=" << y << ": reference " << r
                                             << ", bf16 " << g;
    }
  return ::testing::AssertionSuccess();
}

double mean_abs_diff(const polar::ImageF &a, const polar::ImageF &b) {
  double sum = 0.0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x)
      sum += std::abs(double(a.at(x, y)) - double(b.at(x, y)));
  return sum / (double(a.width()) * a.height());
}

void check_engine(const Model &model, unsigned seed) {
  const auto bf16 = kernel_set_for(CpuTier::Avx512, Precision::Bf16);
  ASSERT_TRUE(bf16.has_value());
  KernelSet twin = *bf16;
  twin.pfadn_layers = &pfadn_layers_reference_bf16();
  KernelSet fp32 = *bf16;
  fp32.pfadn_layers = &pfadn_layers_reference();
  const polar::ImageF mosaic = pfadn_test::random_mosaic(110, 78, seed);
  const EngineRun ref = run_engine(model, twin, mosaic);
  const EngineRun got = run_engine(model, *bf16, mosaic);
  const EngineRun exact = run_engine(model, fp32, mosaic);
  // The kernel against its twin, ten times the fp32 tiers' engine tolerances
  // (pfadn_layers_test.cpp): the kernel's other order of fp32 additions (~1e-6 relative)
  // can move an activation across a bf16 rounding boundary at the next rounded layer,
  // which changes that input by one bf16 step (2^-8 relative) — rare and local, measured
  // up to 1.4e-5 relative on the authors' weights; each layer alone is held to 1e-5 above.
  EXPECT_TRUE(same_image("raw intensity", ref.raw.intensity, got.raw.intensity, 1e-4f));
  EXPECT_TRUE(same_image("u", ref.raw.u, got.raw.u, 1e-3f));
  EXPECT_TRUE(same_image("v", ref.raw.v, got.raw.v, 1e-3f));
  EXPECT_TRUE(same_image("S0", ref.planes.s0, got.planes.s0, 1e-4f));
  // bf16 against fp32: the rounding of ~a dozen layers, each within 2^-8 of its sum of
  // magnitudes. A bound, not a tolerance of the kernel: S0 within 2% of max(1, |S0|)
  // everywhere and 0.2% on average (measured ~10x below both). The accuracy on images
  // is docs/accuracy.md's.
  EXPECT_TRUE(same_image("S0 against fp32", exact.planes.s0, got.planes.s0, 2e-2f));
  EXPECT_LT(mean_abs_diff(exact.planes.s0, got.planes.s0), 2e-3);
  EXPECT_GT(mean_abs_diff(exact.planes.s0, got.planes.s0), 0.0) << "bf16 computed exactly fp32";
}

TEST_F(Bf16Test, EngineInBf16EqualsItsTwinAndStaysNearFp32) { check_engine(pfadn_test::random_model(7), 11); }

TEST_F(Bf16Test, EngineInBf16EqualsItsTwinAndStaysNearFp32WithTheAuthorsWeights) {
  const auto path = pfadn_test::models_dir() / "PFADN_camera_model_14_11.h5";
  PFADN_REQUIRE_SHARED(path);
  check_engine(pfadn_test::imported_model("PFADN_camera_model_14_11"), 12);
}

// ---------------------------------------------------------------------------------
// The factory (demosaic/demosaic_factory.h): DemosaicSettings::precision

TEST_F(Bf16Test, TheFactoryBuildsPfadnInTheRequestedPrecision) {
  const KernelSet kernels = select_kernel_set(nullptr);
  ASSERT_EQ(kernels.tier, CpuTier::Avx512);
  polar::DemosaicSettings s;
  s.method = "pfadn";
  s.threads = 1;
  s.tile = 64;
  const polar::ImageF mosaic = pfadn_test::random_mosaic(96, 64, 5);
  polar::PolarPlanes p32, p16, p16_again;
  auto fp32 = polar::make_demosaicer(s, kernels);
  ASSERT_TRUE(fp32.ok()) << fp32.message();
  ASSERT_TRUE((*fp32)->run(mosaic, {}, p32).ok());
  s.precision = Precision::Bf16;
  auto bf16 = polar::make_demosaicer(s, kernels);
  ASSERT_TRUE(bf16.ok()) << bf16.message();
  ASSERT_TRUE((*bf16)->run(mosaic, {}, p16).ok());
  EXPECT_GT(mean_abs_diff(p32.s0, p16.s0), 0.0) << "precision bf16 ran in fp32";
  EXPECT_LT(mean_abs_diff(p32.s0, p16.s0), 2e-3);
  // The same settings from a bf16 set give the same frame.
  auto again = polar::make_demosaicer(s, *with_precision(kernels, Precision::Bf16));
  ASSERT_TRUE(again.ok());
  ASSERT_TRUE((*again)->run(mosaic, {}, p16_again).ok());
  EXPECT_EQ(mean_abs_diff(p16.s0, p16_again.s0), 0.0);
}

TEST(Bf16Factory, ALoweredTierRefusesBf16NamingWhy) {
  const KernelSet generic = select_kernel_set("generic");
  polar::DemosaicSettings s;
  s.method = "pfadn";
  s.precision = Precision::Bf16;
  auto made = polar::make_demosaicer(s, generic);
  ASSERT_FALSE(made.ok());
  EXPECT_NE(made.message().find("precision bf16 needs the avx512 kernel tier"), std::string::npos) << made.message();
}

} // namespace
