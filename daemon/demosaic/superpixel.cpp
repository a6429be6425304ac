#include "demosaic/superpixel.h"

#include <algorithm>
#include <cstddef>

#include "core/stokes.h"

namespace polar {
namespace {

// Where each filter sits inside every 2x2 cell: the phase decides.
struct CellLayout {
  int x0, y0, x45, y45, x90, y90, x135, y135;
  explicit CellLayout(MosaicPhase phase) {
    phase.position_of(FilterAngle::Deg0, x0, y0);
    phase.position_of(FilterAngle::Deg45, x45, y45);
    phase.position_of(FilterAngle::Deg90, x90, y90);
    phase.position_of(FilterAngle::Deg135, x135, y135);
  }
};

} // namespace

std::string_view SuperpixelDemosaicer::name() const { return "superpixel"; }

Status SuperpixelDemosaicer::demosaic(const ImageF &mosaic, MosaicPhase phase, PolarPlanes &out) {
  if (Status s = check_mosaic_size(mosaic); !s)
    return s;
  const int width = mosaic.width();
  const int height = mosaic.height();
  const int cw = width / 2;
  const int ch = height / 2;
  out.resize(width, height);
  const std::size_t plane = std::size_t(cw);
  if (ring_.size() < 9 * plane)
    ring_.resize(9 * plane);
  if (blend_.size() < plane + 2)
    blend_.resize(plane + 2);

  const CellLayout at(phase);
  const kernels::DemosaicRowKernels &k = rows_;
  int slot_row[3] = {-1, -1, -1};
  // S0, S1, S2 of cell row j, computed on first use.
  auto cell_row = [&](int j) -> float * {
    float *slot = ring_.data() + std::size_t(j % 3) * 3 * plane;
    if (slot_row[j % 3] != j) {
      k.cell_stokes(mosaic.row(2 * j + at.y0) + at.x0, mosaic.row(2 * j + at.y45) + at.x45,
                    mosaic.row(2 * j + at.y90) + at.x90, mosaic.row(2 * j + at.y135) + at.x135, cw, slot, slot + plane,
                    slot + 2 * plane);
      slot_row[j % 3] = j;
    }
    return slot;
  };

  ImageF *planes[3] = {&out.s0, &out.s1, &out.s2};
  // Output pixel 2i (2i+1) lies a quarter cell before (after) the centre of cell i:
  // weights 3/4 on cell i and 1/4 on its neighbour on that side, in each axis.
  for (int y = 0; y < height; ++y) {
    const int j = y >> 1;
    const int j_near = (y & 1) ? std::min(j + 1, ch - 1) : std::max(j - 1, 0);
    const float *own = cell_row(j);
    const float *near = cell_row(j_near);
    for (int p = 0; p < 3; ++p)
      k.upsample_cells(own + std::size_t(p) * plane, near + std::size_t(p) * plane, cw, blend_.data(),
                       planes[p]->row(y));
    kernels::compute_aolp_dolp_rows(math_, out, y, y + 1);
  }
  return {};
}

} // namespace polar
