#include "demosaic/pfadn/tile_finish.h"

#include <algorithm>
#include <cmath>
#include <iterator>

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
    for (int x = 0; x < ox.size(); ++x) {
      float s = 0.0f;
      for (int k = 0; k < 4; ++k)
        s += tap.weight[k] * rows[std::size_t(tap.index[k]) * ox.size() + x];
      dst[x] = std::clamp(s, 0.0f, 1.0f);
    }
  }
}


void finish_tile(const TileContext &context, const TilePlan &plan, const kernels::ConstTensorView &intensity,
                 const kernels::ConstTensorView &uv, const float *dolp, const TileOutputs &outputs) {
  const AxisPlan &px = plan.x, &py = plan.y;
  const Span ox = px.window[kIntensity], oy = py.window[kIntensity];
  const Model &m = *context.model;
  const float to_s0 = m.intensity_to_s0();
  const float sign = float(m.aolp_sign);
  // AoLP = 0.5 atan2(sign v, u) through the vectorised Stokes kernel (kernels/polar_math.h:
  // S1 = u, S2 = sign v, the same wrap into [-pi/2, pi/2)), in row chunks on the stack.
  const kernels::PolarMathKernels &math = *context.polar_math;
  constexpr int kChunk = 256;
  float ones[kChunk], cos2[kChunk], sin2[kChunk], aolp[kChunk], unused_dolp[kChunk];
  std::fill(std::begin(ones), std::end(ones), 1.0f);
  const int x_begin = std::max(ox.begin, outputs.offset_x);
  const int x_end = std::min(ox.end, outputs.offset_x + outputs.width);
  for (int y = oy.begin; y < oy.end; ++y) {
    const int fy = y - outputs.offset_y;
    if (fy < 0 || fy >= outputs.height)
      continue;
    const int ly = y - oy.begin;
    for (int x0 = x_begin; x0 < x_end; x0 += kChunk) {
      const int n = std::min(kChunk, x_end - x0);
      const std::size_t row = std::size_t(fy) * outputs.width + std::size_t(x0 - outputs.offset_x);
      for (int k = 0; k < n; ++k) {
        const int lx = x0 + k - ox.begin;
        const float raw_i = *intensity.at(lx, ly);
        const float *h = uv.at(lx, ly);
        // Keras l2-normalisation of (u, v) (epsilon 1e-12 on the squared norm).
        const float inv = 1.0f / std::sqrt(std::max(h[0] * h[0] + h[1] * h[1], 1e-12f));
        const float u = h[0] * inv, v = h[1] * inv;
        cos2[k] = u; // cos(2 AoLP) = u, sin(2 AoLP) = sign * v for the unit vector (u, v)
        sin2[k] = sign * v;
        const float d = dolp[std::size_t(ly) * ox.size() + lx];
        const float s0 = std::max(raw_i * to_s0, 0.0f);
        const std::size_t i = row + std::size_t(k);
        if (outputs.s0) outputs.s0[i] = s0;
        if (outputs.s1) outputs.s1[i] = s0 * d * u;
        if (outputs.s2) outputs.s2[i] = s0 * d * sign * v;
        if (outputs.dolp) outputs.dolp[i] = d;
        if (outputs.raw_intensity) outputs.raw_intensity[i] = raw_i;
        if (outputs.raw_u) outputs.raw_u[i] = u;
        if (outputs.raw_v) outputs.raw_v[i] = v;
      }
      if (outputs.aolp) {
        math.stokes_to_aolp_dolp(ones, cos2, sin2, aolp, unused_dolp, std::size_t(n));
        std::copy(aolp, aolp + n, outputs.aolp + row);
      }
    }
  }
}

} // namespace polar::pfadn
