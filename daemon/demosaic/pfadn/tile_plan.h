#pragma once
// Tile planning for seam-free tiling of the PFADN network.
//
// A tile is an even-aligned rectangle of output pixels. For it, plan_axis() works back
// through the graph, layer by layer and separately per axis, to the window of every
// intermediate tensor that the tile's outputs depend on, clipped to the image: the
// halo is made of real neighbour pixels, never of padding. Every value a tile computes
// is therefore computed exactly as whole-image inference computes it, and the stitched
// result equals whole-image inference (bit for bit with the reference kernels). The
// forward pass over these windows, and the Keras border rules it applies at the image
// border, are in tile_forward.h.
#include <array>
#include <vector>

namespace polar::pfadn {

// Half-open interval [begin, end) along one axis.
struct Span {
  int begin = 0;
  int end = 0;
  int size() const { return end > begin ? end - begin : 0; }
  friend bool operator==(const Span &, const Span &) = default;
};

// The tensors of one tile; "cells" are quarter-resolution (2x2 pixel) positions.
enum TileTensor : int {
  kMosaicIn,  // full res, the network input (a view of the frame)
  kBlock0,    // full res, 16 ch: mosaiced-conv block 0
  kCube,      // cells, 64 ch: mosaiced-conv block 1, parity-stacked
  kInt1, kInt2, kInt3, kInt4, kInt5, // cells, 12 ch: int.shrink, int.map1..4
  kInt6,      // cells, 64 ch: int.expand (transposed-conv input)
  kAng1, kAng2, // cells, 12 ch: ang.reduce, ang.conv1
  kAng3,      // cells, 8 ch: ang.conv2
  kAngUp,     // full res, 8 ch: bilinear x2 of kAng3 (heads input)
  kUV,        // full res, 2 ch: the u and v heads (the tile's output pixels)
  kIntensity, // full res, 1 ch: raw intensity (the tile's output pixels)
  kDolpCells, // cells: quarter-resolution DoLP for the bicubic upsampling
  kTileTensorCount
};

// For each tensor along one axis: `window`, the span held in scratch memory, and
// `computed`, the part inside the image that a kernel computes (window parts outside
// it are zeros). Only the mosaiced-conv tensors differ: their last image row/column
// comes from the border rule, not from the kernel.
struct AxisPlan {
  std::array<Span, kTileTensorCount> window;
  std::array<Span, kTileTensorCount> computed;
  bool at_end = false; // the windows reach the image's last row/column (border rule applies)
};

// image_length: even, >= 4; output: even-aligned span inside it.
AxisPlan plan_axis(Span output, int image_length);

struct TilePlan {
  AxisPlan x;
  AxisPlan y;
};

// Even-aligned tiles covering a width x height image, at most tile_width x tile_height
// each, sizes balanced so that no thin sliver tile is left at the end.
std::vector<std::array<Span, 2>> make_tile_grid(int width, int height, int tile_width, int tile_height);

} // namespace polar::pfadn
