#pragma once
// Row kernels of the classical demosaicers (demosaic/half_sample_demosaicer.h and
// demosaic/superpixel.h), tiered like kernels/polar_math.h: one plain-loop source,
// kernels/demosaic_rows_simd.inc, compiled per tier so the compiler vectorises it at
// that tier's width (AVX2 is ~25% faster than the SSE2 baseline here: these loops are
// short of memory bandwidth only once they are wide).
//
// Tiers may differ in the last bit (FMA contraction), never more.
#include <string_view>

namespace polar::kernels {

// The bilinear/bicubic rows are produced in blocks of kRowBlock pixels, so that weights
// which alternate with the column parity are fixed per vector lane.
inline constexpr int kRowBlock = 16;

// Per lane of a block: S1 = s1_diag * diag + s1_anti * anti, S2 likewise, where
// diag = c - hv and anti = hc - v (see demosaic/half_sample_demosaicer.cpp).
struct HalfSampleRoles {
  alignas(64) float s1_diag[kRowBlock];
  alignas(64) float s1_anti[kRowBlock];
  alignas(64) float s2_diag[kRowBlock];
  alignas(64) float s2_anti[kRowBlock];
};

// Kernel of a separable half-sample interpolation: weights[k] at +-(2k + 1) pixels.
struct HalfSampleWeights {
  float w[2] = {0, 0};
  int taps = 1; // 1 (bilinear) or 2 (bicubic)
};

struct DemosaicRowKernels {
  std::string_view tier;
  // out[x] = sum_k weights.w[k] * (above[k][x] + below[k][x]) for x < n.
  void (*vertical)(const float *const *above, const float *const *below, const HalfSampleWeights &weights, float *out,
                   int n);
  // S0, S1, S2 of one output row (n even) from `cur` (the mosaic row) and `vert` (the
  // vertical pass), both readable at [-(2 taps - 1), n + 2 taps - 1).
  void (*half_sample_stokes)(const float *cur, const float *vert, const HalfSampleWeights &weights,
                             const HalfSampleRoles &roles, float *s0, float *s1, float *s2, int n);
  // Stokes of `cells` 2x2 cells: i<angle>[2i] is that filter's sample of cell i.
  void (*cell_stokes)(const float *i0, const float *i45, const float *i90, const float *i135, int cells, float *s0,
                      float *s1, float *s2);
  // One output row of the superpixel x2 upsampling: blend = 3/4 own + 1/4 near (the
  // nearer cell row), then dst[2i] = 3/4 blend[i] + 1/4 blend[i-1] and dst[2i+1] =
  // 3/4 blend[i] + 1/4 blend[i+1], edges replicated. `blend` holds cells + 2 floats.
  void (*upsample_cells)(const float *own, const float *near, int cells, float *blend, float *dst);
};

// nullptr where the tier was not compiled; kernels/kernel_set.h checks that the CPU runs it.
const DemosaicRowKernels *demosaic_rows_generic();
const DemosaicRowKernels *demosaic_rows_avx2();
const DemosaicRowKernels *demosaic_rows_avx512();

} // namespace polar::kernels
