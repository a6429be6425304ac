#include "layer_profile.h"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "demosaic/pfadn/network.h"
#include "timing.h"

namespace pfadn_bench {

using namespace polar;
using namespace polar::pfadn;

namespace {


struct LayerSlot {
  std::string name;
  int key = 0;
  double seconds = 0;
  double macs = 0;
  long calls = 0;
};

class LayerProfile {
public:
  void record(int key, const char *kind, int kh, int cin, int cout, double seconds, double macs) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (LayerSlot &s : slots_)
      if (s.key == key) {
        s.seconds += seconds;
        s.macs += macs;
        ++s.calls;
        return;
      }
    char name[96];
    if (kh > 0)
      std::snprintf(name, sizeof name, "%s %dx%d %d->%d", kind, kh, kh, cin, cout);
    else
      std::snprintf(name, sizeof name, "%s %d ch", kind, cin);
    slots_.push_back({name, key, seconds, macs, 1});
  }
  std::vector<LayerSlot> slots() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return slots_;
  }
  void clear() {
    std::lock_guard<std::mutex> lock(mutex_);
    slots_.clear();
  }

private:
  mutable std::mutex mutex_;
  std::vector<LayerSlot> slots_;
};

LayerProfile g_profile;
const kernels::PfadnLayerKernels *g_profiled = nullptr;

void profiled_conv2d(const kernels::Conv2dArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d(a);
  const kernels::ConvWeights &w = *a.weights;
  g_profile.record(1000000 + w.kh * 100000 + w.cin * 100 + w.cout, w.kh == 5 ? "heads conv" : "conv", w.kh, w.cin,
                   w.cout, seconds_since(t0), double(a.out.width) * a.out.height * w.kh * w.kw * w.cin * w.cout);
}
void profiled_mosaic(const kernels::MosaicConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->mosaic_conv(a);
  const kernels::ConvWeights &w = *a.weights[0];
  g_profile.record(2000000 + w.cin * 100 + w.cout, "mosaic conv", 2, w.cin, w.cout, seconds_since(t0),
                   double(a.width) * a.height * 4 * w.cin * w.cout);
}
void profiled_transposed(const kernels::TransposedConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->transposed_conv(a);
  g_profile.record(3000000, "transposed conv", 5, a.in.channels, 1, seconds_since(t0),
                   double(a.out.width) * a.out.height / 4 * 25 * a.in.channels);
}
void profiled_upsample(const kernels::UpsampleArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->upsample_bilinear(a);
  g_profile.record(4000000, "bilinear x2", 0, a.in.channels, 0, seconds_since(t0), 0.0);
}
// The planar entries: the same shape keys with their layout in the name.
template <class Args>
double conv_macs(const Args &a) {
  const kernels::ConvWeights &w = *a.weights;
  return double(a.out.width) * a.out.height * w.kh * w.kw * w.cin * w.cout;
}
void record_conv(int layout, const char *kind, const kernels::ConvWeights &w, double seconds, double macs) {
  g_profile.record(5000000 + layout * 1000000 + w.kh * 100000 + w.cin * 100 + w.cout, kind, w.kh, w.cin, w.cout,
                   seconds, macs);
}
void profiled_conv2d_planar(const kernels::PlanarConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d_planar(a);
  record_conv(0, "conv planar", *a.weights, seconds_since(t0), conv_macs(a));
}
void profiled_conv2d_hwc_to_planar(const kernels::HwcToPlanarConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d_hwc_to_planar(a);
  record_conv(1, "conv hwc->planar", *a.weights, seconds_since(t0), conv_macs(a));
}
void profiled_conv2d_planar_to_hwc(const kernels::PlanarToHwcConvArgs &a) {
  const double t0 = thread_seconds();
  g_profiled->conv2d_planar_to_hwc(a);
  record_conv(2, "conv planar->hwc", *a.weights, seconds_since(t0), conv_macs(a));
}
const kernels::PfadnLayerKernels kProfiledKernels{"profiled",
                                                  profiled_conv2d,
                                                  profiled_mosaic,
                                                  profiled_transposed,
                                                  profiled_upsample,
                                                  profiled_conv2d_planar,
                                                  profiled_conv2d_hwc_to_planar,
                                                  profiled_conv2d_planar_to_hwc};

// ---------------------------------------------------------------------------------
// The 12- and 8-channel layers through the HWC conv2d entry (channels across the lanes,
// the layout before the planar one) and through the planar entries, side by side in one
// process on tile-sized random tensors, calls interleaved, medians of thread CPU time:
// a ratio a shared machine does not distort as much as two separate runs.

struct AbBuffers {
  std::vector<float> kernel, bias;
  kernels::ConvWeights w;
  AbBuffers(int k, int cin, int cout, unsigned seed) {
    w.kh = w.kw = k;
    w.cin = cin;
    w.cout = cout;
    w.co_stride = kernels::round_up_channels(cout);
    kernel.assign(std::size_t(k) * k * cin * w.co_stride, 0.0f);
    bias.assign(std::size_t(w.co_stride), 0.0f);
    unsigned r = seed;
    auto next = [&r] {
      r = r * 1664525u + 1013904223u;
      return float(r >> 8) / float(1u << 24) - 0.5f;
    };
    for (int i = 0; i < k * k * cin; ++i)
      for (int co = 0; co < cout; ++co)
        kernel[std::size_t(i) * w.co_stride + co] = next() * 0.2f;
    for (int co = 0; co < cout; ++co)
      bias[std::size_t(co)] = next() * 0.1f;
    w.kernel = kernel.data();
    w.bias = bias.data();
  }
};

std::vector<float> filled(std::size_t n) {
  std::vector<float> v(n);
  for (std::size_t i = 0; i < n; ++i)
    v[i] = float((i * 7919) % 1000) / 1000.0f - 0.4f;
  return v;
}

kernels::TensorView hwc_view(std::vector<float> &b, int w, int h, int c) {
  kernels::TensorView v;
  v.data = b.data();
  v.width = w;
  v.height = h;
  v.channels = c;
  v.pixel_stride = c <= 2 ? c : kernels::round_up_channels(c);
  v.row_stride = std::ptrdiff_t(w) * v.pixel_stride;
  return v;
}
kernels::PlanarView planar_view(std::vector<float> &b, int w, int h, int c) {
  kernels::PlanarView v;
  v.data = b.data();
  v.width = w;
  v.height = h;
  v.channels = c;
  v.row_stride = kernels::round_up_row(w);
  v.plane_stride = std::ptrdiff_t(h) * v.row_stride;
  return v;
}

void print_old_vs_new(const kernels::PfadnLayerKernels &k, int cells) {
  constexpr int kRepeats = 31;
  std::printf("\nold (HWC conv2d) vs new (planar entries) kernel, tier %s, %dx%d output cells, same process, "
              "median thread CPU time of %d interleaved calls:\n",
              k.name, cells, cells, kRepeats);
  std::printf("  %-22s %12s %12s %12s %12s %7s\n", "layer", "old ms", "old GFLOP/s", "new ms", "new GFLOP/s", "ratio");
  auto row = [&](const char *name, double macs, const std::function<void()> &old_call,
                 const std::function<void()> &new_call) {
    std::vector<double> t_old, t_new;
    old_call();
    new_call();
    for (int i = 0; i < kRepeats; ++i) {
      double t0 = thread_seconds();
      old_call();
      t_old.push_back(seconds_since(t0));
      t0 = thread_seconds();
      new_call();
      t_new.push_back(seconds_since(t0));
    }
    const double o = median(t_old), n = median(t_new);
    std::printf("  %-22s %12.3f %12.1f %12.3f %12.1f %6.2fx\n", name, o * 1e3, 2.0 * macs / o / 1e9, n * 1e3,
                2.0 * macs / n / 1e9, o / n);
  };
  const int w = cells, h = cells;
  { // 3x3 12 -> 12
    AbBuffers wt(3, 12, 12, 1);
    std::vector<float> in_hwc = filled(std::size_t(w + 2) * (h + 2) * 16), out_hwc(std::size_t(w) * h * 16);
    std::vector<float> in_pl = filled(std::size_t(12) * (h + 2) * kernels::round_up_row(w + 2)),
                       out_pl(std::size_t(12) * h * kernels::round_up_row(w));
    kernels::Conv2dArgs a{hwc_view(in_hwc, w + 2, h + 2, 12), hwc_view(out_hwc, w, h, 12), &wt.w, true};
    kernels::PlanarConvArgs b{planar_view(in_pl, w + 2, h + 2, 12), planar_view(out_pl, w, h, 12), &wt.w, true};
    row("conv 3x3 12->12", double(w) * h * 9 * 12 * 12, [&] { k.conv2d(a); }, [&] { k.conv2d_planar(b); });
  }
  { // 1x1 64 -> 12 twice vs 64 -> 24 once
    AbBuffers w12a(1, 64, 12, 2), w12b(1, 64, 12, 3), w24(1, 64, 24, 4);
    std::vector<float> cube = filled(std::size_t(w) * h * 64), out_a(std::size_t(w) * h * 16),
                       out_b(std::size_t(w) * h * 16), out_pl(std::size_t(24) * h * kernels::round_up_row(w));
    kernels::Conv2dArgs a1{hwc_view(cube, w, h, 64), hwc_view(out_a, w, h, 12), &w12a.w, true};
    kernels::Conv2dArgs a2{hwc_view(cube, w, h, 64), hwc_view(out_b, w, h, 12), &w12b.w, true};
    kernels::HwcToPlanarConvArgs b{hwc_view(cube, w, h, 64), planar_view(out_pl, w, h, 24), &w24.w, true};
    row("conv 1x1 64->12 x2", double(w) * h * 64 * 24, [&] { k.conv2d(a1), k.conv2d(a2); },
        [&] { k.conv2d_hwc_to_planar(b); });
  }
  { // 1x1 12 -> 64
    AbBuffers wt(1, 12, 64, 5);
    std::vector<float> in_hwc = filled(std::size_t(w) * h * 16), out(std::size_t(w) * h * 64);
    std::vector<float> in_pl = filled(std::size_t(12) * h * kernels::round_up_row(w));
    kernels::Conv2dArgs a{hwc_view(in_hwc, w, h, 12), hwc_view(out, w, h, 64), &wt.w, true};
    kernels::PlanarToHwcConvArgs b{planar_view(in_pl, w, h, 12), hwc_view(out, w, h, 64), &wt.w, true};
    row("conv 1x1 12->64", double(w) * h * 12 * 64, [&] { k.conv2d(a); }, [&] { k.conv2d_planar_to_hwc(b); });
  }
  { // 3x3 12 -> 8
    AbBuffers wt(3, 12, 8, 6);
    std::vector<float> in_hwc = filled(std::size_t(w + 2) * (h + 2) * 16), out(std::size_t(w) * h * 8);
    std::vector<float> in_pl = filled(std::size_t(12) * (h + 2) * kernels::round_up_row(w + 2));
    kernels::Conv2dArgs a{hwc_view(in_hwc, w + 2, h + 2, 12), hwc_view(out, w, h, 8), &wt.w, true};
    kernels::PlanarToHwcConvArgs b{planar_view(in_pl, w + 2, h + 2, 12), hwc_view(out, w, h, 8), &wt.w, true};
    row("conv 3x3 12->8", double(w) * h * 9 * 12 * 8, [&] { k.conv2d(a); }, [&] { k.conv2d_planar_to_hwc(b); });
  }
}

} // namespace

void print_layer_profile(const Options &o, const Model &model, const ImageF &mosaic,
                         const kernels::PfadnLayerKernels &best, double peak512, double peak256) {
  g_profiled = &best;
  PolarPlanes planes;
  for (int threads : o.threads) {
    g_profile.clear();
    auto engine = make_engine(model, kProfiledKernels, threads, o.tile, o.tile_height);
    RawOutputs raw;
    const EngineTiming t = time_engine(*engine, mosaic, o.runs, planes, raw);
    const double frames = o.runs + 1; // the warm-up frame is clocked too
    std::printf("\nper layer, tier %s, %d thread%s (thread CPU time summed over threads, per frame):\n", best.name,
                threads, threads > 1 ? "s" : "");
    std::printf("  %-26s %6s %10s %9s %10s\n", "layer", "calls", "ms/frame", "share", "GFLOP/s");
    double kernel_s = 0, conv_s = 0, conv_macs = 0;
    for (const LayerSlot &s : g_profile.slots())
      kernel_s += s.seconds;
    for (const LayerSlot &s : g_profile.slots()) {
      std::printf("  %-26s %6ld %10.1f %8.1f%% %10.1f\n", s.name.c_str(), long(s.calls / frames),
                  s.seconds / frames * 1e3, 100.0 * s.seconds / frames * 1e3 / t.cpu_ms,
                  s.macs > 0 ? 2.0 * s.macs / s.seconds / 1e9 : 0.0);
      if (s.macs > 0) {
        conv_s += s.seconds;
        conv_macs += s.macs;
      }
    }
    const double cpu = t.cpu_ms, outside = std::max(cpu - kernel_s / frames * 1e3, 0.0);
    std::printf("  %-26s %6s %10.1f %8.1f%%   (of %.1f CPU ms per frame; wall %.1f ms)\n", "outside the kernels", "",
                outside, 100.0 * outside / cpu, cpu, t.median_ms);
    const double peak = std::string(best.name) == "avx512" ? peak512
                        : std::string(best.name) == "avx2"   ? peak256
                                                                  : 0.0;
    std::printf("  conv layers together: %.1f GFLOP/s per thread", 2.0 * conv_macs / conv_s / 1e9);
    if (peak > 0)
      std::printf(" = %.0f%% of the FMA peak", 100.0 * 2.0 * conv_macs / conv_s / 1e9 / peak);
    const double network_macs = macs_per_pixel() * double(mosaic.width()) * mosaic.height();
    std::printf(" (%.2f GMAC/frame computed, halos included, for a %.2f GMAC network: halo overhead %.1f%%)\n",
                conv_macs / frames / 1e9, network_macs / 1e9, 100.0 * (conv_macs / frames / network_macs - 1.0));
  }
  // The cells of a 12-channel map of a tile: tile / 2 plus the branch's halo.
  print_old_vs_new(best, o.tile / 2 + 8);
}

} // namespace pfadn_bench
