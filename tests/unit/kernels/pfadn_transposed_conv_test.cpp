// The transposed conv of every compiled tier (kernels/pfadn_transposed_conv_simd.inc)
// against the scalar reference at widths the layer tests do not reach: the avx512 path
// runs in column strips of 126 output cells with a three-row ring of tap planes, so
// these shapes cross one and two strip boundaries, end a strip one block short or one
// cell past a block, and use every channel count of whole vectors it takes (16..64).
// Input guard bands and padding lanes hold NaN (a kernel that reads them fails); the
// output starts as a sentinel around the view (one that writes outside it fails).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string_view>
#include <vector>

#include "kernels/cpu_tier.h"
#include "kernels/pfadn_layers.h"
#include "kernels/reference/pfadn_layers.h"
#include "layer_test_tensors.h"

namespace {

using namespace polar::kernels;
using namespace polar::kernels::layer_test;

void check(const PfadnLayerKernels &tier, int cin, int width, int height, unsigned seed) {
  SCOPED_TRACE(::testing::Message() << tier.name << " transposed conv " << cin << "->1 out " << width << "x"
                                    << height);
  std::mt19937 rng(seed);
  const Tensor in = random_input(width / 2 + 2, height / 2 + 2, cin, round_up_channels(cin), rng);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<float> kernel(std::size_t(25) * cin);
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
  int bad = 0;
  for (std::size_t i = 0; i < ref.buffer.size(); ++i) {
    const float r = ref.buffer[i], g = got.buffer[i];
    if (!close(r, g) && ++bad <= 5)
      ADD_FAILURE() << "element " << i << ": reference " << r << ", tier " << g;
  }
  EXPECT_EQ(bad, 0);
}

TEST(PfadnTransposedConv, WideRowsMatchTheReferenceInEveryTier) {
  unsigned seed = 7000;
  for (const PfadnLayerKernels *tier : {pfadn_layers_generic(), pfadn_layers_avx2(), pfadn_layers_avx512()}) {
    if (!tier)
      continue;
    if (std::string_view(tier->name) == "avx512" && !tier_supported(CpuTier::Avx512))
      continue;
    if (std::string_view(tier->name) == "avx2" && !tier_supported(CpuTier::Avx2))
      continue;
    for (int cin : {64, 16, 48})
      for (int width : {252, 254, 256, 286, 506, 540})
        check(*tier, cin, width, 6, seed++);
    check(*tier, 64, 2, 2, seed++);
    check(*tier, 32, 34, 2, seed++);
    check(*tier, 64, 1030, 4, seed++);
  }
}

} // namespace
