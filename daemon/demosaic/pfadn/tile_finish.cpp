#include "demosaic/pfadn/tile_finish.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace polar::pfadn {

namespace {

// OpenCV INTER_CUBIC weights (Keys, a = -0.75) for x2 with half-pixel centres: output
// 2m samples m - 1/4 (taps m-2..m+1), output 2m+1 samples m + 1/4 (taps m-1..m+2).
constexpr float kCubicEven[4] = {-0.03515625f, 0.26171875f, 0.87890625f, -0.10546875f};
constexpr float kCubicOdd[4] = {-0.10546875f, 0.87890625f, 0.26171875f, -0.03515625f};

struct CubicTaps {
  int index[4];
  const float *weight;
};
CubicTaps cubic_taps(int o, int cells, int window_begin) {
  const int m = o >> 1;
  const int first = (o & 1) ? m - 1 : m - 2;
  CubicTaps t{};
  for (int k = 0; k < 4; ++k)
    t.index[k] = std::clamp(first + k, 0, cells - 1) - window_begin;
  t.weight = (o & 1) ? kCubicOdd : kCubicEven;
  return t;
}

} // namespace

void compute_dolp(const Model &model, const ImageF &mosaic, const TilePlan &plan, float *cells_scratch,
                  float *dolp_out, int out_stride) {
  const AxisPlan &px = plan.x, &py = plan.y;
  const Span cx = px.window[kDolpCells], cy = py.window[kDolpCells];
  const Span ox = px.window[kIntensity], oy = py.window[kIntensity];
  const int cells_x = mosaic.width() / 2, cells_y = mosaic.height() / 2;
  float *q = cells_scratch;
  float *rows = q + std::size_t(cx.size()) * cy.size();

  int pos[4][2]; // (x, y) in the 2x2 cell of the filters 0, 45, 90, 135
  for (int a = 0; a < 4; ++a)
    model.mosaic_layout.position_of(FilterAngle(a), pos[a][0], pos[a][1]);
  for (int j = cy.begin; j < cy.end; ++j)
    for (int i = cx.begin; i < cx.end; ++i) {
      auto I = [&](int a) { return mosaic.at(2 * i + pos[a][0], 2 * j + pos[a][1]); };
      const float i0 = I(0), i45 = I(1), i90 = I(2), i135 = I(3);
      const float s0 = 0.5f * (i0 + i45 + i90 + i135);
      const float s1 = i0 - i90, s2 = i45 - i135;
      q[std::size_t(j - cy.begin) * cx.size() + (i - cx.begin)] = s0 > 0.0f ? std::sqrt(s1 * s1 + s2 * s2) / s0 : 0.0f;
    }
  // Horizontal pass first, then vertical, as OpenCV's separable resize.
  for (int j = 0; j < cy.size(); ++j) {
    const float *src = q + std::size_t(j) * cx.size();
    float *dst = rows + std::size_t(j) * ox.size();
    for (int o = ox.begin; o < ox.end; ++o) {
      const CubicTaps tap = cubic_taps(o, cells_x, cx.begin);
      float s = 0.0f;
      for (int k = 0; k < 4; ++k)
        s += tap.weight[k] * src[tap.index[k]];
      dst[o - ox.begin] = s;
    }
  }
  for (int o = oy.begin; o < oy.end; ++o) {
    const CubicTaps tap = cubic_taps(o, cells_y, cy.begin);
    float *dst = dolp_out + std::size_t(o - oy.begin) * out_stride;
    int x = 0;
#if defined(__SSE2__)
    {
      // Four columns at a time, the scalar loop's operations in its order (0 + w0 r0 + ...).
      const float *r[4];
      __m128 wk[4];
      for (int k = 0; k < 4; ++k) {
        r[k] = rows + std::size_t(tap.index[k]) * ox.size();
        wk[k] = _mm_set1_ps(tap.weight[k]);
      }
      const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
      for (; x + 4 <= ox.size(); x += 4) {
        __m128 s = zero;
        for (int k = 0; k < 4; ++k)
          s = _mm_add_ps(s, _mm_mul_ps(wk[k], _mm_loadu_ps(r[k] + x)));
        // std::clamp(s, 0, 1): 0 where s < 0, else 1 where 1 < s, else s (NaN stays NaN).
        const __m128 below = _mm_cmplt_ps(s, zero), above = _mm_cmplt_ps(one, s);
        s = _mm_or_ps(_mm_and_ps(above, one), _mm_andnot_ps(above, s));
        s = _mm_andnot_ps(below, s);
        _mm_storeu_ps(dst + x, s);
      }
    }
#endif
    for (; x < ox.size(); ++x) {
      float s = 0.0f;
      for (int k = 0; k < 4; ++k)
        s += tap.weight[k] * rows[std::size_t(tap.index[k]) * ox.size() + x];
      dst[x] = std::clamp(s, 0.0f, 1.0f);
    }
  }
}


namespace {

// Pointers into the frame planes for the pixels [x0, x0 + n) of one frame row.
struct FinishRow {
  float *s0, *s1, *s2, *dolp, *raw_intensity, *raw_u, *raw_v;
};

FinishRow finish_row(const TileOutputs &o, std::size_t row) {
  auto at = [row](float *plane) { return plane ? plane + row : nullptr; };
  return {at(o.s0), at(o.s1), at(o.s2), at(o.dolp), at(o.raw_intensity), at(o.raw_u), at(o.raw_v)};
}

// One pixel of the finish. The vector loop below does the same operations in the same
// order (IEEE sqrt and division are exact in both), so the two agree bit for bit.
inline void finish_pixel(float raw_i, float hu, float hv, float d, float to_s0, float sign, const FinishRow &r, int k,
                         float *cos2, float *sin2) {
  // Keras l2-normalisation of (u, v) (epsilon 1e-12 on the squared norm).
  const float inv = 1.0f / std::sqrt(std::max(hu * hu + hv * hv, 1e-12f));
  const float u = hu * inv, v = hv * inv;
  cos2[k] = u; // cos(2 AoLP) = u, sin(2 AoLP) = sign * v for the unit vector (u, v)
  sin2[k] = sign * v;
  const float s0 = std::max(raw_i * to_s0, 0.0f);
  if (r.s0) r.s0[k] = s0;
  if (r.s1) r.s1[k] = s0 * d * u;
  if (r.s2) r.s2[k] = s0 * d * sign * v;
  if (r.dolp) r.dolp[k] = d;
  if (r.raw_intensity) r.raw_intensity[k] = raw_i;
  if (r.raw_u) r.raw_u[k] = u;
  if (r.raw_v) r.raw_v[k] = v;
}

#if defined(__SSE2__)
// Four pixels of finish_pixel() at once (SSE2 is in every x86-64 baseline); `intensity`
// has pixel stride 1, `uv` pixel stride 2 (u, v interleaved). Returns the pixels done.
int finish_vectorised(const float *intensity, const float *uv, const float *dolp, int n, float to_s0, float sign,
                      const FinishRow &r, float *cos2, float *sin2) {
  const __m128 eps = _mm_set1_ps(1e-12f), one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps();
  const __m128 vs0 = _mm_set1_ps(to_s0), vsign = _mm_set1_ps(sign);
  // max(a, b) with std::max's choice (b only when a < b): a NaN a stays NaN, as in the scalar code.
  auto max = [](__m128 a, __m128 b) {
    const __m128 take_b = _mm_cmplt_ps(a, b);
    return _mm_or_ps(_mm_and_ps(take_b, b), _mm_andnot_ps(take_b, a));
  };
  int k = 0;
  for (; k + 4 <= n; k += 4) {
    const __m128 p0 = _mm_loadu_ps(uv + 2 * k), p1 = _mm_loadu_ps(uv + 2 * k + 4);
    const __m128 hu = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(2, 0, 2, 0));
    const __m128 hv = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(3, 1, 3, 1));
    const __m128 norm2 = _mm_add_ps(_mm_mul_ps(hu, hu), _mm_mul_ps(hv, hv));
    const __m128 inv = _mm_div_ps(one, _mm_sqrt_ps(max(norm2, eps)));
    const __m128 u = _mm_mul_ps(hu, inv), v = _mm_mul_ps(hv, inv);
    const __m128 sv = _mm_mul_ps(vsign, v);
    _mm_storeu_ps(cos2 + k, u);
    _mm_storeu_ps(sin2 + k, sv);
    const __m128 raw_i = _mm_loadu_ps(intensity + k);
    const __m128 d = _mm_loadu_ps(dolp + k);
    const __m128 s0 = max(_mm_mul_ps(raw_i, vs0), zero);
    const __m128 s0d = _mm_mul_ps(s0, d);
    if (r.s0) _mm_storeu_ps(r.s0 + k, s0);
    if (r.s1) _mm_storeu_ps(r.s1 + k, _mm_mul_ps(s0d, u));
    if (r.s2) _mm_storeu_ps(r.s2 + k, _mm_mul_ps(_mm_mul_ps(s0d, vsign), v));
    if (r.dolp) _mm_storeu_ps(r.dolp + k, d);
    if (r.raw_intensity) _mm_storeu_ps(r.raw_intensity + k, raw_i);
    if (r.raw_u) _mm_storeu_ps(r.raw_u + k, u);
    if (r.raw_v) _mm_storeu_ps(r.raw_v + k, v);
  }
  return k;
}
#endif

} // namespace

void finish_tile(const TileContext &context, const TilePlan &plan, const kernels::ConstTensorView &intensity,
                 const kernels::ConstTensorView &uv, const float *dolp, const TileOutputs &outputs) {
  const AxisPlan &px = plan.x, &py = plan.y;
  const Span ox = px.window[kIntensity], oy = py.window[kIntensity];
  const Model &m = *context.model;
  const float to_s0 = m.intensity_to_s0();
  const float sign = float(m.aolp_sign);
  // AoLP = 0.5 atan2(sign v, u) through the vectorised Stokes kernel (kernels/polar_math.h:
  // S1 = u, S2 = sign v, the same wrap into [-pi/2, pi/2)), in row chunks on the stack,
  // written straight into the AoLP plane.
  const kernels::PolarMathKernels &math = *context.polar_math;
  constexpr int kChunk = 256;
  float ones[kChunk], cos2[kChunk], sin2[kChunk], unused_dolp[kChunk];
  std::fill(std::begin(ones), std::end(ones), 1.0f);
  const int x_begin = std::max(ox.begin, outputs.offset_x);
  const int x_end = std::min(ox.end, outputs.offset_x + outputs.width);
  [[maybe_unused]] const bool packed = intensity.pixel_stride == 1 && uv.pixel_stride == 2;
  for (int y = oy.begin; y < oy.end; ++y) {
    const int fy = y - outputs.offset_y;
    if (fy < 0 || fy >= outputs.height)
      continue;
    const int ly = y - oy.begin;
    for (int x0 = x_begin; x0 < x_end; x0 += kChunk) {
      const int n = std::min(kChunk, x_end - x0);
      const std::size_t row = std::size_t(fy) * outputs.width + std::size_t(x0 - outputs.offset_x);
      const FinishRow r = finish_row(outputs, row);
      const int lx0 = x0 - ox.begin;
      const float *d = dolp + std::size_t(ly) * ox.size() + lx0;
      int k = 0;
#if defined(__SSE2__)
      if (packed)
        k = finish_vectorised(intensity.at(lx0, ly), uv.at(lx0, ly), d, n, to_s0, sign, r, cos2, sin2);
#endif
      for (; k < n; ++k) {
        const float *h = uv.at(lx0 + k, ly);
        finish_pixel(*intensity.at(lx0 + k, ly), h[0], h[1], d[k], to_s0, sign, r, k, cos2, sin2);
      }
      if (outputs.aolp)
        math.stokes_to_aolp_dolp(ones, cos2, sin2, outputs.aolp + row, unused_dolp, std::size_t(n));
    }
  }
}

} // namespace polar::pfadn
