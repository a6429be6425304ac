#include "demosaic/half_sample_demosaicer.h"

#include <algorithm>
#include <cstddef>

#include "core/stokes.h"
#include "kernels/polar_math.h"

namespace polar {
namespace {

// Index of the same-parity sample nearest to i in [0, n) (n even): replicating the edge
// of one channel's sparse grid, not of the mosaic, which would mix in another channel.
inline int clamp_within_channel(int i, int n) {
  if (i < 0)
    return i & 1; // two's complement: the parity of a negative i
  if (i >= n)
    return n - 2 + (i & 1);
  return i;
}

// Fills the `pad` cells on each side of row[0, n) with the channel-wise replicated edges.
void pad_row(float *row, int n, int pad) {
  for (int i = 1; i <= pad; ++i) {
    row[-i] = row[clamp_within_channel(-i, n)];
    row[n - 1 + i] = row[clamp_within_channel(n - 1 + i, n)];
  }
}

// At each pixel four values are at hand: c (the pixel itself), hc (c's row interpolated
// horizontally), v (the rows above and below interpolated vertically) and hv (v
// interpolated horizontally). c and hv carry the filters of one diagonal of the 2x2
// cell, hc and v those of the other, and 0°/90° share a diagonal, as do 45°/135°. So
// with diag = c - hv and anti = hc - v, S1 and S2 are each one of them, signed.
float difference_sign(FilterAngle plus, FilterAngle minus, FilterAngle first, FilterAngle second) {
  if (first == plus && second == minus)
    return 1;
  if (first == minus && second == plus)
    return -1;
  return 0;
}

kernels::HalfSampleRoles roles_for_row(MosaicPhase phase, int y) {
  using F = FilterAngle;
  kernels::HalfSampleRoles r;
  for (int l = 0; l < kernels::kRowBlock; ++l) {
    const F c = phase.filter_at(l, y), hv = phase.filter_at(l + 1, y + 1);
    const F hc = phase.filter_at(l + 1, y), v = phase.filter_at(l, y + 1);
    r.s1_diag[l] = difference_sign(F::Deg0, F::Deg90, c, hv);
    r.s1_anti[l] = difference_sign(F::Deg0, F::Deg90, hc, v);
    r.s2_diag[l] = difference_sign(F::Deg45, F::Deg135, c, hv);
    r.s2_anti[l] = difference_sign(F::Deg45, F::Deg135, hc, v);
  }
  return r;
}

} // namespace

Status HalfSampleDemosaicer::demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) {
  if (Status s = check_mosaic_size(mosaic); !s)
    return s;
  const int width = mosaic.width();
  const int height = mosaic.height();
  const int taps = weights_.taps;
  const int pad = this->pad();
  out.resize(width, height);
  // Grow-only buffers: no allocation after the first frame of a size.
  if (cur_.size() < std::size_t(width + 2 * pad)) {
    cur_.resize(std::size_t(width + 2 * pad));
    vert_.resize(std::size_t(width + 2 * pad));
  }
  float *cur = cur_.data() + pad;
  float *vert = vert_.data() + pad;
  const kernels::DemosaicRowKernels &k = rows_;
  // The phase only matters through these, one per row parity.
  const kernels::HalfSampleRoles roles[2] = {roles_for_row(phase, 0), roles_for_row(phase, 1)};

  for (int y = 0; y < height; ++y) {
    std::copy(mosaic.row(y), mosaic.row(y) + width, cur);
    pad_row(cur, width, pad);
    const float *above[2], *below[2];
    for (int t = 0; t < taps; ++t) {
      above[t] = mosaic.row(clamp_within_channel(y - (2 * t + 1), height));
      below[t] = mosaic.row(clamp_within_channel(y + (2 * t + 1), height));
    }
    k.vertical(above, below, weights_, vert, width);
    pad_row(vert, width, pad);
    k.half_sample_stokes(cur, vert, weights_, roles[y & 1], out.s0.row(y), out.s1.row(y), out.s2.row(y), width);
    kernels::compute_aolp_dolp_rows(math_, out, y, y + 1); // while the row is still in L1
  }
  return {};
}

} // namespace polar
