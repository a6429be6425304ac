// The loops of kernels/demosaic_rows.h, included by kernels/{generic,avx2,avx512}/
// demosaic_rows.cpp inside a tier namespace after "kernels/demosaic_rows.h"; it
// includes nothing itself. As in polar_math_simd.inc, everything has internal linkage
// or lives in the tier namespace, and no inline library function is called, so that no
// code compiled for one tier can be linked into another.

namespace {

template <int Taps>
inline float horizontal(const float *row, int x, const float *w) {
  float sum = w[0] * (row[x - 1] + row[x + 1]);
  if constexpr (Taps > 1)
    sum += w[1] * (row[x - 3] + row[x + 3]);
  return sum;
}

// Pixels x0 .. x0 + n - 1 of the row (x0 even, n <= kRowBlock): lane l has the weights
// of column parity l & 1 because x0 is even.
template <int Taps>
inline void stokes_block(const float *__restrict cur, const float *__restrict vert, int x0, int n, const float *w,
                         const HalfSampleRoles &r, float *__restrict s0, float *__restrict s1,
                         float *__restrict s2) {
  for (int l = 0; l < n; ++l) {
    const int x = x0 + l;
    const float c = cur[x];
    const float hc = horizontal<Taps>(cur, x, w);
    const float v = vert[x];
    const float hv = horizontal<Taps>(vert, x, w);
    const float diag = c - hv;
    const float anti = hc - v;
    s0[x] = 0.5f * ((c + hc) + (v + hv)); // least squares, see core/stokes.h
    s1[x] = r.s1_diag[l] * diag + r.s1_anti[l] * anti;
    s2[x] = r.s2_diag[l] * diag + r.s2_anti[l] * anti;
  }
}

template <int Taps>
void half_sample_row(const float *cur, const float *vert, const float *w, const HalfSampleRoles &roles, float *s0,
                     float *s1, float *s2, int n) {
  int x = 0;
  for (; x + kRowBlock <= n; x += kRowBlock)
    stokes_block<Taps>(cur, vert, x, kRowBlock, w, roles, s0, s1, s2);
  stokes_block<Taps>(cur, vert, x, n - x, w, roles, s0, s1, s2); // the even remainder
}

void vertical_pass(const float *const *above, const float *const *below, const HalfSampleWeights &weights,
                   float *__restrict out, int n) {
  const float w0 = weights.w[0];
  const float *__restrict a0 = above[0];
  const float *__restrict b0 = below[0];
  if (weights.taps == 1) {
    for (int x = 0; x < n; ++x)
      out[x] = w0 * (a0[x] + b0[x]);
    return;
  }
  const float w1 = weights.w[1];
  const float *__restrict a1 = above[1];
  const float *__restrict b1 = below[1];
  for (int x = 0; x < n; ++x)
    out[x] = w0 * (a0[x] + b0[x]) + w1 * (a1[x] + b1[x]);
}

void half_sample_stokes(const float *cur, const float *vert, const HalfSampleWeights &weights,
                        const HalfSampleRoles &roles, float *s0, float *s1, float *s2, int n) {
  if (weights.taps == 1)
    half_sample_row<1>(cur, vert, weights.w, roles, s0, s1, s2, n);
  else
    half_sample_row<2>(cur, vert, weights.w, roles, s0, s1, s2, n);
}

void cell_stokes(const float *__restrict i0, const float *__restrict i45, const float *__restrict i90,
                 const float *__restrict i135, int cells, float *__restrict s0, float *__restrict s1,
                 float *__restrict s2) {
  for (int i = 0; i < cells; ++i) {
    const float a0 = i0[2 * i], a45 = i45[2 * i], a90 = i90[2 * i], a135 = i135[2 * i];
    s0[i] = 0.5f * ((a0 + a90) + (a45 + a135)); // as stokes_from_intensities
    s1[i] = a0 - a90;
    s2[i] = a45 - a135;
  }
}

void upsample_cells(const float *__restrict own, const float *__restrict near, int cells, float *__restrict blend,
                    float *__restrict dst) {
  float *b = blend + 1;
  for (int i = 0; i < cells; ++i)
    b[i] = 0.75f * own[i] + 0.25f * near[i];
  b[-1] = b[0];
  b[cells] = b[cells - 1];
  for (int i = 0; i < cells; ++i) {
    dst[2 * i] = 0.75f * b[i] + 0.25f * b[i - 1];
    dst[2 * i + 1] = 0.75f * b[i] + 0.25f * b[i + 1];
  }
}

} // namespace

const DemosaicRowKernels kDemosaicRows{kTierName, &vertical_pass, &half_sample_stokes, &cell_stokes,
                                       &upsample_cells};
