#include "demosaic/intensity_correlation.h"

#include <algorithm>
#include <cmath>

#include "core/stokes.h"

namespace polar {
namespace {

// Pass 2 reads pass-1 values 3 pixels away, which read the mosaic 3 further.
constexpr int kPad = 6;
constexpr int kPass1Margin = 3; // pass 1 runs on every padded pixel at least this far in

// Mirror about the edge pixels (reflect-101), folded as often as a tiny image needs. The
// period 2(n-1) is even, so a mirrored pixel keeps the parity and hence the filter.
int mirror(int i, int n) {
  const int period = 2 * (n - 1);
  i %= period;
  if (i < 0)
    i += period;
  return i < n ? i : period - i;
}

// Cubic interpolation halfway between the samples at -1 and +1 (and -3, +3).
inline float cubic_half(float m3, float m1, float p1, float p3) {
  return (9.0f * (m1 + p1) - (m3 + p3)) * (1.0f / 16.0f);
}

// The estimate along the clearly smoother direction, else the mean of both; selects
// rather than branches, so that the pixel loops vectorise.
inline float along_smoother(float estimate_a, float gradient_a, float estimate_b, float gradient_b) {
  constexpr float r = IntensityCorrelationDemosaicer::kDirectionRatio;
  const float mean = 0.5f * (estimate_a + estimate_b);
  const float b_or_mean = gradient_b * r < gradient_a ? estimate_b : mean;
  return gradient_a * r < gradient_b ? estimate_a : b_or_mean;
}

} // namespace

void IntensityCorrelationDemosaicer::GradientRows::reset(int dx, int dy) {
  dx_ = dx;
  dy_ = dy;
  for (Slot &s : slots_)
    s.y = -1;
}

const float *IntensityCorrelationDemosaicer::GradientRows::row(const ImageF &f, int y) {
  Slot &slot = slots_[std::size_t(y % 3)];
  if (slot.y == y)
    return slot.sum.data();
  const int w = f.width();
  slot.sum.resize(std::size_t(w));
  diff_.resize(std::size_t(w));
  const float *plus = f.row(y + dy_) + dx_;
  const float *minus = f.row(y - dy_) - dx_;
  float *d = diff_.data();
  for (int x = 1; x < w - 1; ++x)
    d[x] = std::fabs(plus[x] - minus[x]);
  float *sum = slot.sum.data();
  for (int x = 2; x < w - 2; ++x)
    sum[x] = d[x - 1] + d[x] + d[x + 1];
  slot.y = y;
  return sum;
}

std::string_view IntensityCorrelationDemosaicer::name() const { return "ic"; }

Status IntensityCorrelationDemosaicer::demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) {
  if (Status s = check_mosaic_size(mosaic); !s)
    return s;
  const int width = mosaic.width();
  const int height = mosaic.height();
  const int pw = width + 2 * kPad;
  const int ph = height + 2 * kPad;
  padded_.resize(pw, ph);
  for (int y = 0; y < ph; ++y) {
    const float *src = mosaic.row(mirror(y - kPad, height));
    float *dst = padded_.row(y);
    std::copy(src, src + width, dst + kPad);
    for (int i = 0; i < kPad; ++i) {
      dst[i] = src[mirror(i - kPad, width)];
      dst[kPad + width + i] = src[mirror(width + i, width)];
    }
  }

  // Pass 1: the diagonal neighbours' channel, along the smoother diagonal: a runs towards
  // the bottom right (falling), b towards the top right (rising).
  diagonal_.resize(pw, ph);
  gradient_a_.reset(1, 1);
  gradient_b_.reset(1, -1);
  for (int y = kPass1Margin; y < ph - kPass1Margin; ++y) {
    const float *ga[3] = {gradient_a_.row(padded_, y - 1), gradient_a_.row(padded_, y), gradient_a_.row(padded_, y + 1)};
    const float *gb[3] = {gradient_b_.row(padded_, y - 1), gradient_b_.row(padded_, y), gradient_b_.row(padded_, y + 1)};
    const float *up3 = padded_.row(y - 3), *up1 = padded_.row(y - 1);
    const float *down1 = padded_.row(y + 1), *down3 = padded_.row(y + 3);
    float *dst = diagonal_.row(y);
    for (int x = kPass1Margin; x < pw - kPass1Margin; ++x) {
      const float falling = cubic_half(up3[x - 3], up1[x - 1], down1[x + 1], down3[x + 3]);
      const float rising = cubic_half(down3[x - 3], down1[x - 1], up1[x + 1], up3[x + 3]);
      dst[x] = along_smoother(falling, ga[0][x] + ga[1][x] + ga[2][x], rising, gb[0][x] + gb[1][x] + gb[2][x]);
    }
  }

  // Pass 2: the row and column neighbours' channels, then Stokes. Along a row the
  // neighbours carry the row channel measured and the column channel as pass 1 left it
  // (their diagonal); along a column the other way round.
  out.resize(width, height);
  gradient_a_.reset(1, 0);
  gradient_b_.reset(0, 1);
  for (auto &c : channels_)
    c.resize(std::size_t(width));
  for (int y = 0; y < height; ++y) {
    const int py = y + kPad;
    const float *gr[3] = {gradient_a_.row(padded_, py - 1), gradient_a_.row(padded_, py),
                          gradient_a_.row(padded_, py + 1)};
    const float *gc[3] = {gradient_b_.row(padded_, py - 1), gradient_b_.row(padded_, py),
                          gradient_b_.row(padded_, py + 1)};
    const float *m = padded_.row(py) + kPad;
    const float *m_up3 = padded_.row(py - 3) + kPad, *m_up1 = padded_.row(py - 1) + kPad;
    const float *m_down1 = padded_.row(py + 1) + kPad, *m_down3 = padded_.row(py + 3) + kPad;
    const float *d = diagonal_.row(py) + kPad;
    const float *d_up3 = diagonal_.row(py - 3) + kPad, *d_up1 = diagonal_.row(py - 1) + kPad;
    const float *d_down1 = diagonal_.row(py + 1) + kPad, *d_down3 = diagonal_.row(py + 3) + kPad;
    // Which output row gets which channel depends only on the parity of x: even and odd
    // columns are done as two strided halves so that the inner loops have no branches.
    for (int parity = 0; parity < 2; ++parity) {
      float *own = channels_[int(phase.filter_at(parity, y))].data();
      float *diag = channels_[int(phase.filter_at(parity + 1, y + 1))].data();
      float *row_ch = channels_[int(phase.filter_at(parity + 1, y))].data();
      float *col_ch = channels_[int(phase.filter_at(parity, y + 1))].data();
      for (int x = parity; x < width; x += 2) {
        const int px = x + kPad;
        const float g_row = gr[0][px] + gr[1][px] + gr[2][px];
        const float g_col = gc[0][px] + gc[1][px] + gc[2][px];
        const float row_measured = cubic_half(m[x - 3], m[x - 1], m[x + 1], m[x + 3]);
        const float col_measured = cubic_half(m_up3[x], m_up1[x], m_down1[x], m_down3[x]);
        const float col_along_row = cubic_half(d[x - 3], d[x - 1], d[x + 1], d[x + 3]);
        const float row_along_col = cubic_half(d_up3[x], d_up1[x], d_down1[x], d_down3[x]);
        const bool row_smoother = g_row * kDirectionRatio < g_col;
        const bool col_smoother = g_col * kDirectionRatio < g_row;
        own[x] = m[x];
        diag[x] = d[x];
        row_ch[x] = col_smoother ? row_along_col : row_measured;
        col_ch[x] = row_smoother ? col_along_row : col_measured;
      }
    }
    const float *i0 = channels_[int(FilterAngle::Deg0)].data(), *i45 = channels_[int(FilterAngle::Deg45)].data();
    const float *i90 = channels_[int(FilterAngle::Deg90)].data(), *i135 = channels_[int(FilterAngle::Deg135)].data();
    float *s0 = out.s0.row(y), *s1 = out.s1.row(y), *s2 = out.s2.row(y);
    for (int x = 0; x < width; ++x) {
      const Stokes s = stokes_from_intensities(i0[x], i45[x], i90[x], i135[x]);
      s0[x] = s.s0;
      s1[x] = s.s1;
      s2[x] = s.s2;
    }
    kernels::compute_aolp_dolp_rows(math_, out, y, y + 1);
  }
  return {};
}

} // namespace polar
