#include "demosaic/pfadn/tile_plan.h"

#include <algorithm>

namespace polar::pfadn {

namespace {

int floor_div2(int v) { return v >= 0 ? v / 2 : -((1 - v) / 2); }
Span clip(Span s, int length) { return {std::max(s.begin, 0), std::min(s.end, length)}; }
Span grow(Span s, int r) { return {s.begin - r, s.end + r}; }
Span hull(Span a, Span b) {
  if (a.size() == 0)
    return b;
  if (b.size() == 0)
    return a;
  return {std::min(a.begin, b.begin), std::max(a.end, b.end)};
}

} // namespace

AxisPlan plan_axis(Span output, int image_length) {
  const int len = image_length;
  const int n = len / 2;
  AxisPlan p;
  auto set = [&](TileTensor t, Span window, int limit) {
    p.window[t] = window;
    p.computed[t] = clip(window, limit);
  };
  const int a = output.begin / 2; // output cells [a, b)
  const int b = output.end / 2;
  set(kUV, output, len);
  set(kIntensity, output, len);

  // Intensity branch, backwards. The transposed conv's output [2a, 2b) reads cells
  // [a-1, b+1); cells outside the image count as zeros.
  set(kInt6, {a - 1, b + 1}, n);
  set(kInt5, p.computed[kInt6], n); // 1x1
  set(kInt4, grow(p.computed[kInt5], 1), n);
  set(kInt3, grow(p.computed[kInt4], 1), n);
  set(kInt2, grow(p.computed[kInt3], 1), n);
  set(kInt1, grow(p.computed[kInt2], 1), n);
  const Span cube_for_intensity = p.computed[kInt1]; // int.shrink is 1x1

  // Angle branch, backwards. The 5x5 heads read the upsampled map two pixels around;
  // bilinear row o reads cells floor((o-1)/2) .. floor((o+1)/2), clamped to the image.
  set(kAngUp, grow(output, 2), len);
  const Span up = p.computed[kAngUp];
  set(kAng3, {std::max(floor_div2(up.begin - 1), 0), std::min(floor_div2(up.end), n - 1) + 1}, n);
  set(kAng2, grow(p.computed[kAng3], 1), n);
  set(kAng1, grow(p.computed[kAng2], 1), n);
  const Span cube_for_angle = p.computed[kAng1]; // ang.reduce is 1x1

  // The parity cube (block 1). At the image end its last pixel row/column is copied
  // from two rows/columns back, so that row must be in the window too.
  Span cube = hull(cube_for_intensity, cube_for_angle);
  p.at_end = cube.end == n;
  if (p.at_end)
    cube.begin = std::min(cube.begin, n - 2);
  p.window[kCube] = p.computed[kCube] = cube;

  // Block 0 at full resolution: block 1's 2x2 windows reach one pixel further; its own
  // last image row/column again comes from the border rule.
  const Span block0{2 * cube.begin, std::min(2 * cube.end + 1, len)};
  p.window[kBlock0] = block0;
  p.computed[kBlock0] = {block0.begin, block0.end == len ? len - 1 : block0.end};
  p.window[kMosaicIn] = p.computed[kMosaicIn] = {block0.begin, p.computed[kBlock0].end + 1};

  // DoLP: bicubic output o reads cells floor(o/2 - 1/4) - 1 .. + 2, clamped.
  p.window[kDolpCells] = p.computed[kDolpCells] = clip({a - 2, b + 2}, n);
  return p;
}

std::vector<std::array<Span, 2>> make_tile_grid(int width, int height, int tile_width, int tile_height) {
  auto split = [](int length, int tile) {
    const int cells = length / 2;
    const int tile_cells = std::max(tile / 2, 1);
    const int count = std::max((cells + tile_cells - 1) / tile_cells, 1);
    std::vector<Span> spans;
    int begin = 0;
    for (int i = 0; i < count; ++i) {
      const int size = cells / count + (i < cells % count ? 1 : 0);
      spans.push_back({2 * begin, 2 * (begin + size)});
      begin += size;
    }
    return spans;
  };
  std::vector<std::array<Span, 2>> tiles;
  const auto xs = split(width, tile_width);
  const auto ys = split(height, tile_height);
  for (const Span &y : ys)
    for (const Span &x : xs)
      tiles.push_back({x, y});
  return tiles;
}

} // namespace polar::pfadn
