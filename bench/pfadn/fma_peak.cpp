#include "fma_peak.h"

#include <algorithm>

// GCC 12's _mm512_undefined_ps() trips -Wuninitialized where it is inlined (GCC bug
// 105593); the header alone is exempted.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>
#pragma GCC diagnostic pop

#include "timing.h"

namespace pfadn_bench {

using namespace polar;

namespace {

// Register-only FMA peak of one core (16 independent accumulators, no loads), in thread
// CPU time: the yardstick of the per-layer GFLOP/s. Compiled for the ISA by attribute
// and only called where the CPU has it.

__attribute__((target("avx512f,fma"), noinline)) float fma_loop_avx512(long iterations) {
  __m512 acc[16];
  for (int i = 0; i < 16; ++i)
    acc[i] = _mm512_set1_ps(1.0f + 1e-3f * float(i));
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 16; ++i)
      acc[i] = _mm512_fmadd_ps(acc[i], a, b);
  __m512 s = acc[0];
  for (int i = 1; i < 16; ++i)
    s = _mm512_add_ps(s, acc[i]);
  return _mm512_reduce_add_ps(s);
}

__attribute__((target("avx2,fma"), noinline)) float fma_loop_avx2(long iterations) {
  __m256 acc[16];
  for (int i = 0; i < 16; ++i)
    acc[i] = _mm256_set1_ps(1.0f + 1e-3f * float(i));
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  for (long n = 0; n < iterations; ++n)
    for (int i = 0; i < 16; ++i)
      acc[i] = _mm256_fmadd_ps(acc[i], a, b);
  float out[8];
  _mm256_storeu_ps(out, acc[0]);
  return out[0];
}

} // namespace

double fma_peak_gflops(kernels::CpuTier tier) {
  if (!kernels::tier_supported(tier) || tier == kernels::CpuTier::Generic)
    return 0.0;
  const long iterations = 20000000;
  const int lanes = tier == kernels::CpuTier::Avx512 ? 16 : 8;
  double best = 0;
  for (int r = 0; r < 5; ++r) {
    const double t0 = thread_seconds();
    volatile float sink = tier == kernels::CpuTier::Avx512 ? fma_loop_avx512(iterations) : fma_loop_avx2(iterations);
    (void)sink;
    best = std::max(best, 2.0 * lanes * 16 * double(iterations) / (thread_seconds() - t0) / 1e9);
  }
  return best;
}

} // namespace pfadn_bench
