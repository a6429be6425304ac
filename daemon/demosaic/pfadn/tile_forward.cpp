#include "demosaic/pfadn/tile_forward.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "demosaic/pfadn/network.h"
#include "demosaic/pfadn/tile_finish.h"

namespace polar::pfadn {

namespace {

struct TileTensors {
  const TilePlan &plan;
  TileScratch &scratch;
  std::array<kernels::TensorView, kTileTensorCount> views{};   // HWC tensors
  std::array<kernels::PlanarView, kTileTensorCount> planes{}; // planar tensors (tile_scratch.h)

  TileTensors(const TilePlan &p, TileScratch &s) : plan(p), scratch(s) {
    for (int i = 0; i < kTileTensorCount; ++i) {
      const auto t = TileTensor(i);
      if (t == kMosaicIn)
        continue;
      if (tensor_is_planar(t)) {
        kernels::PlanarView &v = planes[std::size_t(i)];
        v.width = plan.x.window[t].size();
        v.height = plan.y.window[t].size();
        v.channels = tensor_planes(t);
        v.row_stride = kernels::round_up_row(v.width);
        v.plane_stride = std::ptrdiff_t(v.height) * v.row_stride;
        if (v.channels > 0)
          v.data = scratch.buffer(t, tensor_floats(t, plan));
        continue;
      }
      kernels::TensorView &v = views[std::size_t(i)];
      v.width = plan.x.window[t].size();
      v.height = plan.y.window[t].size();
      v.channels = tensor_channels(t);
      v.pixel_stride = tensor_pixel_stride(t);
      v.row_stride = std::ptrdiff_t(v.width) * v.pixel_stride;
      v.data = scratch.buffer(t, tensor_floats(t, plan));
    }
    // kAng1: planes 12..23 of kInt1's buffer, its window inside kInt1's.
    const kernels::PlanarView &i1 = planes[kInt1];
    kernels::PlanarView &a1 = planes[kAng1];
    a1.data = i1.at(plan.x.window[kAng1].begin - plan.x.window[kInt1].begin,
                    plan.y.window[kAng1].begin - plan.y.window[kInt1].begin, tensor_channels(kInt1));
    a1.channels = tensor_channels(kAng1);
    a1.row_stride = i1.row_stride;
    a1.plane_stride = i1.plane_stride;
  }
  kernels::TensorView &operator[](TileTensor t) { return views[std::size_t(t)]; }

  // The planar counterparts of sub() and computed().
  kernels::PlanarView planar_sub(TileTensor t, int x, int y, int width, int height) {
    kernels::PlanarView v = planes[std::size_t(t)];
    v.data = v.at(x - plan.x.window[t].begin, y - plan.y.window[t].begin);
    v.width = width;
    v.height = height;
    return v;
  }
  kernels::PlanarView planar_computed(TileTensor t) {
    const Span &x = plan.x.computed[t];
    const Span &y = plan.y.computed[t];
    return planar_sub(t, x.begin, y.begin, x.size(), y.size());
  }

  // The part of tensor t starting at image position (x, y) of its own resolution.
  kernels::TensorView sub(TileTensor t, int x, int y, int width, int height) {
    kernels::TensorView v = views[std::size_t(t)];
    v.data = v.at(x - plan.x.window[t].begin, y - plan.y.window[t].begin);
    v.width = width;
    v.height = height;
    return v;
  }
  kernels::TensorView computed(TileTensor t) {
    const Span &x = plan.x.computed[t];
    const Span &y = plan.y.computed[t];
    return sub(t, x.begin, y.begin, x.size(), y.size());
  }

  // Zeros in the window outside the computed part: Keras' 'same' zero padding.
  void zero_outside_image(TileTensor t) {
    const Span wx = plan.x.window[t], wy = plan.y.window[t];
    const Span cx = plan.x.computed[t], cy = plan.y.computed[t];
    if (tensor_is_planar(t)) {
      const kernels::PlanarView &v = planes[std::size_t(t)];
      for (int c = 0; c < v.channels; ++c)
        for (int y = wy.begin; y < wy.end; ++y) {
          float *row = v.at(0, y - wy.begin, c);
          if (y < cy.begin || y >= cy.end) {
            std::memset(row, 0, std::size_t(v.width) * sizeof(float));
            continue;
          }
          std::memset(row, 0, std::size_t(cx.begin - wx.begin) * sizeof(float));
          std::memset(row + (cx.end - wx.begin), 0, std::size_t(wx.end - cx.end) * sizeof(float));
        }
      return;
    }
    const kernels::TensorView &v = views[std::size_t(t)];
    const std::size_t pixel_bytes = std::size_t(v.pixel_stride) * sizeof(float);
    for (int y = wy.begin; y < wy.end; ++y) {
      float *row = v.at(0, y - wy.begin);
      if (y < cy.begin || y >= cy.end) {
        std::memset(row, 0, std::size_t(v.width) * pixel_bytes);
        continue;
      }
      std::memset(row, 0, std::size_t(cx.begin - wx.begin) * pixel_bytes);
      std::memset(row + std::ptrdiff_t(cx.end - wx.begin) * v.pixel_stride, 0,
                  std::size_t(wx.end - cx.end) * pixel_bytes);
    }
  }
};

// conv from `in` into the computed part of `out`, reading the window around it, through
// the kernel entry of the two tensors' layouts (Args: its argument struct; InPart/OutPart:
// the TileTensors views of that layout, sub/computed for HWC, planar_sub/planar_computed).
template <class Args, class InPart, class OutPart>
void run_conv_as(void (*kernel)(const Args &), InPart in_part, OutPart out_part, TileTensors &t, TileTensor in,
                 TileTensor out, const kernels::ConvWeights &w, bool relu) {
  const int pad = (w.kh - 1) / 2;
  const Span ox = t.plan.x.computed[out], oy = t.plan.y.computed[out];
  Args a;
  a.out = (t.*out_part)(out);
  a.in = (t.*in_part)(in, ox.begin - pad, oy.begin - pad, ox.size() + w.kw - 1, oy.size() + w.kh - 1);
  a.weights = &w;
  a.relu = relu;
  kernel(a);
  t.zero_outside_image(out);
}

// HWC -> HWC, planar -> planar, HWC -> planar, planar -> HWC.
void run_conv(const kernels::PfadnLayerKernels &k, TileTensors &t, TileTensor in, TileTensor out,
              const kernels::ConvWeights &w, bool relu) {
  run_conv_as(k.conv2d, &TileTensors::sub, &TileTensors::computed, t, in, out, w, relu);
}
void run_conv_planar(const kernels::PfadnLayerKernels &k, TileTensors &t, TileTensor in, TileTensor out,
                     const kernels::ConvWeights &w, bool relu) {
  run_conv_as(k.conv2d_planar, &TileTensors::planar_sub, &TileTensors::planar_computed, t, in, out, w, relu);
}
void run_conv_hwc_to_planar(const kernels::PfadnLayerKernels &k, TileTensors &t, TileTensor in, TileTensor out,
                            const kernels::ConvWeights &w, bool relu) {
  run_conv_as(k.conv2d_hwc_to_planar, &TileTensors::sub, &TileTensors::planar_computed, t, in, out, w, relu);
}
void run_conv_planar_to_hwc(const kernels::PfadnLayerKernels &k, TileTensors &t, TileTensor in, TileTensor out,
                            const kernels::ConvWeights &w, bool relu) {
  run_conv_as(k.conv2d_planar_to_hwc, &TileTensors::planar_sub, &TileTensors::computed, t, in, out, w, relu);
}

void copy_pixel(float *dst, const float *src, int floats) { std::memcpy(dst, src, std::size_t(floats) * sizeof(float)); }

// Mosaiced-conv border rule on a full-resolution HWC tensor (block 0): the last image
// column repeats the column two back (kernel rows only), then the last image row repeats
// the row two back (whole window, so the corner gets out(H-3, W-3)).
void border_rule_full(TileTensors &t, TileTensor tensor) {
  const kernels::TensorView &v = t[tensor];
  const AxisPlan &px = t.plan.x, &py = t.plan.y;
  if (px.at_end) {
    const int last = px.window[tensor].size() - 1;
    for (int y = 0; y < py.computed[tensor].size(); ++y)
      copy_pixel(v.at(last, y), v.at(last - 2, y), v.channels);
  }
  if (py.at_end) {
    const int last = py.window[tensor].size() - 1;
    std::memcpy(v.at(0, last), v.at(0, last - 2), std::size_t(v.row_stride) * sizeof(float));
  }
}

// The same rule on the parity cube (block 1): full-res column W-1 is cell column M-1 of
// the column-parity-1 blocks (k = 2, 3), row H-1 is cell row N-1 of the row-parity-1
// blocks (k = 1, 3). Stacking order k: (row 0, col 0), (row 1, col 0), (row 0, col 1),
// (row 1, col 1), i.e. t[::2, ::2], t[1::2, ::2], t[::2, 1::2], t[1::2, 1::2].
void border_rule_cube(TileTensors &t) {
  const kernels::TensorView &v = t[kCube];
  const AxisPlan &px = t.plan.x, &py = t.plan.y;
  constexpr int F = kFeatureChannels;
  if (px.at_end) {
    const int last = v.width - 1;
    for (int i = 0; i < v.height; ++i) {
      copy_pixel(v.at(last, i) + 2 * F, v.at(last - 1, i) + 2 * F, F); // row parity 0
      if (!(py.at_end && i == v.height - 1)) // row parity 1 of the last cell row: row rule below
        copy_pixel(v.at(last, i) + 3 * F, v.at(last - 1, i) + 3 * F, F);
    }
  }
  if (py.at_end) {
    const int last = v.height - 1;
    for (int j = 0; j < v.width; ++j) {
      copy_pixel(v.at(j, last) + 1 * F, v.at(j, last - 1) + 1 * F, F);
      copy_pixel(v.at(j, last) + 3 * F, v.at(j, last - 1) + 3 * F, F);
    }
  }
}

// Bilinear x2 taps (TF half-pixel centres) for image positions [begin, end), as indices
// into a cell window starting at `window_begin`; cells are clamped to [0, cells).
void bilinear_taps(Span out, int cells, int window_begin, std::vector<int> &i0, std::vector<int> &i1,
                   std::vector<float> &f) {
  i0.clear();
  i1.clear();
  f.clear();
  for (int o = out.begin; o < out.end; ++o) {
    const float in = (float(o) + 0.5f) * 0.5f - 0.5f;
    const float fl = std::floor(in);
    const int lower = std::max(int(fl), 0);
    const int upper = std::min(int(fl) + 1, cells - 1);
    i0.push_back(lower - window_begin);
    i1.push_back(upper - window_begin);
    f.push_back(in - fl);
  }
}

} // namespace

void run_tile(const TileContext &context, const ImageF &mosaic, const std::array<Span, 2> &tile,
              TileScratch &scratch, const TileOutputs &outputs) {
  const kernels::PfadnLayerKernels &k = *context.layers;
  const PreparedWeights &w = *context.weights;
  const TilePlan plan{plan_axis(tile[0], mosaic.width()), plan_axis(tile[1], mosaic.height())};
  TileTensors t(plan, scratch);
  const AxisPlan &px = plan.x, &py = plan.y;

  // Mosaiced-conv block 0: full-resolution HWC output.
  {
    kernels::MosaicConvArgs a;
    kernels::ConstTensorView in;
    in.data = mosaic.row(py.window[kMosaicIn].begin) + px.window[kMosaicIn].begin;
    in.width = px.window[kMosaicIn].size();
    in.height = py.window[kMosaicIn].size();
    in.channels = in.pixel_stride = 1;
    in.row_stride = mosaic.width();
    a.in = in;
    a.width = px.computed[kBlock0].size();
    a.height = py.computed[kBlock0].size();
    const kernels::TensorView &out = t[kBlock0];
    for (int p = 0; p < 4; ++p) {
      a.weights[p] = &w.mosaic(0, p);
      a.out_parity[p] = out.at(p & 1, p >> 1);
    }
    a.out_cell_row_stride = 2 * out.row_stride;
    a.out_cell_pixel_stride = 2 * out.pixel_stride;
    k.mosaic_conv(a);
    border_rule_full(t, kBlock0);
  }
  // Mosaiced-conv block 1, parity stacking fused into the store.
  {
    kernels::MosaicConvArgs a;
    a.in = t[kBlock0];
    a.width = px.at_end ? px.window[kBlock0].size() - 1 : 2 * px.window[kCube].size();
    a.height = py.at_end ? py.window[kBlock0].size() - 1 : 2 * py.window[kCube].size();
    const kernels::TensorView &cube = t[kCube];
    for (int p = 0; p < 4; ++p) {
      const int r = p >> 1, c = p & 1;
      a.weights[p] = &w.mosaic(1, p);
      a.out_parity[p] = cube.data + (r + 2 * c) * kFeatureChannels; // stacking order, see border_rule_cube
    }
    a.out_cell_row_stride = cube.row_stride;
    a.out_cell_pixel_stride = cube.pixel_stride;
    k.mosaic_conv(a);
    border_rule_cube(t);
  }
  // int.shrink and ang.reduce in one pass over the cube, into kInt1's 24 planes over
  // kInt1's window (kAng1 is planes 12..23 of it: tile_scratch.h).
  run_conv_hwc_to_planar(k, t, kCube, kInt1, w.cube_reduce(), true);
  // Intensity branch.
  run_conv_planar(k, t, kInt1, kInt2, w.conv(kIntMap1), true);
  run_conv_planar(k, t, kInt2, kInt3, w.conv(kIntMap2), true);
  run_conv_planar(k, t, kInt3, kInt4, w.conv(kIntMap3), true);
  run_conv_planar(k, t, kInt4, kInt5, w.conv(kIntMap4), true);
  run_conv_planar_to_hwc(k, t, kInt5, kInt6, w.conv(kIntExpand), true);
  {
    kernels::TransposedConvArgs a;
    a.in = t[kInt6];
    a.out = t[kIntensity];
    a.kernel = w.deconv_kernel();
    a.bias = w.deconv_bias();
    k.transposed_conv(a);
  }
  // Angle branch.
  run_conv_planar(k, t, kAng1, kAng2, w.conv(kAngConv1), true);
  run_conv_planar_to_hwc(k, t, kAng2, kAng3, w.conv(kAngConv2), true);
  {
    kernels::UpsampleArgs a;
    a.in = t[kAng3];
    a.out = t.computed(kAngUp);
    auto &x0 = scratch.table_int(0), &x1 = scratch.table_int(1), &y0 = scratch.table_int(2),
         &y1 = scratch.table_int(3);
    auto &fx = scratch.table_float(0), &fy = scratch.table_float(1);
    bilinear_taps(px.computed[kAngUp], mosaic.width() / 2, px.window[kAng3].begin, x0, x1, fx);
    bilinear_taps(py.computed[kAngUp], mosaic.height() / 2, py.window[kAng3].begin, y0, y1, fy);
    a.x0 = x0.data();
    a.x1 = x1.data();
    a.fx = fx.data();
    a.y0 = y0.data();
    a.y1 = y1.data();
    a.fy = fy.data();
    k.upsample_bilinear(a);
    t.zero_outside_image(kAngUp);
  }
  run_conv(k, t, kAngUp, kUV, w.heads(), false);

  // DoLP into the tile-local scratch of the output size (reusing block 0's buffer,
  // which is no longer needed), then the per-pixel finish into the frame planes.
  float *dolp = t[kBlock0].data;
  compute_dolp(*context.model, mosaic, plan, t[kDolpCells].data, dolp, px.window[kIntensity].size());
  finish_tile(context, plan, t[kIntensity], t[kUV], dolp, outputs);
}

} // namespace polar::pfadn
